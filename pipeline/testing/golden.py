"""Golden data for the CI figure regression: the numbers behind each thesis figure.

``figure_data(df, metrics)`` samples a figure's trajectory at whole seconds and
keeps the metrics the claims use. ``tests/test_figures.py`` compares a fresh
simulation with ``tests/golden/<figure>.json``: the thesis figures (one run each),
:data:`EXTRA` (the motor and two-wheel figures, one entry per overlaid run under
``runs``) and every other static figure of the report but :data:`NOT_COVERED`, whose
record also holds the numbers its ``data(ctx)`` computes for the plot (``extra``:
poles, Bode data, margins, stability maps and limits, sweep metrics, regions of attraction and
Monte Carlo draws; :func:`flatten`),
computed by the report's own code in a :class:`FigureContext` (fresh runs, no cache).
Each golden quantity carries its own tolerance, *measured*, not guessed
(docs/regression.md):

- every golden run is simulated again under each of :data:`PERTURBATIONS` -- changes
  at rounding level that another machine (another BLAS kernel, another libm) could
  make: the computed gains and the physical parameters by a few ulp, the design
  weights by a few ulp (reaching the Riccati solve, whose conditioning amplifies
  them as a different kernel's rounding does), the initial state by 1e-12, the
  solver tolerances halved;
- the *spread* of a quantity is its largest ``|perturbed - nominal|`` over them (per
  column of samples, per metric, per segment value);
- its tolerance is ``max(SAFETY_FACTOR * spread, floor)``, the floor being
  ``FLOOR_ULPS`` ulp of its magnitude and at least ``FLOOR_ABS``; settling times
  are read on the output grid, so theirs is at least one sample (plus half a sample
  for the grid's rounding). Outcomes, strings, ``None`` and the sample count are
  exact; a perturbation that changes one of them makes ``--write`` fail.

``python -m pipeline.testing.golden --write`` (``make baselines``) regenerates the data
*and* the tolerances, with a ``provenance`` record (perturbations, factor, floors,
date, versions, BLAS kernel); the perturbation runs happen only there, never in
``make test``. ``python -m pipeline.testing.golden`` checks the stored files against
fresh runs; ``--noise`` also against the perturbed runs (each difference as a
multiple of its tolerance).
"""
from __future__ import annotations

import copy
import ctypes
import datetime
import json
import math
import platform
import sys
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.core.arguments import ArgumentParser
from pipeline.core.io import _jsonable, write_json
from pipeline.report import figures  # noqa: F401  (registers the thesis figures)
from pipeline.report.beyond import ROBUST_LOOPS
from pipeline.report.registry import FIGURES
from pipeline.report.report import Context, load_items
from pipeline.setup.config import report_settings
from pipeline.setup.scenario import build_setup
from pipeline.setup.scenario import run as run_scenario
from pipeline.sim.metrics import compute_metrics
from pipeline.sim.simulate import simulate
from pipeline.store.compose import resolved_config
from pipeline.store.memo import canonical
from pipeline.store.runs import RunResult, scenario_run

GOLDEN_DIR = Path(__file__).resolve().parents[2] / "tests" / "golden"
COLUMNS = ("x", "x_dot", "theta", "theta_dot", "F", "x_ref",          # cart
           "Va", "ia", "F_delivered",                                # DC motor
           "psi", "psi_dot", "v_l", "v_r", "theta_ref", "v_l_applied", "v_r_applied")  # two-wheel
METRICS = ("outcome", "peak_abs_theta_deg", "final_theta_deg", "settling_time_theta", "overshoot_x",
           "max_excursion_x", "settling_time_x", "peak_abs_F", "effort_F",
           "peak_abs_Va", "peak_abs_ia",
           "peak_abs_psi_deg", "settling_time_psi", "overshoot_theta", "peak_abs_v_l", "peak_abs_v_l_applied")
SEGMENT_KEYS = ("t_start", "reference", "peak_abs_theta_deg", "peak_abs_psi_deg")
#: the motor and two-wheel figures under regression (the motor Figs 12-13 too, since the compiled
#: engine integrates their 400 held noise samples without restarting: docs/engines.md)
EXTRA = ("motor_fig09", "motor_fig10", "motor_fig11", "motor_fig12", "motor_fig13",
         "tw_open_loop", "tw_balance", "tw_wheel_reference", "tw_push")
#: registered static figures left out of the regression, and why (docs/regression.md); animations
#: (GIFs) are left out as a kind: their frames are drawn from runs whose data are golden already
NOT_COVERED: dict[str, str] = {
    "swing_up_staircase": "integers (swings per bound) and one bisected boundary, computed by the figure's data "
                          "function with no run behind it; tests/test_swing_up.py checks them against the paper",
    "league_scorecard_bars": "bars of the league's scorecard, whose measurements are ROA and Monte Carlo classes "
                             "and single runs' peaks covered elsewhere; tests/test_league.py checks the league",
    "identification_residuals": "residuals of a fit to a noisy simulated experiment: measurement noise by design; "
                                "tests/test_identification.py checks the fit, its standard errors and the residuals' "
                                "level against the noise's",
}

