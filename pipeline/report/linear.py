"""The control engineer's analyses in the report (docs/linear.md).

Pole maps (``poles_lqr``, ``poles_io_lyapunov``), frequency responses (``bode_lqr``,
``bode_motor``), the stability map over k3 × k4 (``stability_k3_k4``), the stability limits of
(4.19)'s gains with the bisected c2 lower limit, and an external check of the LQR code against
the Control Tutorials for MATLAB & Simulink. The numbers come from
:mod:`pipeline.analysis.poles`, :mod:`pipeline.analysis.frequency` and
:mod:`pipeline.analysis.external`, memoized in the report cache; this module only arranges them
and applies the stated rules.
"""
from __future__ import annotations

import pandas as pd

from pipeline.analysis import external as ext
from pipeline.analysis import frequency as fr
from pipeline.analysis import poles as po
from pipeline.plots.linear import bode_plot, pole_map, root_locus_plot, stability_map_plot
from pipeline.report.claims import FIG, SWEEPS, boundary, nominal
from pipeline.report.registry import FigureItem, Section, TableItem, figure, section, table
from pipeline.setup.config import report_settings
from pipeline.store.runs import Run

LINEAR = report_settings("tuning")["linear"]
EXTERNAL = report_settings("external")
OMEGA = po.log_grid(LINEAR["bode_omega"])

#: the LQR loops: printed (4.1) design, K applied to the nonlinear plant of each parameter set
LQR_SETS = {"Appendix A": (f"scenario={FIG[6]}", "plant.model=nonlinear"),
            "Table 1": (f"scenario={FIG[6]}", "plant=cart_pendulum_table1", "plant.model=nonlinear")}
#: (4.19)'s loop of the tuning study (Fig. 11: reference 0) and of the step (Fig. 9)
IO_LOOP = (f"scenario={FIG[11]}",)
IO_STEP = (f"scenario={FIG[9]}",)
MOTOR = {"Appendix C code weights": (f"scenario={FIG[9]}", "actuator=dc_motor_lqr"),
         "text weights (4.20)": (f"scenario={FIG[9]}", "actuator=dc_motor_lqr_text")}


def _memo(ctx, kind: str, overrides: tuple[str, ...], compute, **extra):
    """A linear analysis of the loop ``overrides`` describes, cached on its resolved config."""
    payload = {"overrides": list(overrides), "config": ctx.config_hash(Run(overrides)), **extra}
    return ctx.memo(kind, payload, lambda: compute(ctx.config(Run(overrides))))


def _fmt_poles(pairs) -> str:
    return ", ".join(f"{re:.4g}" + (f"{im:+.3g}j" if abs(im) > 1e-9 else "") for re, im in pairs)


# ---------------------------------------------------------------------------- LQR poles

def lqr_sets(ctx) -> dict:
    return {name: _memo(ctx, "lqr_pole_sets", ov, po.lqr_pole_sets) for name, ov in LQR_SETS.items()}


def _poles_lqr_data(ctx) -> dict:
    sets = lqr_sets(ctx)
    out = {"design on the printed (4.1)": sets["Appendix A"]["design"]}
    for name, d in sets.items():
        out[f"recomputed {name}: eig(A − BK)"] = d["recomputed"]
        out[f"nonlinear {name}, linearized numerically"] = d["simulated"]
    return {"sets": out, "zoom": 1.0}


def lqr_poles_table(ctx) -> pd.DataFrame:
    tol = float(LINEAR["pole_match_tol"])
    rows = []
    for name, d in lqr_sets(ctx).items():
        if name == "Appendix A":
            rows.append({"loop": "printed (4.1) − B K (design)", "poles [1/s]": _fmt_poles(d["design"]),
                         "largest Re [1/s]": d["max_real"]["design"], "numeric = analytic": "—"})
        rows.append({"loop": f"recomputed {name} − B K", "poles [1/s]": _fmt_poles(d["recomputed"]),
                     "largest Re [1/s]": d["max_real"]["recomputed"], "numeric = analytic": "—"})
        rows.append({"loop": f"nonlinear {name} plant + K, linearized numerically",
                     "poles [1/s]": _fmt_poles(d["simulated"]), "largest Re [1/s]": d["max_real"]["simulated"],
                     "numeric = analytic": f"{'yes' if d['simulated_vs_recomputed'] <= tol else 'NO'} "
                                           f"(largest gap {d['simulated_vs_recomputed']:.2g} ≤ {tol:g})"})
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------- root locus over c1

