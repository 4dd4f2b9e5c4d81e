"""``pendulum-repro identify TRAJECTORY.csv [--out DIR] [plant overrides]``: fit the plant's friction
(conf/identify.yaml's ``identify.params``, Beq and Bp by default) to a measured free response with
columns ``t, x, theta`` (pipeline.analysis.identification; docs/identification.md) and write
``identified.json`` (values, standard errors, correlation, residual RMS) into DIR/<csv name>/.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

from pipeline.analysis.identification import identify, load_measurement
from pipeline.cli.common import refused
from pipeline.core import interrupt
from pipeline.core.arguments import ArgumentParser
from pipeline.core.io import writable_dir, write_json
from pipeline.core.validation import ConfigError
from pipeline.setup.config import conf_settings

#: what an override may set: the plant (its group, parameters, initial rates); the experiment's
#: horizon, sampling and tolerances come from the measurement and conf/identify.yaml
PLANT_OVERRIDE = re.compile(r"^(plant=[\w.-]+|plant\.[\w.]+=.*)$")


@interrupt.command("nothing written")
def main(argv: list[str] | None = None) -> int:
    settings = conf_settings("identify.yaml")["identify"]
    ap = ArgumentParser(prog="pendulum-repro identify", description=__doc__.splitlines()[0].strip("`"))
    ap.add_argument("trajectory", type=Path, help="CSV with columns t, x, theta (and F = 0: a free response)")
    ap.add_argument("--out", type=Path, default=Path(settings["out"]),
                    help="folder for <csv name>/identified.json (default %(default)s)")
    ap.add_argument("overrides", nargs="*", help="plant overrides, e.g. plant=cart_pendulum_table1 or "
                                                 "plant.params.Beq=4 (a fitted parameter's start)")
    a = ap.parse_intermixed_args(argv)   # overrides before or after --out
    try:
        for o in a.overrides:
            if not PLANT_OVERRIDE.match(o):
                raise ConfigError(f"{o}: identify takes plant overrides only (plant=<set>, plant.<key>=<value>); "
                                  f"the experiment's horizon and sampling come from the measurement")
        if not a.trajectory.is_file():
            raise ConfigError(f"TRAJECTORY {a.trajectory}: no such file")
        target = writable_dir(a.out, "--out") / a.trajectory.stem / "identified.json"
        if target.exists():
            raise ConfigError(f"--out: {target} exists; move it away or give another --out (nothing is overwritten)")
        data = load_measurement(a.trajectory)
        result = identify(data, settings, a.overrides)
    except Exception as exc:  # noqa: BLE001 - bad input (a ConfigError) or a bug, each said in one line
        return refused(exc)
    target.parent.mkdir(parents=True, exist_ok=True)
    write_json(target, {**result, "trajectory": str(a.trajectory)})
    for k, v in result["params"].items():
        if v["value"] is None:
            print(f"{k}: {v['why']}")
        else:
            print(f"{k} = {v['value']:.6g} ± {v['standard_error']:.2g} (1 standard error)")
    rms = result["residual_rms"]
    print(f"residual RMS: x {rms['x']:.3g} m, theta {rms['theta']:.3g} rad ({result['n_samples']} samples, "
          f"{result['engine']} engine)")
    print(f"-> {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