#: keys of a figure's ``data(ctx)`` left out of its golden data, and why: measured timings, which
#: no tolerance can hold (they live in docs/performance.md only)
TIMING_FIELDS = {
    "seconds": "wall time of an analysis' batch simulation (time.perf_counter around it, in the region of "
               "attraction's and the robustness study's summary; also verify.seconds): differs on every run",
}

#: per-start / per-draw columns of classes kept whole as one exact quantity (the region of attraction's
#: grid, the robustness study's table: pipeline.report.beyond), a changed start reported by count
CLASS_COLUMNS = {(t, c) for t in ("grid", "table") for c in ("outcome", "recovered", "pendulum_up", "success")}

# ---------------------------------------------------------------------------- tolerance rule

EPS = float(np.finfo(float).eps)
#: the rule's settings (conf/report/regression.yaml): the perturbations' size in ulp and of the initial
#: state; tolerance = SAFETY_FACTOR x the measured spread, at least FLOOR_ULPS ulp of the magnitude and FLOOR_ABS
_RULE = report_settings("regression")
ULPS = int(_RULE["ulps"])
X0_DELTA = float(_RULE["x0_delta"])
SAFETY_FACTOR = float(_RULE["safety_factor"])
FLOOR_ULPS = int(_RULE["floor_ulps"])
FLOOR_ABS = float(_RULE["floor_abs"])
#: the design inputs of a controller / actuator config perturbed by ``design_*``
DESIGN_KEYS = ("Q", "R", "k3", "k4", "c1", "c2", "c3")


@dataclass(frozen=True)
class Perturbation:
    """One rounding-level change of a golden run (``seed`` draws the +/- sign of each number)."""

    name: str
    kind: str  # gains | params | design | x0 | solver
    seed: int = 0

    @property
    def what(self) -> str:
        return {
            "gains": f"computed gain arrays after build_setup (controller K, actuator K) x (1 +/- {ULPS} eps), "
                     "random sign per element",
            "params": f"plant.params.* and actuator.motor.* x (1 +/- {ULPS} eps) by config, random sign per "
                      "parameter (plant, model and controller design all see them)",
            "design": f"controller/actuator {', '.join(DESIGN_KEYS)} x (1 +/- {ULPS} eps) by config, random sign "
                      "per entry (through the Riccati solve)",
            "x0": f"initial state + {X0_DELTA:g} x (+/-1), random sign per state, for the solver (the "
                  "recorded t = 0 sample keeps the configured state, exact on every machine)",
            "solver": "sim.rtol and sim.atol halved",
        }[self.kind] + (f" (seed {self.seed})" if self.kind != "solver" else "")


PERTURBATIONS = (
    Perturbation("gains_a", "gains", 1), Perturbation("gains_b", "gains", 2),
    Perturbation("params_a", "params", 3), Perturbation("params_b", "params", 4),
    Perturbation("design_a", "design", 5), Perturbation("design_b", "design", 6),
    Perturbation("x0_a", "x0", 7), Perturbation("x0_b", "x0", 8),
    Perturbation("solver_tol_half", "solver"),
)


class IllConditioned(RuntimeError):
    """A rounding-level perturbation changed a quantity that must stay exact."""


# ---------------------------------------------------------------------------- the data

def figure_data(df: pd.DataFrame, metrics: dict) -> dict:
    t = df["t"].to_numpy()
    whole = np.flatnonzero(np.isclose(t, np.round(t), atol=1e-9))
    sample = df.iloc[whole]
    return {
        "samples": {"t": sample["t"].tolist(), **{c: sample[c].tolist() for c in COLUMNS if c in df}},
        "metrics": {k: metrics[k] for k in METRICS if k in metrics},
        "segments": [{k: s[k] for k in SEGMENT_KEYS if k in s} for s in metrics.get("segments", [])],
        "n_samples": int(len(df)),
    }


def quantities(data: dict):
    """``(section, key, value)`` of every golden quantity of one run (key: column, metric or
    ``(segment index, name)``); samples give the whole column as a list. A figure's ``extra``
    record has the one section ``values`` (:func:`flatten`'s paths)."""
    for col, values in (data.get("samples") or {}).items():
        yield "samples", col, values
    for key, value in (data.get("metrics") or {}).items():
        yield "metrics", key, value
    for i, seg in enumerate(data.get("segments") or ()):
        for key, value in seg.items():
            yield "segments", (i, key), value
    if "n_samples" in data:
        yield "n_samples", None, data["n_samples"]
    for key, value in (data.get("values") or {}).items():
        yield "values", key, value


def _is_array(section: str, value) -> bool:
    """A quantity compared as a whole array: a column of samples, or a numeric list of ``values``."""
    return section == "samples" or (section == "values" and isinstance(value, list) and not _is_classes(value))


def _is_classes(value) -> bool:
    """A per-start (per-draw) column of classes (:data:`CLASS_COLUMNS`): compared whole, for equality."""
    return isinstance(value, list) and bool(value) and all(isinstance(x, (str, bool)) for x in value)


def _is_exact(section: str, value) -> bool:
    """Compared for equality: outcomes, strings, None; in ``values`` also integers (counts, sizes)."""
    if _is_array(section, value):
        return False
    return not _is_number(value) or (section == "values" and isinstance(value, int))


