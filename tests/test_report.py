"""The report generator: composition, cache, measurements, and a small end-to-end build."""
from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

from pipeline.analysis import stability as an
from pipeline.model.plants.cart_pendulum import PRINTED_A, PRINTED_B, CartPendulum, CartPendulumParams
from pipeline.report import registry as reg
from pipeline.report import report as rp
from pipeline.report.tables import implied_parameters
from pipeline.setup.config import compose, searchpath_override, to_plain
from pipeline.store.compose import compose_run
from pipeline.store.pool import Runner
from pipeline.store.runs import Run, scenario_run

SHORT = ("sim.t_end=1",)


def test_compose_run_without_a_run_store_writes_nothing(monkeypatch, tmp_path):
    # pendulum-repro identify and league compose through it and keep no run store
    from pipeline.store import compose as memo

    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(memo._COMPOSE, "dir", None)
    monkeypatch.setattr(memo._PLAIN, "table", None)
    memo._group_config.cache_clear()
    memo.resolved_config(["scenario=fig04_impulse", "sim.t_end=1"], config_name="roa")
    memo.flush_configs()
    memo._group_config.cache_clear()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("config_name, overrides", [
    ("config", ["scenario=fig09_step_reference", "controller.c1=85"]),
    ("config", ["scenario=fig06_lqr_linear_theta5", "signals.input.kind=step", "signals.input.amplitude=1"]),
    ("config", ["scenario=fig11_release_10deg", "plant=cart_pendulum_table1", "plant.initial_state.theta=${deg:1}"]),
    ("config", ["controller=lqr", "controller.Q=[10,1,10,1]"]),
    ("config", ["scenario=fig05_release_5deg", "+sensors.resolution.x=1e-4", "~sensors.velocity_filter"]),
    ("roa", ["plant=two_wheel", "actuator=pwm_driver", "controller=servo_lqr", "roa/grid=two_wheel_psi",
             "roa.dt=0.002", "roa.line.step=${deg:0.5}", "+roa.note=x", "~roa.verify"]),
    ("roa", ["scenario=fig11_release_10deg", "controller=sliding_mode", "actuator.force_limit=20.0"]),
    ("robustness", ["scenario=fig09_step_reference", "robustness.n=30", "robustness.fraction=0.1",
                    "+sensors.resolution.theta=0.0015", "~robustness.progress"]),
    # a user's config folder on the search path: Hydra composes it all (examples/custom_controller)
    ("config", [searchpath_override(Path(__file__).parents[1] / "examples" / "custom_controller" / "conf"),
                "controller=pole_placement", "plant.params.m=0.2"]),
])
def test_compose_run_equals_hydra_compose(config_name, overrides):
    assert (to_plain(compose_run(overrides, config_name=config_name))
            == to_plain(compose(overrides, config_name=config_name)))


def test_a_shared_composition_is_the_kept_one_and_resolves_as_a_copy_would():
    from pipeline.store.compose import resolved_config

    groups = ["scenario=fig12_noise_x_square", "actuator=dc_motor_lqr"]
    assert compose_run(groups, shared=True) is compose_run(groups, shared=True)  # no copy
    assert compose_run(groups) is not compose_run(groups, shared=True)
    valued = [*groups, "actuator.v_max=24.0"]
    assert compose_run(valued, shared=True) is not compose_run(valued, shared=True)  # a value: its own copy
    assert resolved_config(groups) == to_plain(compose(groups))
    assert resolved_config(valued) == to_plain(compose(valued)) != resolved_config(groups)
    assert to_plain(compose_run(groups, shared=True)) == to_plain(compose(groups))  # the copy above left it as it was


#: one composition per plant, actuator and config name the report composes
SESSION_CASES = [("config", ["scenario=fig09_step_reference"]),
                 ("config", ["scenario=fig12_noise_x_square", "actuator=dc_motor_lqr"]),
                 ("config", ["scenario=tw_push"]),
                 ("roa", ["plant=two_wheel", "actuator=pwm_driver", "controller=servo_lqr", "roa/grid=two_wheel_psi"]),
                 ("robustness", ["scenario=fig09_step_reference", "robustness.n=30"])]


def _composed(cases):
    return [to_plain(compose(overrides, config_name=name)) for name, overrides in cases]


