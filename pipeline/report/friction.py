"""Report item: Coulomb friction's stick-slip events counted, and the at-rest check
(pipeline/analysis/friction.py, conf/report/friction.yaml, docs/hardware.md)."""
from __future__ import annotations

import pandas as pd

from pipeline.analysis.friction import stick_slip
from pipeline.report import registry as reg
from pipeline.setup.config import report_settings

SETTINGS = report_settings("friction")


def _table(ctx) -> pd.DataFrame:
    return pd.DataFrame([{"case": r["case"], "engine": r["engine"], "outcome": r["outcome"],
                          "cart stick": r["cart_stick"], "cart slip": r["cart_slip"],
                          "cart reversal": r["cart_reversal"], "pivot stick": r["pivot_stick"],
                          "pivot slip": r["pivot_slip"], "pivot reversal": r["pivot_reversal"],
                          "stop impact": r["stop_impact"], "stop release": r["stop_release"], "t event [s]": r["t_event"],
                          "first switch [s]": r["first"], "last switch [s]": r["last"],
                          "x range [m]": r["x_range"], "max |ẋ| [m/s]": r["x_dot_max"]}
                         for r in _events(ctx)])


_events = reg.computation("friction", lambda: stick_slip(SETTINGS), cost=2.0)


reg.table(reg.TableItem(
    "friction_stick_slip", "beyond", "Coulomb friction: stick and slip as events, counted", _table,
    digits=6,
    note="Coulomb friction on the cart (and at the pivot where a case sets it), next to the viscous Beq and Bp, "
         "with an event-based stick-slip switch (plant.coulomb; docs/hardware.md): slip = a breakaway from "
         "stick, reversal = the velocity through zero without sticking. The levels are illustrative (no "
         "published IP02 value was found). Both engines locate the same switches; in the at-rest case the "
         "force on the cart stays below the breakaway level, and x range and max |ẋ| are exactly 0 "
         "(the cart does not move by one bit). With track.stop=inelastic the cart reaching a stop is held there and "
         "the run goes on (stop impact / release). The thesis has neither."))
