"""Region of attraction: from which starts does a controller bring the pendulum back up?

``python -m pipeline.roa [overrides]`` simulates the configured closed loop (plant,
actuator, controller, ``sim.t_end``; reference and noise as configured, none by
default) from every start of a grid (``conf/roa/grid/``: by default the angle and
its rate, 101 x 101 over +/-90 deg x +/-5 rad/s; the other states from
``plant.initial_state``) and along a fine line of angles (every other state 0),
with the batch engine (:mod:`pipeline.sim.batch`). ``-m`` sweeps the controllers
(LQR on the printed and on the recomputed model, (4.7), (4.19)), each on the
nonlinear plant.

A start is **recovered** when the run has no event (no fall past
``sim.fall_angle_deg``, no controller singularity) over the horizon, it
ends near upright: ``|angle(t_end)| <= roa.upright_deg`` and
``|angle rate(t_end)| <= roa.upright_rate``, *and* the cart has settled:
``|x(t_end) - x_ref(t_end)| <= roa.cart_settle_m`` and
``|x_dot(t_end)| <= roa.cart_settle_rate``. A loop that catches the pendulum while
the cart runs away -- (4.7), whose zero dynamics (4.9) are unstable -- is not a
recovery. The pendulum-only rule (the first two conditions) is kept as
``pendulum_up`` (summary ``fraction_pendulum_up``). Plants without a cart
(``plant.cart_state`` None: the two-wheeled robot, whose reference state is a
wheel angle) are judged by the pendulum-only rule; ``cart_settle_m: null`` drops
the cart clause for every plant.

Writes into Hydra's run directory (``outputs/analysis/roa/<plant>/<actuator>/<controller>/``):
``roa.csv`` (one row per grid start: start, outcome, event time, final state, peak
angle, recovered), ``roa_line.csv``, ``summary.json`` and ``heatmap.png``/``.svg``.
After a multirun, :class:`SummaryCallback` writes ``summary.csv`` and the
side-by-side ``heatmap.png``/``.svg`` of every controller into the sweep directory.
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np
import pandas as pd

from pipeline.core.validation import ConfigError, checked, choice, flag, integer, mapping, n_jobs, setting, wall_budget
from pipeline.setup.scenario import build_setup, check_batch_work, check_runs, limits
from pipeline.sim.batch import Runs, auto_dt, batch_refusal, simulate_batch, simulate_each

#: ``roa.engine``: ``batch`` (pipeline.sim.batch), ``single`` (one start at a time through
#: pipeline.sim.simulate, with ``sim.engine``: compiled by default), ``scipy`` (one at a time by the scipy
#: reference engine), ``auto`` (batch if a batch engine runs the loop,
#: :func:`~pipeline.sim.batch.batch_refusal`, else single)
ENGINES = ("auto", "batch", "single", "scipy")
#: the keys of ``roa`` (conf/roa.yaml sets each): another one is a typo, refused
KEYS = ("grid", "line", "upright_deg", "upright_rate", "cart_settle_m", "cart_settle_rate", "engine", "dt",
        "n_jobs", "shards", "shard", "verify", "progress", "max_wall_s")
#: heatmap colours per class of start ("ok, not settled": no event, but the pendulum is not upright or the cart not at rest)
CLASSES = ("recovered", "ok, not settled (pendulum or cart)", "fallen", "singular", "solver_failed", "track_limit")


def rate_state(plant) -> str | None:
    """The angle's rate state (``theta`` -> ``theta_dot``), if the plant has one."""
    name = f"{plant.angle_state}_dot" if plant.angle_state else None
    return name if name in plant.state_names else None