def _error(overrides):
    with pytest.raises(Exception) as info:
        compose(overrides)
    return type(info.value), str(info.value)


def test_a_composition_session_composes_what_hydra_composes():
    # one Hydra initialisation for the block (the report's), the same compositions and errors as without
    from pipeline.setup.config import composition_session

    alone = _composed(SESSION_CASES)
    bad = ["scenario=no_such_scenario"]
    error = _error(bad)
    with composition_session():
        first, again = _composed(SESSION_CASES), _composed(SESSION_CASES[::-1])[::-1]
        assert _error(bad) == error
    assert first == again == alone


@pytest.mark.parametrize("overrides", [["scenario=fig12_noise_x_square", "actuator=dc_motor_lqr"],
                                       ["scenario=tw_balance_tilt5_zoh"], ["scenario=fig04_impulse"]])
def test_yaml_of_is_omegaconfs_yaml(overrides):
    from omegaconf import OmegaConf

    from pipeline.store.compose import resolved_config, yaml_of

    plain = resolved_config(overrides)
    assert yaml_of(plain) == OmegaConf.to_yaml(OmegaConf.create(plain))


def test_yaml_of_quotes_and_breaks_as_omegaconf_does():
    # strings YAML would read as numbers, booleans or nulls; interpolations, unicode, long lines, int keys
    from omegaconf import OmegaConf

    from pipeline.store.compose import yaml_of

    plain = {"a": "1e-3", "b": "1.0", "c": "???", "d": "${x}", "e": "yes", "f": "null", "g": "1_000", "h": ".inf",
             "i": "0x10", "j": "on", "k": "é ü", "m": "a: b", "n": "-", "o": "", "p": [1, 2.5, None, True, 1e-300],
             "s": "line\nbreak", "t": "x " * 100, 1: "int key", "v": "+1", "w": "~", "nested": {"deep": [{"z": 3}]}}
    assert yaml_of(plain) == OmegaConf.to_yaml(OmegaConf.create(plain))


@pytest.mark.parametrize("bad", [["scenario=fig09_step_reference", "controller.nokey=1"],
                                 ["scenario=fig06_lqr_linear_theta5", "+signals.input.amplitude=1"],
                                 ["scenario=no_such_scenario"], ["~sensors.no_such_key"],
                                 ["~sensors.velocity=False"]])
@pytest.mark.parametrize("config_name", ["config", "roa"])
def test_compose_run_rejects_what_hydra_rejects(bad, config_name):
    with pytest.raises(Exception) as ours:
        compose_run(bad, config_name=config_name)
    with pytest.raises(Exception) as hydras:
        compose(bad, config_name=config_name)
    assert type(ours.value) is type(hydras.value)


def test_a_worker_builds_the_compiled_engine_whose_lock_is_free(monkeypatch, tmp_path):
    import fcntl
    import threading

    from pipeline.setup import warmup
    from pipeline.store import pool

    done = []
    monkeypatch.setitem(warmup.WARMUPS, "single", lambda: done.append("single"))
    monkeypatch.setitem(warmup.WARMUPS, "batch", lambda: done.append("batch"))
    monkeypatch.setattr("pipeline.sim.compiled.CACHE_DIR", tmp_path)
    pool._compiled_once(("single", "batch"))  # not a pool worker: compiles on first use, as before
    assert done == []
    monkeypatch.setitem(pool._WARMED, "pending", {"single", "batch"})
    with open(tmp_path / "report-single.lock", "w") as other:  # another worker compiles the single-run engine
        fcntl.flock(other, fcntl.LOCK_EX)
        threading.Timer(0.5, fcntl.flock, (other, fcntl.LOCK_UN)).start()
        pool._compiled_once(("single", "batch"))
    assert done == ["batch", "single"]
    pool._compiled_once(("single", "batch"))  # once per worker
    assert done == ["batch", "single"]