def _poles_io_data(ctx) -> dict:
    spec = LINEAR["root_locus_c1"]
    grid = po.lin_grid(spec)
    locus = _memo(ctx, "root_locus", IO_LOOP, lambda p: po.root_locus(p, "controller.c1", grid), grid=grid)
    b = boundary(ctx, "controller.c1")
    at = b["boundary"]
    c1 = nominal(ctx, "controller.c1")
    bpoles = (_memo(ctx, "locus_at", IO_LOOP, lambda p: po.locus_at(p, "controller.c1", at), value=at)
              if at is not None else [])
    npoles = _memo(ctx, "locus_at", IO_LOOP, lambda p: po.locus_at(p, "controller.c1", c1), value=c1)
    return {**locus, "boundary": at, "boundary_poles": bpoles, "nominal": c1, "nominal_poles": npoles,
            "claimed": LINEAR["thesis_c1_limit"]}


# ---------------------------------------------------------------------------- frequency response

def lqr_loops(ctx) -> dict:
    return {name: _memo(ctx, "lqr_loops", ov, lambda p: fr.lqr_loops(p, OMEGA), omega=LINEAR["bode_omega"])
            for name, ov in LQR_SETS.items()}


def io_loop(ctx, overrides=IO_STEP) -> dict:
    return _memo(ctx, "linearized_loop", overrides, lambda p: fr.linearized_loop(p, OMEGA),
                 omega=LINEAR["bode_omega"])


def motor_loops(ctx) -> dict:
    return {name: _memo(ctx, "motor_loop", ov, lambda p: fr.motor_loop(p, OMEGA), omega=LINEAR["bode_omega"])
            for name, ov in MOTOR.items()}


def _bode_lqr_data(ctx) -> dict:
    loops = lqr_loops(ctx)
    return {"loops": {"printed K on the printed (4.1) (design)": loops["Appendix A"]["design"],
                      **{f"printed K on recomputed {n}": d["recomputed"] for n, d in loops.items()}},
            "phase_lines": (-180.0,)}


def _guarantee(d: dict) -> str:
    """Kalman's LQR guarantee on the design model, judged on the computed margins (1e-6: rounding slack)."""
    ok = (d["pm_deg"] is not None and d["pm_deg"] >= fr.LQR_GUARANTEED_PM_DEG - 1e-6
          and (d["k_min"] is None or d["k_min"] <= fr.LQR_GUARANTEED_GM_LOW + 1e-6) and d["k_max"] is None
          and d["sm"] >= 1 - 1e-6)
    return "holds" if ok else "VIOLATED"


def margins_table(ctx) -> pd.DataFrame:
    loops = lqr_loops(ctx)
    rows = [("LQR, printed K on the printed (4.1) (design)", loops["Appendix A"]["design"], True)]
    rows += [(f"LQR, printed K on recomputed {n}", d["recomputed"], False) for n, d in loops.items()]
    rows += [("(4.19) linearized at the origin, Appendix A (Fig. 9 loop)", io_loop(ctx), False)]
    out = []
    for label, d, design in rows:
        out.append({"loop (broken at the plant input)": label, "open-loop unstable poles": d["open_loop_unstable_poles"],
                    "gain crossover [rad/s]": d["w_gain_crossover"], "phase margin [deg]": d["pm_deg"],
                    "gain-reduction margin (python-control)": d["gm_low"],
                    "gain-increase margin (python-control)": d["gm_high"] if d["gm_high"] is not None else "∞",
                    "stable gains (eigenvalues): k_min": d["k_min"] if d["k_min"] is not None
                    else f"< {fr.GAIN_SCAN[0]:g}",
                    "stable gains: k_max": d["k_max"] if d["k_max"] is not None else f"> {fr.GAIN_SCAN[1]:g}",
                    "min |1 + L(jω)|": d["sm"],
                    "LQR guarantee (PM ≥ 60°, k_min ≤ 1/2, no k_max, min |1+L| ≥ 1)": _guarantee(d) if design
                    else "not applicable (not the design model)"})
    return pd.DataFrame(out)


