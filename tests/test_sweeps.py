"""Hydra sweeps: the launchers a user switches to, the thesis's sweep configs, a real local multirun."""
from __future__ import annotations

import io
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from pipeline.analysis.sweep import collect
from pipeline.setup.config import CONF_DIR
from tests.conftest import in_process


def _compose(overrides, name="config"):
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose(name, overrides=overrides, return_hydra_config=True)


@pytest.mark.parametrize("launcher", ["submitit_slurm", "slurm"])
def test_slurm_launcher_composes(launcher):
    cfg = _compose([f"hydra/launcher={launcher}", "scenario=fig09_step_reference"])
    lc = cfg.hydra.launcher
    assert lc._target_ == "hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher"
    for key in ("timeout_min", "cpus_per_task", "partition", "array_parallelism", "submitit_folder"):
        assert key in lc
    if launcher == "slurm":  # the project's preset on top of the plugin's defaults
        assert (lc.timeout_min, lc.cpus_per_task, lc.mem_gb) == (30, 2, 4)
        # the environment by its absolute path: a job on another node finds it (shared filesystem)
        assert lc.setup == [f"source {sys.prefix}/bin/activate"] and Path(sys.prefix).is_absolute()


@pytest.mark.parametrize("name, cpus, n_jobs_key", [("roa", 2, "roa.n_jobs"), ("robustness", 1, "robustness.n_jobs")])
def test_analysis_slurm_presets_size_a_job_by_its_settings(name, cpus, n_jobs_key):
    cfg = _compose([f"hydra/launcher={name}_slurm"], name)
    lc = cfg.hydra.launcher
    assert lc._target_.endswith("SlurmLauncher") and "n_jobs" not in lc
    # one CPU per process the job starts, from the analysis's own setting
    assert lc.cpus_per_task == cpus == OmegaConf.select(cfg, n_jobs_key)
    assert lc.mem_gb >= 1 and lc.timeout_min >= 30 and lc.array_parallelism == 64
    assert lc.setup == [f"source {sys.prefix}/bin/activate"]


def test_analyses_default_to_joblib_and_sweep_existing_choices():
    for name, group_keys in (("roa", ["controller"]), ("robustness", ["scenario", "controller"])):
        cfg = _compose([], name)
        assert cfg.hydra.launcher._target_.endswith("JoblibLauncher")
        params = cfg.hydra.sweeper.params
        assert list(params) == group_keys
        for group, choices in params.items():
            for choice in str(choices).split(","):
                assert (CONF_DIR / group / f"{choice}.yaml").is_file(), (group, choice)


@pytest.mark.parametrize("sweep", sorted(p.stem for p in (CONF_DIR / "sweep").glob("*.yaml")))
def test_thesis_sweeps_name_real_keys(sweep):
    cfg = _compose([f"+sweep={sweep}"])
    params = cfg.hydra.sweeper.params
    assert params
    for key, values in params.items():
        assert OmegaConf.select(cfg, key) is not None, key
        assert len(str(values).split(",")) >= 3
    assert cfg.controller.name == "io_lyapunov"


def test_joblib_multirun_and_collect(tmp_path):
    out = tmp_path / "mr"
    # in this process, the jobs one at a time (n_jobs=1: joblib runs them in the caller); joblib's worker
    # processes, each job's overrides reaching it and a failed job listed from one, with a real parent's exit
    # status: tests/test_runs.py (test_a_multirun_runs_every_valid_job_and_lists_the_failed[joblib])
    done = in_process("pipeline.cli.run", "-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=1",
                      "scenario=fig11_release_10deg", "controller.c1=5,10", "sim.t_end=2", f"hydra.sweep.dir={out}")
    assert done.returncode == 0, done.stderr[-2000:]
    table = collect(out)
    assert list(table["controller.c1"]) == [5, 10]
    assert set(table.outcome) == {"ok"} and list(table.job) == ["0", "1"]
    # the gain reaches the controller: the two runs differ
    assert table["final_state.x"].iloc[0] != table["final_state.x"].iloc[1]
    # the collect command, after the fact, detects a run sweep and writes the same table
    done = in_process("pipeline.collect", str(out))
    assert done.returncode == 0 and "pipeline.run, 2 row(s)" in done.stdout, done.stderr[-2000:]
    import pandas as pd

    pd.testing.assert_frame_equal(pd.read_csv(out / "summary.csv"), pd.read_csv(io.StringIO(
        table.to_csv(index=False, float_format="%.8g"))))


@pytest.mark.parametrize("name", ["roa", "robustness"])
@pytest.mark.parametrize("launcher", ["slurm", "submitit_local"])
def test_analyses_compose_with_submitit_launchers(name, launcher):
    # the analyses' joblib settings live in their presets, so switching launcher replaces them
    cfg = _compose([f"hydra/launcher={launcher}"], name)
    lc = cfg.hydra.launcher
    assert lc._target_.endswith("SlurmLauncher" if launcher == "slurm" else "LocalLauncher")
    assert "n_jobs" not in lc
    if launcher == "slurm":
        assert (lc.timeout_min, lc.cpus_per_task) == (30, 2)
    default = _compose([], name).hydra.launcher
    assert default.n_jobs == {"roa": 1, "robustness": 2}[name]