# ---------------------------------------------------------------------------- a figure's computed data

def _numbers(v) -> list[float] | None:
    """``v`` (nested lists of numbers, rectangular or not) as one flat list of floats; None if any
    entry is not a number (None, a string, a bool)."""
    if _is_number(v) or isinstance(v, (np.floating, np.integer)):
        return [float(v)]
    if isinstance(v, (list, tuple, np.ndarray)):
        out = []
        for x in v:
            part = _numbers(x)
            if part is None:
                return None
            out += part
        return out
    return None


def flatten(extra) -> dict:
    """The numbers a figure's ``data(ctx)`` computed, one golden quantity per path
    (``loops.<label>.bode.mag_db``, ``values[3]``): a list of numbers is one quantity (flattened),
    a list with anything else one per entry (but a column of classes, :data:`CLASS_COLUMNS`: whole),
    a trajectory (a DataFrame) its whole-second samples and length as in :func:`figure_data`;
    strings, bools and None as they are. Keys named in :data:`TIMING_FIELDS` are left out."""
    out: dict = {}

    def walk(v, path: str):
        if isinstance(v, pd.DataFrame):
            d = figure_data(v, {})
            for col, values in d["samples"].items():
                out[f"{path}.samples.{col}"] = values
            out[f"{path}.n_samples"] = d["n_samples"]
        elif isinstance(v, dict):
            for k, x in v.items():
                if k not in TIMING_FIELDS:
                    walk(x, f"{path}.{k}" if path else str(k))
        elif isinstance(v, (list, tuple, np.ndarray)):
            nums = _numbers(v)
            if nums is not None:
                out[path] = nums
            elif tuple(path.split(".")[-2:]) in CLASS_COLUMNS and _is_classes(list(v)):
                out[path] = list(v)
            else:
                for i, x in enumerate(v):
                    walk(x, f"{path}[{i}]")
        elif isinstance(v, (np.floating, np.integer)):
            walk(v.item(), path)
        elif isinstance(v, float) and not math.isfinite(v):
            out[path] = repr(v)   # JSON has no nan/inf: kept as the exact string
        else:
            out[path] = v
    walk(extra, "")
    return out


def grid_read(extra, ctx=None) -> tuple[frozenset, float | None]:
    """The paths of ``extra`` read on a run's output grid (a sweep of settling times: ``raw`` and
    ``values``, whole or per entry when one is None; the robustness study's settling times per draw
    and their quantiles, read on its ``sim.dt_out`` record) and that grid's step; they get the
    settling times' tolerance rule."""
    if _is_robustness(extra) and ctx is not None:
        steps = {float(ctx.analysis_config("robustness", ROBUST_LOOPS[c])["sim"]["dt_out"]) for c in extra}
        if len(steps) != 1:
            raise ValueError(f"the robustness loops record on different grids {sorted(steps)}")
        return frozenset(k for k in flatten(extra) if ".settling_time" in k), steps.pop()
    if not (isinstance(extra, dict) and str(extra.get("metric", "")).startswith("settling")):
        return frozenset(), None
    paths = {"raw", "values"} | {f"{k}[{i}]" for k in ("raw", "values") for i in range(len(extra.get(k) or ()))}
    return frozenset(paths), _dt_out(scenario_run(extra["scenario"]))


def _is_robustness(extra) -> bool:
    """A robustness figure's data: ``{controller: {"summary", "table"}}`` (pipeline.report.beyond)."""
    return isinstance(extra, dict) and bool(extra) and set(extra) <= set(ROBUST_LOOPS) and \
        all(isinstance(v, dict) and set(v) == {"summary", "table"} for v in extra.values())


def records_extra(item) -> bool:
    """Whether ``item``'s golden record holds its ``data(ctx)`` (the figures beyond the thesis and
    :data:`EXTRA`, which were under regression by their runs alone)."""
    return item.data is not None and item.section != "thesis" and item.id not in EXTRA


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _tol_slot(tolerances: dict, section: str, key):
    """The tolerance record of one quantity (None: none stated)."""
    if section == "n_samples":
        return tolerances.get("n_samples")
    if section == "segments":
        segs = tolerances.get("segments") or []
        i, k = key
        return segs[i].get(k) if i < len(segs) else None
    return (tolerances.get(section) or {}).get(key)


def _name(section: str, key) -> str:
    if section == "n_samples":
        return "n_samples"
    if section == "segments":
        return f"segments[{key[0]}].{key[1]}"
    return f"{section}.{key}"


# ---------------------------------------------------------------------------- comparison

