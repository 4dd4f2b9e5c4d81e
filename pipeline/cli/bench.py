"""``python -m pipeline.bench`` (``make bench``): how fast, and how exactly, the pipeline simulates.

Writes ``outputs/bench/bench.json``:

- **single run vs python-control.** Fig. 9 (nonlinear plant + (4.19), 0.5 m step,
  20 s, no noise) through :func:`pipeline.sim.simulate.simulate`, and the *same*
  closed-loop right-hand side (:class:`pipeline.sim.simulate.ClosedLoop`) wrapped as a
  python-control ``nlsys`` and integrated by ``control.input_output_response``
  with the same ``solve_ivp`` method, ``rtol``, ``atol`` and output grid. Best of
  ``--repeat`` wall times each, their ratio, and the largest difference of the two
  trajectories (``single_run_max_abs_diff``, over all states and samples).
- **batch throughput.** The region-of-attraction grid (``conf/roa/grid/cart_theta``:
  101 x 101 starts, 20 s each) of (4.19) by :func:`pipeline.sim.batch.simulate_batch`
  (the default batch engine, ``sim.batch_engine``) on ``--n-jobs`` threads or processes: wall and
  CPU seconds, simulated seconds per wall second; the same grid by the compiled fixed-step
  reference (:mod:`pipeline.sim.batch_reference`, the yardstick of the batch engine's target) timed alternately in the
  same process, and the ratio of the two; the numpy batch engine on the grid's first 1,000
  starts; with ``--verify`` (``all`` or a number of random starts) the same starts
  through ``simulate`` one by one, and how many outcomes agree.
- **compositions.** The report's Hydra compositions (:data:`COMPOSITIONS`) by ``setup.config.compose``
  against the same overrides through Hydra's own file source and against Hydra's ``compose`` as it
  comes, alternated in one process (:func:`compositions`).
- **CLI start-up.** One CLI run of Fig. 9, whole process, against the imports every compiled
  run needs and a bare interpreter, all best of 3 (:func:`cli_run`).
- **report.** ``report_cold_seconds``/``report_warm_seconds``: a cold and a warm
  ``python -m pipeline.report`` in fresh interpreters on a temporary cache
  (``--report-only``: just these, ``make bench-report``); and the seconds its animations
  and effort figures take to draw (:func:`media_drawing`).
- **against another checkout.** ``--against DIR``: only cold reports of this checkout and of ``DIR``,
  alternated over ``--rounds`` (``make bench-against BASELINE=DIR``, :mod:`pipeline.cli.bench_against`),
  into their own generated block of ``docs/performance.md``.

The numbers also replace the generated block of ``docs/performance.md``, dated, unless
``--no-doc``: the one place measured timings are written down.
"""
from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from pipeline.analysis.roa import grid_axes, grid_starts
from pipeline.cli.bench_against import load_average, main_against
from pipeline.core import interrupt
from pipeline.core.arguments import ArgumentParser, path_arg
from pipeline.core.io import writable_dir, write_generated_block, write_json
from pipeline.core.validation import ConfigError, integer, n_jobs
from pipeline.setup.config import CHECKOUT, compose
from pipeline.setup.scenario import build_setup
from pipeline.sim.batch import Runs, auto_dt, simulate_batch, simulate_each
from pipeline.sim.simulate import ClosedLoop, simulate

#: where the timed commands run: the checkout, or (an installed wheel) the current folder
ROOT = CHECKOUT or Path.cwd()
OUT = Path("outputs/bench/bench.json")