def test_a_warm_up_that_succeeded_for_the_cache_directory_is_not_run_again(tmp_path):
    import shutil

    from pipeline.setup.warmup import built_once

    done = []

    def fails():
        done.append("fails")
        raise RuntimeError("no kernel")

    warmups = {"single": lambda: done.append("single"), "batch": lambda: done.append("batch"), "fails": fails}
    cache = tmp_path / "numba"
    built_once(["single", "batch"], "t-", warmups, cache)
    assert sorted(done) == ["batch", "single"]
    built_once(["single", "batch"], "u-", warmups, cache)  # another process's, later: nothing to build
    assert sorted(done) == ["batch", "single"]
    for _ in range(2):  # a failed warm-up leaves no marker: tried again
        with pytest.raises(RuntimeError, match="no kernel"):
            built_once(["fails"], "t-", warmups, cache)
    assert done.count("fails") == 2
    shutil.rmtree(cache)  # the cache deleted: built again
    built_once(["single"], "t-", warmups, cache)
    assert done.count("single") == 2


def test_a_worker_loads_the_batch_kernel_only_for_a_task(monkeypatch, tmp_path):
    from pipeline.setup import warmup
    from pipeline.store import pool

    done = []
    monkeypatch.setitem(warmup.WARMUPS, "single", lambda: done.append("single"))
    monkeypatch.setitem(warmup.WARMUPS, "batch", lambda: done.append("batch"))
    monkeypatch.setattr("pipeline.sim.compiled.CACHE_DIR", tmp_path)
    monkeypatch.setitem(pool._WARMED, "pending", {"single", "batch"})
    pool._compiled_once(("single",))  # a run
    pool._compiled_once(("single", "batch"))  # then a task
    assert done == ["single", "batch"]


def test_cache_miss_then_hit_returns_the_same_trajectory(tmp_path):
    from pipeline.setup.scenario import run as run_scenario

    run = scenario_run("fig09_step_reference", *SHORT)
    lines = []
    first = Runner(tmp_path, n_jobs=1, progress=lines.append).get(run)
    second = Runner(tmp_path, n_jobs=1, progress=lines.append).get(run)
    assert not first.cached and second.cached
    assert "miss" in lines[0] and "hit" in lines[1]
    result, metrics, _ = run_scenario(compose_run(run.overrides))
    fresh = result.trajectory
    # the CSV round-trips every float exactly
    np.testing.assert_array_equal(second.trajectory[fresh.columns].to_numpy(), fresh.to_numpy())
    assert second.metrics["outcome"] == metrics["outcome"] == "ok"
    assert (tmp_path / first.key / "config.json").exists()


def test_a_different_config_is_a_different_entry(tmp_path):
    runner = Runner(tmp_path, n_jobs=1, progress=None)
    a = runner.get(scenario_run("fig09_step_reference", *SHORT))
    b = runner.get(scenario_run("fig09_step_reference", *SHORT, "controller.c1=20"))
    assert a.key != b.key and a.config_hash != b.config_hash


def test_failed_runs_are_reported_not_cached_and_do_not_stop_others(tmp_path):
    runs = [scenario_run("fig09_step_reference", *SHORT, "plant.params.m=-1"),
            scenario_run("fig09_step_reference", *SHORT, "controller.nokey=3"),
            scenario_run("fig11_release_10deg", *SHORT)]
    out = Runner(tmp_path, n_jobs=2, progress=None).run_all(runs)
    bad_param, bad_key, good = (out[r] for r in runs)
    assert "plant.params.m must be > 0" in bad_param.error
    assert bad_key.error and bad_key.key is None
    assert good.ok and good.outcome == "ok"
    entries = [p for p in tmp_path.iterdir() if not p.name.startswith(".") and p.name not in ("compose", "memo")]
    assert [p.name for p in entries] == [good.key]


def _kill_worker(cache_dir):
    os._exit(3)  # a worker that dies (segfault, OOM kill) rather than raising


def test_a_dead_worker_is_reported_and_the_pool_replaced(tmp_path):
    from pipeline.store.runs import Task

    lines = []
    with Runner(tmp_path, n_jobs=2, progress=lines.append) as runner:
        runner.run_all([], tasks=[Task("die", 1.0, _kill_worker)])
        assert [line for line in lines if line.startswith("[task] die: FAILED die: BrokenProcessPool")]
        after = runner.get(scenario_run("fig09_step_reference", *SHORT))  # on a fresh pool
    assert after.ok and not after.cached


def test_leftover_temporary_directory_is_not_an_entry(tmp_path):
    run = scenario_run("fig09_step_reference", *SHORT)
    runner = Runner(tmp_path, n_jobs=1, progress=None)
    key = runner._prepare(run).key
    (tmp_path / f".tmp-{key[:12]}-interrupted").mkdir()   # what a killed writer leaves behind
    assert not runner.get(run).cached


