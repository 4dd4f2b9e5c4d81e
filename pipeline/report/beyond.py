"""Report items beyond the thesis: region of attraction, robustness.

The analyses are those of :mod:`pipeline.analysis.roa` and :mod:`pipeline.analysis.robustness`,
composed from the same Hydra configs as ``make roa`` / ``make robustness`` but on a
coarser grid and fewer Monte Carlo runs, so that a cold report stays within its
time budget; the overrides are listed with each item and the full-resolution
commands are given. Their results are memoized in the report cache like runs.
Timings are not science: they live in ``docs/performance.md`` (``make bench``), which the provenance page links.
"""
from __future__ import annotations

from types import SimpleNamespace

import pandas as pd

from pipeline.analysis.effort import stall_current
from pipeline.core.validation import params_from_config
from pipeline.model.plants.dc_motor import DCMotorParams
from pipeline.report import registry as reg
from pipeline.report.motor import SUPPLY_V
from pipeline.setup.config import conf_settings
from pipeline.store.memo import memo_ok
from pipeline.store.runs import Task

#: report-time resolution (make roa: 101 x 101 starts, 20 s, 0.1 deg line). The horizon is make roa's
#: 20 s: 'recovered' requires the cart to settle, and the LQR's slowest pole (-0.18 1/s) leaves the cart
#: of most large-angle starts more than roa.cart_settle_m away at 10 s (21.6 % recovered at 10 s)
_ROA_RESOLUTION = ("roa.line.step=${deg:1}", "roa.progress=false", "roa.n_jobs=1")
ROA_CONTROLLERS = ("lqr", "lqr_recomputed", "io_linearization", "io_lyapunov")
TWO_WHEEL = "two_wheel servo_lqr"
#: each loop's overrides of conf/roa.yaml: the cart under its four controllers, and the two-wheel
#: robot under its servo LQR through the PWM driver (whose 8.087 V limit bounds the region)
ROA_LOOPS = {**{c: (f"controller={c}", "roa.grid.theta.n=25", "roa.grid.theta_dot.n=25", *_ROA_RESOLUTION)
                for c in ROA_CONTROLLERS},
             TWO_WHEEL: ("plant=two_wheel", "actuator=pwm_driver", "controller=servo_lqr", "roa/grid=two_wheel_psi",
                         "roa.dt=null", "roa.grid.psi.n=25", "roa.grid.psi_dot.n=25", *_ROA_RESOLUTION)}
#: the cart under (4.19) through the DC motor at the supply the project assumes (the thesis states none:
#: conf/report/supply.yaml): the physically bounded region. Each start is a single compiled run with the
#: motor (the batch engine has no motor form), so a coarser grid: 11 x 11, a 2 deg line
MOTOR_LOOP = f"io_lyapunov, DC motor at {SUPPLY_V:g} V (assumed supply)"
ROA_LOOPS[MOTOR_LOOP] = ("controller=io_lyapunov", "actuator=dc_motor_lqr", f"actuator.v_max={SUPPLY_V!r}",
                         "roa.grid.theta.n=11", "roa.grid.theta_dot.n=11", "roa.line.step=${deg:2}",
                         "roa.progress=false", "roa.n_jobs=1")


def stall_force(v_supply: float) -> float:
    """The largest force Appendix A's motor (conf/actuator/dc_motor_lqr.yaml) puts on the cart from a supply
    ``v_supply``: at standstill, where no back-EMF opposes the supply, ia = v_supply / Ra ((3.31) in steady
    state), the torque Kt ia (3.33b) and, through the gear and the wheel, F = (Keng / r) Kt ia (the drive of
    :class:`pipeline.model.actuators.DCMotorLQR`). Moving, the back-EMF leaves less; so a force clipped here
    bounds what the motor can give from above, without its lag."""
    p = params_from_config(DCMotorParams, conf_settings("actuator/dc_motor_lqr.yaml")["motor"], "actuator.motor")
    return p.drive_ratio * p.Kt * stall_current(v_supply, p.Ra)


