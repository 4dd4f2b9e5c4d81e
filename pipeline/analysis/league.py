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
- ``peak_Va``, ``motor_outcome``, ``v_min_supply``, ``v_fail_supply``: Fig. 9 through the DC motor
  (``league.motor_overrides``), the peak armature voltage with the supply unlimited, the outcome at the
  assumed supply, and the least supply that holds, bisected (:mod:`pipeline.analysis.supply_voltage`'s
  bracket, to ``league.supply.tol``);
- ``rms_theta_deg``, ``rms_x_err``: on ``league.noise_scenario`` (Fig. 13's noise, held at the origin:
  ``league.noise_overrides``);
- ``hanging_*``: for the rows of ``league.from_hanging.rows`` (a swing-up), their own task: from hanging
  at rest to upright and held (:func:`from_hanging`);
- ``delay_margin``: the largest input delay survived, by simulation (:func:`delay_margin_by_simulation`);

a part of ``league.not_applicable.<row>`` is not measured for that row: its columns are empty and
``not_applicable`` says why. And :func:`total_variation_rate`, the chattering measure.
"""
from __future__ import annotations

import copy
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
    "v_min_supply": "Fig. 9 via the motor: least supply that holds, bisected (V)",
    "rms_theta_deg": "Fig. 13 noise: RMS theta (deg)", "rms_x_err": "Fig. 13 noise: RMS x - x_ref (m)",
    "hanging_caught_s": "from hanging: time to the catch, held after (s)",
    "hanging_peak_x": "from hanging: peak |x| (m)", "hanging_peak_F": "from hanging: peak |F| (N)",
    "delay_margin": "largest delay.seconds survived by simulation, the ROA's rule on league.delay.scenario (s)",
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


def parts(league: Mapping, label: str | None = None) -> list[str]:
    """The measurements of a row, each computed alone (the report runs them in parallel): ``roa``, one
    ``mc_<percent>`` per Monte Carlo fraction, ``runs`` (the effort and noise runs), ``supply`` (the
    motor); ``hanging`` for a row of ``league.from_hanging.rows``. With a ``label``, that row's: without
    the parts of ``league.not_applicable.<label>`` (:func:`not_applicable`)."""
    bounded = ["roa_bounded"] if league.get("force_limit") is not None else []
    out = ["roa", *bounded, *(f"mc_{int(round(100 * f))}" for f in league["monte_carlo"]["fractions"]), "runs",
           "supply", "delay"]
    if label is None:
        return out
    skip = not_applicable(league, label)
    hanging = ["hanging"] if label in list((league.get("from_hanging") or {}).get("rows") or []) else []
    return [p for p in out if _family(p) not in skip] + hanging


def _family(part: str) -> str:
    return "mc" if part.startswith("mc_") else part


def not_applicable(league: Mapping, label: str) -> dict[str, str]:
    """``league.not_applicable.<label>`` checked: part (``roa``, ``roa_bounded``, ``mc``, ``runs``,
    ``supply``, ``delay``) -> why it does not apply to that row."""
    raw = (league.get("not_applicable") or {}).get(label) or {}
    if not isinstance(raw, Mapping) or not all(isinstance(v, str) and v for v in raw.values()):
        raise ConfigError(f"league.not_applicable.{label}: a mapping part -> reason, got {raw!r}")
    unknown = set(map(str, raw)) - {"roa", "roa_bounded", "mc", "runs", "supply", "delay"}
    if unknown:
        raise ConfigError(f"league.not_applicable.{label}: no part {', '.join(sorted(unknown))} (roa, roa_bounded, "
                          f"mc, runs, supply, delay)")
    return {str(k): str(v) for k, v in raw.items()}


def from_hanging(tr) -> dict:
    """The swing-up's own task from a run from hanging: the time the controller's ``mode`` becomes 1 (the
    catch) for the rest of the run (NaN: never, or dropped again), the peak |x| and |F|, and whether it
    ends upright (|wrapped theta| < 1 deg)."""
    caught = tr["mode"].to_numpy() > 0.5
    held = caught.any() and caught[int(np.argmax(caught)):].all()
    end = float(tr["theta"].iloc[-1])
    return {"hanging_caught_s": float(tr["t"].iloc[int(np.argmax(caught))]) if held else math.nan,
            "hanging_peak_x": float(np.max(np.abs(tr["x"]))), "hanging_peak_F": float(np.max(np.abs(tr["F"]))),
            "hanging_upright_at_end": bool(abs(math.degrees(math.atan2(math.sin(end), math.cos(end)))) < 1.0)}


def score_part(part: str, overrides: list[str], league: Mapping, search: Sequence[str] = ()) -> dict:
    """One measurement of :func:`parts` for the row of ``overrides``; ``search``: the overrides that
    put a user's config folder on Hydra's search path."""
    from pipeline.store.compose import compose_run

    extra = [*overrides, *search]
    t0 = time.process_time()
    out: dict = {}
    if part == "roa":
        from pipeline.analysis.roa import region_of_attraction

        _, _, roa = region_of_attraction(compose_run([*extra, *league["roa"]], config_name="roa"))
        out.update(roa_fraction=roa["fraction_recovered"], roa_largest_deg=roa["largest_recoverable_abs_angle_deg"],
                   roa_engine=roa["engine"])
    elif part == "roa_bounded":
        from pipeline.analysis.roa import region_of_attraction

        limit = checked("league.force_limit", league["force_limit"], "positive")
        _, _, roa = region_of_attraction(compose_run([*extra, *league["roa"], f"actuator.force_limit={limit!r}"],
                                                     config_name="roa"))
        out.update(roa_bounded_fraction=roa["fraction_recovered"], force_limit=limit)
    elif part.startswith("mc_"):
        from pipeline.analysis.robustness import study

        mc, boot = league["monte_carlo"], league["monte_carlo"]["bootstrap"]
        f = next(f for f in mc["fractions"] if f"mc_{int(round(100 * f))}" == part)
        table, _ = study(compose_run([*extra, *mc["overrides"], f"robustness.n={mc['n']}", f"robustness.fraction={f}"],
                                     config_name="robustness"))
        out[part] = float(table["success"].mean())
        out[f"{part}_lo"], out[f"{part}_hi"] = bootstrap_interval(table["success"], boot["resamples"],
                                                                  boot["confidence"], boot["seed"])
    elif part == "runs":
        from pipeline.setup.scenario import run

        result, metrics, _ = run(compose_run([f"scenario={league['effort_scenario']}", *extra]))
        force = result.trajectory["F"]
        out["rms_F"], out["peak_F"] = _rms(force), float(np.max(np.abs(force)))
        out["settling_x"] = math.nan if metrics.get("settling_time_x") is None else float(metrics["settling_time_x"])
        out["effort_outcome"] = metrics["outcome"]
        result, metrics, _ = run(compose_run([f"scenario={league['noise_scenario']}", *league["noise_overrides"], *extra]))
        tr = result.trajectory
        out["rms_theta_deg"] = math.degrees(_rms(tr["theta"]))
        out["rms_x_err"] = _rms(tr["x"] - tr["x_ref"])
        out["noise_outcome"] = metrics["outcome"]
    elif part == "supply":
        out.update(_supply(league, extra))
    elif part == "hanging":
        from pipeline.setup.scenario import run

        hanging = league["from_hanging"]
        result, metrics, _ = run(compose_run([f"scenario={hanging['scenario']}", *hanging["overrides"], *extra]))
        out.update(from_hanging(result.trajectory))
    elif part == "delay":
        out.update(delay_margin_by_simulation(extra, league["delay"]))
    else:
        raise ValueError(f"no league measurement {part!r}")
    out[f"cpu_s_{part}"] = time.process_time() - t0
    return out


def delay_margin_by_simulation(overrides: list[str], settings: Mapping) -> dict:
    """``delay_margin``: the largest ``delay.seconds`` (its output held on ``delay.hold``) with which the run
    of ``settings['scenario']`` is recovered by the region of attraction's rule (conf/roa.yaml: no event,
    upright and the cart settled at t_end), bisected to ``settings['resolution']`` in ``settings['bracket']``
    (:func:`pipeline.analysis.delay.largest_delay`); ``delay_bound`` says when the bracket cut it off."""
    from pipeline.analysis.delay import largest_delay
    from pipeline.analysis.roa import apply_rule
    from pipeline.analysis.roa import settings as roa_settings
    from pipeline.setup.scenario import build_setup
    from pipeline.store.compose import compose_run

    cfg = compose_run([f"scenario={settings['scenario']}", *settings["overrides"], *overrides], config_name="roa")
    built, rule = build_setup(cfg), roa_settings(cfg)
    setup, names = built.setup, built.setup.plant.state_names

    def recovered(result) -> bool:
        final = {f"{k}_final": [float(result.columns[k][-1])] for k in names}
        frame = pd.DataFrame({"outcome": [result.outcome], **final})
        apply_rule(frame, setup, rule)
        return bool(frame["recovered"].iloc[0])

    tol = checked("league.delay.resolution", settings["resolution"], "positive")
    found = largest_delay(setup, recovered, settings["bracket"], tol, float(built.cfg["delay"]["hold"]))
    return {"delay_margin": found["tau"], "delay_bound": found["bound"], "delay_runs": found["runs"]}


def _supply(league: Mapping, extra: list[str]) -> dict:
    """Fig. 9 through the motor: the unlimited run, the assumed supply first, then bisection on
    ``actuator.v_max`` to ``league.supply.tol`` (:func:`pipeline.analysis.supply_voltage.table_rows`)."""
    from pipeline.analysis.supply_voltage import table_rows
    from pipeline.setup.config import report_settings
    from pipeline.setup.scenario import run
    from pipeline.store.compose import compose_run

    supply = float(report_settings("supply")["assumed_supply_v"])
    tol = checked("league.supply.tol", league["supply"]["tol"], "positive")
    # composed once: a run's only change is actuator.v_max, set on a copy (what the override would set)
    base = compose_run([f"scenario={league['effort_scenario']}", *league["motor_overrides"], *extra])
    seen: dict = {}

    def evaluate(todo):
        out = []
        for _, _, v in todo:
            cfg = copy.deepcopy(base)
            cfg.actuator.v_max = v
            _, metrics, built = run(cfg)
            seen[v] = {**metrics, "actuator_info": built.setup.actuator.describe()}
            out.append(seen[v])
        return out

    row = table_rows([(league["effort_scenario"], "motor")], evaluate, tol, supply)[0]
    if supply not in seen:  # not tried: the unlimited run fell, or asked for less (then it is the run at supply)
        seen[supply] = seen[None] if seen[None]["outcome"] == "ok" else evaluate([(None, None, supply)])[0]
    return {"peak_Va": row["peak_Va_unlimited"], "motor_outcome": seen[supply]["outcome"], "supply_v": supply,
            "v_min_supply": math.nan if row["v_min"] is None else float(row["v_min"]),
            "v_fail_supply": math.nan if row["v_fail"] is None else float(row["v_fail"]),
            "supply_runs": int(row["runs"])}


def score_row(overrides: list[str], league: Mapping, search: Sequence[str] = (), label: str | None = None) -> dict:
    """Every measurement of one row (module docstring); ``label``: the row's, for its parts (:func:`parts`)."""
    out: dict = {}
    for part in parts(league, label):
        out.update(score_part(part, overrides, league, search))
    skip = not_applicable(league, label) if label is not None else {}
    out["not_applicable"] = "; ".join(f"{k}: {v}" for k, v in skip.items())
    return out


def scorecard(league: Mapping, search: list[str] = (), only: Sequence[str] | None = None) -> pd.DataFrame:
    """One row per ``league.rows`` entry (``only``: those labels), columns as :func:`score_row`'s."""
    table = rows(league)
    if only:
        missing = [o for o in only if o not in table]
        if missing:
            raise ConfigError(f"league row(s) {', '.join(missing)} not in league.rows ({', '.join(table)})")
        table = {k: table[k] for k in only}
    for label in table:  # every row's settings checked before the first is measured
        parts(league, label)
    checked("league.supply.tol", league["supply"]["tol"], "positive")
    return pd.DataFrame([{"row": label, "overrides": " ".join(ov), **score_row(ov, league, search, label)}
                         for label, ov in table.items()])