def test_crossings_and_reversals_on_known_signals():
    t = np.linspace(0, 10, 2001)
    assert an.crossings(np.sin(t), 0.0, 0.01) == 3          # zeros at pi, 2 pi, 3 pi
    assert an.reversals(np.sin(t), 0.01) == 3               # extrema at pi/2, 3 pi/2, 5 pi/2
    assert an.reversals(t, 0.01) == 0
    assert an.crossings(1e-3 * np.sin(50 * t), 0.0, 0.01) == 0  # chatter inside the band


def test_spearman_is_the_rank_correlation():
    # 1 - 6 sum(d^2) / (n (n^2 - 1)) without ties: d = (-1, 1, -1, 1, 0), so 1 - 24/120 = 0.8 exactly
    assert an.spearman([1, 2, 3, 4, 5], [2, 1, 4, 3, 5]) == pytest.approx(0.8, abs=1e-15)
    assert an.spearman([1, 2, 3, 4], [10, 20, 30, 45]) == pytest.approx(1.0, abs=1e-15)
    assert an.spearman([1, 2, 3, 4], [4, 3, 2, 1]) == pytest.approx(-1.0, abs=1e-15)
    # ties share their mean rank, as scipy.stats.spearmanr: the two differ by rounding only (measured at most
    # 2.2e-16 over 1000 random cases of 3-101 points, with and without ties)
    from scipy.stats import spearmanr

    rng = np.random.default_rng(1)
    for n in (3, 7, 30, 101):
        a, b = rng.integers(0, 5, n).astype(float), rng.normal(size=n)
        assert an.spearman(a, b) == pytest.approx(spearmanr(a, b).statistic, abs=1e-14)
    assert np.isnan(an.spearman([1, 1, 1], [1, 2, 3]))
    assert an.trend([1, 2, 3, 4, 5], [2, 1, None, 3, 5])["rho"] == pytest.approx(0.8, abs=1e-15)


def test_verdict_rule():
    c = [reg.Check("a", 1, True, ""), reg.Check("b", 2, False, "")]
    assert reg.Verdict.from_checks(c).verdict == "partly"
    assert reg.Verdict.from_checks(c[:1]).verdict == "reproduced"
    assert reg.Verdict.from_checks(c[1:]).verdict == "not reproduced"


def test_c1_boundary_is_the_thesis_84():
    # the thesis (ch. 5): 'para c1 > 84, o sistema começa a oscilar de forma crescente'
    from pipeline.report.claims import BOUNDARY_GRIDS

    b = an.stability_boundary(["scenario=fig11_release_10deg"], "controller.c1",
                              BOUNDARY_GRIDS["controller.c1"], 10.0)
    assert b["stable_side"] == "below"
    assert 83.5 < b["boundary"] < 84.5


def test_implied_parameters_reproduce_the_printed_matrices():
    imp = implied_parameters()
    # by hand from (4.1): 37/(9.81*3.22), 2.4/(9.81*3.22), 1.06 * (2.4/(9.81*3.22))/3.22
    assert imp["m+M"] == pytest.approx(1.1713, abs=1e-4)
    assert imp["m l"] == pytest.approx(0.07598, abs=1e-5)
    assert imp["m l²+J"] == pytest.approx(0.02501, abs=1e-5)
    assert imp["J with m = 0.16985"] < 0
    # a mass above the bound gives a physical set whose Jacobian is (4.1) to its printed digits
    m = 1.05 * imp["smallest m for J ≥ 0"]
    l = imp["m l"] / m
    p = CartPendulumParams(M=imp["m+M"] - m, m=m, l=l, J=imp["m l²+J"] - m * l ** 2, Beq=5.4, Bp=2.4e-3, g=9.81)
    A, B = CartPendulum(p).jacobian()
    np.testing.assert_allclose(A, PRINTED_A, rtol=0.01, atol=1e-4)
    np.testing.assert_allclose(B, PRINTED_B, rtol=0.01)


def test_fig4_cart_rests_at_impulse_over_beq(tmp_path):
    # momentum balance (3.17): d/dt [(M+m) x_dot - m l cos(theta) theta_dot] = F - Beq x_dot, and the
    # system starts and ends at rest, so Beq * x_final = the impulse
    res = Runner(tmp_path, n_jobs=1, progress=None).get(scenario_run("fig04_impulse"))
    x_final = res.trajectory["x"].iloc[-1]
    assert x_final == pytest.approx(0.1 / 5.4, abs=2e-4)