def grid_axes(grid_cfg: Mapping[str, Any], plant, max_runs: float = math.inf) -> dict[str, np.ndarray]:
    """``roa.grid``: state -> ``linspace(min, max, n)`` (state units, radians for angles); more
    than ``max_runs`` starts in all (``sim.limits.runs``) is refused before any axis is built."""
    grid_cfg = mapping("roa.grid", grid_cfg)
    if not grid_cfg:
        raise ConfigError("roa.grid needs at least one axis")
    specs, total = {}, 1.0
    for name, spec in grid_cfg.items():
        if name not in plant.state_names:
            raise ConfigError(f"roa.grid.{name}: not a state of {plant.name} ({', '.join(plant.state_names)})")
        spec = mapping(f"roa.grid.{name}", spec, ("min", "max", "n"))
        lo, hi = (checked(f"roa.grid.{name}.{k}", spec.get(k), None) for k in ("min", "max"))
        n = checked(f"roa.grid.{name}.n", spec.get("n"), "positive")
        if n != int(n) or hi < lo:
            raise ConfigError(f"roa.grid.{name}: needs an integer n and min <= max")
        if n > 1 and not (hi > lo and math.isfinite(hi - lo)):  # equal starts: the heatmap's cells collide
            raise ConfigError(f"roa.grid.{name}: n={int(n)} starts need min < max (and max - min finite), "
                              f"got min={lo:g}, max={hi:g}; for one value use n=1")
        specs[name], total = (lo, hi, int(n)), total * n
    check_runs(total, "roa.grid", max_runs, f"{' x '.join(str(n) for *_, n in specs.values())} =")
    return {name: np.linspace(lo, hi, n) for name, (lo, hi, n) in specs.items()}


def grid_starts(axes: Mapping[str, np.ndarray], plant, base: np.ndarray) -> np.ndarray:
    """Every combination of the axes (first axis slowest), other states from ``base``."""
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    x0 = np.tile(np.asarray(base, float), (mesh[0].size, 1))
    for name, values in zip(axes, mesh):
        x0[:, plant.index(name)] = values.ravel()
    return x0


def line_starts(line_cfg: Mapping[str, Any], plant, max_runs: float = math.inf) -> np.ndarray:
    """Angles ``-max .. max`` every ``step``, every other state 0 (at most ``max_runs`` of them)."""
    line_cfg = mapping("roa.line", line_cfg, ("max", "step"))
    hi = checked("roa.line.max", line_cfg.get("max"), "positive")
    step = checked("roa.line.step", line_cfg.get("step"), "positive")
    if step > hi:  # the line would be the start at 0 alone, or overshoot max
        raise ConfigError(f"roa.line.step={step:g} must be <= roa.line.max={hi:g}")
    check_runs(2 * (hi / step) + 1, "roa.line.step", max_runs, "roa.line.max / step asks for")
    n = int(round(hi / step))
    x0 = np.zeros((2 * n + 1, plant.n_states))
    x0[:, plant.index(plant.angle_state)] = np.arange(-n, n + 1) * step
    return x0


def recovered(frame: pd.DataFrame, plant, upright_deg: float, upright_rate: float,
              cart_settle_m: float | None = None, cart_settle_rate: float | None = None,
              cart_ref: float = 0.0) -> np.ndarray:
    """The recovery rule (module docstring) on a table of :meth:`BatchResult.frame` columns.

    ``cart_settle_m`` None (or a plant without ``cart_state``): the pendulum-only rule.
    ``cart_ref``: the cart reference at ``t_end``.
    """
    ok = frame["outcome"].to_numpy() == "ok"
    up = np.abs(frame[f"{plant.angle_state}_final"].to_numpy()) <= np.radians(upright_deg)
    rate = rate_state(plant)
    if rate:
        up &= np.abs(frame[f"{rate}_final"].to_numpy()) <= upright_rate
    cart = getattr(plant, "cart_state", None)
    if cart_settle_m is not None and cart is not None:
        up &= np.abs(frame[f"{cart}_final"].to_numpy() - cart_ref) <= cart_settle_m
        if cart_settle_rate is not None and f"{cart}_dot" in plant.state_names:
            up &= np.abs(frame[f"{cart}_dot_final"].to_numpy()) <= cart_settle_rate
    return ok & up