#: the cart under (4.19) with the ideal force clipped at the motor's stall force at the assumed supply: the
#: motor's force bound without its dynamics, between the unbounded region and the motor's. The batch engine
#: clips (actuator.force_limit), so the same grid as the unbounded loops
FORCE_BOUND_N = stall_force(SUPPLY_V)
BOUNDED_LOOP = f"io_lyapunov, force clipped at ±{FORCE_BOUND_N:.3g} N"
ROA_LOOPS[BOUNDED_LOOP] = ("controller=io_lyapunov", f"actuator.force_limit={FORCE_BOUND_N!r}",
                           "roa.grid.theta.n=25", "roa.grid.theta_dot.n=25", *_ROA_RESOLUTION)
#: the loops of the figure roa_cart_bounded, one panel each: (4.19) under the three actuators
BOUNDED_PANELS = ("io_lyapunov", BOUNDED_LOOP, MOTOR_LOOP)
#: report-time Monte Carlo (make robustness: N = 200 on Figs 9 and 11), on the default batch engine
#: (sim.batch_engine: compiled)
ROBUST_OVERRIDES = ("scenario=fig09_step_reference", "robustness.n=30", "robustness.progress=false")
ROBUST_LOOPS = {c: (f"controller={c}", *ROBUST_OVERRIDES) for c in ROA_CONTROLLERS}


def _roa_compute(label: str, cfg: dict, perturb=None) -> dict:
    from pipeline.analysis.roa import region_of_attraction

    grid, _, summary = region_of_attraction(cfg, label=label, perturb=perturb)
    cols = [c for c in grid.columns if c.endswith("0")] + ["outcome", "recovered", "pendulum_up"]
    return {"summary": summary, "grid": grid[cols].to_dict(orient="list")}


def _robustness_compute(label: str, cfg: dict, perturb=None) -> dict:
    from pipeline.analysis.robustness import study

    table, summary = study(cfg, label=label, perturb=perturb)
    keep = [c for c in ("success", "pendulum_up", "outcome", "peak_abs_angle_deg", "settling_time_angle", "settling_time_x")
            if c in table]
    return {"summary": summary, "table": table[keep].to_dict(orient="list")}


#: kind (also the analysis command's config name, conf/<kind>.yaml) -> (compute(label, cfg), loops)
ANALYSES = {"roa": (_roa_compute, ROA_LOOPS), "robustness": (_robustness_compute, ROBUST_LOOPS)}


def _payload(kind: str, label: str) -> dict:
    return {"controller": label, "overrides": ANALYSES[kind][1][label]}


def _analysis(ctx, kind: str, label: str) -> dict:
    """One loop's analysis through the context's memo, on the config the context composes (the
    report's: cached on disk; the regression's golden.FigureContext: in the process, perturbed, its
    ``perturb`` handed to the analysis)."""
    compute, loops = ANALYSES[kind]
    return ctx.memo(kind, _payload(kind, label),
                    lambda: compute(label, ctx.analysis_config(kind, loops[label]), ctx.perturb))


def analysis_task(cache_dir: str, kind: str, *labels: str) -> str:
    """A prefetch task: analyses computed one after the other in a worker of the report's first phase."""
    from pipeline.report.report import Context

    ctx = Context(SimpleNamespace(cache_dir=cache_dir))   # only its memo and configs: no runs
    lines = []
    for label in labels:
        summary = _analysis(ctx, kind, label)["summary"]
        rate = summary.get("fraction_recovered", summary.get("success_rate"))
        lines.append(f"{kind} {label}: {100 * rate:.1f} % recovered")
    return "; ".join(lines)


def _tasks(kind: str, cost: float, together: bool = False):
    """The analyses of ``kind`` whose memo is missing: a task each, or (``together``) one task for all
    of them, so that one worker loads the compiled batch engine once instead of every worker."""
    def prefetch(ctx) -> list[Task]:
        todo = tuple(c for c in ANALYSES[kind][1] if not memo_ok(ctx.runner.cache_dir, kind, _payload(kind, c)))
        if together and todo:
            return [Task(f"{kind} {', '.join(todo)}", cost * len(todo), analysis_task, (kind, *todo))]
        return [Task(f"{kind} {c}", cost, analysis_task, (kind, c)) for c in todo]
    return prefetch


def _roa(ctx, label: str) -> dict:
    return _analysis(ctx, "roa", label)


def _robustness(ctx, controller: str) -> dict:
    return _analysis(ctx, "robustness", controller)


def _roa_data(ctx) -> dict:
    return {c: _roa(ctx, c) for c in ROA_CONTROLLERS}


