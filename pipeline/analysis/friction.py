"""Coulomb friction's stick-slip events, counted (issue 26, check (b)): the report's cases run on each
engine, and the at-rest check (the cart's ``x`` and ``x_dot`` over the run: exactly constant while it
sticks). The events themselves are the engines' (pipeline.model.friction, ``metrics.json``'s ``coulomb``).
"""
from __future__ import annotations

import numpy as np

from pipeline.model.friction import ELEMENTS, EVENT_KINDS, IMPACT_EVENT, RELEASE_EVENT


def stick_slip(settings: dict) -> list[dict]:
    """One row per case of ``settings`` (conf/report/friction.yaml) and engine: the outcome, each element's
    count of stick, slip (breakaway) and reversal events (``"off"``: no friction there), an inelastic
    end stop's impacts and releases, the outcome's time, the first and last switch, and how far the
    cart moved (``x`` range, largest ``|x_dot|``)."""
    from pipeline.setup.scenario import build_setup
    from pipeline.sim.simulate import simulate
    from pipeline.store.compose import compose_run

    rows = []
    for case in settings["cases"]:
        for engine in settings["engines"]:
            setup = build_setup(compose_run([*case["overrides"], f"sim.engine={engine}"])).setup
            res = simulate(setup)
            tr = res.columns
            times = [t for t, _ in res.switches]
            row = {"case": case["name"], "engine": res.engine, "outcome": res.outcome,
                   "first": min(times, default=float("nan")), "last": max(times, default=float("nan")),
                   "x_range": float(np.ptp(tr["x"])), "x_dot_max": float(np.max(np.abs(tr["x_dot"])))}
            for i, element in enumerate(ELEMENTS):
                on = setup.coulomb is not None and setup.coulomb.on(element)
                for j, kind in enumerate(EVENT_KINDS):
                    row[f"{element}_{kind}"] = sum(c == 3 * i + j for _, c in res.switches) if on else "off"
            stop = setup.coulomb is not None and setup.coulomb.stop > 0
            for kind, code in (("impact", IMPACT_EVENT), ("release", RELEASE_EVENT)):
                row[f"stop_{kind}"] = sum(c == code for _, c in res.switches) if stop else "off"
            row["t_event"] = res.t_event
            rows.append(row)
    return rows