def _bode_motor_data(ctx) -> dict:
    motor, io, lqr = motor_loops(ctx), io_loop(ctx), lqr_loops(ctx)["Appendix A"]["design"]
    return {"loops": {f"motor torque loop τ/τ_ref, {n}": d for n, d in motor.items()}
            | {"outer loop L, (4.19) at the origin (Fig. 9)": io, "outer loop L, LQR on the printed (4.1)": lqr},
            "level_db": -3.0, "phase_lines": (-180.0,)}


def bandwidth_table(ctx) -> pd.DataFrame:
    sep = float(LINEAR["bandwidth_separation"])
    outer = {"(4.19), Fig. 9 loop": io_loop(ctx)["w_gain_crossover"],
             "LQR on the printed (4.1)": lqr_loops(ctx)["Appendix A"]["design"]["w_gain_crossover"]}
    rows = []
    for name, m in motor_loops(ctx).items():
        for o, wc in outer.items():
            ratio = m["bandwidth"] / wc
            rows.append({"motor LQR weights": name, "motor loop bandwidth (−3 dB) [rad/s]": m["bandwidth"],
                         "slowest motor-loop pole [1/s]": m["poles"][-1][0], "outer loop": o,
                         "outer gain crossover [rad/s]": wc, "bandwidth / crossover": ratio,
                         f"inner loop fast (ratio ≥ {sep:g})": "yes" if ratio >= sep else "no"})
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------- stability map, limits

def _stability_map_data(ctx) -> dict:
    spec = LINEAR["stability_map"]
    g3, g4 = po.log_grid(spec["k3"]), po.log_grid(spec["k4"])
    m = _memo(ctx, "stability_map", IO_LOOP,
              lambda p: po.stability_map(p, "controller.k3", g3, "controller.k4", g4), grid=spec)
    k3, k4 = nominal(ctx, "controller.k3"), nominal(ctx, "controller.k4")
    limits = {}
    b3, b4 = boundary(ctx, "controller.k3")["boundary"], boundary(ctx, "controller.k4")["boundary"]
    if b3 is not None:
        limits[f"k3 limit at k4 = {k4:g} (bisected)"] = (b3, k4)
    if b4 is not None:
        limits[f"k4 limit at k3 = {k3:g} (bisected)"] = (k3, b4)
    return {**m, "point": (k3, k4), "limits": limits, "stable_fraction": po.stable_fraction(m)}


#: what the thesis says about each gain, and the rule judging the bisected limit against it
LIMITS = {
    "controller.k3": ("ch. 5: small k3 does not hold the pendulum", "a lower limit exists, below the nominal",
                      lambda b, nom: b["boundary"] is not None and b["stable_side"] == "above" and b["boundary"] < nom),
    "controller.k4": ("ch. 5: small k4 does not hold the pendulum", "a lower limit exists, below the nominal",
                      lambda b, nom: b["boundary"] is not None and b["stable_side"] == "above" and b["boundary"] < nom),
    "controller.c1": (f"ch. 5: growing oscillation for c1 > {LINEAR['thesis_c1_limit']:g}",
                      f"an upper limit within {LINEAR['thesis_c1_limit']:g} ± {LINEAR['thesis_c1_band']:g}",
                      lambda b, nom: b["boundary"] is not None and b["stable_side"] == "below"
                      and abs(b["boundary"] - LINEAR["thesis_c1_limit"]) <= LINEAR["thesis_c1_band"]),
    "controller.c2": ("(4.12): c2 > 0 (V positive definite); ch. 5: c2 = 1, 'c2 sets the settling time'",
                      "the nominal c2 = 1 is on the stable side of the limit (a limit above 0 means "
                      "c2 > 0 alone is not enough)",
                      lambda b, nom: b["boundary"] is not None and b["stable_side"] == "above" and nom > b["boundary"]),
}


