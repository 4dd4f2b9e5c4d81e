"""The smallest motor supply voltage that still keeps the pendulum up, per closed-loop scenario.

For each closed-loop thesis scenario (Figs 9-13) and each motor-actuator variant
(``actuator=dc_motor_lqr``: Appendix C's code weights; ``dc_motor_lqr_text``: the text's
(4.20)), bisection on ``actuator.v_max`` (the clip on the armature voltage ``|Va|``):

- criterion: the run's outcome is ``ok`` (the pendulum never passes the fall angle nor
  the IO controller's cos(theta) guard over the scenario's horizon);
- bracket: first the run with unlimited voltage. If it fails, the published weighting
  fails on its own and the row says so (no bisection). Otherwise its peak ``|Va|`` is the
  upper end -- with ``v_max`` at that peak the clip never acts, so the run is the
  unlimited one and ``ok`` -- and 0 V (no drive) is the lower end;
- tolerance: bisect until the bracket is narrower than ``tol`` (default 0.05 V); the row
  gives both ends, ``v_min`` (smallest voltage found ``ok``) and ``v_fail`` (largest
  found failing).

Bisection assumes that a run which holds at some voltage holds at every higher one;
nothing guarantees that for a nonlinear loop, so each row also gives the number of
runs, the peak current at ``v_min`` (the other number a motor driver must meet) and
whether the cart still settles on every reference segment there (``x_settles_at_v_min``).

``python -m pipeline.supply_voltage [--scenarios ...] [--actuators ...] [--tol V] [overrides]``
writes ``outputs/supply_voltage/min_supply_voltage.csv`` and ``.json``; extra
``key=value`` overrides apply to every run (e.g. ``actuator.reflect_inertia=true``).
"""
from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

from pipeline.config import CONF_DIR, compose, scenario_names
from pipeline.io import write_atomic, write_json
from pipeline.scenario import run
from pipeline.validation import ConfigError

#: the closed-loop thesis scenarios (Figs 9-13)
CLOSED_LOOP = ("fig09_step_reference", "fig10_square_reference", "fig11_release_10deg",
               "fig12_noise_x_square", "fig13_noise_x_theta_square")
#: the published motor-LQR weightings
ACTUATORS = ("dc_motor_lqr", "dc_motor_lqr_text")
TOL = 0.05  # V
OUT = Path("outputs/supply_voltage")


def _run(scenario: str, actuator: str, overrides: tuple[str, ...], v_max: float | None) -> dict:
    ov = [f"scenario={scenario}", f"actuator={actuator}", *overrides]
    if v_max is not None:
        ov.append(f"actuator.v_max={v_max!r}")
    _, metrics, built = run(compose(ov))
    return {**metrics, "figure": built.cfg["scenario"].get("figure"),
            "actuator_info": built.setup.actuator.describe()}


def min_supply_voltage(scenario: str, actuator: str = "dc_motor_lqr", overrides=(), tol: float = TOL) -> dict:
    """One table row: the unlimited run, then bisection on ``actuator.v_max`` (see module doc)."""
    overrides = tuple(overrides)
    free = _run(scenario, actuator, overrides, None)
    info = free["actuator_info"]
    if "peak_abs_Va" not in free:
        raise ConfigError(f"actuator={actuator} reports no armature voltage Va; it is not a motor actuator")
    row = {"scenario": scenario, "figure": free["figure"], "actuator": actuator, "variant": info.get("variant"),
           "Q": info.get("Q"), "reflect_inertia": info.get("reflect_inertia"),
           "outcome_unlimited": free["outcome"], "t_event_unlimited": free["t_event"],
           "peak_Va_unlimited": free["peak_abs_Va"], "peak_ia_unlimited": free["peak_abs_ia"],
           "peak_F_delivered_unlimited": free["peak_abs_F_delivered"],
           "peak_theta_deg_unlimited": free.get("peak_abs_theta_deg"),
           "v_min": None, "v_fail": None, "peak_ia_at_v_min": None, "x_settles_at_v_min": None,
           "theta_peak_deg_at_v_min": None,
           "tol": tol, "runs": 1}
    if free["outcome"] != "ok":
        row["note"] = (f"falls even with unlimited voltage ({free['outcome']} at t = {free['t_event']:.2f} s): "
                       f"this weighting does not hold the pendulum")
        return row
    lo, hi, at_hi = 0.0, float(free["peak_abs_Va"]), free
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        m = _run(scenario, actuator, overrides, mid)
        row["runs"] += 1
        if m["outcome"] == "ok":
            hi, at_hi = mid, m
        else:
            lo = mid
    row.update(v_min=hi, v_fail=lo if lo > 0 else None, peak_ia_at_v_min=at_hi["peak_abs_ia"],
               x_settles_at_v_min=all(g["settling_time_x"] is not None for g in at_hi.get("segments", [])),
               theta_peak_deg_at_v_min=at_hi.get("peak_abs_theta_deg"),
               note=f"holds at {hi:.2f} V, falls at {lo:.2f} V")
    return row


def _row(args) -> dict:
    return min_supply_voltage(*args)


def min_supply_voltage_table(scenarios=CLOSED_LOOP, actuators=ACTUATORS, overrides=(), tol: float = TOL,
                             jobs: int = 1) -> pd.DataFrame:
    """The table (one row per scenario and actuator variant) as a DataFrame, for the report."""
    tasks = [(s, a, tuple(overrides), tol) for a in actuators for s in scenarios]
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            rows = list(pool.map(_row, tasks))
    else:
        rows = [_row(t) for t in tasks]
    return pd.DataFrame(rows)


def _check_names(scenarios, actuators) -> None:
    known = scenario_names()
    for s in scenarios:
        if s not in known:
            raise ConfigError(f"--scenarios: unknown scenario {s!r}; scenarios are {', '.join(known)}")
    options = sorted(p.stem for p in (CONF_DIR / "actuator").glob("*.yaml"))
    for a in actuators:
        if a not in options:
            raise ConfigError(f"--actuators: unknown actuator {a!r}; options are {', '.join(options)}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pipeline.supply_voltage", description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=list(CLOSED_LOOP))
    ap.add_argument("--actuators", nargs="+", default=list(ACTUATORS))
    ap.add_argument("--tol", type=float, default=TOL, help="bisection tolerance on v_max, V")
    ap.add_argument("--jobs", type=int, default=1, help="parallel processes")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("overrides", nargs="*", help="Hydra overrides applied to every run")
    a = ap.parse_args(argv)
    try:
        if not a.tol > 0:
            raise ConfigError(f"--tol must be > 0, got {a.tol:g}")
        _check_names(a.scenarios, a.actuators)
        table = min_supply_voltage_table(a.scenarios, a.actuators, a.overrides, a.tol, a.jobs)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # a malformed override: Hydra's own error, in one line
        print(f"error: {type(exc).__name__}: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    write_atomic(a.out / "min_supply_voltage.csv", table.to_csv(index=False, float_format="%.6g"))
    write_json(a.out / "min_supply_voltage.json", {
        "criterion": "outcome ok over the scenario's horizon (pendulum kept up)",
        "bracket": "[0 V, peak |Va| of the unlimited run]", "tol_V": a.tol, "overrides": a.overrides,
        "rows": table.astype(object).where(table.notna(), None).to_dict(orient="records")})
    print(table[["scenario", "actuator", "outcome_unlimited", "peak_Va_unlimited", "v_min", "v_fail",
                 "peak_ia_at_v_min"]].to_string(index=False))
    print(f"-> {a.out / 'min_supply_voltage.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
