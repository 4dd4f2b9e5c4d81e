"""Monte Carlo robustness: per-run metrics equal the single-run path's; seeds are what they claim."""
from __future__ import annotations

import json
import shutil

import numpy as np
import pandas as pd
import pytest

from pipeline.analysis import robustness
from pipeline.cli import robustness as rob_cli
from pipeline.core.validation import ConfigError
from pipeline.setup.config import compose
from pipeline.setup.scenario import run
from tests.conftest import ROBUSTNESS_CASE, ROBUSTNESS_SHARDS


def test_metrics_of_run_i_equal_the_configured_single_run():
    cfg = compose(["robustness.n=6", "sim.t_end=8", "robustness.progress=false"], config_name="robustness")
    table, summ = robustness.study(cfg)
    assert summ["n"] == 6 and summ["perturbed_params"] == ["M", "m", "l", "J", "Beq", "Bp"]
    f = table[[c for c in table if c.endswith("_factor")]].to_numpy()
    assert np.all((f >= 0.8) & (f <= 1.2)) and np.ptp(f) > 0.1
    for i in (0, 5):
        _, m, built = run(compose(["scenario=fig09_step_reference", "sim.t_end=8",
                                   "plant.perturbation.fraction=0.2", f"plant.perturbation.seed={i}"]))
        assert built.setup.plant.params.M == pytest.approx(table.M_factor[i] * 0.56755)
        assert m["outcome"] == table.outcome[i]
        assert table.peak_abs_angle_deg[i] == pytest.approx(m["peak_abs_theta_deg"], abs=1e-3)
        # settling times read off the same 10 ms samples: equal to a sample
        assert table.settling_time_angle[i] == pytest.approx(m["settling_time_theta"], abs=0.011)
        assert table.settling_time_x[i] == pytest.approx(m["settling_time_x"], abs=0.011)
    assert summ["success_rate"] == table.success.mean()


def test_noise_study_seeds():
    cfg = compose(["scenario=fig13_noise_x_theta_square", "robustness.study=noise",
                   "robustness.n=3", "sim.t_end=2", "robustness.progress=false"], config_name="robustness")
    table, summ = robustness.study(cfg)
    assert list(table.noise_seed_x) == [23341, 23343, 23345]      # run 0 is the scenario as configured
    assert list(table.noise_seed_theta) == [23342, 23344, 23346]  # no seed shared by two channels
    assert summ["study"] == "noise" and summ["fraction"] is None
    assert table.theta_final.nunique() == 3


def test_noise_study_needs_noise():
    cfg = compose(["robustness.study=noise", "robustness.n=2"],
                  config_name="robustness")
    with pytest.raises(ConfigError, match="no signals.noise"):
        robustness.study(cfg)


SMALL = ["robustness.n=5", "sim.t_end=4", "robustness.progress=false", "controller=io_lyapunov"]


@pytest.mark.xdist_group("robustness_shards")
def test_two_shards_merged_equal_one_study(tmp_path, robustness_shards):
    whole, shards = robustness_shards  # the study whole and as two shards (tests/conftest.py), merged here
    assert ROBUSTNESS_SHARDS == SMALL
    shutil.copytree(shards, tmp_path / "sweep")
    case = tmp_path.joinpath("sweep", *ROBUSTNESS_CASE)
    for k in range(2):
        part = case / f"shard-{k}-of-2"
        # run i keeps the seed of run i in the unsharded study: runs 0..1 and 2..4 (the slice's table as
        # the task wrote it, so each shard is simulated once)
        table = pd.read_csv(part / "runs.csv")
        assert list(table.run) == [[0, 1], [2, 3, 4]][k] and list(table.perturbation_seed) == list(table.run)
        assert not (part / "distributions.png").exists()  # a slice: no figure of its own
    table = rob_cli.write_summary(tmp_path / "sweep")
    assert len(table) == 1 and table.n[0] == 5
    # per-run draws and outcomes, same order; the file as the unsharded run writes it
    assert (case / "runs.csv").read_text() == (whole / "runs.csv").read_text()
    a, b = (json.loads((d / "summary.json").read_text()) for d in (whole, case))
    assert b.pop("merged_from") == 2
    for s in (a, b):
        assert "seconds" not in s  # the timings are in timing.json: summary.json is the same for identical runs
    assert a == b
    assert a["outcomes"] and sum(a["outcomes"].values()) == 5
    assert (case / "distributions.png").read_bytes() == (whole / "distributions.png").read_bytes()
    assert len(rob_cli.write_summary(tmp_path / "sweep")) == 1  # the merged case is not counted twice