def _sweep_inside(b: dict, grid) -> str:
    """Whether a tuning sweep's grid (claims T2–T6) stays on the stable side of the limit."""
    if b["boundary"] is None:
        return "—"
    inside = all(v > b["boundary"] if b["stable_side"] == "above" else v < b["boundary"] for v in grid)
    return f"{'yes' if inside else 'no'} ({min(grid):g}–{max(grid):g})"


def limits_table(ctx) -> pd.DataFrame:
    rows = []
    for p, (says, rule, judge) in LIMITS.items():
        b, nom = boundary(ctx, p), nominal(ctx, p)
        key = p.split(".")[1]
        rows.append({"gain": key, "nominal": nom, "stability limit (bisected)": b["boundary"],
                     "stable": b["stable_side"] or "—",
                     "nominal / limit": None if b["boundary"] is None else nom / b["boundary"],
                     "the thesis says": says, "rule": rule, "consistent": "yes" if judge(b, nom) else "no",
                     "sweep grid on the stable side": _sweep_inside(b, SWEEPS[key][2]) if key in SWEEPS else "—"})
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------- external check

def ctms_check(ctx) -> dict:
    e = EXTERNAL["ctms_lqr"]
    ov = tuple(e["overrides"])
    return _memo(ctx, "ctms_lqr", ov, lambda p: ext.lqr_gain_check(p, e["published_K"], e["decimals"], e["solver_tol"]),
                 published=e["published_K"], decimals=e["decimals"], solver_tol=e["solver_tol"])


def ctms_table(ctx) -> pd.DataFrame:
    d = ctms_check(ctx)
    dec = int(EXTERNAL["ctms_lqr"]["decimals"])
    # the published entries and the pipeline's rounded ones as printed, trailing zeros kept
    rows = [{"entry": f"K{i + 1}", f"published (CTMS, {dec} decimals)": f"{pub:.{dec}f}", "pipeline": k,
             f"pipeline, {dec} decimals": f"{r:.{dec}f}",
             "difference": diff, "|difference| ≤ tolerance": "yes" if ok else "NO"}
            for i, (pub, k, r, diff, ok) in enumerate(zip(d["published"], d["K"], d["rounded"], d["diff"], d["passed"]))]
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------- registration

section(Section("linear", "Linear analyses: poles, frequency response, stability maps", "figures",
                "The loops linearized at the upright: where their poles are, how much gain and phase they can lose, "
                "how fast the motor's loop is against the pendulum's, and where in the gains (4.19) stays stable. "
                "Computed with python-control and from the very right-hand side the simulator integrates "
                "(docs/linear.md)."))
section(Section("linear", "Linear analyses: tables", "tables"))

figure(FigureItem(
    "poles_lqr", "linear", "LQR poles: the design on the printed (4.1) against the loops K ends up in", {},
    pole_map, data=_poles_lqr_data,
    caption="Circles: eig(A − BK) on the printed (4.1), the design (python-control lqr, Q = I₄, R = 1). The same K "
            "on the Jacobian recomputed from each parameter set, and on the nonlinear plant linearized numerically "
            "at the origin (the simulator's right-hand side): these two coincide (table 'lqr_poles'). Right: the "
            "slow cart pole, ≈ −0.18 1/s in every model."))
figure(FigureItem(
    "poles_io_lyapunov", "linear", "Root locus of (4.19) over c1: the crossing at 84", {},
    root_locus_plot, data=_poles_io_data,
    caption=f"Closed-loop poles of Fig. 11's loop (k3 = 90, k4 = 16, c2 = 1, c3 = 15, Appendix A) linearized at the "
            f"origin for c1 from {LINEAR['root_locus_c1']['start']:g} to {LINEAR['root_locus_c1']['stop']:g}; "
            "the star marks the poles at the bisected crossing (the stability boundary of claim T7, 1e-4 relative), "
            "the square those at the nominal c1 = 10."))
figure(FigureItem(
    "bode_lqr", "linear", "LQR loop broken at the plant input: L(s) = K (sI − A)⁻¹ B", {},
    bode_plot, data=_bode_lqr_data,
    caption="The printed (4.1)'s K on its design model and on the recomputed Jacobians. The open loop has one "
            "unstable pole (the pendulum), so the Nyquist curve must encircle −1 once: the gain margin is a gain "
            "reduction. Margins in table 'loop_margins'."))