def _failing(trajectories, item, extra):
    raise RuntimeError("plot exploded")


def test_small_build_reports_failures_in_place_and_reruns_from_cache(tmp_path, monkeypatch):
    rp.load_items()
    figs = {f.id: f for f in reg.FIGURES}
    claims = {c.id: c for c in reg.CLAIMS}
    tables = {t.id: t for t in reg.TABLES}
    bad_run = scenario_run("fig09_step_reference", "plant.params.m=-1")
    monkeypatch.setattr(reg, "FIGURES", [
        figs["fig09"],
        reg.FigureItem("broken_run", "thesis", "a run that cannot be built", {"x": bad_run}, plot=figs["fig09"].plot),
        reg.FigureItem("broken_plot", "thesis", "a plot that raises", {"x": figs["fig09"].runs["simulated"]},
                       plot=_failing)])
    monkeypatch.setattr(reg, "CLAIMS", [claims["C09"]])
    monkeypatch.setattr(reg, "TABLES", [tables["params"]])
    monkeypatch.setattr(reg, "AMBIGUITIES", [])
    out, cache = tmp_path / "report", tmp_path / "cache"
    summary = rp.build(out, cache, n_jobs=1, progress=lambda s: None)
    assert {f.split(":")[0] for f in summary["failures"]} == {"figure broken_run", "figure broken_plot"}
    assert summary["claims"][0]["verdict"] == "reproduced"
    html = "".join(p.read_text() for p in sorted(out.glob("*.html")))   # index.html and the part pages
    assert 'src="figures/fig09.png"' in html and (out / "figures" / "fig09.png").exists()
    assert "plot exploded" in html and "plant.params.m must be &gt; 0" in html
    assert (out / "tables" / "params.csv").exists() and "| symbol" in (out / "report.md").read_text()
    report = json.loads((out / "report.json").read_text())
    assert report["runs"][0]["command"].startswith("python -m pipeline.run scenario=fig09_step_reference")
    # the build's phases, in order, each with its wall and CPU seconds (n_jobs=1: no workers)
    phases = report["timing"]["phases"]
    assert [p["phase"] for p in phases] == ["items_loaded", "runs_and_tasks", "claims_ambiguities_tables",
                                            "figures_waited", "pool_closed", "rendered"]
    assert all(p["wall"] >= 0 and p["cpu_main"] >= 0 for p in phases)
    # each phase's wall is rounded to 1 ms (report.py): their sum may exceed the total by half a ms per phase
    assert sum(p["wall"] for p in phases) <= report["timing"]["total_seconds"] + 0.5e-3 * len(phases)
    again = rp.build(out, cache, n_jobs=1, progress=lambda s: None)
    assert again["timing"]["simulated"] == 0
    assert again["figures"]["fig09"]["cached"] is True


def test_registry_rejects_duplicate_ids():
    rp.load_items()
    with pytest.raises(ValueError):
        reg.figure(reg.FIGURES[0])


def _letters(text: str) -> str:
    """Lower-case letters and digits only, with the thesis's LaTeX symbols spelled as in the quotes."""
    for latex, plain in (("\\theta", "θ"), ("^\\circ", "°"), ("\\pm", "±"), ("−", "-")):
        text = text.replace(latex, plain)
    return "".join(ch for ch in text.lower() if ch.isalnum())


def test_every_claim_quotes_the_thesis():
    from pipeline.store.keys import ROOT

    path = ROOT.parent / "shared" / "seeds" / "cart_pendulum_thesis.txt"
    if not path.exists():
        pytest.skip("thesis text not beside the checkout")
    thesis = _letters(path.read_text(encoding="utf-8"))
    rp.load_items()
    for c in reg.CLAIMS:
        for piece in re.split(r"\[[^\]]*\]", c.quote_pt):  # [...] and [editorial words] are not quoted
            assert _letters(piece) in thesis, (c.id, piece[:60])


def _fill(cache_dir, overrides):
    """A prefetch task: simulates one run into the cache, as motor.bisect_row does for its bisection."""
    res = Runner(cache_dir, n_jobs=1, progress=None).run_all([Run(tuple(overrides))])
    return next(iter(res.values())).outcome