def compare(new: dict, golden: dict) -> list[str]:
    """Differences beyond the golden file's per-quantity tolerances, one line each (empty: equal).

    A numeric difference reads ``got != stored (k x tol t)``: k, the difference in units
    of its tolerance, tells noise (k just above 1 on one quantity) from a change.
    """
    tol = golden.get("tolerances") or {}
    out = []
    if "n_samples" in golden and new.get("n_samples") != golden["n_samples"]:
        out.append(f"trajectory length {new.get('n_samples')} != {golden['n_samples']}")
    if "segments" in golden and len(new.get("segments") or ()) != len(golden["segments"]):
        out.append(f"{len(new.get('segments') or ())} reference segments != {len(golden['segments'])}")
    if "values" in golden and set(new.get("values") or {}) != set(golden["values"]):
        added, gone = sorted(set(new.get("values") or {}) - set(golden["values"])), \
            sorted(set(golden["values"]) - set(new.get("values") or {}))
        out.append(f"quantities added {added[:5]}, removed {gone[:5]}")
    for section, key, ref in quantities(golden):
        if section == "n_samples":
            continue
        slot = _tol_slot(tol, section, key)
        name = _name(section, key)
        if slot is None:
            out.append(f"{name}: no tolerance stated (run `make baselines`)")
            continue
        if _is_array(section, ref) and not slot.get("exact"):
            try:
                got = np.asarray(_value(new, section, key), float)
            except (TypeError, ValueError):
                got = np.asarray([])
            ref = np.asarray(ref, float)
            if got.shape != ref.shape:
                out.append(f"{name}: shape {got.shape} != {ref.shape}")
                continue
            err = np.where(np.isnan(got) & np.isnan(ref), 0.0, np.abs(got - ref))
            if err.size and not err.max() <= slot["atol"]:
                i = int(np.nanargmax(np.where(np.isnan(err), np.inf, err)))
                at = f"at t = {golden['samples']['t'][i]:g} s" if section == "samples" else f"[{i}]"
                out.append(f"{name} {at}: {got[i]:.9g} != {ref[i]:.9g}"
                           f" ({err[i] / slot['atol']:.3g} x tol {slot['atol']:.2g})")
            continue
        if section == "segments" and key[0] >= len(new.get("segments") or ()):
            continue
        out += _diff(name, _value(new, section, key), ref, slot)
    return out


def _diff(name, got, ref, slot) -> list[str]:
    if _is_classes(ref) and isinstance(got, list) and len(got) == len(ref):
        bad = [i for i, (a, b) in enumerate(zip(got, ref)) if a != b]
        return [f"{name}: {len(bad)} of {len(ref)} differ ("
                + ", ".join(f"[{i}] {got[i]!r} != {ref[i]!r}" for i in bad[:3]) + (", ..." if len(bad) > 3 else "")
                + ")"] if bad else []
    if slot.get("exact") or not (_is_number(got) and _is_number(ref)):
        return [] if got == ref else [f"{name}: {got!r} != {ref!r}"]
    err = abs(got - ref)
    if not err <= slot["atol"]:
        return [f"{name}: {got:.9g} != {ref:.9g} ({err / slot['atol']:.3g} x tol {slot['atol']:.2g})"]
    return []


def worst_ratio(new: dict, golden: dict) -> tuple[float, str]:
    """The largest ``|new - stored| / tolerance`` over a run's numeric quantities, and its name
    (``inf`` for a changed exact quantity)."""
    tol = golden["tolerances"]
    worst, where = 0.0, ""
    for section, key, ref in quantities(golden):
        slot = _tol_slot(tol, section, key)
        if section == "n_samples" or slot.get("exact"):
            got = new["n_samples"] if section == "n_samples" else _value(new, section, key)
            if got != ref:
                return math.inf, _name(section, key)
            continue
        got = _value(new, section, key)
        if _is_array(section, ref):
            try:
                got, ref = np.asarray(got, float), np.asarray(ref, float)
            except (TypeError, ValueError):
                return math.inf, _name(section, key)
            if got.shape != ref.shape:
                return math.inf, _name(section, key)
        elif not _is_number(got):
            return math.inf, _name(section, key)
        r = float(np.max(np.abs(got - ref))) / slot["atol"] if np.size(ref) else 0.0
        if r > worst:
            worst, where = r, _name(section, key)
    return worst, where


def _value(data: dict, section: str, key):
    if section == "samples":
        return (data.get("samples") or {}).get(key, [])
    if section in ("metrics", "values"):
        return (data.get(section) or {}).get(key)
    i, k = key
    segs = data.get("segments") or []
    return segs[i].get(k) if i < len(segs) else None


# ---------------------------------------------------------------------------- runs

def fresh(run) -> tuple[pd.DataFrame, dict]:
    """Simulate ``run`` now (no cache), through the same composition as the report."""
    result, metrics, _ = run_scenario(resolved_config(run.overrides))
    # the report reads the trajectory back from CSV; repr round-trips, so the values are the same
    return result.trajectory, metrics


def _signs(rng, shape) -> np.ndarray:
    return rng.choice(np.array([-1.0, 1.0]), size=shape)


def _scale_numbers(value, rng):
    """``value`` (a number or nested list) with each number x (1 +/- ULPS eps)."""
    if _is_number(value):
        return float(value) * (1.0 + ULPS * EPS * _signs(rng, None))
    if isinstance(value, list):
        return [_scale_numbers(v, rng) for v in value]
    return value


