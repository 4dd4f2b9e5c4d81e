"""Friction identified from a measured trajectory: simulation-error least squares.

The plant's parameters named in ``identify.params`` (conf/identify.yaml) are fitted so that the
simulated free response -- the configured open-loop scenario, sampled at the measurement's times,
from a start ``x0, theta0`` fitted with them (the first measured sample carries the noise) and
the configured initial rates -- matches the measured ``x`` and ``theta``:
``min_p sum_k ((x_sim - x_meas)/sigma_x)^2 + ((theta_sim - theta_meas)/sigma_theta)^2`` with scipy's
``least_squares``, each simulation through the project's own engine (compiled where it can).

Standard errors come from the Jacobian at the optimum, ``cov = s^2 (J^T J)^-1`` with
``s^2 = RSS / (N - p)`` (so a wrong guess of sigma's overall level does not bias them), in the
log parameters and carried to the parameters (``se(p) = p se(log p)``). Parameters the data cannot
tell apart (a correlation or a condition number beyond the configured bounds) are reported as not
identifiable, with the correlation, and no value.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from pipeline.core.validation import ConfigError
from pipeline.setup.scenario import run
from pipeline.store.compose import compose_run

COLUMNS = ("t", "x", "theta")


def load_measurement(path: Path) -> pd.DataFrame:
    """``t, x, theta`` (and an input column ``F``, which must be zero: a free response) from a CSV."""
    try:
        data = pd.read_csv(path)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise ConfigError(f"TRAJECTORY {path}: cannot be read as CSV ({type(exc).__name__}: {exc})") from None
    missing = [c for c in COLUMNS if c not in data.columns]
    if missing:
        raise ConfigError(f"TRAJECTORY {path}: no column(s) {', '.join(missing)} (it needs t, x, theta; "
                          f"it has {', '.join(map(str, data.columns))})")
    for c in COLUMNS + tuple(c for c in ("F", "Va") if c in data.columns):
        if not pd.api.types.is_numeric_dtype(data[c]) or not np.isfinite(data[c].to_numpy(float)).all():
            raise ConfigError(f"TRAJECTORY {path}: column {c} has values that are not finite numbers")
    for c in ("F", "Va"):
        if c in data.columns and np.any(data[c].to_numpy(float) != 0.0):
            raise ConfigError(f"TRAJECTORY {path}: column {c} is not zero: only a free response (no input) "
                              f"can be identified so far (a sampled input signal is not supported yet)")
    t = data["t"].to_numpy(float)
    if len(t) < 10:
        raise ConfigError(f"TRAJECTORY {path}: {len(t)} rows; at least 10 samples are needed")
    dt = np.diff(t)
    if not (dt > 0).all() or np.ptp(dt) > 1e-6 * dt.mean():
        raise ConfigError(f"TRAJECTORY {path}: column t must be evenly spaced and increasing "
                          f"(spacing from {dt.min():g} to {dt.max():g} s)")
    if abs(t[0]) > 1e-9 * max(1.0, t[-1]):
        raise ConfigError(f"TRAJECTORY {path}: t must start at 0 (it starts at {t[0]:g} s)")
    return data


def _experiment(settings: Mapping, data: pd.DataFrame, overrides: Sequence[str]) -> list[str]:
    t = data["t"].to_numpy(float)
    rates = settings["initial_rates"]
    return [*_solver(settings, overrides), f"sim.t_end={float(t[-1])!r}", f"sim.dt_out={float(np.mean(np.diff(t)))!r}",
            *(f"plant.initial_state.{k}={float(v)!r}" for k, v in rates.items())]


def _solver(settings: Mapping, overrides: Sequence[str]) -> list[str]:
    """The experiment's scenario, the user's overrides and the solver settings of ``identify``."""
    return [f"scenario={settings['scenario']}", *overrides, "sim.stop_on_fall=false",
            f"sim.rtol={float(settings['rtol'])!r}", f"sim.atol={float(settings['atol'])!r}"]


#: a fitted name ``coulomb.<element>``: that element's Coulomb friction (its kinetic level, the static one
#: kept in the same ratio to it), pipeline.model.friction; any other name is a ``plant.params`` key
COULOMB = "coulomb."


def _overrides(values: Mapping[str, float], ratios: Mapping[str, float]) -> list[str]:
    """``plant.params.<k>=<v>``, or for ``coulomb.<element>`` its levels ``{kinetic: v, static: v * ratio}``."""
    out = []
    for k, v in values.items():
        if k.startswith(COULOMB):
            out.append(f"plant.{k}={{kinetic: {float(v)!r}, static: {float(v) * ratios.get(k, 1.0)!r}}}")
        else:
            out.append(f"plant.params.{k}={float(v)!r}")
    return out


def _start_state(logp_and_x0, names, ratios) -> list[str]:
    """The overrides of one evaluation: the parameters (log) and the fitted start ``x0, theta0``."""
    p, (x0, th0) = logp_and_x0[:len(names)], logp_and_x0[len(names):]
    return (_overrides({k: math.exp(v) for k, v in zip(names, p)}, ratios)
            + [f"plant.initial_state.x={float(x0)!r}", f"plant.initial_state.theta={float(th0)!r}"])


def _coulomb_terms(cfg) -> dict[str, tuple[float, float]]:
    """The Coulomb friction switched on in ``cfg`` (``plant.coulomb``): ``coulomb.<element>`` -> its
    ``(kinetic, static / kinetic)``."""
    from pipeline.model.friction import ELEMENTS, _element

    spec = (cfg["plant"].get("coulomb") or {})
    out = {}
    for e in ELEMENTS:
        kinetic, static = _element(f"plant.coulomb.{e}", spec.get(e))
        if kinetic > 0:
            out[f"{COULOMB}{e}"] = (kinetic, static / kinetic)
    return out


def simulated_experiment(settings: Mapping, truth: Mapping[str, float], noise: Mapping[str, float],
                         seed: int, overrides: Sequence[str] = ()) -> pd.DataFrame:
    """``t, x, theta`` of the configured experiment run with the parameters ``truth``, Gaussian noise of
    standard deviation ``noise[channel]`` added (numpy seed ``seed``): a measurement to identify from."""
    cfg = compose_run(_solver(settings, overrides) + _overrides(truth, {}))
    data = run(cfg)[0].trajectory[list(COLUMNS)].copy()
    rng = np.random.default_rng(seed)
    for c in ("x", "theta"):
        data[c] = data[c] + rng.normal(0.0, noise[c], len(data))
    return data


def identify(data: pd.DataFrame, settings: Mapping, overrides: Sequence[str] = ()) -> dict:
    """Fit ``settings['params']`` to ``data``, and the Coulomb friction where the overrides switch it on
    (``coulomb.cart``, ``coulomb.pivot``: the level the overrides give is the fit's start); the result
    that ``identified.json`` holds."""
    names = list(settings["params"])
    base = _experiment(settings, data, overrides)
    start_cfg = compose_run(base)
    coulomb = _coulomb_terms(start_cfg)
    names += [k for k in coulomb if k not in names]
    ratios = {k: r for k, (_, r) in coulomb.items()}
    for k in names:
        if k.startswith(COULOMB) and k not in coulomb:
            raise ConfigError(f"identify.params: {k} is fitted only where it is switched on (plant.{k}=<a start>)")
    start = np.array([coulomb[k][0] if k in coulomb else float(start_cfg["plant"]["params"][k]) for k in names])
    for k, v in zip(names, start):
        if not v > 0:
            raise ConfigError(f"plant.params.{k}={v:g}: the fit starts from it in log space and needs it > 0")
    sig = settings["sigma"]
    meas = np.concatenate([data["x"].to_numpy(float) / sig["x"], data["theta"].to_numpy(float) / sig["theta"]])
    n = len(data)

    def simulate(z):
        cfg = compose_run(base + _start_state(z, names, ratios))
        res = run(cfg)[0]
        cols = res.trajectory
        if len(cols) != n:
            raise ConfigError(f"the simulated experiment gave {len(cols)} samples for {n} measured "
                              f"(outcome {res.outcome}): check the scenario and the plant overrides")
        return cols, res.engine

    def residuals(z):
        cols = simulate(z)[0]
        return np.concatenate([cols["x"].to_numpy(float) / sig["x"], cols["theta"].to_numpy(float) / sig["theta"]]) - meas

    # the start x0, theta0 is fitted too (a nuisance pair): the first measured sample carries the noise
    z0 = np.r_[np.log(start), data["x"].iloc[0], data["theta"].iloc[0]]
    fit = least_squares(residuals, z0, diff_step=settings["diff_step"], x_scale="jac",
                        max_nfev=settings["max_evaluations"])
    best = np.exp(fit.x[:len(names)])
    cols, engine = simulate(fit.x)
    dof = max(1, len(meas) - len(fit.x))
    s2 = 2.0 * fit.cost / dof
    # the parameters' block of the covariance, the start's uncertainty accounted for
    jtj_all = fit.jac.T @ fit.jac
    cov_all = s2 * np.linalg.pinv(jtj_all)
    jtj = jtj_all[:len(names), :len(names)]
    cond = float(np.linalg.cond(jtj))
    cov_log = cov_all[:len(names), :len(names)]
    sd_log = np.sqrt(np.clip(np.diag(cov_log), 0.0, None))
    corr = cov_log / np.outer(sd_log, sd_log) if np.all(sd_log > 0) else np.full_like(cov_log, np.nan)
    off = np.abs(corr - np.eye(len(names)))
    worst = float(np.nanmax(off)) if len(names) > 1 else 0.0
    identifiable = cond <= settings["max_condition"] and worst <= settings["max_correlation"]
    out = {"params": {}, "identifiable": identifiable, "engine": engine, "n_samples": n,
           "condition_number": cond, "iterations": int(fit.nfev), "start": dict(zip(names, start.tolist())),
           "initial_state": {"x": float(fit.x[len(names)]), "theta": float(fit.x[len(names) + 1])},
           "residual_rms": {"x": float(np.sqrt(np.mean((cols["x"] - data["x"]) ** 2))),
                            "theta": float(np.sqrt(np.mean((cols["theta"] - data["theta"]) ** 2)))},
           "correlation": {a: {b: float(corr[i, j]) for j, b in enumerate(names)} for i, a in enumerate(names)},
           "overrides": list(overrides), "settings": dict(settings),
           "coulomb_static_to_kinetic": ratios}
    for i, k in enumerate(names):
        se = float(best[i] * sd_log[i])
        out["params"][k] = ({"value": float(best[i]), "standard_error": se,
                             "within_3_se": [float(best[i] - 3 * se), float(best[i] + 3 * se)]} if identifiable else
                            {"value": None, "standard_error": None,
                             "why": f"not identifiable from these data: correlation {worst:.4f} "
                                    f"(> {settings['max_correlation']}) or condition number {cond:.3g} "
                                    f"(> {settings['max_condition']:g}) of J^T J"})
    out["residuals"] = {"t": data["t"].tolist(), "x": (cols["x"] - data["x"]).tolist(),
                        "theta": (cols["theta"] - data["theta"]).tolist()}
    return out
