"""Pole maps of the closed loops: LQR design poles against the loops they end up in, the root
locus of (4.19) over one gain, and the largest real part over a grid of two gains.

A loop is linearized at the origin as simulated (:func:`pipeline.sim.linearization.closed_loop_poles`);
a gain study composes the config once and rebuilds the setup for each value (the config goes
through the same validation as a run, without a Hydra composition per point).
"""
from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence

import numpy as np

from pipeline.setup.scenario import build_setup
from pipeline.sim.linearization import closed_loop_poles


def log_grid(spec: Mapping) -> list[float]:
    """``{start, stop, n}`` as ``n`` log-spaced values (a grid of conf/report/tuning.yaml)."""
    return [float(v) for v in np.geomspace(float(spec["start"]), float(spec["stop"]), int(spec["n"]))]


def lin_grid(spec: Mapping) -> list[float]:
    """``{start, stop, n}`` as ``n`` evenly spaced values."""
    return [float(v) for v in np.linspace(float(spec["start"]), float(spec["stop"]), int(spec["n"]))]


def with_values(plain: Mapping, values: Mapping[str, float]) -> dict:
    """A copy of the resolved config ``plain`` with dotted keys (``controller.c1``) set to ``values``."""
    out = copy.deepcopy(dict(plain))
    for key, v in values.items():
        node = out
        *path, last = key.split(".")
        for p in path:
            node = node[p]
        if last not in node:
            raise KeyError(f"{key}: not a key of the config")
        node[last] = float(v)
    return out


def loop_poles(plain: Mapping, values: Mapping[str, float] | None = None) -> np.ndarray:
    """Closed-loop eigenvalues at the origin of the loop ``plain`` describes, with ``values`` set."""
    return closed_loop_poles(build_setup(with_values(plain, values or {})).setup)


def closed_poles(A, B, K) -> np.ndarray:
    """Eigenvalues of ``A − B K`` (state feedback ``u = −K x`` on the linear model ``(A, B)``, (2.14))."""
    return np.linalg.eigvals(np.asarray(A, float) - np.asarray(B, float) @ np.atleast_2d(np.asarray(K, float)))


def sorted_poles(p) -> np.ndarray:
    """Poles in a canonical order (real part, then imaginary part), so two sets compare entry by entry."""
    p = np.asarray(p, complex)
    return p[np.lexsort((np.round(p.imag, 9), np.round(p.real, 9)))]


def pole_distance(p, q) -> float:
    """Largest distance between two pole sets matched in :func:`sorted_poles` order."""
    return float(np.max(np.abs(sorted_poles(p) - sorted_poles(q))))


def root_locus(plain: Mapping, param: str, grid: Sequence[float]) -> dict:
    """Closed-loop eigenvalues over ``param`` (others as in ``plain``): ``{grid, re, im, max_real}``,
    ``re``/``im`` one row per grid value, poles in :func:`sorted_poles` order."""
    rows = [sorted_poles(loop_poles(plain, {param: v})) for v in grid]
    return {"param": param, "grid": [float(v) for v in grid], "re": [r.real.tolist() for r in rows],
            "im": [r.imag.tolist() for r in rows], "max_real": [float(r.real.max()) for r in rows]}


def stability_map(plain: Mapping, p1: str, grid1: Sequence[float], p2: str, grid2: Sequence[float]) -> dict:
    """Largest real part of the closed loop's poles over ``grid1 × grid2`` (``max_real[i][j]``: ``p1 =
    grid1[i]``, ``p2 = grid2[j]``); the others as in ``plain``."""
    re = [[float(loop_poles(plain, {p1: a, p2: b}).real.max()) for b in grid2] for a in grid1]
    return {"p1": p1, "p2": p2, "grid1": [float(v) for v in grid1], "grid2": [float(v) for v in grid2],
            "max_real": re}


def stable_fraction(m: dict) -> float:
    """The share of a :func:`stability_map`'s grid points whose loop is stable (largest Re < 0)."""
    a = np.asarray(m["max_real"], float)
    return float(np.mean(a < 0))


def pairs(p) -> list[list[float]]:
    """Poles as ``[re, im]`` pairs in :func:`sorted_poles` order (JSON-able)."""
    return [[float(z.real), float(z.imag)] for z in sorted_poles(p)]


def lqr_pole_sets(plain: Mapping) -> dict:
    """The LQR loop ``plain`` describes (``controller=lqr``), its gain ``K`` on three models:

    - ``design``: ``eig(A_d − B_d K)`` on the model K was designed on (``controller.linear_model``:
      the printed (4.1) or the recomputed Jacobian) -- python-control's closed-loop poles;
    - ``recomputed``: ``eig(A_r − B_r K)`` on the analytic Jacobian of ``plant.params``;
    - ``simulated``: the loop as simulated, linearized numerically at the origin
      (:func:`~pipeline.sim.linearization.closed_loop_poles`; with ``plant.model=nonlinear``
      the nonlinear plant's linearization).
    """
    from pipeline.model.plants import build_model, linear_matrices

    setup = build_setup(plain).setup
    K = np.atleast_2d(setup.controller.K)
    model = build_model(plain["plant"])
    which = plain["controller"].get("linear_model", "printed")
    Ad, Bd = linear_matrices(plain["plant"], model, which, "controller.linear_model")
    Ar, Br = model.jacobian()
    sim = closed_loop_poles(setup)
    rec = closed_poles(Ar, Br, K)
    return {"K": K.ravel().tolist(), "design_model": which, "design": pairs(closed_poles(Ad, Bd, K)),
            "recomputed": pairs(rec), "simulated": pairs(sim), "simulated_vs_recomputed": pole_distance(sim, rec),
            "max_real": {"design": float(closed_poles(Ad, Bd, K).real.max()), "recomputed": float(rec.real.max()),
                         "simulated": float(sim.real.max())}}


def locus_at(plain: Mapping, param: str, value: float) -> list[list[float]]:
    """The closed-loop poles at one value of ``param`` (e.g. at a bisected stability boundary)."""
    return pairs(loop_poles(plain, {param: value}))