def _plot_roa(trajectories, item, extra):
    from pipeline.plots.roa import heatmap

    return heatmap({c: pd.DataFrame(d["grid"]) for c, d in extra.items()},
                   {c: d["summary"] for c, d in extra.items()})


def _roa_bounded_data(ctx) -> dict:
    return {loop: _roa(ctx, loop) for loop in BOUNDED_PANELS}


def _roa_two_wheel_data(ctx) -> dict:
    return {TWO_WHEEL: _roa(ctx, TWO_WHEEL)}


#: what bounds each loop's region: the table's "bounded by" column, by which conf/report/summary.yaml picks rows
BOUND_WORDS = {TWO_WHEEL: "battery voltage (PWM driver)", MOTOR_LOOP: "supply voltage (DC motor)",
               BOUNDED_LOOP: "force (ideal, clipped)"}
UNBOUNDED = "nothing (ideal force)"
#: the bound itself, the table's "bound" column (the headline's prose reads it)
BOUND_VALUES = {MOTOR_LOOP: f"|Va| ≤ {SUPPLY_V:g} V", BOUNDED_LOOP: f"|F| ≤ {FORCE_BOUND_N:.3g} N"}


def _roa_table(ctx) -> pd.DataFrame:
    rows = []
    for c in (*ROA_CONTROLLERS, BOUNDED_LOOP, MOTOR_LOOP, TWO_WHEEL):   # the cart's from unbounded to the motor's
        s = _roa(ctx, c)["summary"]
        rows.append({"loop": c if c == TWO_WHEEL else f"cart {c}", "bounded by": BOUND_WORDS.get(c, UNBOUNDED),
                     "bound": BOUND_VALUES.get(c, "none" if c in ROA_CONTROLLERS else "—"), "starts": s["n_starts"],
                     "recovered: pendulum up and cart settled (%)": 100 * s["fraction_recovered"],
                     "pendulum up, cart not required (%)": 100 * s["fraction_pendulum_up"],
                     "largest recovered angle at rest (± deg)": s["largest_recoverable_abs_angle_deg"],
                     **{f"outcome {k}": v for k, v in sorted(s["outcomes"].items())}})
    return pd.DataFrame(rows).fillna(0)


def _robust_data(ctx) -> dict:
    return {c: _robustness(ctx, c) for c in ROA_CONTROLLERS}


def _plot_robust(trajectories, item, extra):
    from pipeline.plots.robustness import figure

    return figure({c: pd.DataFrame(d["table"]) for c, d in extra.items()})


def _robust_table(ctx) -> pd.DataFrame:
    rows = []
    for c, d in _robust_data(ctx).items():
        s = d["summary"]
        row = {"controller": c, "runs": s["n"], "success: pendulum up and cart settled (%)": 100 * s["success_rate"],
               "pendulum up, cart not required (%)": 100 * s["pendulum_up_rate"]}
        for col, name in (("peak_abs_angle_deg", "peak θ magnitude (deg)"), ("settling_time_x", "cart settling (s)")):
            q = s.get(col) or {}
            row[f"{name} median"] = q.get("q50")
            row[f"{name} 95 %"] = q.get("q95")
        rows.append(row)
    return pd.DataFrame(rows)


reg.section(reg.Section(
    "beyond", "Beyond the thesis: region of attraction and robustness", "figures",
    "Where each controller works and how much model error it survives (nonlinear cart, ideal actuator; (4.19) also "
    "with its force bounded and through the DC motor; and the two-wheeled robot through its PWM driver). "
    "Report-time resolution: region of attraction on a 25 × 25 grid of "
    "(θ0, θ̇0) — (ψ0, ψ̇0) for the robot — over ±90° × ±5 rad/s with conf/roa.yaml's 20 s horizon and a 1° line search at "
    "rest; robustness from 30 Monte Carlo runs of Fig. 9 with every "
    "plant parameter perturbed ±20 % (the controller keeps the nominal model). `make roa` (101 × 101, 20 s, "
    "0.1°) and `make robustness` (N = 200, Figs 9 and 11) give the full-resolution numbers."))
reg.section(reg.Section("beyond", "Beyond the thesis: tables", "tables"))

reg.figure(reg.FigureItem(
    "roa_cart", "beyond", "Region of attraction of each cart controller", {}, _plot_roa, data=_roa_data,
    caption="Outcome of each start: recovered (no event, |θ| ≤ 2° and |θ̇| ≤ 0.2 rad/s at the end, and the cart "
            "within 0.1 m of its reference moving slower than 0.1 m/s: conf/roa.yaml), "
            "up but not settled (pendulum or cart), fallen, or singular (the IO laws' cos θ guard). "
            "`python -m pipeline.roa -m` for the full grid."))