def perturbed_config(cfg: dict, p: Perturbation) -> tuple[dict, bool]:
    """A deep copy of the resolved ``cfg`` with ``p``'s config changes; and whether anything changed."""
    cfg = copy.deepcopy(cfg)
    rng = np.random.default_rng(p.seed)
    changed = False
    if p.kind == "params":
        for section, key in (("plant", "params"), ("actuator", "motor")):
            block = (cfg.get(section) or {}).get(key) or {}
            for k, v in block.items():
                block[k] = _scale_numbers(v, rng)
                changed |= block[k] != v
    elif p.kind == "design":
        for section in ("controller", "actuator"):
            block = cfg.get(section) or {}
            for k in DESIGN_KEYS:
                if block.get(k) is not None:
                    v = block[k]
                    block[k] = _scale_numbers(v, rng)
                    changed |= block[k] != v
    elif p.kind == "solver":
        sim = cfg["sim"]
        sim["rtol"] = sim["rtol"] / 2
        sim["atol"] = sim["atol"] / 2
        changed = True
    return cfg, changed


def perturb_setup(setup, p: Perturbation) -> bool:
    """Apply ``p``'s changes to the built objects (gains, initial state); whether anything changed.

    Gains: every ``K`` array the controller and the actuator computed (LQR, servo LQR,
    the DC motor's LQR) -- the numbers a different BLAS kernel's Riccati solve
    rounds differently. ``DCMotorLQR`` also keeps ``K`` as a tuple ``_k`` of Python
    floats for its right-hand side; it is refreshed from the perturbed ``K``.
    """
    rng = np.random.default_rng(p.seed)
    changed = False
    if p.kind == "gains":
        for obj in (setup.controller, setup.actuator):
            K = getattr(obj, "K", None)
            if isinstance(K, np.ndarray) and K.size:
                obj.K = K * (1.0 + ULPS * EPS * _signs(rng, K.shape))
                if hasattr(obj, "_k"):
                    obj._k = tuple(np.asarray(obj.K, float).reshape(-1).tolist())
                changed = True
    elif p.kind == "x0":
        setup.x0 = np.asarray(setup.x0, float) + X0_DELTA * _signs(rng, np.shape(setup.x0))
        changed = True
    return changed


def perturbed(run, p: Perturbation) -> tuple[pd.DataFrame, dict] | None:
    """Simulate ``run`` under ``p`` (None: ``p`` changes nothing in this run, e.g. gains of an
    open loop), as :func:`pipeline.setup.scenario.run` does with the perturbation in between."""
    cfg, changed = perturbed_config(resolved_config(run.overrides), p)
    built = build_setup(cfg)
    x0 = np.array(built.setup.x0, float)
    changed |= perturb_setup(built.setup, p)
    if not changed:
        return None
    result = simulate(built.setup)
    if p.kind == "x0" and len(result.trajectory):
        # the configured initial state is parsed, not computed: every machine records it exactly at
        # t = 0 (metrics read it there, e.g. the direction of travel of an overshoot); what rounding
        # can change is the state the solver carries from its first step on
        result.trajectory.loc[result.trajectory.index[0], list(built.setup.plant.state_names)] = x0
    return result.trajectory, compute_metrics(result, built.setup, built.cfg.get("metrics") or {})


@dataclass(frozen=True)
class AnalysisPerturbation:
    """``p``'s changes of the built objects, handed to the region of attraction and the robustness
    study as their ``perturb`` argument (:func:`perturb_setup`: the gains after the Riccati solve; the
    initial state), as a run gets them between ``build_setup`` and ``simulate``. The region of
    attraction's starts are its grid and line, not ``setup.x0``: ``x0`` moves each of them by
    +/- X0_DELTA per state for the simulation (the recorded start columns keep the configured starts,
    as a run's t = 0 sample); a start on or past the fall angle is left as configured (its outcome is
    decided at t = 0 on it). ``params``, ``design`` and ``solver`` reach the analyses through their
    configs (:meth:`FigureContext.analysis_config`)."""

    p: Perturbation

    def built(self, setup, analysis: str) -> None:
        if analysis != "roa" or self.p.kind == "gains":   # the region's starts: starts() below
            perturb_setup(setup, self.p)

    def starts(self, setup, x0: np.ndarray) -> np.ndarray:
        if self.p.kind != "x0":
            return x0
        signs = _signs(np.random.default_rng(self.p.seed + 1), x0.shape)
        # a start on or past the fall angle (or the IO laws' singularity) is judged at t = 0 on the
        # configured start, exact on every machine (the grid's +/-90 deg edge is the fall angle)
        fall = np.asarray(setup.plant.fall_margin(x0.T, setup.fall_angle), float)
        sing = setup.controller.singularity_margin(x0.T)
        at_edge = (fall <= 0) | (False if sing is None else np.asarray(sing, float) <= 0)
        signs[at_edge] = 0.0
        return x0 + X0_DELTA * signs


# ---------------------------------------------------------------------------- tolerances

def floor(value) -> float:
    """The smallest tolerance of a quantity: FLOOR_ULPS ulp of its magnitude, at least FLOOR_ABS."""
    mag = float(np.max(np.abs(np.asarray(value, float)))) if np.size(value) else 0.0
    return max(FLOOR_ULPS * EPS * mag, FLOOR_ABS)