def test_prefetch_task_fills_the_cache_for_the_runs(tmp_path):
    from pipeline.store.runs import Task

    run = Run(("scenario=fig04_impulse", "sim.t_end=0.5"))
    lines = []
    out = Runner(tmp_path, n_jobs=1, progress=lines.append).run_all(
        [run], tasks=[Task("fill", 1e9, _fill, (run.overrides,))])  # tasks start before the runs
    assert [line for line in lines if line.startswith("[task] fill: ok")]
    assert out[run].ok and out[run].cached  # found in the cache: the task had simulated it
    assert len([p for p in tmp_path.iterdir() if p.is_dir() and p.name not in ("compose", "memo")]) == 1


def test_summary_comes_first_and_reads_the_built_results(tmp_path, monkeypatch):
    rp.load_items()
    figs = {f.id: f for f in reg.FIGURES}
    claims = {c.id: c for c in reg.CLAIMS}
    tables = {t.id: t for t in reg.TABLES}
    monkeypatch.setattr(reg, "FIGURES", [figs["fig09"]])
    monkeypatch.setattr(reg, "CLAIMS", [claims["C09"]])
    monkeypatch.setattr(reg, "TABLES", [tables["matrices_41"]])
    monkeypatch.setattr(reg, "AMBIGUITIES", [])
    out = tmp_path / "report"
    summary = rp.build(out, tmp_path / "cache", n_jobs=1, progress=lambda s: None)
    assert summary["failures"] == []
    html = (out / "index.html").read_text()
    assert 'id="summary"' in html and "<img" not in html and "<figure" not in html   # the figures: their pages
    assert 'href="thesis.html#reproductions-of-thesis-figures' in html              # listed in the contents
    rows = {r["result"]: r for r in summary["headline"]}
    r41 = rows["(4.1) and where it comes from"]
    assert r41["error"] is None and r41["verdict"] == "partly"      # Quanser's set matches, Table 1 does not
    assert any(s.endswith("8 of 8") for s in r41["ideal"]) and any(s.endswith("0 of 8") for s in r41["ideal"])
    assert rows["c1 stability limit"]["error"].startswith("not built")   # its table is not in this build
    md = (out / "report.md").read_text()
    assert 'id="summary"' in md
    # every verdict counted, the zeros too (a "0 not reproduced" is a finding), and no dangling separator
    counts = re.search(r"^Claims \(1\): (\d+) reproduced, (\d+) partly, (\d+) not reproduced\.$", md, re.M)
    assert counts and sum(map(int, counts.groups())) == 1


def test_figures_without_svg_when_the_conf_leaves_it_out(tmp_path, monkeypatch):
    rp.load_items()
    figs = {f.id: f for f in reg.FIGURES}
    monkeypatch.setattr(reg, "FIGURES", [figs["fig09"]])
    for kind in ("CLAIMS", "TABLES", "AMBIGUITIES"):
        monkeypatch.setattr(reg, kind, [])
    monkeypatch.setattr(rp, "figure_formats", lambda: ("png",))
    out = tmp_path / "report"
    (out / "figures").mkdir(parents=True)
    (out / "figures" / "fig09.svg").write_text("<svg/>")  # from a build with both formats
    summary = rp.build(out, tmp_path / "cache", n_jobs=1, progress=lambda s: None)
    assert (out / "figures" / "fig09.png").exists() and not (out / "figures" / "fig09.svg").exists()
    assert summary["figures"]["fig09"]["svg"] is None
    html = (out / "thesis.html").read_text()
    assert '<a href="figures/fig09.png"><img src="figures/fig09.png"' in html and "fig09.svg" not in html


