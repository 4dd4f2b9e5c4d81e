"""Numbers read off a trajectory: the quantities the thesis's text talks about.

Settling time: the last instant the signal is outside its band around the target,
so a run that never leaves the band settles at its start. Bands are
``max(rel * |move|, abs)`` -- configurable under ``metrics.*``.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from pipeline.core.validation import ConfigError, checked, mapping
from pipeline.model import friction

#: the settling bands' settings (their defaults: conf/config.yaml, ``metrics:``)
KEYS = ("ref_band_rel", "ref_band_abs", "angle_band_deg")


def settings(cfg: Mapping[str, Any] | None) -> dict[str, float]:
    """``metrics.*`` checked: a mapping of :data:`KEYS`, each set (conf/config.yaml holds the
    defaults; no second copy here) and a number >= 0."""
    cfg = mapping("metrics", cfg, KEYS)
    for k in KEYS:
        if cfg.get(k) is None:
            raise ConfigError(f"metrics.{k} is missing (conf/config.yaml sets the defaults)")
    return {k: checked(f"metrics.{k}", cfg[k], "nonnegative") for k in KEYS}


def settling_time(t: np.ndarray, s: np.ndarray, target: float, band: float) -> float | None:
    """Time after which ``|s - target| <= band`` for good; ``None`` if it never settles."""
    outside = np.flatnonzero(np.abs(s - target) > band)
    if outside.size == 0:
        return float(t[0]) if t.size else None
    if outside[-1] == s.size - 1:
        return None
    return float(t[outside[-1] + 1])


def overshoot(s: np.ndarray, start: float, target: float) -> float:
    """Largest excursion past ``target`` in the direction of travel from ``start`` (>= 0)."""
    direction = math.copysign(1.0, target - start) if target != start else 0.0
    if direction == 0.0 or s.size == 0:
        return 0.0
    return max(0.0, float(np.max(direction * (s - target))))


def _column(traj, name: str) -> np.ndarray:
    """One column of a trajectory (its :class:`~pipeline.sim.trajectory.Trajectory` or a DataFrame) as an array."""
    return np.asarray(traj[name], dtype=float)


def _segments(traj, ref_col: str, ref_state: str, angle: str, cfg) -> list[dict]:
    """One entry per constant piece of the reference (square waves, steps)."""
    t, r = _column(traj, "t"), _column(traj, ref_col)
    starts = [0] + [i for i in range(1, r.size) if r[i] != r[i - 1]]
    out = []
    for k, i0 in enumerate(starts):
        i1 = starts[k + 1] if k + 1 < len(starts) else r.size
        if i1 - i0 < 2:  # a change on the very last sample has no response to measure
            continue
        seg = slice(i0, i1)
        s = _column(traj, ref_state)[seg]
        start, target = float(s[0]), float(r[i0])
        band = max(cfg["ref_band_rel"] * abs(target - start), cfg["ref_band_abs"])
        st = settling_time(t[seg], s, target, band)
        out.append({
            "t_start": float(t[i0]), "t_stop": float(t[i1 - 1]), "reference": target, "start": start,
            f"peak_abs_{angle}_deg": float(np.degrees(np.max(np.abs(_column(traj, angle)[seg])))),
            f"overshoot_{ref_state}": overshoot(s, start, target),
            f"settling_time_{ref_state}": None if st is None else st - float(t[i0]),
        })
    return out


def compute_metrics(result, setup, cfg: Mapping[str, Any]) -> dict:
    """``metrics.json``: outcome, final state, peaks, overshoot, settling, effort."""
    cfg = settings(cfg)
    traj, plant = result.columns, setup.plant
    t = _column(traj, "t")
    m: dict[str, Any] = {"outcome": result.outcome, "t_event": result.t_event, "message": result.message,
                         "t_final": float(t[-1]) if t.size else 0.0,
                         "engine": getattr(result, "engine", "scipy")}
    if getattr(result, "notes", None):
        m["notes"] = list(result.notes)
    if getattr(setup, "coulomb", None) is not None:  # the stick-slip switches, counted and timed
        switches = getattr(result, "switches", [])
        m["coulomb"] = friction.summary([w[0] for w in switches], [w[1] for w in switches], setup.coulomb)
    if not t.size:
        return m
    m["final_state"] = {k: float(_column(traj, k)[-1]) for k in plant.state_names}
    angle, ref = plant.angle_state, plant.reference_state
    if angle:
        a = _column(traj, angle)
        with np.errstate(over="ignore"):  # a start of 1e308 rad (solver_failed at 0): inf, written null
            m[f"peak_abs_{angle}_deg"] = float(np.degrees(np.max(np.abs(a))))
            m[f"final_{angle}_deg"] = float(np.degrees(a[-1]))
        m[f"settling_time_{angle}"] = settling_time(t, a, 0.0, math.radians(cfg["angle_band_deg"]))
    if ref:
        s = _column(traj, ref)
        target = float(_column(traj, f"{ref}_ref")[-1])
        band = max(cfg["ref_band_rel"] * abs(target - s[0]), cfg["ref_band_abs"])
        m[f"overshoot_{ref}"] = overshoot(s, float(s[0]), target)
        m[f"max_excursion_{ref}"] = float(np.max(np.abs(s - target)))
        m[f"settling_time_{ref}"] = settling_time(t, s, target, band)
        m["segments"] = _segments(traj, f"{ref}_ref", ref, angle, cfg) if angle else []
    for name in plant.input_names:
        u = _column(traj, name)
        m[f"peak_abs_{name}"] = float(np.max(np.abs(u)))
        m[f"effort_{name}"] = float(np.trapezoid(u ** 2, t)) if t.size > 1 else 0.0
    for name in setup.actuator.output_names:
        m[f"peak_abs_{name}"] = float(np.max(np.abs(_column(traj, name))))
    return m


def parting_time(a, b, column: str, tol: float) -> float | None:
    """First time two runs' ``column`` differ by more than ``tol`` (None: never, over their common span).

    ``b`` is interpolated onto ``a``'s sample times, so the runs may stop at different
    instants (e.g. a nonlinear and a linear model falling at different times).
    """
    t, tb = _column(a, "t"), _column(b, "t")
    t = t[t <= tb[-1]]
    diff = np.abs(_column(a, column)[:t.size] - np.interp(t, tb, _column(b, column)))
    over = np.flatnonzero(diff > tol)
    return float(t[over[0]]) if over.size else None


def partings(a, b, spec) -> list[tuple[str, float | None]]:
    """:func:`parting_time` for each ``(column, tol, words)`` of ``spec``: ``[(words, time or None)]``."""
    return [(words, parting_time(a, b, col, tol)) for col, tol, words in spec]