def test_a_missing_robustness_shard_is_reported_not_merged(tmp_path, capsys):
    case = tmp_path / "parameters" / "fig09_step_reference" / "cart_pendulum" / "ideal" / "io_lyapunov"
    over = [*SMALL, "robustness.shards=3", "robustness.shard=2"]
    rob_cli.task(compose(over, config_name="robustness"), case / "shard-2-of-3", over)
    assert not len(rob_cli.write_summary(tmp_path))
    assert "shards [0, 1] of 3 missing" in capsys.readouterr().err
    assert not (case / "runs.csv").exists()


@pytest.mark.parametrize("override, key", [("robustness.shard=2", "robustness.shard"),
                                           ("robustness.shards=0", "robustness.shards"),
                                           ("robustness.shard=0.5", "robustness.shard")])
def test_bad_robustness_shard_is_a_config_error(override, key):
    base = [o for o in ("robustness.shards=2", "robustness.shard=0") if o.split("=")[0] != override.split("=")[0]]
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")) as err:
        robustness.study(compose([*SMALL, *base, override], config_name="robustness"))
    assert "\n" not in str(err.value)


def test_success_reads_the_reference_held_at_the_end_not_a_change_at_t_end():
    """Fig. 10's square wave (period 20 s) changes level exactly at its 40 s horizon: the cart is
    judged against the level of [30, 40) s (−0.5 m), not the +0.5 m that starts at t_end."""
    from pipeline.analysis.roa import cart_reference
    from pipeline.setup.scenario import build_setup

    setup = build_setup(compose(["scenario=fig10_square_reference"])).setup
    assert setup.reference(setup.t_end) == pytest.approx(0.5)      # the new period's level
    assert cart_reference(setup) == pytest.approx(-0.5)
    cfg = compose(["scenario=fig10_square_reference", "robustness.n=2", "robustness.fraction=0.01",
                   "robustness.progress=false"], config_name="robustness")
    table, summ = robustness.study(cfg)
    assert table.x_final.to_numpy() == pytest.approx(-0.5, abs=0.01)
    assert summ["success_rate"] == 1.0 and table.settling_time_x.notna().all()


def test_compiled_batch_engine_gives_the_numpy_study():
    """sim.batch_engine=compiled (the default) integrates the same RK4 with the same events as
    sim.batch_engine=numpy: outcomes and successes equal, every number equal to rounding."""
    base = ["robustness.n=6", "sim.t_end=8", "robustness.progress=false", "controller=io_lyapunov"]
    t_np, s_np = robustness.study(compose([*base, "sim.batch_engine=numpy"], config_name="robustness"))
    t_c, s_c = robustness.study(compose([*base, "sim.batch_engine=compiled"], config_name="robustness"))
    assert list(t_c.outcome) == list(t_np.outcome) and list(t_c.success) == list(t_np.success)
    assert s_c["success_rate"] == s_np["success_rate"]
    for col in ("peak_abs_angle_deg", "settling_time_angle", "settling_time_x"):
        np.testing.assert_allclose(t_c[col], t_np[col], rtol=1e-9, atol=1e-12, equal_nan=True)


def test_batch_engine_is_checked():
    cfg = compose(["robustness.n=2", "sim.batch_engine=fast"], config_name="robustness")
    with pytest.raises(ConfigError, match="sim.batch_engine"):
        robustness.study(cfg)


def test_a_law_that_does_not_broadcast_runs_on_the_compiled_batch_and_is_refused_on_numpy():
    """swing_up_catch's mode switch does not broadcast over a numpy batch, but the compiled batch kernel
    has its form: the study runs there (each run's outcome and peak angle those of the configured single
    run, as in the first test), and asked for the numpy batch it is refused in one line naming the key."""
    base = ["robustness.n=4", "sim.t_end=8", "robustness.progress=false", "controller=swing_up_catch"]
    # at half the default batch step: the fixed-step RK4's own error in the peak is then <= 1.8e-4 deg on
    # these runs (1.3e-3 deg at the default 5 ms step), measured against the adaptive single runs; 2 %
    # more cart mass moves the peak by 3.3e-3 deg
    table, summ = robustness.study(compose([*base, "robustness.dt=0.0025"], config_name="robustness"))
    assert summ["n"] == 4 and summ["success_rate"] == table.success.mean()
    for i in (0, 3):
        _, m, _ = run(compose(["scenario=fig09_step_reference", "sim.t_end=8", "controller=swing_up_catch",
                               "plant.perturbation.fraction=0.2", f"plant.perturbation.seed={i}"]))
        assert m["outcome"] == table.outcome[i]
        assert table.peak_abs_angle_deg[i] == pytest.approx(m["peak_abs_theta_deg"], abs=5e-4)
    with pytest.raises(ConfigError, match=r"sim.batch_engine=numpy\): .*TypeError"):
        robustness.study(compose([*base, "sim.batch_engine=numpy"], config_name="robustness"))
