"""The controller league (docs/league.md): one scorecard, every row's columns measured the same way.

A row is a label and the overrides its runs get (``conf/league.yaml: league.rows``; a user's controller
is a row like any other). Per row:

- ``roa_fraction``, ``roa_largest_deg``: the region of attraction of :mod:`pipeline.analysis.roa` on
  the grid ``league.roa`` sets (the fraction of starts recovered with the cart settled; the largest
  recoverable angle of its line search);
- ``roa_bounded_fraction``: the same with the force clipped at ``league.force_limit`` (``actuator.force_limit``);
- ``mc_<f>``, ``mc_<f>_lo``, ``mc_<f>_hi``: Monte Carlo success (:mod:`pipeline.analysis.robustness`,
  its rule and scenario) with every parameter perturbed by up to ``f``, and a bootstrap interval
  (:func:`bootstrap_interval`);
- ``rms_F``, ``peak_F``, ``settling_x``: on ``league.effort_scenario`` (Fig. 9), ``settling_x`` NaN
  when the cart has not settled within the horizon;
- ``peak_Va``, ``motor_outcome``: Fig. 9 through the DC motor (``league.motor_overrides``), the peak
  armature voltage with the supply unlimited and the outcome at the assumed supply;
- ``rms_theta_deg``, ``rms_x_err``: on ``league.noise_scenario`` (Fig. 13's noise, held at the origin:
  ``league.noise_overrides``);

and :func:`total_variation_rate`, the chattering measure.
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from pipeline.core.validation import ConfigError, checked

#: the scorecard's columns in order, with what each is (docs/league.md)
COLUMNS = {
    "roa_fraction": "ROA: fraction of the grid recovered, cart settled",
    "roa_largest_deg": "ROA: largest recoverable |theta0| (deg)",
    "roa_bounded_fraction": "ROA, force clipped at league.force_limit: fraction recovered, cart settled",
    "rms_F": "Fig. 9: RMS force (N)", "peak_F": "Fig. 9: peak |F| (N)",
    "settling_x": "Fig. 9: cart settling time (s)",
    "peak_Va": "Fig. 9 via the motor: peak |Va|, supply unlimited (V)",
    "rms_theta_deg": "Fig. 13 noise: RMS theta (deg)", "rms_x_err": "Fig. 13 noise: RMS x - x_ref (m)",
}


def total_variation_rate(t, u) -> float:
    """``sum |u[i+1] - u[i]| / (t[-1] - t[0])`` on the sampled grid (N/s for a force): the
    chattering measure. On a grid of step ``h`` it misses what happens between two samples, so
    two grids compare only at the same ``h``."""
    t, u = np.asarray(t, float), np.asarray(u, float)
    return float(np.abs(np.diff(u)).sum() / (t[-1] - t[0]))


def bootstrap_interval(success, resamples: int, confidence: float, seed: int) -> tuple[float, float]:
    """The percentile bootstrap interval of the mean of ``success`` (booleans): ``resamples`` draws
    with replacement from ``numpy.random.default_rng(seed)``."""
    s = np.asarray(success, float)
    if not s.size:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    means = s[rng.integers(0, s.size, size=(int(resamples), s.size))].mean(axis=1)
    a = (1.0 - confidence) / 2.0
    return float(np.quantile(means, a)), float(np.quantile(means, 1.0 - a))


def rows(league: Mapping) -> dict[str, list[str]]:
    """``league.rows`` checked: label -> overrides (a list of ``key=value`` strings)."""
    out = {}
    for label, overrides in dict(league.get("rows") or {}).items():
        if isinstance(overrides, str) or not isinstance(overrides, Sequence) or not all(
                isinstance(o, str) and "=" in o for o in overrides):
            raise ConfigError(f"league.rows.{label}: a list of key=value overrides, got {overrides!r}")
        out[str(label)] = [str(o) for o in overrides]
    if not out:
        raise ConfigError("league.rows: no rows")
    return out


def _rms(v) -> float:
    v = np.asarray(v, float)
    return float(np.sqrt(np.mean(v ** 2)))


def parts(league: Mapping) -> list[str]:
    """The measurements of a row, each computed alone (the report runs them in parallel): ``roa``, one
    ``mc_<percent>`` per Monte Carlo fraction, ``runs`` (the effort and noise runs)."""
    bounded = ["roa_bounded"] if league.get("force_limit") is not None else []
    return ["roa", *bounded, *(f"mc_{int(round(100 * f))}" for f in league["monte_carlo"]["fractions"]), "runs",
            "motor"]


def score_part(part: str, overrides: list[str], league: Mapping, search: Sequence[str] = ()) -> dict:
    """One measurement of :func:`parts` for the row of ``overrides``; ``search``: the overrides that
    put a user's config folder on Hydra's search path."""
    from pipeline.setup.config import compose

    extra = [*overrides, *search]
    t0 = time.process_time()
    out: dict = {}
    if part == "roa":
        from pipeline.analysis.roa import region_of_attraction

        _, _, roa = region_of_attraction(compose([*extra, *league["roa"]], config_name="roa"))
        out.update(roa_fraction=roa["fraction_recovered"], roa_largest_deg=roa["largest_recoverable_abs_angle_deg"],
                   roa_engine=roa["engine"])
    elif part == "roa_bounded":
        from pipeline.analysis.roa import region_of_attraction

        limit = checked("league.force_limit", league["force_limit"], "positive")
        _, _, roa = region_of_attraction(compose([*extra, *league["roa"], f"actuator.force_limit={limit!r}"],
                                                 config_name="roa"))
        out.update(roa_bounded_fraction=roa["fraction_recovered"], force_limit=limit)
    elif part.startswith("mc_"):
        from pipeline.analysis.robustness import study

        mc, boot = league["monte_carlo"], league["monte_carlo"]["bootstrap"]
        f = next(f for f in mc["fractions"] if f"mc_{int(round(100 * f))}" == part)
        table, _ = study(compose([*extra, *mc["overrides"], f"robustness.n={mc['n']}", f"robustness.fraction={f}"],
                                 config_name="robustness"))
        out[part] = float(table["success"].mean())
        out[f"{part}_lo"], out[f"{part}_hi"] = bootstrap_interval(table["success"], boot["resamples"],
                                                                  boot["confidence"], boot["seed"])
    elif part == "runs":
        from pipeline.setup.scenario import run

        result, metrics, _ = run(compose([f"scenario={league['effort_scenario']}", *extra]))
        force = result.trajectory["F"]
        out["rms_F"], out["peak_F"] = _rms(force), float(np.max(np.abs(force)))
        out["settling_x"] = math.nan if metrics.get("settling_time_x") is None else float(metrics["settling_time_x"])
        out["effort_outcome"] = metrics["outcome"]
        result, metrics, _ = run(compose([f"scenario={league['noise_scenario']}", *league["noise_overrides"], *extra]))
        tr = result.trajectory
        out["rms_theta_deg"] = math.degrees(_rms(tr["theta"]))
        out["rms_x_err"] = _rms(tr["x"] - tr["x_ref"])
        out["noise_outcome"] = metrics["outcome"]
    elif part == "motor":
        from pipeline.setup.config import report_settings
        from pipeline.setup.scenario import run

        supply = float(report_settings("supply")["assumed_supply_v"])
        base = [f"scenario={league['effort_scenario']}", *league["motor_overrides"], *extra]
        _, free, _ = run(compose(base))
        _, held, _ = run(compose([*base, f"actuator.v_max={supply!r}"]))
        out.update(peak_Va=free.get("peak_abs_Va"), motor_outcome=held["outcome"], supply_v=supply)
    else:
        raise ValueError(f"no league measurement {part!r}")
    out[f"cpu_s_{part}"] = time.process_time() - t0
    return out


def score_row(overrides: list[str], league: Mapping, search: Sequence[str] = ()) -> dict:
    """Every measurement of one row (module docstring)."""
    out: dict = {}
    for part in parts(league):
        out.update(score_part(part, overrides, league, search))
    return out


def scorecard(league: Mapping, search: list[str] = (), only: Sequence[str] | None = None) -> pd.DataFrame:
    """One row per ``league.rows`` entry (``only``: those labels), columns as :func:`score_row`'s."""
    table = rows(league)
    if only:
        missing = [o for o in only if o not in table]
        if missing:
            raise ConfigError(f"league row(s) {', '.join(missing)} not in league.rows ({', '.join(table)})")
        table = {k: table[k] for k in only}
    return pd.DataFrame([{"row": label, "overrides": " ".join(ov), **score_row(ov, league, search)}
                         for label, ov in table.items()])
