"""The two-wheeled inverted pendulum (Rocha 2019) in the report (docs/two-wheel.md).

Figures of the ``tw_*`` scenarios -- wheel angle θ and body pitch ψ in degrees and the
motor voltages (commanded and applied, with the PWM driver's limit) against time --
and tables: the analytic A, B (33) and C (34) for both parameter sets, the servo-LQR
gain K (2 × 5) and its comparison with the precalculated gain nxtOSEK ships for NXTway-GS, and what each
scenario measured. Ambiguity A17 (wheel inertia Jw) evaluates with :func:`jw_changes`.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from pipeline.model.plants.two_wheel import pwm_voltage
from pipeline.plots.two_wheel import tw_layout
from pipeline.report import motor  # noqa: F401  (its sections come before this part's)
from pipeline.report.numbers import format_number as fmt
from pipeline.report.registry import FigureItem, Section, TableItem, figure, section, table
from pipeline.setup.scenario import build_setup
from pipeline.sim.metrics import partings
from pipeline.store.runs import Run, scenario_run

PARAM_SETS = {"document (Jw = 0)": "plant=two_wheel", "NXTway-GS (Jw = m R²/2)": "plant=two_wheel_nxtway"}
NXT = ("plant=two_wheel_nxtway",)
STATES = ("theta", "psi", "theta_dot", "psi_dot")
K_STATES = ("theta", "psi", "theta_dot", "psi_dot", "int_theta_err")
#: how a table names each state: the document's symbols, not the code's names
SYMBOL = {"theta": "θ", "psi": "ψ", "theta_dot": "θ̇", "psi_dot": "ψ̇", "int_theta_err": "∫(θ − θ_ref) dt"}

#: The precalculated balance gain nxtOSEK ships for NXTway-GS (Y. Yamamoto's servo LQR), row
#: [k_f (4), k_i] for one wheel over [theta, psi, theta_dot, psi_dot, int(theta - theta_ref)], as
#: printed (the literal's digits are its precision). Source, verbatim: nxtOSEK's NXTway-GS balancer,
#: file balancer_param.c -- ``F32 K_F[4] = {-0.870303F, -31.9978F, -1.1566F, -2.78873F};`` under
#: "servo control state feedback gain for RCX Motorcycle tire" (the default build; the NXT standard
#: tire's set, built with NXT_STD_TIRE, is NXTWAY_PUBLISHED_K_STD_TIRE) and ``F32 K_I = -0.44721F;``.
#: Copied unchanged in public repositories, e.g. github.com/taketanaka62g/nxt_project,
#: balancer_param.c at commit 9c7667041e7f. Published data, not computed here.
NXTWAY_PUBLISHED_K = ("-0.870303", "-31.9978", "-1.1566", "-2.78873", "-0.44721")
NXTWAY_PUBLISHED_K_STD_TIRE = ("-0.834434", "-38.1749", "-1.0985", "-3.55477", "-0.44721")
NXTWAY_SOURCE = "nxtOSEK NXTway-GS balancer_param.c (K_F, RCX Motorcycle tire: the default build; K_I)"


def significant_digits(literal: str) -> int:
    """Significant digits of a printed number ("-0.870303" -> 6, "-31.9978" -> 6, "-0.44721" -> 5)."""
    digits = literal.lstrip("+-").split("e")[0].replace(".", "").lstrip("0")
    return len(digits)


OPEN = scenario_run("tw_pwm_step_open_loop")
OPEN_LIN = scenario_run("tw_pwm_step_open_loop_linear")
TILT = scenario_run("tw_balance_tilt5")
TILT_ZOH = scenario_run("tw_balance_tilt5_zoh")
WHEEL = scenario_run("tw_wheel_reference")
PUSH = scenario_run("tw_push")
#: (column, tolerance, words): where the linear model parts from the nonlinear one
PARTING = (("theta", 0.01, "θ by 0.01 rad"), ("psi", math.radians(0.1), "ψ by 0.1°"),
           ("psi", math.radians(1.0), "ψ by 1°"))


section(Section(
    "two_wheel", "Two-wheeled inverted pendulum (Rocha 2019)", "figures",
    "The document's nonlinear model (21)–(28) with the NXTway-GS parameters and PWM driver (7); the balance "
    "controller is NXTway-GS's servo LQR (the document designs none). Top: wheel angle θ; middle: body pitch ψ "
    "(both in degrees); bottom: the motor voltage — commanded (dashed) and applied by the driver (solid), with "
    "its limit ±(μ Vb − Vo) dotted."))
section(Section("two_wheel", "Tables — two-wheeled pendulum", "tables"))




def v_limit(ctx, run: Run) -> float:
    a = ctx.config(run)["actuator"]
    return pwm_voltage(1.0, a["mu"], a["Vb"], a["Vo"])


def _fig(fid, title, runs, caption, falls=False, partings=False):
    first = next(iter(runs.values()))
    figure(FigureItem(fid, "two_wheel", title, runs=runs, plot=tw_layout, caption=caption,
                      data=lambda ctx: {"v_limit": v_limit(ctx, first), "falls": falls, "partings": PARTING if partings else None}))


_fig("tw_open_loop", "Open loop, PWM step (7), Gu = 0.1 from t = 0.5 s: nonlinear (27)–(28) vs linear (33)",
     {"nonlinear": OPEN, "linear (33)": OPEN_LIN},
     "tw_pwm_step_open_loop and tw_pwm_step_open_loop_linear. The wheels roll forward, the body falls backwards; "
     "× marks the fall (|ψ| = 90°), the dotted lines where the runs part (pipeline.sim.metrics.parting_time).",
     falls=True, partings=True)
_fig("tw_balance", "Servo LQR from ψ0 = 5°: continuous law vs sampled every 4 ms (ZOH)",
     {"continuous": TILT, "ZOH 4 ms": TILT_ZOH},
     "tw_balance_tilt5 and tw_balance_tilt5_zoh (the same continuous gain, held every 4 ms).")
_fig("tw_wheel_reference", "Servo LQR: wheel-angle reference θ_ref = 2π rad at t = 1 s", {"servo LQR": WHEEL},
     "tw_wheel_reference: the robot rolls back first (non-minimum phase), then forward; the integral term makes θ "
     "overshoot.")
_fig("tw_push", "Servo LQR: a 0.3 N s push on the body, driver limited to μ Vb − Vo", {"servo LQR": PUSH},
     "tw_push: the command exceeds the driver's limit for a moment; the applied voltage is clipped.")
_fig("amb_tw_jw", "ψ0 = 5°: document form (Jw = 0) vs NXTway-GS (Jw = m R²/2)",
     {"Jw = 0": TILT, "Jw = m R²/2": scenario_run("tw_balance_tilt5", *NXT)},
     "Ambiguity A17: the wheels' inertia changes the servo LQR's gain and the recovery by little.")


# ---------------------------------------------------------------------------- tables

def _built(ctx, *overrides: str):
    return build_setup(ctx.config(Run(overrides)))


def _model(ctx, plant: str):
    return _built(ctx, "scenario=tw_balance_tilt5", plant).model


def matrices_table(ctx) -> pd.DataFrame:
    rows = []
    for name, plant in PARAM_SETS.items():
        A, B = _model(ctx, plant).jacobian()
        for i, s in enumerate(STATES):
            rows.append({"parameter set": name, "row": f"d{SYMBOL[s]}/dt",
                         **{f"A: {SYMBOL[c]}": A[i, j] for j, c in enumerate(STATES)},
                         "B: v_l": B[i, 0], "B: v_r": B[i, 1]})
    return pd.DataFrame(rows)


table(TableItem("tw_AB", "two_wheel", "Jacobian (33) at the upright: A and B for both parameter sets", matrices_table,
                "Analytic (pipeline.model.plants.two_wheel.TwoWheel.jacobian), state [θ, ψ, θ̇, ψ̇] (rad, rad/s), inputs "
                "[v_l, v_r] (V). The document prints no numbers; these are from the NXTway-GS parameters.",
                digits=5))


def c_table(ctx) -> pd.DataFrame:
    rows = []
    for name, plant in PARAM_SETS.items():
        model = _model(ctx, plant)
        for i, y in enumerate(model.output_names):
            rows.append({"parameter set": name, "output": SYMBOL[y],
                         **{SYMBOL[c]: model.C[i, j] for j, c in enumerate(STATES)}})
    return pd.DataFrame(rows)


table(TableItem("tw_C", "two_wheel", "Output matrix C (34): y = [θ, θ̇, ψ̇] (wheel encoder, gyro)", c_table,
                "The same for both parameter sets: ψ itself is not measured.", digits=6))


def _servo(ctx, *overrides):
    ctrl = _built(ctx, "scenario=tw_balance_tilt5", *overrides).setup.controller
    return ctrl.K, ctrl.linear_design()


DESIGNS = {"document (Jw = 0), continuous": ("plant=two_wheel",),
           "NXTway-GS (Jw = m R²/2), continuous": NXT,
           "document (Jw = 0), dlqr at 4 ms": ("plant=two_wheel", "controller.sample_time=0.004",
                                                "controller.discretization=dlqr")}


def _poles(p) -> str:
    p = np.sort_complex(np.asarray(p, complex))
    return ", ".join(f"{z.real:.4g}" + (f"{z.imag:+.3g}j" if abs(z.imag) > 1e-9 else "") for z in p)


def gains_table(ctx) -> pd.DataFrame:
    rows = []
    for name, ov in DESIGNS.items():
        K, lin = _servo(ctx, *ov)
        assert tuple(lin["K_states"]) == K_STATES
        poles = lin.get("poles_closed_discrete_s", lin["poles_closed_design"])
        for i, u in enumerate(("v_l", "v_r")):
            rows.append({"design": name, "input": u, **{f"K: {SYMBOL[s]}": K[i, j] for j, s in enumerate(K_STATES)},
                         "closed-loop poles [1/s]": _poles(poles) if i == 0 else ""})
    return pd.DataFrame(rows)


table(TableItem("tw_servo_gains", "two_wheel", "Servo LQR gain K (2 × 5), Q = diag(1, 6e5, 1, 1, 4e2), R = 1e3 I₂",
                gains_table,
                "u = −K [θ − θ_ref, ψ, θ̇, ψ̇, ∫(θ − θ_ref) dt] (pipeline.model.controllers.servo_lqr, python-control lqr / "
                "dlqr on the Jacobian (33) augmented with the integrator). The dlqr row's poles are log(z)/ts.",
                digits=6))


def _sig(v: float, digits: int) -> float:
    return float(f"{v:.{digits}g}")


def nxtway_table(ctx) -> pd.DataFrame:
    rows = []
    for name, plant in (("NXTway-GS (Jw = m R²/2)", NXT), ("document (Jw = 0)", ("plant=two_wheel",))):
        K, _ = _servo(ctx, *plant)
        for j, s in enumerate(K_STATES):
            ours, lit = float(K[0, j]), NXTWAY_PUBLISHED_K[j]
            pub, n = float(lit), significant_digits(lit)
            rows.append({"design": name, "state": SYMBOL[s], "published (nxtOSEK)": lit, "ours (LQR)": ours,
                         "ours / published": ours / pub,
                         "equal at the published digits": _sig(ours, n) == _sig(pub, n),
                         "published, NXT standard tire": NXTWAY_PUBLISHED_K_STD_TIRE[j]})
    return pd.DataFrame(rows)


table(TableItem("tw_nxtway_gain", "two_wheel",
                "Our servo LQR gain vs the precalculated gain nxtOSEK ships for NXTway-GS (first row of K)",
                nxtway_table,
                "Published values, verbatim: nxtOSEK's NXTway-GS balancer_param.c, K_F for the RCX Motorcycle tire "
                "(its default build) and K_I, printed to the digits shown; its NXT-standard-tire K_F in the last "
                "column (pipeline.report.two_wheel.NXTWAY_PUBLISHED_K, with the source). 'Equal' rounds ours to "
                "the published literal's significant digits. The integral gain of an integrator-augmented LQR with "
                "two equal inputs is √(q_i / 2r) whatever the model; the state gains depend on the model, and "
                "NXTway-GS's own model code (which computed the published ones) is not reproduced here.",
                digits=6))

RESULT_RUNS = {"tw_pwm_step_open_loop": OPEN, "tw_pwm_step_open_loop_linear": OPEN_LIN,
               "tw_balance_tilt5": TILT, "tw_balance_tilt5_zoh": TILT_ZOH, "tw_wheel_reference": WHEEL,
               "tw_push": PUSH}


def results_table(ctx) -> pd.DataFrame:
    rows = []
    for name, run in RESULT_RUNS.items():
        res = ctx.result(run)
        if not res.ok:
            raise RuntimeError(f"{name}: {res.error}")
        m, df = res.metrics, res.trajectory
        rows.append({"scenario": name, "outcome": m["outcome"], "t_event [s]": m["t_event"],
                     "peak |ψ| [deg]": m["peak_abs_psi_deg"], "ψ settles (±0.5°) [s]": m["settling_time_psi"],
                     "θ settles [s]": m["settling_time_theta"], "overshoot θ [rad]": m["overshoot_theta"],
                     "peak |v_l| commanded [V]": m["peak_abs_v_l"], "peak |v_l| applied [V]": m["peak_abs_v_l_applied"],
                     "final θ [rad]": float(df["theta"].iloc[-1])})
    return pd.DataFrame(rows)


def _results_note():
    return ("Metrics as in metrics.json (settling: last time outside the band). Where the linear model parts from "
            "the nonlinear one, and the ZOH run from the continuous one: see the figures' captions and A17.")


table(TableItem("tw_results", "two_wheel", "What each two-wheel scenario measures", results_table, _results_note(),
                runs=tuple(RESULT_RUNS.values())))


def differences_table(ctx) -> pd.DataFrame:
    a, b = ctx.result(OPEN), ctx.result(OPEN_LIN)
    rows = [{"comparison": "open loop: linear (33) vs nonlinear", "quantity": "falls (|ψ| = 90°) at [s]",
             "value": f"{fmt(a.metrics['t_event'])} (nonlinear), {fmt(b.metrics['t_event'])} (linear)"}]
    rows += [{"comparison": "open loop: linear (33) vs nonlinear", "quantity": f"first parts, {w} [s]",
              "value": "never before the fall" if t is None else fmt(t)}
             for w, t in partings(a.trajectory, b.trajectory, PARTING)]
    z0, z1 = ctx.result(TILT).trajectory, ctx.result(TILT_ZOH).trajectory
    rows += [{"comparison": "ψ0 = 5°: ZOH 4 ms vs continuous", "quantity": "max |Δψ| [deg]",
              "value": fmt(np.degrees(np.max(np.abs(z0['psi'].to_numpy() - z1['psi'].to_numpy()))))},
             {"comparison": "ψ0 = 5°: ZOH 4 ms vs continuous", "quantity": "max |Δθ| [rad]",
              "value": fmt(np.max(np.abs(z0['theta'].to_numpy() - z1['theta'].to_numpy())))}]
    return pd.DataFrame(rows)


table(TableItem("tw_differences", "two_wheel", "Where the linear model and the sampled law part from the reference runs",
                differences_table, "pipeline.sim.metrics.parting_time: the first output sample at which the two runs "
                "differ by more than the tolerance (the linear run interpolated onto the nonlinear one's times).",
                runs=(OPEN, OPEN_LIN, TILT, TILT_ZOH)))


# ---------------------------------------------------------------------------- A17

JW_PAIRS = {"tw_balance_tilt5": TILT, "tw_push": PUSH, "tw_pwm_step_open_loop": OPEN}
A17_RUNS = tuple(r for run in JW_PAIRS.values() for r in (run, run.with_overrides(*NXT)))


def jw_changes(ctx) -> str:
    out = []
    for name, run in JW_PAIRS.items():
        a, b = ctx.result(run), ctx.result(run.with_overrides(*NXT))
        if name == "tw_pwm_step_open_loop":
            out.append(f"{name}: falls at {a.metrics['t_event']:.4f} s → {b.metrics['t_event']:.4f} s")
        else:
            out.append(f"{name}: peak |ψ| {a.metrics['peak_abs_psi_deg']:.3f}° → {b.metrics['peak_abs_psi_deg']:.3f}°, "
                       f"θ settles {a.metrics['settling_time_theta']:.2f} s → {b.metrics['settling_time_theta']:.2f} s, "
                       f"peak |v_l| {a.metrics['peak_abs_v_l']:.2f} V → {b.metrics['peak_abs_v_l']:.2f} V")
    K0, K1 = _servo(ctx, "plant=two_wheel")[0][0], _servo(ctx, *NXT)[0][0]
    rel = np.max(np.abs(K1 - K0) / np.abs(K0))
    A0, A1 = (_model(ctx, p).jacobian()[0] for p in PARAM_SETS.values())
    return ("; ".join(out) + f". Servo-LQR gain: largest relative change {rel * 100:.2f} % (K[0] "
            f"[{', '.join(f'{v:.4g}' for v in K0)}] → [{', '.join(f'{v:.4g}' for v in K1)}]); A's largest relative "
            f"change {np.max(np.abs(A1 - A0) / np.maximum(np.abs(A0), 1e-12)) * 100:.2f} %. Neither form reproduces "
            "the state gains nxtOSEK ships for NXTway-GS; both give its integral gain (table 'tw_nxtway_gain').")