def _best(fn, repeat: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def closed_loop_nlsys(setup):
    """The simulator's closed loop as a python-control ``nlsys`` (no inputs; outputs = states).

    The signals are evaluated at ``t`` itself (``simulate`` holds them per piece;
    for Fig. 9 -- one step at t = 0 -- the two coincide).
    """
    import control as ct

    loop = ClosedLoop(setup)
    n = loop.np_ + loop.na + loop.nc
    return ct.nlsys(lambda t, x, u, params: loop.rhs(t, x, loop.piece(t), None), lambda t, x, u, params: x,
                    inputs=0, outputs=n, states=n, name="closed_loop")


def closed_loop_interconnect(setup):
    """The same loop as python-control blocks: plant ``nlsys`` + static controller, ``interconnect``-ed.

    Idiomatic python-control; the blocks call the project's ``dynamics`` and
    ``output`` (ideal actuator, no noise), wired by signal name.
    """
    import control as ct

    if setup.actuator.n_states or setup.controller.n_states or setup.actuator.name != "ideal":
        raise ValueError("the interconnect comparison is for the ideal actuator and a static law")
    plant, ctrl = setup.plant, setup.controller
    states = list(plant.state_names)
    p_sys = ct.nlsys(lambda t, x, u, params: plant.dynamics(t, x, u), lambda t, x, u, params: x,
                     states=states, inputs=list(plant.input_names), outputs=states, name="plant")
    c_sys = ct.nlsys(None, lambda t, x, u, params: ctrl.output(t, (), u, setup.reference(t)),
                     inputs=states, outputs=list(plant.input_names), name="controller")
    return ct.interconnect([p_sys, c_sys], inputs=[], outputs=states, name="closed_loop")


def single_run(scenario: str = "fig09_step_reference", repeat: int = 5) -> dict:
    import control as ct

    s = build_setup(compose([f"scenario={scenario}"])).setup
    if s.noise or s.controller.sample_time:
        raise ValueError("the python-control comparison needs a continuous, noise-free scenario")
    t0 = time.perf_counter()
    first = simulate(replace(s, engine="compiled"))
    first_s = time.perf_counter() - t0  # loads the on-disk cache (or compiles, on a fresh clone)
    compiled_s, res = _best(lambda: simulate(replace(s, engine="compiled")), repeat)
    scipy_s, res_scipy = _best(lambda: simulate(replace(s, engine="scipy")), repeat)
    ours_s = compiled_s if s.engine == "compiled" else scipy_s
    res = res if s.engine == "compiled" else res_scipy
    # integration only (without building the trajectory table's input columns)
    sys_cl = closed_loop_nlsys(s)
    t = res.trajectory["t"].to_numpy()
    kw = {"rtol": s.rtol, "atol": s.atol}
    if np.isfinite(s.max_step):
        kw["max_step"] = s.max_step
    pc_s, resp = _best(lambda: ct.input_output_response(sys_cl, T=t, X0=s.x0, solve_ivp_method=s.method,
                                                        solve_ivp_kwargs=kw), repeat)
    ours = res.trajectory[list(s.plant.state_names)].to_numpy()
    theirs = np.asarray(resp.states).T[:, :s.plant.n_states]
    ic_s, ic = _best(lambda: ct.input_output_response(closed_loop_interconnect(s), T=t, X0=s.x0,
                                                      solve_ivp_method=s.method, solve_ivp_kwargs=kw), repeat)
    ic_states = np.asarray(ic.outputs).T
    scipy_states = res_scipy.trajectory[list(s.plant.state_names)].to_numpy()
    return {
        "scenario": scenario, "method": s.method, "rtol": s.rtol, "atol": s.atol, "t_end": s.t_end,
        "samples": int(t.size), "outcome": res.outcome, "engine": s.engine, "engine_ran": res.engine,
        "single_run_seconds": ours_s, "single_run_python_control_seconds": pc_s,
        "single_run_compiled_seconds": compiled_s, "single_run_scipy_seconds": scipy_s,
        "single_run_compiled_first_call_seconds": first_s, "first_call_engine": first.engine,
        "speed_ratio_python_control_over_compiled": pc_s / compiled_s,
        "speed_ratio_scipy_over_compiled": scipy_s / compiled_s,
        "single_run_compiled_vs_scipy_max_abs_diff": float(np.max(np.abs(
            first.trajectory[list(s.plant.state_names)].to_numpy() - scipy_states))),
        "speed_ratio_python_control_over_ours": pc_s / ours_s,
        "single_run_max_abs_diff": float(np.max(np.abs(ours - theirs))),
        "single_run_max_abs_diff_per_state": dict(zip(s.plant.state_names,
                                                      np.max(np.abs(ours - theirs), axis=0).tolist())),
        "interconnect_python_control_seconds": ic_s,
        "speed_ratio_interconnect_over_ours": ic_s / ours_s,
        "interconnect_max_abs_diff": float(np.max(np.abs(ours - ic_states))),
        "note": "single_run_python_control_*: the simulator's own closed-loop RHS as one nlsys (the same "
                "function, same solve_ivp settings: the difference measures the two drivers); "
                "interconnect_*: plant and controller as python-control blocks joined by ct.interconnect",
    }


def batch_grid(controller: str = "io_lyapunov", n_jobs: int = 2, dt: float | None = None, verify: str = "0",
               numpy_runs: int = 1000, repeat: int = 2) -> dict:
    """The ROA grid by the default batch engine, and by the compiled reference kernel
    (:mod:`pipeline.sim.batch_reference`) in the same process, alternately, best of ``repeat``:
    their ratio is measured on the same machine at the same moment. The numpy batch engine on the
    grid's first ``numpy_runs`` starts, with the default engine's outcomes on them."""
    import resource

    from pipeline.sim.batch_reference import reference_batch

    cfg = compose([f"controller={controller}"], config_name="roa")
    s = build_setup(cfg).setup
    axes = grid_axes(cfg.roa.grid, s.plant)
    runs = Runs(grid_starts(axes, s.plant, s.x0))
    dt = cfg.roa.dt if dt is None else dt  # conf/roa.yaml's step, as `pendulum-repro roa` takes it
    dt = auto_dt(s) if dt is None else dt
    t0 = time.perf_counter()
    simulate_batch(s, runs.subset(np.arange(4)), dt, n_jobs=n_jobs)  # loads (or compiles) the kernel
    first_s = time.perf_counter() - t0
    res, ref = None, None
    for _ in range(max(1, repeat)):
        r = simulate_batch(s, runs, dt, n_jobs=n_jobs)  # the default batch engine (sim.batch_engine)
        q = reference_batch(s, runs.x0, dt, n_jobs)
        res = r if res is None or r.wall_seconds < res.wall_seconds else res
        ref = q if ref is None or q["wall_seconds"] < ref["wall_seconds"] else ref
    n = res.n_runs
    out = {"roa_grid_engine": res.engine, "roa_grid_first_call_seconds": first_s,
           "roa_grid_peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
           "roa_reference_seconds": ref["wall_seconds"], "roa_reference_cpu_seconds": ref["cpu_seconds"],
           "roa_reference_run_steps": ref["run_steps"], "roa_grid_run_steps": res.run_steps,
           "roa_batch_over_reference": res.wall_seconds / ref["wall_seconds"],
           "roa_batch_over_reference_cpu": res.cpu_seconds / ref["cpu_seconds"],
           "roa_seconds_per_run_step_us": 1e6 * res.wall_seconds / max(res.run_steps, 1),
           "roa_reference_seconds_per_run_step_us": 1e6 * ref["wall_seconds"] / max(ref["run_steps"], 1)}
    if numpy_runs:  # the numpy batch on the first numpy_runs starts of the grid
        idx = np.arange(min(numpy_runs, n))
        q = simulate_batch(s, runs.subset(idx), dt, n_jobs=n_jobs, engine="numpy")
        out.update({"roa_numpy_runs": int(idx.size), "roa_numpy_seconds": q.wall_seconds,
                    "roa_numpy_outcomes_agree": int(np.sum(q.outcome == res.outcome[idx])),
                    "roa_numpy_seconds_per_run_step_us": 1e6 * q.wall_seconds / max(q.run_steps, 1)})
    out.update({
        "controller": controller, "roa_grid_runs": n, "roa_grid_seconds": res.wall_seconds,
        "roa_grid_horizon_s": s.t_end, "dt": dt, "n_jobs": n_jobs,
        "roa_grid_cpu_seconds": res.cpu_seconds,  # summed over the threads / worker processes
        "roa_grid_cpu_seconds_per_core": res.cpu_seconds / max(1, min(n_jobs, os.cpu_count() or 1)),
        "batch_simulated_seconds_per_wall_second": n * s.t_end / res.wall_seconds,
        "batch_integrated_seconds_per_wall_second": res.run_steps * dt / res.wall_seconds,
        "outcomes": {k: int(v) for k, v in zip(*np.unique(res.outcome, return_counts=True))},
    })
    out.update(grid_peak_memory(controller, dt))
    if verify != "0":
        idx = np.arange(n) if verify == "all" else np.sort(
            np.random.default_rng(0).choice(n, min(int(verify), n), replace=False))
        t0 = time.perf_counter()
        ref = simulate_each(replace(s, dt_out=s.t_end / 20), runs.subset(idx), n_jobs=n_jobs, progress=True)
        agree = res.outcome[idx] == ref["outcome"].to_numpy()
        out.update({"verify_runs": int(idx.size), "verify_engine": ref.attrs["engine"],
                    "verify_outcomes_agree": int(agree.sum()),
                    "verify_seconds": time.perf_counter() - t0,
                    "verify_mismatches": [{"theta0_deg": float(np.degrees(runs.x0[i, 2])),
                                           "theta_dot0": float(runs.x0[i, 3]), "batch": res.outcome[i],
                                           "single": ref["outcome"].iloc[j]}
                                          for j, i in enumerate(idx) if not agree[j]][:20]})
    return out


_PEAK_CHILD = """
import json, resource, sys
from pipeline.analysis.roa import grid_axes, grid_starts
from pipeline.setup.config import compose
from pipeline.setup.scenario import build_setup
from pipeline.sim.batch import Runs, simulate_batch
cfg = compose([f"controller={sys.argv[1]}"], config_name="roa")
s = build_setup(cfg).setup
runs = Runs(grid_starts(grid_axes(cfg.roa.grid, s.plant), s.plant, s.x0))
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
simulate_batch(s, runs, None if sys.argv[2] == 'None' else float(sys.argv[2]), n_jobs=1)
print(json.dumps([before, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, len(runs)]))
"""


def grid_peak_memory(controller: str = "io_lyapunov", dt: float | None = None) -> dict:
    """Peak resident memory (``ru_maxrss``) of a fresh process that simulates the whole ROA grid
    on one core (``n_jobs=1``, as a job of one shard would), and of the same process just before
    the grid (interpreter, imports, set-up), in MiB."""
    done = subprocess.run([sys.executable, "-c", _PEAK_CHILD, controller, repr(dt)], cwd=ROOT,
                          capture_output=True, text=True, check=True)
    before, peak, n = json.loads(done.stdout.strip().splitlines()[-1])
    kib = 1024.0  # Linux reports ru_maxrss in KiB
    return {"roa_grid_peak_rss_mib": peak / kib, "roa_grid_rss_before_grid_mib": before / kib,
            "roa_grid_peak_rss_runs": n}


def held_piece_runs(repeat: int = 2) -> dict:
    """Runs with many held pieces: Figs 12-13 with the DC motor (400 noise samples; the report's
    motor figures) and the 4 ms ZOH two-wheel run (2,500 periods), compiled and scipy."""
    out = {}
    for name, overrides in (("fig12_noise_x_square", ["actuator=dc_motor_lqr"]),
                            ("fig13_noise_x_theta_square", ["actuator=dc_motor_lqr"]),
                            ("tw_balance_tilt5_zoh", [])):
        s = build_setup(compose([f"scenario={name}", *overrides])).setup
        key = name.split("_")[0] + ("_motor" if overrides else "")
        c_s, c = _best(lambda: simulate(replace(s, engine="compiled")), repeat)
        q_s, q = _best(lambda: simulate(replace(s, engine="scipy")), 1)
        out[f"{key}_compiled_seconds"], out[f"{key}_scipy_seconds"] = c_s, q_s
        out[f"{key}_engine_ran"] = c.engine
        out[f"{key}_compiled_vs_scipy_max_abs_diff"] = float(np.max(np.abs(
            c.trajectory[list(s.plant.state_names)].to_numpy() - q.trajectory[list(s.plant.state_names)].to_numpy())))
    return out


#: group sets the report composes: every root config it reads, both plants, the motor, a league row
COMPOSITIONS = (("config", ["scenario=fig09_step_reference"]),
                ("config", ["scenario=fig13_noise_x_theta_square", "actuator=dc_motor_lqr", "controller=lqg"]),
                ("config", ["scenario=tw_push", "plant=two_wheel_nxtway"]),
                ("roa", ["scenario=fig11_release_10deg", "controller=sliding_mode"]),
                ("robustness", ["controller=io_lyapunov", "scenario=fig09_step_reference"]),
                ("league", []))


def compositions(repeat: int = 3) -> dict:
    """The report's Hydra compositions, CPU s per composition (best of ``repeat`` rounds over
    :data:`COMPOSITIONS`, the three alternated in one process): ``setup.config.compose`` (conf/ through the
    parse-once config source, Hydra's own groups left out, the hydra node dropped); the same overrides
    and deletions through Hydra's ``compose`` on a copy of conf/, which Hydra's own file source reads
    (what the config source saves); and Hydra's ``compose`` of the bare overrides on that copy (Hydra
    as it comes)."""
    import shutil

    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from pipeline.setup.config import CONF_DIR, composition_session, without_hydra_node

    def per_composition(fn) -> float:
        t0 = time.process_time()
        for name, overrides in COMPOSITIONS:
            fn(name, list(overrides))
        return (time.process_time() - t0) / len(COMPOSITIONS)

    arms: dict[str, list[float]] = {"ours": [], "file": [], "hydra": []}
    with tempfile.TemporaryDirectory(prefix="bench-conf-") as tmp:
        copy = shutil.copytree(CONF_DIR, Path(tmp) / "conf")
        for _ in range(repeat + 1):  # the first round reads the plugins and the files: left out
            with composition_session():
                arms["ours"].append(per_composition(lambda n, o: compose(o, config_name=n)))
            GlobalHydra.instance().clear()
            with initialize_config_dir(config_dir=str(copy), version_base="1.3"):
                arms["file"].append(per_composition(
                    lambda n, o: hydra_compose(config_name=n, overrides=without_hydra_node(o))))
                arms["hydra"].append(per_composition(lambda n, o: hydra_compose(config_name=n, overrides=o)))
            GlobalHydra.instance().clear()
    best = {k: min(v[1:]) for k, v in arms.items()}
    return {"compose_cpu_seconds": best["ours"], "compose_file_source_cpu_seconds": best["file"],
            "compose_hydra_cpu_seconds": best["hydra"], "compose_over_hydra": best["ours"] / best["hydra"],
            "compose_over_file_source": best["ours"] / best["file"]}


def _timed(cmd: list[str], env: dict | None = None, cwd: Path | None = None) -> tuple[float, float, int, str]:
    """Wall seconds, CPU seconds (the process and its workers), exit code, last output line; run in
    ``cwd`` (default: :data:`ROOT`)."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd or ROOT, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.returncode, (proc.stdout + proc.stderr).strip().splitlines()[-1:]


#: what every compiled run must pay outside the pipeline's own code: the imports (a run needs no
#: pandas: pipeline.sim.trajectory) and numba's first-use set-up of its typing and target registries,
#: as the engine's module sets them up (its BLAS probe answered without importing scipy.linalg), the
#: floor under :func:`cli_run`'s whole-process time; beyond it a run adds Hydra's composition, the
#: engine's cache load and the run itself
CLI_FLOOR = ("import numpy, omegaconf, hydra; import pipeline.sim.compiled; from numba.core.registry import "
             "cpu_target; cpu_target.typing_context.refresh(); cpu_target.target_context.refresh()")


def cold_compile() -> dict:
    """Each build of ``pipeline.setup.warmup.WARMUPS`` compiled from an empty cache (a temporary
    ``NUMBA_CACHE_DIR``) in a fresh process, one after the other: what a fresh clone pays once
    (the report's pool and the test workers share these builds between them, docs/testing.md)."""
    from pipeline.setup.warmup import WARMUPS

    out: dict = {}
    for name in WARMUPS:
        with tempfile.TemporaryDirectory(prefix="bench-numba-") as tmp:
            code = f"from pipeline.setup.warmup import WARMUPS; WARMUPS[{name!r}]()"
            wall, cpu, rc, tail = _timed([sys.executable, "-c", code], env={**os.environ, "NUMBA_CACHE_DIR": tmp})
        if rc != 0:
            raise RuntimeError(f"compiling {name} failed: {tail}")
        key = name.replace("-", "_")
        out[f"compile_{key}_seconds"], out[f"compile_{key}_cpu_seconds"] = round(wall, 1), round(cpu, 1)
    out["compile_all_cpu_seconds"] = round(sum(v for k, v in out.items() if k.endswith("_cpu_seconds")), 1)
    return out


def cli_run(scenario: str = "fig09_step_reference", repeat: int = 3) -> dict:
    """One CLI run, whole process (``python -m pipeline.run scenario=...`` in a fresh interpreter
    into a temporary run directory), best of ``repeat`` wall and CPU seconds; next to it, in the same
    bench run, the floor :data:`CLI_FLOOR` and a bare interpreter, so the start-up target
    is judged against what the imports alone cost on this machine at this moment."""
    out: dict = {}
    with tempfile.TemporaryDirectory(prefix="bench-cli-") as tmp:
        cases = {"cli_run": [sys.executable, "-m", "pipeline.run", f"scenario={scenario}"],
                 "cli_import_floor": [sys.executable, "-c", CLI_FLOOR],
                 "cli_bare_interpreter": [sys.executable, "-c", "pass"]}
        for key, cmd in cases.items():
            best = (np.inf, np.inf)
            for i in range(repeat):
                args = cmd + [f"hydra.run.dir={tmp}/run{i}"] if key == "cli_run" else cmd
                wall, cpu, rc, tail = _timed(args)
                if rc != 0:
                    raise RuntimeError(f"{' '.join(args)} failed: {tail}")
                best = (min(best[0], wall), min(best[1], cpu))
            out[f"{key}_seconds"], out[f"{key}_cpu_seconds"] = round(best[0], 3), round(best[1], 3)
    return out


def bench_report(jobs: int | None = None) -> dict:
    """A cold (empty cache) and a warm (nothing changed) ``python -m pipeline.report``, each in a
    fresh interpreter as ``make report`` runs it, on a temporary cache and report directory so
    the user's ``outputs/`` are never touched: ``{"report_cold_seconds": .., ...}``."""
    with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
        cmd = [sys.executable, "-m", "pipeline.report", "--cache", f"{tmp}/cache", "--out", f"{tmp}/report"]
        if jobs:
            cmd += ["--jobs", str(jobs)]
        load = load_average()
        cold, cold_cpu, rc_cold, tail_cold = _timed(cmd)
        # the cold build's own breakdown (phases, each task's seconds), read before the warm run
        cold_json = json.loads(Path(f"{tmp}/report/report.json").read_text())
        warm, warm_cpu, rc_warm, tail_warm = _timed(cmd)
        n_runs = len(cold_json["runs"])
    out = {"report_cold_seconds": round(cold, 2), "report_warm_seconds": round(warm, 2),
           # CPU time: what the runs cost regardless of other load on the machine
           "report_cold_cpu_seconds": round(cold_cpu, 2), "report_warm_cpu_seconds": round(warm_cpu, 2),
           "exit_codes": [rc_cold, rc_warm], "runs": n_runs, "cpus": os.cpu_count(),
           "load_average_before": load, "python": platform.python_version(), "platform": platform.platform(),
           "last_lines": {"cold": tail_cold, "warm": tail_warm},
           "cold_phases": cold_json["timing"].get("phases"), "cold_tasks": cold_json["timing"].get("tasks")}
    return out


def media_drawing(cache_dir: str | None = None) -> dict:
    """Seconds to draw the report's animations (GIF) and ``effort_figNN`` figures from their runs, one
    after the other in this process: what they add to a cold report's drawing (the runs themselves
    are made for other items too; simulated first, untimed, into ``cache_dir`` or a temporary cache)."""
    from pipeline.report import registry as reg
    from pipeline.report import report as rp
    from pipeline.store.pool import Runner

    rp.load_items()
    kinds = {"animation": [f for f in reg.FIGURES if f.media == "animation"],
             "effort": [f for f in reg.FIGURES if f.id.startswith("effort_fig")]}
    out: dict = {}
    with tempfile.TemporaryDirectory(prefix="bench-media-") as tmp, \
            Runner(cache_dir or f"{tmp}/cache", n_jobs=1, progress=None) as runner:
        ctx = rp.Context(runner)
        runner.run_all([r for items in kinds.values() for f in items for r in f.runs.values()])
        for kind, items in kinds.items():
            t = time.perf_counter()
            errors = [e["error"] for e in (rp.build_figure(ctx, f, Path(tmp) / "report") for f in items) if e["error"]]
            out[f"report_{kind}_drawing_seconds"] = round(time.perf_counter() - t, 2)
            out[f"report_{kind}_items"] = len(items)
            if errors:
                raise RuntimeError(f"drawing failed: {errors[0]}")
        out["report_animation_bytes"] = sum((Path(tmp) / "report" / "animations" / f"{f.id}.gif").stat().st_size
                                            for f in kinds["animation"])
    return out


PERF_DOC = ROOT / "docs" / "performance.md"
BEGIN, END = "<!-- generated by make bench: begin -->", "<!-- generated by make bench: end -->"
#: (key in bench.json, what it measures, unit)
REPORTED = (
    ("single_run_seconds", "Fig. 9, one 20 s run through `simulate`, default engine (best of N)", "s"),
    ("single_run_compiled_seconds", "the same, compiled engine", "s"),
    ("single_run_compiled_first_call_seconds", "the same, first call in a fresh process (cache load)", "s"),
    ("single_run_scipy_seconds", "the same run, scipy engine (solve_ivp per piece)", "s"),
    ("single_run_python_control_seconds", "the same loop through python-control `input_output_response`", "s"),
    ("speed_ratio_python_control_over_compiled", "python-control time / compiled", "×"),
    ("speed_ratio_scipy_over_compiled", "scipy engine time / compiled", "×"),
    ("single_run_compiled_vs_scipy_max_abs_diff", "largest state difference, compiled vs scipy", ""),
    ("single_run_max_abs_diff", "largest difference, default engine vs python-control", ""),
    ("cli_run_seconds", "one CLI run of Fig. 9, whole process (`python -m pipeline.run`), best of 3", "s"),
    ("cli_run_cpu_seconds", "the same, CPU time", "s"),
    ("cli_import_floor_seconds", "what every compiled run pays before its own code: the imports (numpy, omegaconf, "
     "hydra, numba, the engine's module) and numba's registries", "s"),
    ("cli_import_floor_cpu_seconds", "the same, CPU time", "s"),
    ("cli_bare_interpreter_seconds", "a bare `python -c pass`", "s"),
    ("compose_cpu_seconds", "one of the report's Hydra compositions (`setup.config.compose`, Hydra's own groups "
     "left out), CPU time, best of 3 rounds of 6", "s"),
    ("compose_file_source_cpu_seconds", "the same, conf/ read by Hydra's own file source (a copy of conf/), alternated", "s"),
    ("compose_over_file_source", "the two's ratio: what the parse-once config source saves", "×"),
    ("compose_hydra_cpu_seconds", "the same overrides through Hydra's `compose` with its own groups and file source", "s"),
    ("compose_over_hydra", "ours over Hydra as it comes", "×"),
    ("fig12_motor_compiled_seconds", "Fig. 12 with the DC motor (400 noise pieces), compiled", "s"),
    ("fig12_motor_scipy_seconds", "the same, scipy", "s"),
    ("fig13_motor_compiled_seconds", "Fig. 13 with the DC motor, compiled", "s"),
    ("fig13_motor_scipy_seconds", "the same, scipy", "s"),
    ("tw_compiled_seconds", "two-wheel, 4 ms ZOH (2,500 periods), compiled", "s"),
    ("tw_scipy_seconds", "the same, scipy", "s"),
    ("roa_grid_seconds", "ROA grid of (4.19), 10,201 starts × 20 s, batch engine (wall)", "s"),
    ("roa_grid_cpu_seconds", "the same, CPU time of all processes", "s"),
    ("roa_grid_engine", "which batch engine that was", ""),
    ("roa_reference_seconds", "the same grid, the compiled fixed-step reference (hand-specialised RK4 kernel, "
     "same threads)", "s"),
    ("roa_batch_over_reference", "batch engine wall / reference wall (issue 24: <= 1.3)", "×"),
    ("roa_batch_over_reference_cpu", "the same ratio in CPU time", "×"),
    ("roa_grid_first_call_seconds", "first batch call in the process (kernel cache load)", "s"),
    ("roa_seconds_per_run_step_us", "batch engine, wall µs per run-step (whole grid)", "µs"),
    ("roa_numpy_seconds_per_run_step_us", "numpy batch engine, wall µs per run-step (the grid's first 1,000 starts)",
     "µs"),
    ("roa_grid_peak_rss_mb", "peak resident memory of the bench process", "MB"),
    ("batch_simulated_seconds_per_wall_second", "batch throughput, simulated s per wall s", ""),
    ("roa_grid_peak_rss_mib", "peak memory (max RSS) of one process simulating that grid (n_jobs=1)", "MiB"),
    ("roa_grid_rss_before_grid_mib", "the same process just before the grid (imports, set-up)", "MiB"),
    ("compile_single_cpu_seconds", "compiling the single-run engine from an empty cache, fresh process, CPU time",
     "s"),
    ("compile_batch_cpu_seconds", "the same, the cart batch kernel", "s"),
    ("compile_batch_generic_cpu_seconds", "the same, the two-wheel batch kernel", "s"),
    ("compile_reference_cpu_seconds", "the same, `make bench`'s reference kernel", "s"),
    ("compile_all_cpu_seconds", "the four together: what a fresh clone's first report and tests share once "
     "(imports of four processes included)", "s"),
    ("report_cold_seconds", "`make report`, cold (empty cache, fresh interpreter)", "s"),
    ("report_cold_cpu_seconds", "the same, CPU time of all processes", "s"),
    ("report_warm_seconds", "`make report`, warm (nothing changed)", "s"),
    ("report_animation_drawing_seconds", "the report's animations (GIF), drawn one after the other, one process", "s"),
    ("report_animation_bytes", "their size together", "bytes"),
    ("report_effort_drawing_seconds", "the report's `effort_figNN` figures, the same way", "s"),
)


def write_performance_doc(result: dict, path: Path = PERF_DOC) -> None:
    """Replace the generated block of ``docs/performance.md`` with ``result``'s numbers, dated:
    the one place measured timings are written down."""
    m = result.get("machine", {})

    def load(key):
        v = m.get(key)
        return "n/a" if v is None else ", ".join(f"{x:.2f}" for x in v)

    rows = [f"| {what} | {_fmt(result.get(key))} {unit} |" for key, what, unit in REPORTED if key in result]
    block = "\n".join([
        BEGIN, "", f"Measured {time.strftime('%Y-%m-%d')} by `make bench` on {m.get('cpus')} CPUs "
        f"(Python {m.get('python')}; load average at start {load('load_average_at_start')}, "
        f"at end {load('load_average_at_end')}); the raw numbers are in `outputs/bench/bench.json`.", "",
        "| quantity | value |", "|---|---|", *rows, "", END])
    write_generated_block(path, BEGIN, END, block, "Latest `make bench`")


def _fmt(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 1e4 else f"{v:,.0f}"
    return str(v)


def _check_options(a) -> None:
    """``--repeat`` >= 1, ``--n-jobs`` a worker count, ``--verify`` ``all`` or a count, ``--out`` a file
    whose directory can be made and written into; else a ConfigError naming the option."""
    integer("--repeat", a.repeat, 1)
    integer("--rounds", a.rounds, 1)
    n_jobs("--n-jobs", a.n_jobs)
    if a.verify != "all" and not a.verify.isdigit():
        raise ConfigError(f"--verify must be 'all' or an integer >= 0, got {a.verify!r}")
    if a.out.is_dir():
        raise ConfigError(f"--out: {a.out} is a directory; --out names the JSON file to write")
    writable_dir(a.out.parent, "--out")


@interrupt.command("nothing written")
def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(prog="python -m pipeline.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=path_arg, default=OUT)
    ap.add_argument("--repeat", type=int, default=5, help="repeats of the single run (best is kept)")
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--verify", default="0", help="'all' or a number of grid starts re-run one at a time "
                    "through simulate (sim.engine, compiled by default)")
    ap.add_argument("--skip-report", action="store_true", help="leave out the cold/warm report")
    ap.add_argument("--report-only", action="store_true", help="only the cold/warm report (make bench-report)")
    ap.add_argument("--no-doc", action="store_true", help="do not update docs/performance.md")
    ap.add_argument("--against", type=path_arg, default=None, metavar="DIR",
                    help="only cold reports of this checkout and of checkout DIR (with its own .venv), alternated "
                         "(make bench-against; pipeline/cli/bench_against.py)")
    ap.add_argument("--rounds", type=int, default=3, help="--against: rounds of the two cold reports")
    a = ap.parse_args(argv)
    try:  # before minutes of benchmarks, not at an option's first use
        _check_options(a)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if a.against is not None:
        doc = None if (a.no_doc or CHECKOUT is None) else PERF_DOC
        return main_against(a, ROOT, _timed, doc)
    t0 = time.perf_counter()
    result: dict = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                                "platform": platform.platform(),
                                "load_average_at_start": load_average()}}
    if a.report_only:
        result.update(bench_report())
        return _finish(a, result, t0)
    print("bench: single run vs python-control ...", flush=True)
    result.update(single_run(repeat=a.repeat))
    print(f"  ours {result['single_run_seconds']:.3f} s, python-control "
          f"{result['single_run_python_control_seconds']:.3f} s (x{result['speed_ratio_python_control_over_ours']:.2f}),"
          f" max |diff| {result['single_run_max_abs_diff']:.2e}", flush=True)
    print("bench: one CLI run, whole process ...", flush=True)
    result.update(cli_run())
    print(f"  {result['cli_run_seconds']:.2f} s ({result['cli_run_cpu_seconds']:.2f} CPU s); the imports alone "
          f"{result['cli_import_floor_seconds']:.2f} s", flush=True)
    print("bench: compiling the engines from an empty cache ...", flush=True)
    result.update(cold_compile())
    print(f"  {result['compile_all_cpu_seconds']:.1f} CPU s in all", flush=True)
    print("bench: the report's Hydra compositions ...", flush=True)
    result.update(compositions())
    print(f"  {result['compose_cpu_seconds']:.3f} CPU s a composition, with Hydra's file source "
          f"{result['compose_file_source_cpu_seconds']:.3f} (x{result['compose_over_file_source']:.2f}), Hydra as it comes "
          f"{result['compose_hydra_cpu_seconds']:.3f} (x{result['compose_over_hydra']:.2f})", flush=True)
    print("bench: held-piece runs (noise, ZOH) ...", flush=True)
    result.update(held_piece_runs())
    print("bench: batch region-of-attraction grid ...", flush=True)
    result.update(batch_grid(n_jobs=a.n_jobs, verify=a.verify))
    print(f"  {result['roa_grid_runs']} runs x {result['roa_grid_horizon_s']:g} s in "
          f"{result['roa_grid_seconds']:.1f} s ({result['batch_simulated_seconds_per_wall_second']:.0f} "
          f"simulated s per wall s)" + (f"; scipy agrees on {result['verify_outcomes_agree']}/"
                                        f"{result['verify_runs']}" if "verify_runs" in result else ""), flush=True)
    if not a.skip_report:
        result.update(bench_report())
        print("bench: drawing the animations and effort figures ...", flush=True)
        result.update(media_drawing())
    return _finish(a, result, t0)


def _finish(a, result: dict, t0: float) -> int:
    result["machine"]["load_average_at_end"] = load_average()
    result["bench_seconds"] = time.perf_counter() - t0
    if "report_cold_seconds" in result:
        print(f"  report: cold {result['report_cold_seconds']:.1f} s ({result['report_cold_cpu_seconds']:.1f} CPU s),"
              f" warm {result['report_warm_seconds']:.1f} s", flush=True)
    write_json(a.out, result)
    if CHECKOUT is None and not a.no_doc:  # an installed wheel: its docs/ is package data, never rewritten
        print("bench: not in the project's checkout, so docs/performance.md is left as it is", flush=True)
        a.no_doc = True
    if a.report_only:  # the dated block is make bench's whole table: a report-only run would replace it with its two rows
        a.no_doc = True
    if not a.no_doc:
        write_performance_doc(result)
    print(f"bench -> {a.out}" + ("" if a.no_doc else f", {PERF_DOC.relative_to(ROOT)}"))
    return 0 if result.get("exit_codes", [0, 0]) == [0, 0] else 1


if __name__ == "__main__":
    sys.exit(main())