def rule_settings(get, section: str) -> dict:
    """The recovery rule's bounds (``<section>.upright_*``, ``<section>.cart_settle_*``), checked."""
    out = {k: checked(f"{section}.{k}", get(k), "positive") for k in ("upright_deg", "upright_rate")}
    for k in ("cart_settle_m", "cart_settle_rate"):
        out[k] = None if get(k) is None else checked(f"{section}.{k}", get(k), "positive")
    return out


def cart_reference(setup) -> float:
    """The cart reference held over the run's last interval (0 without a reference signal). A
    change exactly at ``t_end`` (a square wave whose period ends at the horizon) lasts no time in
    the run, so the reference is read inside the last interval, not at ``t_end`` itself."""
    ref = getattr(setup, "reference", None)
    if ref is None:
        return 0.0
    before = [b for b in ref.breakpoints(setup.t_end) if b < setup.t_end]
    t = 0.5 * (max(before) + setup.t_end) if before else setup.t_end
    return float(ref(t))


def apply_rule(frame: pd.DataFrame, setup, opt: dict, column: str = "recovered") -> None:
    """``frame[column]`` by the full rule and ``frame['pendulum_up']`` by the pendulum-only rule."""
    frame[column] = recovered(frame, setup.plant, opt["upright_deg"], opt["upright_rate"],
                              opt["cart_settle_m"], opt["cart_settle_rate"], cart_reference(setup))
    frame["pendulum_up"] = recovered(frame, setup.plant, opt["upright_deg"], opt["upright_rate"])


def largest_recoverable(frame: pd.DataFrame, angle: str) -> float:
    """Largest ``A`` (deg) such that every start on the line with ``|angle0| <= A`` is recovered.

    ``frame`` holds starts along one line through 0 (other states fixed); 0.0 if
    the start at 0 itself is not recovered.
    """
    f = frame.sort_values(f"{angle}0")
    a, rec = f[f"{angle}0"].to_numpy(), f["recovered"].to_numpy()
    i0 = int(np.argmin(np.abs(a)))
    if not rec[i0]:
        return 0.0
    lo = i0
    while lo > 0 and rec[lo - 1]:
        lo -= 1
    hi = i0
    while hi < a.size - 1 and rec[hi + 1]:
        hi += 1
    return float(np.degrees(min(abs(a[lo]), abs(a[hi]))))


def run_starts(setup, runs: Runs, engine: str, dt: float, n_jobs: int, progress,
               deadline: float | None = None) -> tuple[pd.DataFrame, str]:
    """Simulate ``runs`` with the batch engine or one by one (``engine``, :data:`ENGINES`); also the
    engine as the summary names it: ``batch``, or ``single (<the single-run engine that ran>)``.
    Runs the ``deadline`` (``time.monotonic()``) ends first are ``solver_failed`` (``attrs["unfinished"]``)."""
    if engine == "auto":
        reason = batch_refusal(setup, runs)
        engine = "batch" if reason is None else "single"
        if reason is not None:
            print(f"roa: no batch engine runs this closed loop ({reason}); simulating {len(runs)} starts "
                  f"one at a time (sim.engine={setup.engine})", flush=True)
    if engine == "batch":
        try:
            return simulate_batch(setup, runs, dt, n_jobs=n_jobs, progress=progress, deadline=deadline).frame(), engine
        except ValueError as exc:  # a step that does not fit the signals' breakpoints
            raise ConfigError(f"roa.dt: {exc}") from None
    if engine == "scipy":
        setup = replace(setup, engine="scipy")
    frame = simulate_each(setup, runs, n_jobs=n_jobs, progress=bool(progress), deadline=deadline)
    return frame, f"single ({frame.attrs['engine']})"