def tolerances(nominal: dict, variants: dict[str, dict], dt_out: float | None,
               grid_keys: frozenset = frozenset()) -> dict:
    """Per-quantity tolerances of one run from its nominal data and its perturbed data
    (``{perturbation name: figure_data}``), or of a figure's ``extra`` record (``values``;
    ``grid_keys``: its paths read on the output grid of step ``dt_out``); raises
    :class:`IllConditioned` when a perturbation changes an exact quantity."""
    out: dict = {s: {} for s in ("samples", "metrics", "values") if s in nominal}
    if "segments" in nominal:
        out["segments"] = [{} for _ in nominal["segments"]]
    if "n_samples" in nominal:
        out["n_samples"] = {"exact": True}
    for name, v in variants.items():
        if v.get("n_samples") != nominal.get("n_samples") or \
                len(v.get("segments") or ()) != len(nominal.get("segments") or ()):
            raise IllConditioned(f"{name} changes the trajectory length or the segments")
    for section, key, ref in quantities(nominal):
        if section == "n_samples":
            continue
        slot_name = _name(section, key)
        if _is_exact(section, ref):   # outcome, None, a count: exact
            for name, v in variants.items():
                if _value(v, section, key) != ref:
                    what = _diff(slot_name, _value(v, section, key), ref, {"exact": True})[0]
                    raise IllConditioned(f"{name} changes {what[:300]}")
            slot = {"exact": True}
        else:
            spread, by = 0.0, None
            for name, v in variants.items():
                got = _value(v, section, key)
                if not (_is_array(section, ref) or _is_number(got)) or \
                        (_is_array(section, ref) and np.shape(got) != np.shape(ref)):
                    raise IllConditioned(f"{name} changes {slot_name}: {got!r} != {ref!r}")
                d = float(np.max(np.abs(np.asarray(got, float) - np.asarray(ref, float)))) if np.size(ref) else 0.0
                if not d <= spread:   # NaN counts as the largest
                    spread, by = d, name
            if (section == "metrics" and key.startswith("settling")) or (section == "values" and key in grid_keys):
                grid = dt_out
                atol = max(SAFETY_FACTOR * spread, grid) + grid / 2
                rule = "grid" if SAFETY_FACTOR * spread < grid else "factor"
            else:
                fl = floor(ref)
                atol = max(SAFETY_FACTOR * spread, fl)
                rule = "floor" if SAFETY_FACTOR * spread < fl else "factor"
            slot = {"atol": atol, "spread": spread, "by": by, "rule": rule}
        if section == "segments":
            out["segments"][key[0]][key[1]] = slot
        else:
            out[section][key] = slot
    return out


def _blas_core() -> str | None:
    """The OpenBLAS kernel numpy runs on (e.g. ``Haswell``, ``SkylakeX``), if it can tell."""
    try:
        import numpy  # noqa: F401  (loads its OpenBLAS)
        maps = Path("/proc/self/maps").read_text()
        for lib in sorted({ln.split()[-1] for ln in maps.splitlines() if "openblas" in ln.lower()}):
            handle = ctypes.CDLL(lib)
            for sym in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename"):
                if hasattr(handle, sym):
                    fn = getattr(handle, sym)
                    fn.restype = ctypes.c_char_p
                    return fn().decode()
    except Exception:  # not Linux, another BLAS: the record just says so
        pass
    return None