reg.figure(reg.FigureItem(
    "roa_cart_bounded", "beyond", "Region of attraction of (4.19): unbounded force, bounded force, DC motor", {},
    _plot_roa, data=_roa_bounded_data,
    caption=f"The thesis's law (4.19) from each start (θ0, θ̇0), the cart at rest at its reference, through three "
            f"actuators, one panel each: the ideal force the thesis simulates, unbounded (as in the figure above); the "
            f"same force clipped at ±{FORCE_BOUND_N:.3g} N (actuator.force_limit), the most Appendix A's motor gives the cart from "
            f"the assumed {SUPPLY_V:g} V supply — at standstill, F = (Keng/r) Kt V/Ra; moving, its back-EMF leaves less "
            f"— so the motor's force bound without its dynamics; and the DC motor itself with its LQR, Va clipped at "
            f"±{SUPPLY_V:g} V (a coarser grid, 11 × 11: each start a single run). The supply is the project's assumption (the "
            f"thesis states none, A19). Outcomes as in the figure above."))
reg.figure(reg.FigureItem(
    "roa_two_wheel", "beyond", "Region of attraction of the two-wheeled robot (servo LQR, PWM voltage limit)", {},
    _plot_roa, data=_roa_two_wheel_data,
    caption="Body pitch ψ0 and rate ψ̇0 at the start, wheels at rest; the servo LQR's voltages through the PWM "
            "driver (7), clipped at 8.087 V. `python -m pipeline.roa plant=two_wheel actuator=pwm_driver "
            "controller=servo_lqr roa/grid=two_wheel_psi roa.dt=null` for the full grid; with "
            "`actuator=ideal` (no limit) the region is far larger (docs/beyond.md)."))
reg.figure(reg.FigureItem(
    "robustness_cart", "beyond", "Monte Carlo robustness (Fig. 9, ±20 % on every plant parameter)", {},
    _plot_robust, data=_robust_data,
    caption="`python -m pipeline.robustness -m` for N = 200 on Figs 9 and 11."))
# cost: rough CPU seconds, only so that the scheduler starts them among the long jobs
reg.table(reg.TableItem("roa_summary", "beyond", "Region of attraction: share of starts recovered", _roa_table,
                        note="Batch RK4 engine (pipeline.sim.batch), outcomes by the rules of pipeline.sim.simulate. "
                             "Recovered: no event, the pendulum within roa.upright_deg/upright_rate of upright and "
                             "the cart within roa.cart_settle_m/cart_settle_rate of rest at its reference at t_end "
                             "(conf/roa.yaml; pipeline.analysis.roa.recovered). The next column drops the cart "
                             "clause: the pendulum is caught while the cart may run away, as under (4.7) whose "
                             "zero dynamics (4.9) are unstable. The two-wheeled robot has no cart: both columns use "
                             "the pendulum-only rule. The cart's rows bounded by 'nothing' have no force limit, "
                             "unlike the robot's, which its 8.087 V bounds: they are the law's, not a physical cart's. "
                             "Two rows bound (4.19)'s: the ideal force clipped at the stall force of Appendix A's motor "
                             f"at the assumed {SUPPLY_V:g} V, F = (Keng/r) Kt V/Ra = {FORCE_BOUND_N:.3g} N "
                             "(actuator.force_limit; the most the motor can give, at standstill), and the motor itself "
                             "with its LQR, the voltage clipped at that supply, on an 11 × 11 grid with a 2° line (each "
                             "start a single compiled run: the batch engine has no motor form). The supply is the "
                             "project's assumption (the thesis states none; conf/report/supply.yaml).",
                        prefetch=_tasks("roa", 2.0)))
reg.table(reg.TableItem("robustness_summary", "beyond", "Robustness: success rate and spread", _robust_table,
                        note="Success: the recovery rule of the region of attraction with the bounds of "
                             "conf/robustness.yaml (cart within robustness.cart_settle_m of its reference, slower "
                             "than cart_settle_rate at t_end); the next column is the pendulum-only rule.",
                        prefetch=_tasks("robustness", 2.0, together=True)))