def settings(cfg: Mapping[str, Any]) -> dict:
    """``roa.*`` checked; every default is in ``conf/roa.yaml``."""
    r = mapping("roa", cfg.get("roa"), KEYS)

    def get(key):
        return setting(r, key, "roa")

    verify = get("verify")
    if verify != "all":
        verify = integer("roa.verify", verify)
    shards = integer("roa.shards", get("shards"), 1)
    shard = integer("roa.shard", get("shard"), 0)
    if shard >= shards:
        raise ConfigError(f"roa.shard must be in [0, roa.shards) = [0, {shards}), got {shard}")
    return {
        "shards": shards, "shard": shard,
        "engine": choice("roa.engine", get("engine"), ENGINES),
        "dt": None if get("dt") is None else checked("roa.dt", get("dt"), "positive"),
        "n_jobs": n_jobs("roa.n_jobs", get("n_jobs")),
        **rule_settings(get, "roa"),
        "verify": verify,
        "progress": flag("roa.progress", get("progress")),
        "limits": limits(cfg.get("sim") or {}),
        "max_wall_s": wall_budget("roa.max_wall_s", get("max_wall_s")),
    }


def region_of_attraction(cfg, label: str | None = None, perturb=None) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """``(grid table, line table, summary)`` for the configured closed loop.

    ``perturb`` (None but in the figure regression, pipeline/testing/golden.py): a rounding-level change,
    ``perturb.built(setup, "roa")`` applied to the built objects before any run and
    ``perturb.starts(setup, x0) -> x0`` to the starts the batch integrates from; the start columns
    record the configured starts, as a run's t = 0 sample does."""
    started = time.monotonic()  # roa.max_wall_s counts from here
    built = build_setup(cfg)
    c, s = built.cfg, built.setup
    if perturb is not None:
        perturb.built(s, "roa")
    plant = s.plant
    if plant.angle_state is None:
        raise ConfigError(f"roa needs a plant with an angle state; {plant.name} has none")
    opt = settings(c)
    axes = grid_axes((c.get("roa") or {}).get("grid"), plant, opt["limits"]["runs"])
    check_batch_work(s.t_end, opt["dt"], "roa.dt", opt["limits"])
    label = label or c["controller"]["name"]
    progress = f"roa {label}" if opt["progress"] else False

    # grid and line in one batch: one pass of the per-step overhead
    grid_x0 = grid_starts(axes, plant, s.x0)
    line_x0 = line_starts((c.get("roa") or {}).get("line"), plant, opt["limits"]["runs"])
    shard = None
    if opt["shards"] > len(grid_x0):
        raise ConfigError(f"roa.shards={opt['shards']} is more than the grid's {len(grid_x0)} starts: a shard "
                          f"would be empty")
    if opt["shards"] > 1:  # this job's contiguous slice of the grid and of the line
        g, ln = (shard_slice(len(x), opt["shard"], opt["shards"]) for x in (grid_x0, line_x0))
        shard = {"index": opt["shard"], "of": opt["shards"], "grid": [g.start, g.stop], "line": [ln.start, ln.stop],
                 "n_grid": len(grid_x0), "n_line": len(line_x0),
                 "line_step": checked("roa.line.step", ((c.get("roa") or {}).get("line") or {}).get("step"), "positive")}
        grid_x0, line_x0 = grid_x0[g], line_x0[ln]
    t0 = time.perf_counter()
    deadline = None if opt["max_wall_s"] is None else started + opt["max_wall_s"]
    starts = np.vstack((grid_x0, line_x0))
    both, engine = run_starts(s, Runs(starts if perturb is None else perturb.starts(s, starts)), opt["engine"],
                              opt["dt"], opt["n_jobs"], progress, deadline)
    if perturb is not None:
        for j, name in enumerate(plant.state_names):
            if f"{name}0" in both:
                both[f"{name}0"] = starts[:, j]
    seconds = time.perf_counter() - t0
    grid = both.iloc[:len(grid_x0)].reset_index(drop=True)
    line = both.iloc[len(grid_x0):].reset_index(drop=True)
    grid_runs = Runs(grid_x0)
    for f in (grid, line):
        apply_rule(f, s, opt)

    summary: dict[str, Any] = {
        "label": label, "plant": plant.name, "angle_state": plant.angle_state, "actuator": s.actuator.describe(),
        "controller": s.controller.describe(), "t_end": s.t_end,
        "axes": {k: {"min": float(v[0]), "max": float(v[-1]), "n": int(v.size)} for k, v in axes.items()},
        "n_starts": None, "fraction_recovered": None, "outcomes": None,
        "largest_recoverable_abs_angle_deg": None,
        "line": None,
        "rule": {"upright_deg": opt["upright_deg"], "upright_rate": opt["upright_rate"],
                 "cart_settle_m": opt["cart_settle_m"] if plant.cart_state else None,
                 "cart_settle_rate": opt["cart_settle_rate"] if plant.cart_state else None,
                 "cart_ref": cart_reference(s), "fall_angle_deg": float(np.degrees(s.fall_angle))},
        "engine": engine, "dt": (opt["dt"] or auto_dt(s)) if engine == "batch" else None,
        "seconds": seconds, "n_simulated": int(len(both)),
    }
    if both.attrs.get("unfinished"):  # starts the command's budget ended first (solver_failed, as past sim.max_wall_s)
        summary["budget"] = {"max_wall_s": opt["max_wall_s"], "unfinished": int(both.attrs["unfinished"])}
    if shard is None:
        summarize(summary, grid, line)
    else:  # a part: the grid's figures come from the merged shards (merge_shards)
        summary.update(n_starts=int(len(grid)), line={"n": int(len(line))}, shard=shard)
    if opt["verify"] and "budget" not in summary:
        summary["verify"] = verify(s, grid, grid_runs, opt)
    return grid, line, summary