@pytest.mark.parametrize("formats", [["svg"], ["png", "pdf"], "png", ["png", "png"]])
def test_figure_formats_that_cannot_be_used_are_one_line_exit_2(tmp_path, monkeypatch, capsys, formats):
    import pipeline.setup.config as config
    from pipeline.report.__main__ import main

    settings = config.report_settings
    monkeypatch.setattr(config, "report_settings",
                        lambda name: {"formats": formats} if name == "figures" else settings(name))
    assert main(["--out", str(tmp_path / "report"), "--cache", str(tmp_path / "cache")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: conf/report/figures.yaml: formats") and "\n" not in err
    assert not (tmp_path / "report").exists() and not (tmp_path / "cache").exists()


#: every root config, both plants, a launcher chosen on the command line, a user's folder on the search path
HYDRA_NODE_CASES = [("config", []), ("config", ["scenario=fig12_noise_x_square", "actuator=dc_motor_lqr"]),
                    ("config", ["scenario=tw_push"]), ("league", []), ("identify", []), ("linearize", []),
                    ("supply_voltage", []), ("robustness", ["scenario=fig09_step_reference"]),
                    ("roa", ["plant=two_wheel", "actuator=pwm_driver", "controller=servo_lqr", "roa/grid=two_wheel_psi"]),
                    ("roa", ["hydra/launcher=roa_slurm", "hydra.launcher.timeout_min=5"]),
                    ("roa", ["hydra.launcher.n_jobs=4"]), ("robustness", ["hydra.job.chdir=true"]),
                    ("config", [searchpath_override(Path(__file__).parents[1] / "examples" / "custom_controller" / "conf"),
                                "controller=pole_placement"])]


@pytest.mark.parametrize("config_name, overrides", HYDRA_NODE_CASES)
def test_a_composition_without_the_hydra_node_is_hydras(config_name, overrides):
    # compose() deletes the groups of Hydra's own defaults list (~hydra/help, ...) that fill the hydra node
    # it drops: the config is what Hydra composes with them, resolved and as YAML
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    from pipeline.setup.config import CONF_DIR, without_hydra_node

    assert {"~hydra/help", "~hydra/launcher", "~hydra/job_logging"} <= set(without_hydra_node([]))
    assert "~hydra/launcher" not in without_hydra_node(["hydra/launcher=roa_slurm"])
    assert "~hydra/launcher" not in without_hydra_node(["hydra.launcher.n_jobs=4"])  # a value set in its node
    ours = compose(overrides, config_name=config_name)
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        theirs = hydra_compose(config_name=config_name, overrides=list(overrides))
    assert to_plain(ours) == to_plain(theirs)
    assert OmegaConf.to_yaml(ours) == OmegaConf.to_yaml(theirs)


def test_a_hydra_group_chosen_with_a_package_is_refused_as_hydra_refuses_it():
    # the overrides are read by Hydra's parser, so the group of hydra/launcher@<package>=... is not deleted
    # under it: the composition fails with Hydra's own message, not with one about a deleted entry
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from pipeline.setup.config import CONF_DIR, without_hydra_node

    bad = ["hydra/launcher@hydra.launcher=basic"]
    assert "~hydra/launcher" not in without_hydra_node(bad)
    with pytest.raises(Exception) as ours:
        compose(bad, config_name="roa")
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"), pytest.raises(Exception) as hydras:
        hydra_compose(config_name="roa", overrides=bad)
    assert (type(ours.value), str(ours.value)) == (type(hydras.value), str(hydras.value))


def test_figures_are_drawn_longest_first_and_listed_in_the_registry_order(tmp_path):
    class Recording:  # the runner's pool, recording what it is handed
        def __init__(self):
            self.drawn = []

        def submit(self, fn, job):
            self.drawn.append(job[0].id)

    items = [reg.FigureItem(name, "thesis", name, {}, plot=_failing, cost=cost)
             for name, cost in (("a", 1.0), ("b", 4.0), ("c", 1.0), ("d", 2.0))]
    ctx = rp.Context(Runner(tmp_path / "cache", n_jobs=1, progress=None))
    ctx.runner = Recording()
    entries, pending = rp.start_figures(ctx, items, tmp_path / "report")
    assert ctx.runner.drawn == ["b", "d", "a", "c"]  # by cost, ties in the registry's order
    assert list(entries) == ["a", "b", "c", "d"] and set(pending) == set(entries)
    league = next(f for f in (rp.load_items() or reg.FIGURES) if f.id == "league_scorecard_bars")
    assert league.cost > 1  # a panel per column: the longest figure of a build (docs/performance.md)


def test_the_report_command_ends_with_its_code_and_its_output_flushed():
    import subprocess
    import sys

    code = ("import sys; from pipeline.report.__main__ import exit_now; "
            "print('written', end=''); print('warned', end='', file=sys.stderr); exit_now(3)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert (done.returncode, done.stdout, done.stderr) == (3, "written", "warned")
