"""The DC-motor actuator in the report (thesis §3.2, §4.3, Appendix C; docs/dc-motor.md).

Companion figures (Figs 9–13 with the ideal force and with the motor in the loop),
the motor's armature voltage, the motor LQR gains for both published weightings,
the minimum supply voltage per closed-loop scenario, and companion claims (C09m–C13m:
the ch. 5 statements judged on the motor-in-the-loop runs, next to the ideal-actuator
verdicts). The ambiguity entries on the motor (A14, A16, A18, A19) are in
:mod:`pipeline.report.ambiguities` and evaluate with the functions here.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.analysis import io_lyapunov as io
from pipeline.analysis import stability as an
from pipeline.analysis import supply_voltage as sv
from pipeline.core.validation import params_from_config, weight_matrix
from pipeline.model.actuators import motor_lqr_design
from pipeline.model.plants.dc_motor import DCMotorParams
from pipeline.plots.motor import voltage_plot
from pipeline.plots.thesis import thesis_layout
from pipeline.report import claims as cl
from pipeline.report.claims import FIG, R
from pipeline.report.registry import (
    CLAIMS,
    ClaimItem,
    FigureItem,
    Section,
    TableItem,
    Verdict,
    claim,
    figure,
    section,
    table,
)
from pipeline.setup.config import report_settings
from pipeline.store.compose import compose_run
from pipeline.store.keys import conf_version
from pipeline.store.memo import memo_json, memo_ok
from pipeline.store.runs import Run, Task

CODE = ("actuator=dc_motor_lqr",)          # Appendix C's code weights Q = diag(1e8, 1e-5, 100)
TEXT = ("actuator=dc_motor_lqr_text",)     # the text's (4.20) Q = diag(1e-8, 1e-5, 100)
REFLECT = ("actuator.reflect_inertia=true",)
CLOSED = (9, 10, 11, 12, 13)


#: The rows bisected at report time, the tolerance there, and the supply the report assumes (the project's
#: choice: the thesis states none): conf/report/supply.yaml
SUPPLY = report_settings("supply")
SUPPLY_V = float(SUPPLY["assumed_supply_v"])


def v_max(v: float) -> tuple[str, ...]:
    """The override of a clipped run, spelled as :func:`pipeline.analysis.supply_voltage.overrides_for` spells it
    (so the bisection's 12 V probe and ambiguity A19's run are one cache entry)."""
    return (f"actuator.v_max={float(v)!r}",)


def M(n: int, *extra: str) -> Run:
    """Thesis scenario ``n`` with the motor (code weights, unlimited voltage) in the loop."""
    return R(n, *CODE, *extra)


V12 = v_max(SUPPLY_V)
ALTERNATIVES = {"code weights, unlimited": M(9), "text weights (4.20)": R(9, *TEXT),
                f"code weights, ±{SUPPLY_V:g} V": M(9, *V12), "reflect_inertia=true": M(9, *REFLECT)}


def _ok(ctx, run: Run):
    res = ctx.result(run)
    if not res.ok:
        raise RuntimeError(f"run failed: {res.error}")
    return res


def outcome_words(res) -> str:
    m = res.metrics
    if m["outcome"] == "ok":
        return f"holds (peak |θ| {m['peak_abs_theta_deg']:.2f}°, peak |Va| {m.get('peak_abs_Va', float('nan')):.1f} V)"
    return (f"{m['outcome']} at t = {m['t_event']:.2f} s (peak |Va| {m.get('peak_abs_Va', float('nan')):.3g} V, "
            f"peak |F delivered| {m.get('peak_abs_F_delivered', float('nan')):.3g} N)")


# ---------------------------------------------------------------------------- sections

section(Section(
    "motor", "The DC motor in the loop", "figures",
    "Thesis ch. 5 says the motors (Appendix H, a lost Simulink diagram) are in its simulated loop. Each closed-loop "
    "figure is shown with the ideal force (the default reading) and with the DC motor under Appendix C's motor LQR "
    "(code weights, unlimited voltage, coupling of docs/dc-motor.md); both readings are reported."))
section(Section("motor", "Tables — DC motor", "tables"))
section(Section(
    "motor", "Claims with the DC motor in the loop", "claims",
    "The ch. 5 statements of C09–C13 judged by the same rules on the motor-in-the-loop runs; each summary also gives "
    "the verdict with the ideal actuator, so a verdict the motor changes is visible."))


# ---------------------------------------------------------------------------- figures

for _n in CLOSED:
    figure(FigureItem(
        f"motor_fig{_n:02d}", "motor", f"Fig. {_n} ({FIG[_n]}): ideal force vs DC motor (code weights)",
        runs={"ideal force": R(_n), "DC motor": M(_n)}, plot=thesis_layout,
        caption=f"{FIG[_n]} with the ideal actuator (the default) and with actuator=dc_motor_lqr (Appendix C's code "
                "weights, unlimited voltage, reflect_inertia=false)."))


figure(FigureItem(
    "motor_voltage", "motor", f"Armature voltage Va with the motor in the loop (dashed: ±{SUPPLY_V:g} V)",
    runs={f"Fig. {n}": M(n) for n in CLOSED}, plot=voltage_plot, data=lambda ctx: {"supply_v": SUPPLY_V},
    caption=f"Unlimited voltage, code weights. The dashed ±{SUPPLY_V:g} V is the project's assumed supply (the "
            "thesis states none); every scenario asks for more than it, and the minimum supply voltage table gives "
            "what each needs."))

figure(FigureItem(
    "amb_motor_alternatives", "ambiguity", "Fig. 9 with the motor: code weights vs the alternatives that fall",
    runs=ALTERNATIVES, plot=thesis_layout,
    caption=f"Ambiguities A16 (text weights), A18 (reflected rotor inertia) and A19 (an assumed ±{SUPPLY_V:g} V "
            "supply; the thesis states none): each alternative "
            "reading of the motor drops the pendulum; the code weights with unlimited voltage hold it."))


# ---------------------------------------------------------------------------- tables

def motor_params(ctx, actuator: tuple[str, ...] = CODE) -> tuple[dict, DCMotorParams]:
    cfg = ctx.config(Run(actuator))["actuator"]
    return cfg, params_from_config(DCMotorParams, dict(cfg["motor"]), "actuator.motor")


def loop_max_real(ctx, overrides: tuple[str, ...]) -> float:
    """Largest Re(pole) of cart + motor + (4.19) linearized at the origin (Fig. 9's loop), memoized."""
    base = [f"scenario={FIG[9]}", *overrides]
    return ctx.memo("motor_loop_pole", {"base": base, "config": ctx.config_hash(Run(tuple(base)))},
                    lambda: an.max_real_pole(base, compose_run))


WEIGHTINGS = {"Appendix C code": CODE, "text (4.20)": TEXT}


def motor_lqr_table(ctx) -> pd.DataFrame:
    rows = []
    for name, ov in WEIGHTINGS.items():
        cfg, params = motor_params(ctx, ov)
        d = motor_lqr_design(params, weight_matrix("actuator.Q", cfg["Q"], 3),
                             weight_matrix("actuator.R", cfg["R"], 1, positive_definite=True))
        poles = np.sort_complex(d["poles"])
        rows.append({"weighting": name, "config": ov[0], "Q": "diag(" + ", ".join(f"{q:g}" for q in cfg["Q"]) + ")",
                     "R": float(cfg["R"]), "K1m (torque integral)": d["K1m"], "K2m (ω)": float(d["K2m"][0]),
                     "K2m (ia)": float(d["K2m"][1]),
                     "motor-loop poles [1/s]": ", ".join(f"{p.real:.4g}" + (f"{p.imag:+.3g}j" if abs(p.imag) > 0 else "")
                                                         for p in poles),
                     "largest Re(pole), Fig. 9 loop with the motor [1/s]": loop_max_real(ctx, ov)})
    return pd.DataFrame(rows)


table(TableItem(
    "motor_lqr", "motor", "Motor LQR gains (Appendix C) for both published weightings", motor_lqr_table,
    "Designed with python-control on the torque-integrator system A1 = [[0, C], [0, A]], B1 = [0; B] (state [z, ω, "
    "ia], C = [0, Kt]), Va = −K [z, ω, ia]. The motor-loop poles are the free motor's (A1 − B1K); the last column "
    "linearizes the whole loop (cart + motor + (4.19), 6 states) at the origin. With the text's weights the torque "
    "integrator is practically dead and the loop is unstable."))

REPORT_SUPPLY = tuple(SUPPLY["figures"])
REPORT_TOL = float(SUPPLY["tol"])
SUPPLY_REST = tuple(n for n in CLOSED if n not in REPORT_SUPPLY)
SUPPLY_REST_COMMAND = ("python -m pipeline.supply_voltage --scenarios " + " ".join(FIG[n] for n in SUPPLY_REST)
                       + f" --actuators dc_motor_lqr --lower {SUPPLY_V:g} --tol {REPORT_TOL:g} --jobs 2")


def supply_runs(ctx=None) -> tuple[Run, ...]:
    """What the bisection starts from (run in the report's first, parallel phase): each scenario with
    unlimited voltage and at 12 V (code weights), and with the text weights (unlimited)."""
    return tuple(r for n in CLOSED for r in (M(n), M(n, *V12), R(n, *TEXT)))


def supply_rows(runner, tasks, bisected) -> list[dict]:
    """The table's rows for ``tasks`` (``(scenario, actuator)``): :mod:`pipeline.analysis.supply_voltage`'s
    bisection with every run through ``runner`` (the report's cache). The rows are bisected
    together, one voltage per row and round, a round's runs in parallel; a row's voltages depend
    only on its own runs, so bisecting it alone (:func:`bisect_row`) visits the same ones."""

    def results(runs):
        got = runner.run_all(runs)
        bad = [r for r in runs if not got[r].ok]
        if bad:
            raise RuntimeError(f"run failed: {bad[0].command}: {got[bad[0]].error}")
        return [{**got[r].metrics, "figure": got[r].config["scenario"].get("figure")} for r in runs]

    def evaluate(todo):
        return results([Run(tuple(sv.overrides_for(s, a, (), v)), s) for s, a, v in todo])

    rows = sv.table_rows(tasks, evaluate, REPORT_TOL, SUPPLY_V, narrow=bisected)
    for row in rows:
        if not row.pop("narrowed", True):
            row["note"] += f" — not narrowed at report time (noise runs are slow): {SUPPLY_REST_COMMAND}"
    return rows


def _row_payload(scenario: str, actuator: str) -> dict:
    # conf_version (every file of conf/) rather than the row's composed config: the check costs no
    # composition, so the report starts these tasks at once (the memo key also holds science_version)
    return {"scenario": scenario, "actuator": actuator, "conf": conf_version(), "tol": REPORT_TOL,
            "lower": SUPPLY_V}


def bisect_row(cache_dir: str, scenario: str, actuator: str = "dc_motor_lqr") -> str:
    """One row's bisection in one worker of the report's first phase (a prefetch task): its
    runs go to the cache, so :func:`supply_table` later finds every one of them there. A memo
    marks the row done, so a warm report schedules no task."""
    from pipeline.store.pool import Runner

    def compute():
        row = supply_rows(Runner(cache_dir, n_jobs=1, progress=None), [(scenario, actuator)], {scenario})[0]
        return f"{scenario}: {row['note']}, {row['runs']} runs"
    return memo_json(cache_dir, "supply_row", _row_payload(scenario, actuator), compute)


#: a scheduling weight only (rough CPU seconds of a row, about 8 motor runs): the rows start before the
#: regions of attraction
SUPPLY_TASK_SECONDS = 8.0


def supply_tasks(ctx) -> list[Task]:
    return [Task(f"min supply voltage {FIG[n]}", SUPPLY_TASK_SECONDS, bisect_row, (FIG[n],)) for n in REPORT_SUPPLY
            if not memo_ok(ctx.runner.cache_dir, "supply_row", _row_payload(FIG[n], "dc_motor_lqr"))]


def supply_table(ctx) -> pd.DataFrame:
    tasks = [(FIG[n], a) for a in ("dc_motor_lqr", "dc_motor_lqr_text") for n in CLOSED]
    df = pd.DataFrame(supply_rows(ctx.runner, tasks, {FIG[n] for n in REPORT_SUPPLY}))
    df["figure"] = df["figure"].map(lambda n: f"Fig. {n}")
    keep = {"figure": "figure", "actuator": "actuator", "outcome_unlimited": "unlimited voltage",
            "peak_Va_unlimited": "peak |Va| unlimited [V]", "v_min": "holds at [V]", "v_fail": "falls at [V]",
            "peak_ia_at_v_min": "peak ia there [A]", "x_settles_at_v_min": "cart settles every segment there",
            "runs": "runs", "note": "note"}
    return df[list(keep)].rename(columns=keep)


table(TableItem(
    "min_supply_voltage", "motor", "Minimum supply voltage per closed-loop scenario (motor LQR, bisection on "
                                   "actuator.v_max)",
    supply_table,
    f"Criterion: outcome ok over the scenario's horizon. Bracket: the unlimited run's peak |Va| (holds: with v_max "
    f"there the clip never acts) and a first probe at {SUPPLY_V:g} V (the supply the project assumes; the thesis "
    f"states none), which falls in every "
    f"scenario, so every bracket end is a run that was made ('runs' counts every run of the row). Bisected at "
    f"report time to {REPORT_TOL:g} V: "
    f"{', '.join(f'Fig. {n}' for n in REPORT_SUPPLY)} (each run cached, so a warm report re-runs none)"
    + (f"; Figs {', '.join(str(n) for n in SUPPLY_REST)} keep the bracket of the runs made anyway, "
       f"`{SUPPLY_REST_COMMAND}` narrows them" if SUPPLY_REST else "")
    + f". The smallest supply lies between 'falls at' and 'holds at'. `pendulum-repro supply-voltage --jobs 2` "
    f"bisects the whole table to {sv.DEFAULTS['tol']:g} V (conf/supply_voltage.yaml; docs/dc-motor.md): its v_min "
    f"lies in this bracket, up to {REPORT_TOL:g} V below the 'holds at' here (e.g. Fig. 11). Bisection assumes that a "
    "run holding at some voltage holds at every higher one.", runs=supply_runs, prefetch=supply_tasks))


# ---------------------------------------------------------------------------- claims

_EVALUATORS = {9: cl.verdict_fig09, 10: cl.verdict_fig10, 11: cl.verdict_fig11, 12: lambda ctx, extra=(): cl.verdict_noise(ctx, 12, extra),
               13: lambda ctx, extra=(): cl.verdict_noise(ctx, 13, extra)}


def companion(n: int):
    def evaluate(ctx) -> Verdict:
        v = _EVALUATORS[n](ctx, CODE)
        ideal = _EVALUATORS[n](ctx, ())
        before = {c.name: c.passed for c in ideal.checks}
        flips = [f"'{c.name}' {'fails → passes' if c.passed else 'passes → fails'}" for c in v.checks
                 if c.name in before and before[c.name] != c.passed]
        change = ("the motor changes no check" if not flips else "with the motor " + ", ".join(flips))
        verdict = ("the same verdict" if ideal.verdict == v.verdict
                   else f"the motor changes the verdict from '{ideal.verdict}' to '{v.verdict}'")
        v.summary += f". Ideal actuator (C{n:02d}): {ideal.verdict} — {ideal.summary}; {verdict}; {change}"
        v.figures = (f"motor_fig{n:02d}",)
        return v
    return evaluate


for _n in CLOSED:
    _c = next(c for c in CLAIMS if c.id == f"C{_n:02d}")
    claim(ClaimItem(
        f"C{_n:02d}m", "motor", _c.source + ", with the DC motor", _c.quote_pt, _c.text_en,
        _c.method.replace(FIG[_n], f"{FIG[_n]} actuator=dc_motor_lqr") + " The motor run has Appendix C's code "
        "weights and unlimited voltage.", companion(_n),
        runs=tuple(r for n in ({_n, 12} if _n == 13 else {_n}) for r in (R(n), M(n))), figure=_n))


# ---------------------------------------------------------------------------- ambiguity evaluations

def motor_in_loop(ctx) -> str:
    """A14: the peaks at the ±1 m changes with the ideal force and with the motor."""
    from pipeline.report.claims import PEAK_15_BAND

    parts = []
    for n in (10, 12, 13):
        ideal, motor = _ok(ctx, R(n)), _ok(ctx, M(n))
        pk = {k: [s["peak_abs_theta_deg"] for s in r.metrics["segments"][1:]] for k, r in (("i", ideal), ("m", motor))}
        parts.append(f"Fig. {n}: peak |θ| at the ±1 m changes {', '.join(f'{p:.2f}°' for p in pk['i'])} (ideal) → "
                     f"{', '.join(f'{p:.2f}°' for p in pk['m'])} (motor; peak |θ| overall "
                     f"{ideal.metrics['peak_abs_theta_deg']:.2f}° → {motor.metrics['peak_abs_theta_deg']:.2f}°)")
    lo, hi = PEAK_15_BAND
    return ("; ".join(parts) + f". The motor's lag roughly doubles the deflection: the thesis's 'about ±15°' "
            f"(band [{lo:g}, {hi:g}]°) is met with the motor in the loop — see claims C12m, C13m — not with the "
            "ideal force (C12, C13). " + lag_mechanism(ctx) + " Both readings are reported; the default stays the "
            "ideal actuator, which the thesis's equations (4.19) describe.")


def law_419(ctx, n: int = 12) -> dict:
    """(4.19) in closed form on scenario ``n``'s plant and gains (:mod:`pipeline.analysis.io_lyapunov`): the
    equivalent linear gain at the origin, the linearized loop's poles and its least-damped pair."""
    cfg = ctx.config(R(n))
    params, gains = cfg["plant"]["params"], cfg["controller"]
    poles = io.poles(params, gains)
    top = max((p for p in poles if p.imag > 0), key=lambda p: p.imag)
    return {"K_eq": io.equivalent_gain(params, gains), "poles": poles, "pair": top,
            "zeta": float(-top.real / abs(top)), "k3": float(gains["k3"]), "k4": float(gains["k4"])}


def law_419_words(ctx) -> str:
    """What (4.19) does to the pendulum, in words and numbers (the report once said it gave θ̈ + k4 θ̇ + k3 θ = 0:
    that is (4.7) alone; (4.19) subtracts ν3)."""
    d = law_419(ctx)
    k = ", ".join(f"{v:.2f}" for v in d["K_eq"])
    return (f"(4.19) does not make the pendulum obey θ̈ + k4 θ̇ + k3 θ = 0 (that is (4.7) alone): it subtracts ν3, "
            f"so θ̈ = 2ν − (m g l sin θ − Bp θ̇)/(m l² + J) + (m l cos θ/(m l² + J))(c1 e1 + c3 x2)/c2. Near the "
            f"origin it is the linear state feedback u' = −K_eq [e1, ẋ, θ, θ̇], K_eq = [{k}], and the ideal-force "
            f"loop's fast pair is {d['pair'].real:.2f} ± {d['pair'].imag:.2f}j 1/s (ζ = {d['zeta']:.2f}; table "
            "'law_419')")


def lag_mechanism(ctx) -> str:
    """Why the motor raises the peaks, in numbers: the motor loop's slowest pole against the time scale
    of (4.19)'s loop, and the least-damped pair of the whole loop with and without the motor."""
    cfg, params = motor_params(ctx, CODE)
    design = motor_lqr_design(params, weight_matrix("actuator.Q", cfg["Q"], 3),
                              weight_matrix("actuator.R", cfg["R"], 1, positive_definite=True))
    slow = max(np.real(design["poles"]))  # the motor loop's pole nearest the imaginary axis
    fast = law_419(ctx)["pair"]
    pairs = {}
    for key, extra in (("ideal", ()), ("motor", CODE)):
        base = [f"scenario={FIG[12]}", *extra]
        pairs[key] = ctx.memo("least_damped_pair", {"base": base, "config": ctx.config_hash(Run(tuple(base)))},
                              lambda base=base: an.least_damped_pair(base, compose_run))
    m = pairs["motor"]
    pair = (f"the least-damped pair of the linearized loop is {m['re']:.3g} ± {m['im']:.3g}j 1/s "
            f"(ζ = {m['zeta']:.3f})" if m["re"] is not None else "the linearized loop has no oscillatory pair")
    return (f"Mechanism: the motor loop's slowest pole (A1 − B1K, code weights) is at {slow:.3g} 1/s, a time "
            f"constant of {-1 / slow:.2f} s, slower than the {-1 / fast.real:.2f} s of (4.19)'s fast pair "
            f"({fast.real:.2f} ± {fast.imag:.2f}j with the ideal force): the force the cart gets lags the command by "
            f"more than the pendulum loop's time scale. " + law_419_words(ctx) + f". With the motor {pair}; with the "
            "ideal force the least-damped pair is "
            + ("none (every pole real)" if pairs["ideal"]["re"] is None else
               f"{pairs['ideal']['re']:.3g} ± {pairs['ideal']['im']:.3g}j (ζ = {pairs['ideal']['zeta']:.3f})")
            + ". The thesis's conclusion (ch. 6) notes that the loop 'começa a se tornar cada vez mais oscilante ao "
            "sofrer interferências externas, como distúrbios e ruídos' — consistent with this lightly damped pair, "
            "though the thesis puts it down to disturbances and noise, not to the motor. " + c1_contradiction(ctx))


def c1_contradiction(ctx) -> str:
    """The two findings no single loop reproduces: the ±15° peaks need the motor, 'c1 > 84' needs the ideal force."""
    ideal = cl.boundary(ctx, "controller.c1")["boundary"]
    motor = cl.boundary(ctx, "controller.c1", plant=CODE)["boundary"]
    return (f"But with the motor in the loop the c1 stability limit moves from {ideal:.5g} (ideal force) to "
            f"{motor:.4g} (table 'c1_boundary'), so the thesis's 'para c1 > 84, o sistema começa a oscilar' fits "
            "only the ideal-force loop, and the ±15° peaks only the motor loop: no single configuration reproduces "
            "both (table 'consistency').")


def _all(ctx, fn) -> str:
    return "; ".join(f"Fig. {n}: {outcome_words(_ok(ctx, fn(n)))}" for n in CLOSED)


def text_weights(ctx) -> str:
    """A16: both weightings run on Figs 9–13."""
    tab = motor_lqr_table(ctx).set_index("weighting")
    return (f"Code weights: {_all(ctx, M)}. Text weights (4.20): {_all(ctx, lambda n: R(n, *TEXT))}. Gains: code "
            f"K1m = {tab.loc['Appendix C code', 'K1m (torque integral)']:.4g}, text K1m = "
            f"{tab.loc['text (4.20)', 'K1m (torque integral)']:.4g} (= sqrt(1e-8/1e-2)); linearized Fig. 9 loop: "
            f"largest Re(pole) {tab.loc['Appendix C code', 'largest Re(pole), Fig. 9 loop with the motor [1/s]']:.3g} "
            f"(code) vs {tab.loc['text (4.20)', 'largest Re(pole), Fig. 9 loop with the motor [1/s]']:.3g} (text) 1/s.")


def reflect_inertia(ctx) -> str:
    """A18: the rotor's inertia and friction on the cart (the controller keeps its nominal model)."""
    info = _ok(ctx, M(9, *REFLECT)).metrics["actuator"]
    cart_m = float(ctx.config(M(9))["plant"]["params"]["M"])
    held = sum(_ok(ctx, M(n, *REFLECT)).outcome == "ok" for n in CLOSED)
    return (f"The reflected rotor inertia Jm n² = {info['reflected_mass']:.3f} kg is {100 * info['reflected_mass'] / cart_m:.0f} % "
            f"of the cart's M = {cart_m:g} kg; with it {held} of {len(CLOSED)} motor scenarios hold. "
            f"reflect_inertia=false (chosen): {_all(ctx, M)}. reflect_inertia=true (M + {info['reflected_mass']:.3f} kg, "
            f"Beq + {info['reflected_damping']:.3f} N s/m on the cart): {_all(ctx, lambda n: M(n, *REFLECT))}. "
            f"Linearized Fig. 9 loop: largest Re(pole) {loop_max_real(ctx, CODE):.3g} → "
            f"{loop_max_real(ctx, CODE + REFLECT):.3g} 1/s.")


def supply_12v(ctx) -> str:
    """A19: the supply the project assumes (the thesis states none)."""
    return (f"Unlimited (chosen): {_all(ctx, M)}. ±{SUPPLY_V:g} V: {_all(ctx, lambda n: M(n, *V12))}. What each "
            "scenario needs: table 'min_supply_voltage'.")


A14_RUNS = tuple(r for n in (10, 12, 13) for r in (R(n), M(n)))
A16_RUNS = tuple(r for n in CLOSED for r in (M(n), R(n, *TEXT)))
A18_RUNS = tuple(r for n in CLOSED for r in (M(n), M(n, *REFLECT)))
A19_RUNS = tuple(r for n in CLOSED for r in (M(n), M(n, *V12)))