def shard_slice(n: int, shard: int, shards: int) -> slice:
    """Shard ``shard``'s part of ``n`` starts: contiguous, sizes differing by at most one."""
    lo, hi = (n * k // shards for k in (shard, shard + 1))
    return slice(lo, hi)


def summarize(summary: dict, grid: pd.DataFrame, line: pd.DataFrame) -> dict:
    """The figures of a whole grid and line (tables with ``recovered``) into ``summary``."""
    angle = summary["angle_state"]
    summary.update({
        "n_starts": int(len(grid)), "fraction_recovered": float(grid["recovered"].mean()),
        "fraction_pendulum_up": float(grid["pendulum_up"].mean()),
        "outcomes": {k: int(v) for k, v in grid["outcome"].value_counts().items()},
        "largest_recoverable_abs_angle_deg": largest_recoverable(line, angle),
        "line": {"n": int(len(line)), "step_deg": float(np.degrees(np.diff(np.sort(line[f"{angle}0"]))[0]))},
    })
    axes = list(summary["axes"])
    rate = f"{angle}_dot"
    if len(axes) == 2 and set(axes) == {angle, rate} and f"{rate}0" in grid:
        at_rest = grid[np.isclose(grid[f"{rate}0"], 0.0)]
        if len(at_rest):
            summary["largest_recoverable_abs_angle_grid_deg"] = largest_recoverable(at_rest, angle)
    return summary


def merge_shards(parts: list[tuple[pd.DataFrame, pd.DataFrame, dict]]) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """One case's shards ``(grid, line, summary)`` -> the grid, line and summary of the unsharded run.

    Raises ``ValueError`` naming what is missing if the parts are not every shard of one grid.
    """
    parts = sorted(parts, key=lambda p: p[2]["shard"]["index"])
    n = parts[0][2]["shard"]["of"]
    have = [p[2]["shard"]["index"] for p in parts]
    if have != list(range(n)):
        raise ValueError(f"shards {sorted(set(range(n)) - set(have))} of {n} missing (have {have})")
    grid = pd.concat([p[0] for p in parts], ignore_index=True)
    line = pd.concat([p[1] for p in parts], ignore_index=True)
    first = parts[0][2]
    if len(grid) != first["shard"]["n_grid"] or len(line) != first["shard"]["n_line"]:
        raise ValueError(f"the shards hold {len(grid)} grid / {len(line)} line starts, "
                         f"not {first['shard']['n_grid']} / {first['shard']['n_line']}")
    # the start columns as the unsharded run holds them in memory (the CSV keeps 8 digits)
    axes = {k: np.linspace(v["min"], v["max"], v["n"]) for k, v in first["axes"].items()}
    for name, values in zip(axes, np.meshgrid(*axes.values(), indexing="ij")):
        grid[f"{name}0"] = values.ravel()
    half = (len(line) - 1) // 2
    line[f"{first['angle_state']}0"] = np.arange(-half, half + 1) * first["shard"]["line_step"]
    summary = {k: v for k, v in first.items() if k not in ("shard", "verify")}
    summary["seconds"] = float(sum(p[2]["seconds"] for p in parts))  # summed over the jobs
    summary["n_simulated"] = int(sum(p[2]["n_simulated"] for p in parts))
    spent = [p[2]["budget"] for p in parts if p[2].get("budget")]
    if spent:
        summary["budget"] = {**spent[0], "unfinished": int(sum(b["unfinished"] for b in spent))}
    summary["merged_from"] = n
    ver = [p[2]["verify"] for p in parts if p[2].get("verify")]
    if ver:
        summary["verify"] = {k: sum(v[k] for v in ver) for k in ("n", "outcome_agree", "recovered_agree", "seconds")}
        summary["verify"]["engine"] = "+".join(sorted({v.get("engine", "?") for v in ver}))
        summary["verify"]["mismatches"] = [m for v in ver for m in v["mismatches"]][:20]
    return grid, line, summarize(summary, grid, line)


def verify(setup, grid: pd.DataFrame, runs: Runs, opt: dict, seed: int = 0) -> dict:
    """Re-run grid starts through :func:`pipeline.sim.simulate.simulate` (``sim.engine``) and count
    agreements; ``engine`` names the single-run engine that ran."""
    n = len(grid)
    idx = np.arange(n) if opt["verify"] == "all" else np.sort(
        np.random.default_rng(seed).choice(n, min(int(opt["verify"]), n), replace=False))
    t0 = time.perf_counter()
    ref = simulate_each(setup, runs.subset(idx), n_jobs=opt["n_jobs"], progress=opt["progress"],
                        dt_out=setup.t_end / 20)
    apply_rule(ref, setup, opt)
    mine = grid.iloc[idx].reset_index(drop=True)
    same_outcome = mine["outcome"].to_numpy() == ref["outcome"].to_numpy()
    same_rec = mine["recovered"].to_numpy() == ref["recovered"].to_numpy()
    bad = np.flatnonzero(~(same_outcome & same_rec))
    starts = [f"{k}0" for k in setup.plant.state_names]
    return {"n": int(idx.size), "outcome_agree": int(same_outcome.sum()), "recovered_agree": int(same_rec.sum()),
            "engine": ref.attrs["engine"], "seconds": time.perf_counter() - t0,
            "mismatches": [{**{k: float(mine.loc[i, k]) for k in starts}, "batch": mine.loc[i, "outcome"],
                            "single": ref.loc[i, "outcome"]} for i in bad[:20]]}


# -- figures and tables (functions of saved data) -------------------------------------------

def classes(frame: pd.DataFrame) -> np.ndarray:
    """Index into ``CLASSES`` for each start."""
    out = np.select([frame["recovered"].to_numpy(), frame["outcome"].to_numpy() == "ok",
                     frame["outcome"].to_numpy() == "fallen", frame["outcome"].to_numpy() == "singular",
                     frame["outcome"].to_numpy() == "track_limit"],
                    [0, 1, 2, 3, 5], default=4)
    return out