def provenance() -> dict:
    versions = {"python": platform.python_version()}
    for pkg in ("numpy", "scipy", "control", "pandas", "slycot", "hydra-core", "omegaconf"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    return {
        "method": "each run re-simulated under every perturbation below; spread = max |perturbed - nominal| "
                  "per quantity (per column of samples, per metric, per segment value); "
                  "atol = max(safety_factor x spread, floor); settling times: "
                  "atol = max(safety_factor x spread, dt_out) + dt_out / 2 (read on the output grid); "
                  "outcome, strings, None and n_samples exact",
        "perturbations": [{"name": p.name, "what": p.what} for p in PERTURBATIONS],
        "safety_factor": SAFETY_FACTOR,
        "floor": {"ulps_of_magnitude": FLOOR_ULPS, "abs": FLOOR_ABS},
        "date": datetime.date.today().isoformat(),
        "versions": versions,
        "machine": {"arch": platform.machine(), "blas_core": _blas_core()},
        "generator": "python -m pipeline.testing.golden --write (make baselines)",
    }


# ---------------------------------------------------------------------------- figures

def thesis_items():
    return [f for f in FIGURES if f.section == "thesis"]


def items():
    """Every figure under regression: the thesis figures, :data:`EXTRA`, then every other static
    figure of the report in its registration order, but :data:`NOT_COVERED`."""
    load_items()
    extra = {f.id: f for f in FIGURES if f.id in EXTRA}
    first = thesis_items() + [extra[i] for i in EXTRA]
    taken = {f.id for f in first}
    return first + [f for f in FIGURES if f.id not in taken and f.id not in NOT_COVERED and f.media == "figure"]


class FigureContext(Context):
    """What a figure's ``data(ctx)`` sees in the regression, in place of the report's cached context:
    runs from ``simulate(run) -> (trajectory, metrics)`` (fresh ones: :func:`fresh`, a perturbed run,
    the tests' shared runs), configs composed as the report composes them -- with ``perturbation``'s
    config changes (:func:`perturbed_config`) and ``overrides`` appended to every run (the 2 % check)
    -- and memoized computations computed here, JSON round-tripped as the report's cache returns them,
    and kept for the context's life (never on disk)."""

    def __init__(self, simulate=None, perturbation: Perturbation | None = None, overrides: tuple[str, ...] = ()):
        super().__init__(runner=None)
        self.simulate = simulate or fresh
        self.perturbation = perturbation
        self.perturb = AnalysisPerturbation(perturbation) if perturbation and perturbation.kind in ("gains", "x0") \
            else None
        self.overrides = tuple(overrides)
        self._memos: dict = {}

    def config(self, run) -> dict:
        key = run.overrides
        if key not in self._configs:
            cfg = resolved_config(run.overrides + self.overrides)
            self._configs[key] = perturbed_config(cfg, self.perturbation)[0] if self.perturbation else cfg
        return self._configs[key]

    def analysis_config(self, config_name: str, overrides: tuple[str, ...]) -> dict:
        """An analysis command's config (roa, robustness) as the report composes it, with ``overrides``
        appended and ``perturbation``'s config changes, as :meth:`config` does for a run."""
        key = (config_name, tuple(overrides))
        if key not in self._configs:
            cfg = super().analysis_config(config_name, tuple(overrides) + self.overrides)
            self._configs[key] = perturbed_config(cfg, self.perturbation)[0] if self.perturbation else cfg
        return self._configs[key]

    def result(self, run):
        df, metrics = self.simulate(run.with_overrides(*self.overrides))
        return RunResult(run=run, config=self.config(run), trajectory=df, metrics=metrics)

    def memo(self, kind: str, payload, compute):
        key = (kind, canonical(_jsonable(payload)))
        if key not in self._memos:
            self._memos[key] = json.loads(canonical(_jsonable(compute())))
        return self._memos[key]


def _runs(item) -> dict:
    """``{role: run}``; a thesis figure's single run has the role ``""`` (its record is flat)."""
    return {"": item.runs["simulated"]} if item.section == "thesis" else dict(item.runs)


def _assemble(item, records: dict) -> dict:
    if item.section == "thesis":
        return {"figure": item.id, **records[""]}
    return {"figure": item.id, "runs": records}


def entry(item, fresh_run=None, extra=None) -> dict:
    """The golden record of ``item`` (data only): flat for a thesis figure (one run), ``runs``
    by role otherwise, and for a figure of :func:`records_extra` its ``data(ctx)`` under ``extra``
    (given, or computed in a :class:`FigureContext` on ``fresh_run``)."""
    fresh_run = fresh_run or fresh
    out = _assemble(item, {role: {"command": run.command, **figure_data(*fresh_run(run))}
                           for role, run in _runs(item).items()})
    if records_extra(item):
        out["extra"] = {"values": flatten(item.data(FigureContext(fresh_run)) if extra is None else extra)}
    return out


def run_records(golden: dict) -> dict:
    """``{role: record}`` of a golden file or entry (``""`` for a thesis figure's flat record)."""
    return golden["runs"] if "runs" in golden else {"": golden}


def compare_entry(new: dict, golden: dict) -> list[str]:
    if "runs" not in golden:
        return compare(new, golden)
    out = [] if set(new["runs"]) == set(golden["runs"]) else [f"roles {sorted(new['runs'])} != {sorted(golden['runs'])}"]
    for role, g in golden["runs"].items():
        if role in new["runs"]:
            out += [f"{role}: {d}" for d in compare(new["runs"][role], g)]
    if "extra" in golden or "extra" in new:
        if "extra" not in golden or "extra" not in new:
            out.append(f"extra data {'not stored (run `make baselines`)' if 'extra' not in golden else 'missing'}")
        else:
            out += [f"data: {d}" for d in compare(new["extra"], golden["extra"])]
    return out


class _Memo:
    """Perturbed and nominal runs, each simulated once (Figs 9-11 recur in the motor figures); and one
    :class:`FigureContext` per perturbation for the figures' ``data(ctx)`` (their analyses shared)."""

    def __init__(self, log=print):
        self.cache: dict = {}
        self.raw_runs: dict = {}
        self.contexts: dict = {}
        self.log = log

    def raw(self, run, p: Perturbation | None):
        """``(trajectory, metrics)`` of ``run`` under ``p`` (the nominal run where ``p`` changes nothing)."""
        key = (run.overrides, p)
        if key not in self.raw_runs:
            out = None if p is None else perturbed(run, p)
            self.raw_runs[key] = out if out is not None else (self.raw(run, None) if p is not None else fresh(run))
        return self.raw_runs[key]

    def context(self, p: Perturbation | None) -> FigureContext:
        if p not in self.contexts:
            self.contexts[p] = FigureContext(lambda run: self.raw(run, p), perturbation=p)
        return self.contexts[p]

    def extra(self, item, p: Perturbation | None) -> dict:
        t0 = time.perf_counter()
        values = {"values": flatten(item.data(self.context(p)))}
        self.log(f"  {item.id} data [{p.name if p else 'nominal'}] {time.perf_counter() - t0:.1f} s")
        return values

    def get(self, run, p: Perturbation | None):
        key = (run.overrides, p)
        if key not in self.cache:
            t0 = time.perf_counter()
            out = fresh(run) if p is None else perturbed(run, p)
            self.cache[key] = None if out is None else figure_data(*out)
            self.log(f"  {' '.join(run.overrides)} [{p.name if p else 'nominal'}] "
                     f"{'n/a' if out is None else f'{time.perf_counter() - t0:.1f} s'}")
        return self.cache[key]


def _dt_out(run) -> float:
    return float(resolved_config(run.overrides)["sim"]["dt_out"])


def golden_file(item, memo: _Memo) -> dict:
    """Data, per-quantity tolerances and provenance of ``item``, measured now."""
    records = {}
    for role, run in _runs(item).items():
        nominal = memo.get(run, None)
        variants = {p.name: v for p in PERTURBATIONS if (v := memo.get(run, p)) is not None}
        try:
            tol = tolerances(nominal, variants, _dt_out(run))
        except IllConditioned as exc:
            raise IllConditioned(f"{item.id} {role or 'run'}: {exc}; this run is not reproducible at "
                                 "rounding level and cannot be a golden run") from None
        records[role] = {"command": run.command, **nominal, "tolerances": tol}
    out = _assemble(item, records)
    if records_extra(item):
        nominal = memo.extra(item, None)
        variants = {p.name: memo.extra(item, p) for p in PERTURBATIONS}
        grid_keys, dt = grid_read(item.data(memo.context(None)), memo.context(None))
        try:
            tol = tolerances(nominal, variants, dt, grid_keys)
        except IllConditioned as exc:
            raise IllConditioned(f"{item.id} data: {exc}; not reproducible at rounding level") from None
        out["extra"] = {**nominal, "tolerances": tol}
    return {**out, "provenance": provenance()}


def write_all(directory: Path = GOLDEN_DIR, only: list[str] | None = None) -> list[Path]:
    memo, paths = _Memo(), []
    for item in items():
        if only and item.id not in only:
            continue
        print(f"golden: {item.id}: {len(PERTURBATIONS)} perturbations per run")
        path = directory / f"{item.id}.json"
        write_json(path, golden_file(item, memo))
        paths.append(path)
        print(f"golden: {path}")
    return paths


def check(only: list[str] | None = None, noise: bool = False) -> int:
    """Compare the stored files with fresh (and with ``noise``, perturbed) runs; print the
    worst difference in units of tolerance per run. Exit status 1 if any differs."""
    memo, failed = _Memo(log=lambda s: None), False
    for item in items():
        if only and item.id not in only:
            continue
        stored = json.loads((GOLDEN_DIR / f"{item.id}.json").read_text())
        new = _assemble(item, {role: {"command": run.command, **memo.get(run, None)}
                               for role, run in _runs(item).items()})
        if records_extra(item):
            new["extra"] = memo.extra(item, None)
        diffs = compare_entry(new, stored)
        failed |= bool(diffs)
        print(f"{item.id}: {'ok' if not diffs else '; '.join(diffs)}")
        for role, g in run_records(stored).items():
            r, where = worst_ratio(run_records(new)[role], g)
            print(f"  {'nominal':16s} {role or 'run':12s} worst {r:.3g} x tol ({where})")
            for p in (PERTURBATIONS if noise else ()):
                data = memo.get(_runs(item)[role], p)
                if data is not None:
                    r, where = worst_ratio(data, g)
                    failed |= r > 1
                    print(f"  {p.name:16s} {role or 'run':12s} worst {r:.3g} x tol ({where})")
        if "extra" in stored and "extra" in new:
            for p in (None, *(PERTURBATIONS if noise else ())):
                r, where = worst_ratio(new["extra"] if p is None else memo.extra(item, p), stored["extra"])
                failed |= p is not None and r > 1
                print(f"  {p.name if p else 'nominal':16s} {'data':12s} worst {r:.3g} x tol ({where})")
    return int(failed)


def main(argv=None) -> int:
    p = ArgumentParser(prog="python -m pipeline.testing.golden")
    p.add_argument("figures", nargs="*", help="figure ids (default: all)")
    p.add_argument("--write", action="store_true",
                   help="regenerate tests/golden/*.json: data and measured tolerances (make baselines)")
    p.add_argument("--noise", action="store_true",
                   help="check: also rerun every perturbation and show its worst difference in tolerances")
    args = p.parse_args(argv)
    known = [item.id for item in items()]
    unknown = [f for f in args.figures if f not in known]
    if unknown:  # not skipped in silence: exit 0 having checked (or written) nothing
        print(f"error: figures: unknown {', '.join(unknown)}; under regression are {', '.join(known)}",
              file=sys.stderr)
        return 2
    if args.write:
        write_all(only=args.figures or None)
        return 0
    return check(args.figures or None, args.noise)


if __name__ == "__main__":
    sys.exit(main())
