"""Report item: the limit cycle the encoders' quantization causes (pipeline/analysis/quantization.py,
conf/report/quantization.yaml, docs/hardware.md)."""
from __future__ import annotations

import pandas as pd

from pipeline.analysis.quantization import cycles
from pipeline.report import registry as reg
from pipeline.setup.config import report_settings

SETTINGS = report_settings("quantization")
_VELOCITIES = {"lqr": "true (full-state LQR, App. B)", "lqg": "Kalman filter on the quantized x, θ"}


def _table(ctx) -> pd.DataFrame:
    return pd.DataFrame([{"controller": r["controller"], "velocities": _VELOCITIES.get(r["controller"], ""),
                          "encoder steps × IP02": r["scale"], "θ step [rad]": r["theta_step"],
                          "x step [m]": r["x_step"], "outcome": r["outcome"],
                          "θ peak to peak [rad]": r["theta_pp"], "θ peak to peak [counts]": r["theta_pp"] / r["theta_step"],
                          "x peak to peak [m]": r["x_pp"], "period [s]": r["period"], "periods measured": r["n_periods"]}
                         for r in _cycles(ctx)])


_cycles = reg.computation("quantization", lambda: cycles(SETTINGS), cost=2.5)


reg.table(reg.TableItem(
    "quantization_limit_cycle", "beyond", "Encoders: the limit cycle their quantization causes", _table,
    digits=4,
    note=f"Fig. 11's plant from θ0 = {SETTINGS['theta0']:g} rad, reference 0, compiled engine, {SETTINGS['t_end']:g} s; "
         f"measured from {SETTINGS['t_from']:g} s. The controller sees x and θ rounded to whole encoder counts "
         f"(sensors=ip02: Quanser's IP02 encoders, 2.27485e-5 m and 2π/4096 rad per count, scaled). The swing "
         f"is proportional to the step and the period does not depend on it: the cycle is the quantization's; "
         f"with exact measurement the offset decays (docs/hardware.md). The thesis has no encoders."))
