"""The limit cycle an encoder's quantization causes (issue 26, check (c)): its amplitude and period.

From a run's samples after the transient (``t >= t_from``): the peak-to-peak swing of the cart
``x`` and the angle ``theta``, and the period as the mean spacing of the upward crossings of
``x`` through its mean over that window (linearly interpolated between samples).
"""
from __future__ import annotations

import numpy as np


def limit_cycle(t, x, theta, t_from: float) -> dict:
    """``{'x_pp', 'theta_pp', 'period', 'n_periods'}`` of the samples with ``t >= t_from``;
    ``period`` NaN with fewer than two upward crossings."""
    t, x, theta = (np.asarray(v, dtype=float) for v in (t, x, theta))
    keep = t >= t_from
    t, x, theta = t[keep], x[keep], theta[keep]
    v = x - x.mean()
    up = np.flatnonzero((v[:-1] < 0) & (v[1:] >= 0))
    cross = t[up] - v[up] * (t[up + 1] - t[up]) / (v[up + 1] - v[up])
    period = float(np.mean(np.diff(cross))) if cross.size >= 2 else float("nan")
    return {"x_pp": float(np.ptp(x)), "theta_pp": float(np.ptp(theta)), "period": period,
            "n_periods": int(max(cross.size - 1, 0))}


def cycles(settings: dict) -> list[dict]:
    """The limit cycle of each controller and encoder scale of ``settings`` (conf/report/quantization.yaml):
    one row per case, the steps those of ``sensors=ip02`` times the scale."""
    from pipeline.setup.scenario import build_setup
    from pipeline.sim.simulate import simulate
    from pipeline.store.compose import compose_run

    base = [f"scenario={settings['scenario']}", f"plant.initial_state.theta={settings['theta0']!r}",
            f"sim.t_end={settings['t_end']!r}"]
    rows = []
    for controller in settings["controllers"]:
        ip02 = build_setup(compose_run([*base, f"controller={controller}", "sensors=ip02"])).setup
        names = ip02.plant.state_names
        for k in settings["scales"]:
            steps = {names[i]: d * k for i, d in enumerate(ip02.resolution) if d > 0}
            setup = build_setup(compose_run([*base, f"controller={controller}",
                                             *(f"+sensors.resolution.{n}={d!r}" for n, d in steps.items())])).setup
            res = simulate(setup)
            tr = res.trajectory
            lc = limit_cycle(tr["t"], tr["x"], tr["theta"], settings["t_from"])
            rows.append({"controller": controller, "scale": k, "theta_step": steps["theta"], "x_step": steps["x"],
                         "outcome": res.outcome, **lc})
    return rows
