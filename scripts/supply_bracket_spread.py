"""The spread of the plain supply-voltage bisection's answer (Fig. 11, dc_motor_lqr) under the figure
regression's rounding-level perturbations (golden.PERTURBATIONS) and under two 2 % changes: the tolerances of
tests/test_dc_motor.py's BRACKET_TOL (docs/testing.md). Run: .venv/bin/python scripts/supply_bracket_spread.py"""
import time

from pipeline.analysis import supply_voltage as sv
from pipeline.report import motor
from pipeline.setup.config import composition_session, to_plain
from pipeline.setup.scenario import build_setup, composed
from pipeline.sim.metrics import compute_metrics
from pipeline.sim.simulate import simulate
from pipeline.testing import golden

KEYS = ("v_min", "v_fail", "peak_ia_at_v_min")
task = [(motor.FIG[11], "dc_motor_lqr")]

def plain(p=None, extra=()):
    def evaluate(todo):
        out = []
        for s, a, v in todo:
            cfg = to_plain(composed(sv.overrides_for(s, a, extra, v)))
            if p is not None:
                cfg, _ = golden.perturbed_config(cfg, p)
            built = build_setup(cfg)
            if p is not None:
                golden.perturb_setup(built.setup, p)
            res = simulate(built.setup)
            out.append(compute_metrics(res, built.setup, built.cfg.get("metrics") or {}))
        return out
    return sv.table_rows(task, evaluate, motor.REPORT_TOL, motor.SUPPLY_V)[0]

with composition_session():
    t = time.time()
    nom = plain()
    print("nominal", {k: nom[k] for k in KEYS}, nom["runs"], f"{time.time()-t:.1f}s", flush=True)
    spread = {k: 0.0 for k in KEYS}
    for p in golden.PERTURBATIONS:
        r = plain(p)
        for k in KEYS:
            spread[k] = max(spread[k], abs(r[k] - nom[k]))
        print(p.name, {k: r[k] - nom[k] for k in KEYS}, flush=True)
    print("spread", spread)
    r = plain(None, ("plant.params.l=" + repr(0.239 * 1.02),))
    print("l+2%", {k: r[k] - nom[k] for k in KEYS})
    r = plain(None, ("actuator.motor.Ra=" + repr(34.2387 * 1.02),))
    print("Ra+2%", {k: r[k] - nom[k] for k in KEYS})