figure(FigureItem(
    "bode_motor", "linear", "Motor torque loop against the outer pendulum loop", {},
    bode_plot, data=_bode_motor_data,
    caption="Motor loops: the free motor under its LQR (A1 − B1K, Appendix C; τ_ref → τ = Kt ia, DC gain 1), "
            "dotted at its −3 dB bandwidth. Outer loops: the pendulum loops' L(s) at the plant input, dashed at "
            "their 0 dB crossover. Numbers in table 'motor_bandwidth'."))
figure(FigureItem(
    "stability_k3_k4", "linear", "Stability map of (4.19): largest closed-loop real part over k3 × k4", {},
    stability_map_plot, data=_stability_map_data,
    caption=f"Fig. 11's loop (c1 = 10, c2 = 1, c3 = 15, Appendix A) linearized at the origin on a "
            f"{LINEAR['stability_map']['k3']['n']} × {LINEAR['stability_map']['k4']['n']} log grid; blue stable, "
            "red unstable, the black line the boundary. The star is the thesis's (90, 16); the markers the one-gain "
            "limits of claim T1, which lie on the boundary."))

table(TableItem("lqr_poles", "linear", "LQR closed-loop poles on each model (printed K)", lqr_poles_table,
                note=f"Rule for 'numeric = analytic': the numeric linearization of the nonlinear loop and eig(A − BK) "
                     f"on the analytic Jacobian agree pole by pole within {LINEAR['pole_match_tol']:g} 1/s.",
                float_format="{:.4g}"))
table(TableItem("loop_margins", "linear", "Gain and phase margins at the plant input", margins_table,
                note="python-control stability_margins on L(s) = K (sI − A)⁻¹ B; the stable gain range is checked "
                     "independently by the eigenvalues of A − k B K (bisected). Rule for the design row: Kalman's "
                     "inequality |1 + L(jω)| ≥ 1 guarantees every LQR loop PM ≥ 60° and stability for k in (1/2, ∞); "
                     "the row must show all of it.", float_format="{:.4g}"))
table(TableItem("motor_bandwidth", "linear", "Motor loop bandwidth against the outer loop's crossover", bandwidth_table,
                note=f"Rule: the motor loop is transparent to the outer loop when its −3 dB bandwidth (python-control "
                     f"bandwidth) is ≥ {LINEAR['bandwidth_separation']:g} × the outer loop's gain crossover "
                     "(conf/report/tuning.yaml linear.bandwidth_separation). The motor loop is the free motor's; in "
                     "the cascade the rotor turns with the cart (docs/dc-motor.md).", float_format="{:.4g}"))
# with the tuning tables (c1 boundary, sweeps) of the Tables section
table(TableItem("stability_limits", "cart", "Stability limits of (4.19)'s gains, each bisected with the others nominal",
                limits_table,
                note="Fig. 11's loop linearized at the origin (Appendix A); the limit is where the largest real part "
                     "crosses 0 nearest the nominal, bisected to 1e-4 relative (grids: conf/report/tuning.yaml "
                     "boundary_grids). 'consistent' applies the row's rule. The last column: whether the one-gain sweep of claims "
                     "T2–T6 (its grid in brackets) stays where the linearized loop is stable (the sweeps run Figs 9 "
                     "and 11, whose loops share these gains).", float_format="{:.4g}"))
table(TableItem("ctms_lqr", "linear", "External check: the Control Tutorials' inverted-pendulum LQR gain", ctms_table,
                note=f"{EXTERNAL['ctms_lqr']['source']} ({EXTERNAL['ctms_lqr']['url']}): M = 0.5 kg, m = 0.2 kg, "
                     "b = 0.1 N s/m, l = 0.3 m, I = 0.006 kg m², g = 9.8 m/s², Q = C'C on x and φ, R = 1 "
                     "(conf/plant/cart_pendulum_ctms.yaml, conf/report/external.yaml). The tutorial's φ is the "
                     "thesis's θ (same sign in the linearized equations; Bp = 0). Rule: |difference| ≤ "
                     f"0.5e-{EXTERNAL['ctms_lqr']['decimals']} + {EXTERNAL['ctms_lqr']['solver_tol']:g} per entry.",
                float_format="{:.9g}"))
