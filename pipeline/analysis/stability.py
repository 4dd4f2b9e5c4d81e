"""Measurements the claims share: crossings, stability boundaries, sweep trends.

Each function reads saved trajectories or builds a setup and linearizes it; none
simulates by itself (the report's runs go through its cached ``Runner``).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from pipeline.setup.config import compose, to_plain
from pipeline.setup.scenario import build_setup
from pipeline.sim.linearization import closed_loop_poles


def crossings(s: np.ndarray, level: float, band: float) -> int:
    """How often ``s`` passes from one side of ``level`` to the other, by more than ``band``
    (hysteresis: chatter inside the band is not a crossing)."""
    side, n = 0, 0
    for v in np.asarray(s, float):
        z = 1 if v > level + band else (-1 if v < level - band else 0)
        if z and side and z != side:
            n += 1
        if z:
            side = z
    return n


def reversals(s: np.ndarray, band: float) -> int:
    """Direction changes of ``s`` by more than ``band`` (back-and-forth motion)."""
    s = np.asarray(s, float)
    n, direction, extreme = 0, 0, (s[0] if s.size else 0.0)
    for v in s[1:]:
        if direction == 0:
            if abs(v - extreme) > band:
                direction, extreme = (1 if v > extreme else -1), v
        elif direction * (v - extreme) > 0:  # still going the same way
            extreme = v
        elif abs(v - extreme) > band:          # turned back by more than the band
            n, direction, extreme = n + 1, -direction, v
    return n


def angle_mod_deg(theta_rad: float) -> float:
    """An angle folded into [0, 360) degrees (180 = hanging down)."""
    return math.degrees(theta_rad) % 360.0


def window_peak(df: pd.DataFrame, col: str, t0: float, t1: float) -> float:
    sel = (df["t"] >= t0) & (df["t"] <= t1)
    return float(np.max(np.abs(df.loc[sel, col].to_numpy()))) if sel.any() else float("nan")


def envelope_ratio(df: pd.DataFrame, col: str = "theta", early: tuple[float, float] = (5.0, 25.0),
                   window: float = 20.0) -> float:
    """Peak |col| over the last ``window`` s divided by the peak over ``early``:
    > 1 a growing oscillation, < 1 a decaying one."""
    t_end = float(df["t"].iloc[-1])
    return window_peak(df, col, t_end - window, t_end) / window_peak(df, col, *early)


def segment_residual_rms(df: pd.DataFrame, col: str, ref: str, segments: Sequence[dict]) -> float:
    """RMS of ``col - ref`` over the second half of every reference segment (the settled part)."""
    parts = []
    for seg in segments:
        mid = 0.5 * (seg["t_start"] + seg["t_stop"])
        sel = (df["t"] >= mid) & (df["t"] <= seg["t_stop"])
        parts.append((df.loc[sel, col] - df.loc[sel, ref]).to_numpy())
    e = np.concatenate(parts) if parts else np.zeros(1)
    return float(np.sqrt(np.mean(e ** 2)))


# ---------------------------------------------------------------------------- stability

def max_real_pole(overrides: Sequence[str], compose=compose) -> float:
    """Largest real part of the closed loop's poles, linearized at the origin as simulated.
    ``compose`` turns overrides into a config (Hydra's; the report passes its faster, cached one)."""
    built = build_setup(compose(list(overrides)))
    return float(np.max(closed_loop_poles(built.setup).real))


def least_damped_pair(overrides: Sequence[str], compose=compose) -> dict:
    """The closed loop's least-damped oscillatory pole pair, linearized at the origin as simulated:
    ``{"re", "im", "zeta", "wn"}`` (None if every pole is real)."""
    built = build_setup(compose(list(overrides)))
    poles = [p for p in closed_loop_poles(built.setup) if p.imag > 1e-9]
    if not poles:
        return {"re": None, "im": None, "zeta": None, "wn": None}
    p = min(poles, key=lambda z: -z.real / abs(z))
    return {"re": float(p.real), "im": float(p.imag), "zeta": float(-p.real / abs(p)), "wn": float(abs(p))}


def max_real_closed(A, B, K) -> float:
    """Largest real part of the poles of ``A − B K``: a state feedback ``K`` on a linear model."""
    return float(np.max(np.linalg.eigvals(np.asarray(A) - np.asarray(B) @ np.asarray(K)).real))


def gain_function(base: Sequence[str], param: str, compose=compose):
    """``v -> ``largest real part of the closed loop's poles with ``param = v``: ``base`` composed once,
    ``v`` then set in its resolved config, as the override ``param=v`` sets it (no file of ``conf/``
    refers to a controller gain, so nothing else moves), without a composition per value."""
    from pipeline.analysis.poles import loop_poles

    cfg = compose(list(base))
    plain = to_plain(cfg) if isinstance(cfg, DictConfig) else dict(cfg)
    return lambda v: float(np.max(loop_poles(plain, {param: v}).real))


def stability_boundary(base: Sequence[str], param: str, grid: Sequence[float], nominal: float,
                       tol: float = 1e-4, compose=compose) -> dict:
    """The value of ``param`` nearest ``nominal`` where the closed loop loses stability.

    Scans ``grid`` (sorted) for the sign change of the largest real part nearest the
    nominal value, then bisects it to ``tol`` (relative). Returns the boundary, the
    side that is stable, and the scan (for plots).
    """
    grid = sorted(float(v) for v in grid)
    f = gain_function(base, param, compose)
    re = [f(v) for v in grid]
    changes = [i for i in range(len(grid) - 1) if (re[i] < 0) != (re[i + 1] < 0)]
    out = {"param": param, "grid": grid, "max_real": re, "boundary": None, "stable_side": None}
    if not changes:
        return out
    i = min(changes, key=lambda k: abs(math.log(grid[k] / nominal)) + abs(math.log(grid[k + 1] / nominal)))
    lo, hi = grid[i], grid[i + 1]
    f_lo = re[i]
    while hi - lo > tol * max(abs(lo), 1e-12):
        mid = 0.5 * (lo + hi)
        f_mid = f(mid)
        if (f_mid < 0) == (f_lo < 0):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    out["boundary"] = 0.5 * (lo + hi)
    out["stable_side"] = "below" if f_lo < 0 else "above"
    return out


# ---------------------------------------------------------------------------- sweep trends

def spearman(a: Sequence[float], b: Sequence[float]) -> float:
    """Spearman's rank correlation: Pearson's correlation of the ranks, a tie sharing the mean of its ranks
    (what ``scipy.stats.spearmanr`` returns; that module costs a report a second of start-up); nan when
    ``a`` or ``b`` is constant."""
    return float(pd.Series(a, dtype=float).rank().corr(pd.Series(b, dtype=float).rank()))


def trend(values: Sequence[float], metric: Sequence[float | None]) -> dict:
    """Spearman rank correlation of ``metric`` with ``values`` over the defined points."""
    pts = [(v, m) for v, m in zip(values, metric) if m is not None and math.isfinite(m)]
    if len(pts) < 3:
        return {"n": len(pts), "rho": None, "min": None, "max": None}
    v, m = zip(*pts)
    rho = spearman(v, m) if len(set(m)) > 1 else 0.0
    return {"n": len(pts), "rho": float(rho), "min": float(min(m)), "max": float(max(m))}