def test_roa_multirun_runs_with_submitit_local(tmp_path):
    out = tmp_path / "mr"
    # the sweep's parent in this process; submitit_local starts each job's own process, which runs the task.
    # Two laws without an LQR design: a job's process does not import python-control (≈ 3 CPU s each)
    done = in_process("pipeline.roa", "-m", "hydra/launcher=submitit_local", "controller=io_linearization,io_lyapunov",
                      "sim.t_end=1", "roa.grid.theta.n=5", "roa.grid.theta_dot.n=5", "roa.line.step=${deg:10}",
                      "roa.progress=false", f"hydra.sweep.dir={out}")
    assert done.returncode == 0, done.stderr[-2000:]
    import pandas as pd

    table = pd.read_csv(out / "summary.csv")
    assert sorted(table.controller) == ["io_linearization", "io_lyapunov"] and set(table.n_starts) == {25}
    assert (out / "heatmap.png").is_file() and not (out / "failures.yaml").exists()
    for case in ("io_linearization", "io_lyapunov"):
        d = out / "cart_pendulum" / "ideal" / case
        assert (d / "run.json").is_file() and (d / "roa.csv").is_file()
        assert not [p for p in d.iterdir() if p.name.startswith(".partial-")]  # staging moved, then removed


def test_a_failed_job_under_submitit_local_is_listed_and_its_dir_removed(tmp_path):
    out = tmp_path / "mr"
    # the sweep's parent in this process; submitit starts the job's own process (a law without an LQR design:
    # the job fails after building its setup, which for the LQR would import python-control first)
    done = in_process("pipeline.roa", "-m", "hydra/launcher=submitit_local", "controller=io_lyapunov", "roa.dt=-1",
                      f"hydra.sweep.dir={out}")
    assert done.returncode == 2, done.stderr[-2000:]
    assert "roa.dt must be > 0" in (out / "failures.yaml").read_text()
    assert not (out / "cart_pendulum").exists()


def test_sharded_roa_multirun_merges_into_one_case(tmp_path):
    out = tmp_path / "mr"
    # in this process (the roa command's real processes: the submitit_local tests above)
    done = in_process("pipeline.roa", "-m", "controller=lqr", "roa.shards=2", "roa.shard=range(2)",
                      "sim.t_end=1", "roa.grid.theta.n=5", "roa.grid.theta_dot.n=5", "roa.line.step=${deg:10}",
                      "roa.progress=false", "roa.n_jobs=1", f"hydra.sweep.dir={out}")
    assert done.returncode == 0, done.stderr[-2000:]
    import pandas as pd

    case = out / "cart_pendulum" / "ideal" / "lqr"
    assert sorted(p.name for p in case.glob("shard-*")) == ["shard-0-of-2", "shard-1-of-2"]
    table = pd.read_csv(out / "summary.csv")
    assert list(table.case) == ["cart_pendulum/ideal/lqr"] and list(table.n_starts) == [25]
    assert len(pd.read_csv(case / "roa.csv")) == 25 and (case / "heatmap.png").is_file()
    # without the submitting process: the merged files and the summary rebuilt from the shards alone
    written = {p: p.read_bytes() for p in (out / "summary.csv", case / "roa.csv", case / "summary.json",
                                           case / "heatmap.png")}
    for p in written:
        p.unlink()
    done = in_process("pipeline.collect", str(out))
    assert done.returncode == 0 and "pipeline.roa, 1 row(s)" in done.stdout, done.stderr[-2000:]
    assert {p: p.read_bytes() for p in written} == written


def test_sharded_robustness_multirun_merges_into_one_case(tmp_path):
    out = tmp_path / "mr"
    # the sweep in this process: its default launcher (joblib) with one job at a time runs the shards here, as
    # the ROA test above; joblib's worker processes are tested by test_joblib_multirun_and_collect and
    # tests/test_runs.py (the merge is the callback's, in the parent either way)
    done = in_process("pipeline.robustness", "-m", "scenario=fig09_step_reference", "controller=lqr",
                      "robustness.shards=2", "robustness.shard=range(2)", "robustness.n=4", "sim.t_end=2",
                      "robustness.progress=false", "hydra.launcher.n_jobs=1", f"hydra.sweep.dir={out}")
    assert done.returncode == 0, done.stderr[-2000:]
    import pandas as pd

    case = out / "parameters" / "fig09_step_reference" / "cart_pendulum" / "ideal" / "lqr"
    assert sorted(p.name for p in case.glob("shard-*")) == ["shard-0-of-2", "shard-1-of-2"]
    table = pd.read_csv(out / "summary.csv")
    assert list(table.case) == ["parameters/fig09_step_reference/cart_pendulum/ideal/lqr"] and list(table.n) == [4]
    assert list(pd.read_csv(case / "runs.csv").run) == [0, 1, 2, 3] and (case / "distributions.png").is_file()
