"""``python -m pipeline.supply_voltage [--scenarios ...] [--actuators ...] [--tol V] [overrides]``:
the minimum motor supply voltage table (:mod:`pipeline.analysis.supply_voltage`) into
``outputs/supply_voltage/min_supply_voltage.csv`` and ``.json``; extra ``key=value``
overrides apply to every run (e.g. ``actuator.reflect_inertia=true``).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

from pipeline.analysis.supply_voltage import DEFAULTS, min_supply_voltage_table
from pipeline.cli.common import refused
from pipeline.core import interrupt
from pipeline.core.arguments import ArgumentParser, capped_jobs, path_arg
from pipeline.core.io import writable_dir, write_atomic, write_failure, write_json
from pipeline.core.validation import ConfigError
from pipeline.setup.config import CONF_DIR, report_settings, scenario_names


def _check_names(scenarios, actuators) -> None:
    known = scenario_names()
    for s in scenarios:
        if s not in known:
            raise ConfigError(f"--scenarios: unknown scenario {s!r}; scenarios are {', '.join(known)}")
    options = sorted(p.stem for p in (CONF_DIR / "actuator").glob("*.yaml"))
    for a in actuators:
        if a not in options:
            raise ConfigError(f"--actuators: unknown actuator {a!r}; options are {', '.join(options)}")


@interrupt.command("nothing written")
def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(prog="python -m pipeline.supply_voltage",
                        description="The smallest motor supply voltage (actuator.v_max) at which each scenario still "
                                    "holds with each motor LQR, bisected between a run that falls and one that holds; "
                                    "a table (CSV and JSON) into --out. Defaults: conf/supply_voltage.yaml; "
                                    "docs/dc-motor.md.")
    d = DEFAULTS  # conf/supply_voltage.yaml
    ap.add_argument("--scenarios", nargs="+", default=list(d["scenarios"]), metavar="NAME",
                    help="closed-loop scenarios (default: %(default)s)")
    ap.add_argument("--actuators", nargs="+", default=list(d["actuators"]), metavar="NAME",
                    help="motor actuators of conf/actuator/ (default: %(default)s)")
    ap.add_argument("--tol", type=float, default=d["tol"], help="bisection tolerance on v_max, V (default %(default)s)")
    ap.add_argument("--lower", type=float, default=d["lower"],
                    help="try this voltage first (e.g. 12): a run that falls there is the bracket's lower end")
    ap.add_argument("--jobs", type=int, default=d["jobs"], help="parallel processes (default %(default)s)")
    ap.add_argument("--out", type=path_arg, default=Path(d["out"]), metavar="DIR",
                    help="folder of min_supply_voltage.csv and .json (default %(default)s)")
    ap.add_argument("overrides", nargs="*", help="Hydra overrides applied to every run")
    a = ap.parse_args(argv)
    # `--scenarios a b key=value` puts the overrides into the greedy list: names never hold '='
    for opt in ("scenarios", "actuators"):
        names = getattr(a, opt)
        setattr(a, opt, [n for n in names if "=" not in n])
        a.overrides = [n for n in names if "=" in n] + a.overrides
    try:
        if not a.tol > 0:
            raise ConfigError(f"--tol must be > 0, got {a.tol:g}")
        if not (math.isfinite(a.lower) and a.lower >= 0):
            raise ConfigError(f"--lower must be a voltage >= 0, got {a.lower:g}")
        if a.jobs < 1:
            raise ConfigError(f"--jobs must be >= 1, got {a.jobs}")
        a.jobs = capped_jobs(a.jobs)
        writable_dir(a.out, "--out")
        _check_names(a.scenarios, a.actuators)
        table = min_supply_voltage_table(a.scenarios, a.actuators, a.overrides, a.tol, a.jobs, a.lower)
    except Exception as exc:  # noqa: BLE001 - bad input (a ConfigError) or a bug, each said in one line
        return refused(exc)
    try:
        write_atomic(a.out / "min_supply_voltage.csv", table.to_csv(index=False, float_format="%.6g"))
        write_json(a.out / "min_supply_voltage.json", {
            "criterion": "outcome ok over the scenario's horizon (pendulum kept up)",
            "bracket": "[0 V, peak |Va| of the unlimited run]" + (f", first probe {a.lower:g} V" if a.lower else ""),
            "tol_V": a.tol, "overrides": a.overrides,
            "rows": table.astype(object).where(table.notna(), None).to_dict(orient="records")})
    except OSError as exc:  # a full disk
        print(f"error: --out: {write_failure(a.out, exc)}", file=sys.stderr)
        return 2
    print(table[["scenario", "actuator", "outcome_unlimited", "peak_Va_unlimited", "v_min", "v_fail",
                 "peak_ia_at_v_min"]].to_string(index=False))
    print(f"v_min is where a run still holds and v_fail where one falls, bisected until they are {a.tol:g} V "
          f"apart (--tol): the smallest supply lies between them. The report bisects to "
          f"{report_settings('supply')['tol']:g} V (conf/report/supply.yaml), so its 'holds at' can be up to that "
          f"much above this v_min and still agree with it.")
    print(f"-> {a.out / 'min_supply_voltage.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
