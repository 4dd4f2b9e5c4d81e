"""Report item: the input delay the thesis's LQR loop survives, from the frequency response and by
simulation (pipeline/analysis/delay.py, conf/report/delay.yaml, docs/delay.md)."""
from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.analysis.delay import critical_delay, delay_margin, engine_critical_delay
from pipeline.model.controllers.lqr import design_lqr
from pipeline.model.plants.cart_pendulum import PRINTED_A, PRINTED_B
from pipeline.report import registry as reg
from pipeline.setup.config import compose, report_settings

SETTINGS = report_settings("delay")


def _compute() -> dict:
    s = SETTINGS
    K = design_lqr(PRINTED_A, PRINTED_B, np.eye(4), 1.0)[0]
    m = delay_margin(PRINTED_A, PRINTED_B, K)
    sim = critical_delay(PRINTED_A, PRINTED_B, K, s)
    rel = (sim - m["tau"]) / m["tau"]
    from pipeline.setup.scenario import build_setup

    built = build_setup(compose([f"scenario={s['engine_scenario']}"]))
    hold = float(built.cfg["delay"]["hold"])
    eng = engine_critical_delay(built.setup, s, hold)["tau"]
    rel_eng = (eng - m["tau"]) / m["tau"]
    ok = max(abs(rel), abs(rel_eng)) <= s["max_relative_difference"]
    return {"loop": "LQR (Q = I₄, R = 1) on the printed (4.1)", "phase margin [deg]": m["pm_deg"],
            "gain crossover [rad/s]": m["w_c"], "delay margin PM/ωc [s]": m["tau"],
            "simulated critical delay [s]": sim, "relative difference": rel,
            f"engine, delay.seconds held on {hold * 1e3:g} ms [s]": eng,
            "engine's relative difference": rel_eng,
            f"within {s['max_relative_difference']:.0%}": bool(ok)}


_row = reg.computation("delay_margin", _compute, cost=2.0)


def _table(ctx) -> pd.DataFrame:
    return pd.DataFrame([_row(ctx)])


reg.table(reg.TableItem(
    "delay_margin", "linear", "Input delay the LQR loop survives: frequency response against simulation", _table,
    digits=4,
    note=f"The delay margin is python-control's phase margin over its gain crossover. The simulation: ẋ = A x − B K x(t − τ) "
         f"on the printed (4.1) from θ0 = 5° (the state held there before t = 0), fixed-step RK4 with "
         f"{SETTINGS['steps_per_delay']} steps per delay, {SETTINGS['t_end']:g} s; a delay is survived when the "
         f"largest |state| of the last {SETTINGS['window']:g} s is below that of the {SETTINGS['window']:g} s before; "
         f"bisected to {SETTINGS['tol']:g} s. The engine's column: the same loop ({SETTINGS['engine_scenario']}) run by the "
         f"project's engine with delay.seconds, the output read and held on the delay.hold grid, which lags by half a "
         f"hold on average (the engine's number is that much lower), same rule and bisection. The thesis states no "
         f"delay or sample time. docs/delay.md."))
