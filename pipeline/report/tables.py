"""Tables: pandas DataFrames computed at report time, written as CSV, Markdown, LaTeX and HTML.

Cart-pendulum tables: Table 1 next to the Appendix A values, the printed (4.1)
next to the matrices recomputed from each parameter set, what (4.1)'s entries
imply about the parameters, the LQR gains from the printed and the recomputed
matrices, the c1 stability boundary, and the tuning sweeps.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.analysis.stability import max_real_closed
from pipeline.core.io import write_atomic
from pipeline.model.controllers import lqr_design
from pipeline.model.plants import build_model, linear_matrices
from pipeline.model.plants.cart_pendulum import PRINTED_A, PRINTED_B
from pipeline.report.numbers import format_frame
from pipeline.report.registry import TableItem, table
from pipeline.setup.config import report_settings
from pipeline.store.compose import compose_run
from pipeline.store.runs import Run

#: the thesis's Appendix A `Setup` script, line by line (the source's own primitives)
APPENDIX_A = {"m": 0.16985, "L": 0.478, "M_total": 0.7374, "g": 9.81, "Beq": 5.4, "Bp": 2.4e-3}
PLANTS = {"Appendix A": "plant=cart_pendulum", "Table 1": "plant=cart_pendulum_table1"}
#: the published set that reproduces (4.1) to its printed digits (conf/plant/cart_pendulum_quanser_ip02.yaml):
#: a column of the (4.1) tables only (the thesis's figures stay on its own sets)
QUANSER = "Quanser IP02+weight, LONG_24IN, J = 0"
SOURCE_SETS = {**PLANTS, QUANSER: "plant=cart_pendulum_quanser_ip02"}
DESCRIPTIONS = {"M": "cart mass [kg]", "m": "pendulum mass [kg]", "l": "pivot to centre of mass [m]",
                "J": "pendulum inertia [kg m²]", "Beq": "cart damping [N s/m]", "Bp": "pivot damping [N m s/rad]",
                "g": "gravity [m/s²]"}


def table_digits(item) -> int | None:
    """A table's significant digits: ``digits``, or those of its older ``float_format`` ("{:.5g}" -> 5)."""
    if item.digits is not None or not item.float_format:
        return item.digits
    m = re.fullmatch(r"\{:\.?(\d*)g\}", item.float_format)
    if m is None:
        raise ValueError(f"table {item.id}: float_format {item.float_format!r} is not '{{:.Ng}}'")
    return int(m.group(1) or 6)


def md_cell(v) -> str:
    """Text for a Markdown table cell: a '|' (|Va|, |F| ≤ 6 N) escaped, so that it does not end the cell."""
    return str(v).replace("|", r"\|")


def write_table(df: pd.DataFrame, base: Path, digits: int | None = None,
                zero_below: float | str | None = "default") -> dict[str, Path]:
    """``base.csv`` (full precision), ``.md``, ``.tex`` and ``.html`` (every cell through the one
    formatter, :func:`pipeline.report.numbers.format_frame`)."""
    shown = format_frame(df, digits, zero_below)
    out = {"csv": base.with_suffix(".csv"), "md": base.with_suffix(".md"), "tex": base.with_suffix(".tex"),
           "html": base.with_suffix(".html")}
    write_atomic(out["csv"], df.to_csv(index=False))
    # numparse off: tabulate would re-read the formatted text as numbers and print them its own way;
    # numeric columns stay right-aligned
    align = ["right" if pd.api.types.is_numeric_dtype(df[c]) and not pd.api.types.is_bool_dtype(df[c]) else "left"
             for c in df.columns]
    # a '|' in a cell or header (|Va|, |F| ≤ 6 N) would end the Markdown cell: escaped there only
    md = shown.apply(lambda col: col.map(md_cell))
    md.columns = [md_cell(c) for c in shown.columns]
    write_atomic(out["md"], md.to_markdown(index=False, disable_numparse=True, colalign=align) + "\n")
    write_atomic(out["tex"], shown.style.hide(axis="index").to_latex(hrules=True))
    write_atomic(out["html"], shown.to_html(index=False, border=0, classes="table", escape=True))
    return out


def plant_config(ctx, set_name: str) -> dict:
    return ctx.config(Run((SOURCE_SETS[set_name],)))["plant"]


def _model(ctx, set_name: str):
    cfg = plant_config(ctx, set_name)
    return cfg, build_model(cfg)


# ---------------------------------------------------------------------------- Table 1 vs Appendix A

def appendix_a_values() -> dict[str, float]:
    """The Appendix A expressions evaluated: M = 0.7374 − m, l = L/2, J = m L²/12."""
    a = APPENDIX_A
    return {"M": a["M_total"] - a["m"], "m": a["m"], "l": a["L"] / 2, "J": a["m"] * a["L"] ** 2 / 12,
            "Beq": a["Beq"], "Bp": a["Bp"], "g": a["g"]}


EXPRESSIONS = {"M": "0.7374 − m", "l": "L/2, L = 0.478", "J": "m L²/12"}


def params_table(ctx) -> pd.DataFrame:
    t1, aa = plant_config(ctx, "Table 1")["params"], plant_config(ctx, "Appendix A")["params"]
    expr = appendix_a_values()
    rows = []
    for k in DESCRIPTIONS:
        rows.append({"symbol": k, "parameter": DESCRIPTIONS[k], "Table 1": t1[k],
                     "Appendix A (config)": aa[k], "Appendix A expression": EXPRESSIONS.get(k, "value"),
                     "config = expression": bool(np.isclose(aa[k], expr[k], rtol=1e-9)),
                     "Table 1 − Appendix A": t1[k] - aa[k],
                     "relative difference": (t1[k] - aa[k]) / aa[k] if aa[k] else 0.0})
    return pd.DataFrame(rows)


table(TableItem("params", "cart", "Table 1 next to Appendix A", params_table,
                "The two parameter sets of the thesis. The default config (plant=cart_pendulum) is Appendix A; "
                "'config = expression' checks that conf/plant/cart_pendulum.yaml holds the Appendix A expressions. "
                "Table 1 uses the rod length L as l (Appendix A: l = L/2).", digits=6))


# ---------------------------------------------------------------------------- (4.1) printed vs recomputed

ENTRIES = [("A", 1, 1), ("A", 1, 2), ("A", 1, 3), ("A", 3, 1), ("A", 3, 2), ("A", 3, 3), ("B", 1, 0), ("B", 3, 0)]


def round_sig(v: float, digits: int) -> float:
    """``v`` rounded to ``digits`` significant figures (MATLAB ``vpa(v, digits)`` as printed)."""
    return float(f"{v:.{digits}g}")


def recomputed_41(ctx) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The Jacobian at the upright of each parameter set (Appendix A, Table 1, Quanser)."""
    out = {}
    for name in SOURCE_SETS:
        cfg, model = _model(ctx, name)
        out[name] = linear_matrices(cfg, model, "recomputed", "plant.linear_model")
    return out


def matrices_table(ctx) -> pd.DataFrame:
    rec = recomputed_41(ctx)
    digits = report_settings("sources")["printed_41_significant_figures"]
    rows = []
    for mat, i, j in ENTRIES:
        printed = (PRINTED_A if mat == "A" else PRINTED_B)[i, j]
        row = {"entry": f"{mat}{i + 1}{j + 1}" if mat == "A" else f"B{i + 1}", "printed (4.1)": printed}
        for name, (A, B) in rec.items():
            v = (A if mat == "A" else B)[i, j]
            row[f"recomputed, {name}"] = v
            row[f"printed − {name}"] = printed - v
        for name, (A, B) in rec.items():
            row[f"{name} rounds to printed ({digits} s.f.)"] = round_sig((A if mat == "A" else B)[i, j], digits) == printed
        rows.append(row)
    return pd.DataFrame(rows)


def quanser_41_match(ctx) -> dict:
    """How the Quanser set's Jacobian compares with (4.1): entries matching at the printed digits, largest gap."""
    digits = report_settings("sources")["printed_41_significant_figures"]
    df = matrices_table(ctx)
    gaps = df[f"printed − {QUANSER}"].abs() / df["printed (4.1)"].abs()
    cfg = plant_config(ctx, QUANSER)
    J = cfg["published_J"]
    A, B = build_model({**cfg, "params": {**cfg["params"], "J": J}}).jacobian()
    with_j = [round_sig((A if mat == "A" else B)[i, j], digits) == (PRINTED_A if mat == "A" else PRINTED_B)[i, j]
              for mat, i, j in ENTRIES]
    return {"published_J": J, "n_match_published_J": int(sum(with_j)), "n_entries": int(len(df)),
            "n_match": int(df[f"{QUANSER} rounds to printed ({digits} s.f.)"].sum()),
            "digits": digits, "largest_relative_gap": float(gaps.max()),
            "largest_gap_entry": str(df["entry"][int(np.argmax(gaps.to_numpy()))])}


table(TableItem("matrices_41", "cart", "(4.1) as printed next to the Jacobian recomputed from each parameter set",
                matrices_table,
                "Non-trivial entries only (the others are 0 or 1 in every set). The thesis says (4.1) comes from "
                "Table 1; it matches neither of the thesis's sets. The last set is Quanser's published IP02 cart "
                "with the extra weight and the 24-inch pendulum, taken as a point mass "
                "(conf/plant/cart_pendulum_quanser_ip02.yaml; sources in its comments and ambiguity A01): its "
                "Jacobian rounds to every printed entry. Quanser's own inertia Mp Lp²/12 = 7.88e-3 kg m² "
                "does not (tests/test_quanser_41.py)."))


def implied_parameters() -> dict[str, float]:
    """What (4.1)'s entries imply, from the structure of the Jacobian at the origin.

    With ``d0 = m M l^2 + J (m+M)``: ``B2 = (m l^2 + J)/d0``, ``B4 = m l/d0``,
    ``A23 = (m l)^2 g/d0``, ``A43 = (m+M) m g l/d0``, ``A22 = -(m l^2 + J) Beq/d0``,
    ``A24 = -m l Bp/d0``. Hence ``m+M = A43/(g B4)``, ``m l = A23/(g B4)``,
    ``m l^2 + J = B2 m l/B4``; given m, ``J = (m l^2 + J) - (m l)^2/m``.
    """
    g, A, B = APPENDIX_A["g"], PRINTED_A, PRINTED_B
    mu = A[3, 2] / (g * B[3, 0])
    ml = A[1, 2] / (g * B[3, 0])
    d0 = ml / B[3, 0]
    beta = B[1, 0] * d0
    m = APPENDIX_A["m"]
    return {"m+M": mu, "m l": ml, "d0": d0, "m l²+J": beta, "d0 check: (m+M)(m l²+J) − (m l)²": mu * beta - ml ** 2,
            "Beq from A22/B2": -A[1, 1] / B[1, 0], "Beq from A42/B4": -A[3, 1] / B[3, 0],
            "Bp from A24/B4": -A[1, 3] / B[3, 0],
            "l with m = 0.16985": ml / m, "M with m = 0.16985": mu - m, "J with m = 0.16985": beta - ml ** 2 / m,
            "smallest m for J ≥ 0": ml ** 2 / beta}


def implied_table(ctx) -> pd.DataFrame:
    sets = {n: plant_config(ctx, n)["params"] for n in SOURCE_SETS}

    def physical(p):
        return {"m+M": p["m"] + p["M"], "m l": p["m"] * p["l"], "m l²+J": p["m"] * p["l"] ** 2 + p["J"],
                "d0": p["m"] * p["M"] * p["l"] ** 2 + p["J"] * (p["m"] + p["M"]), "Beq from A22/B2": p["Beq"],
                "Beq from A42/B4": p["Beq"], "Bp from A24/B4": p["Bp"]}
    phys = {n: physical(p) for n, p in sets.items()}
    rows = [{"quantity": k, "implied by (4.1)": v, **{n: phys[n].get(k) for n in SOURCE_SETS}}
            for k, v in implied_parameters().items()]
    return pd.DataFrame(rows)


table(TableItem("implied_41", "cart", "What the printed (4.1) implies about the parameters", implied_table,
                "Read backwards from (4.1)'s entries (formulas in pipeline.report.tables.implied_parameters). With "
                "the thesis's pendulum mass m = 0.16985 kg the implied inertia J is negative: no physical parameter "
                "set with that mass gives (4.1). Quanser's IP02 + 24-inch pendulum with J = 0 (last column) "
                "sits on the implied values."))


# ---------------------------------------------------------------------------- LQR gains

def lqr_table(ctx) -> pd.DataFrame:
    ctrl = ctx.config(Run(("controller=lqr",)))["controller"]
    rows = []
    designs = [("printed (4.1)", "Appendix A", "printed")] + [(f"recomputed, {n}", n, "recomputed") for n in PLANTS]
    for label, set_name, which in designs:
        cfg, model = _model(ctx, set_name)
        d = lqr_design({**ctrl, "linear_model": which}, cfg, model)
        K = d["K"].ravel()
        row = {"design model": label, "Q": "diag(1, 1, 1, 1)", "R": float(d["R"][0, 0])}
        row.update({f"K{i + 1}": float(v) for i, v in enumerate(K)})
        row["slowest pole (design model) [1/s]"] = float(np.max(d["poles"].real))
        for n in PLANTS:
            c2, m2 = _model(ctx, n)
            A, B = linear_matrices(c2, m2, "recomputed", "plant.linear_model")
            row[f"slowest pole with this K on recomputed {n} [1/s]"] = max_real_closed(A, B, d["K"])
        rows.append(row)
    return pd.DataFrame(rows)


table(TableItem("lqr_gains", "cart", "LQR gains (Q = I₄, R = 1) from the printed and the recomputed matrices",
                lqr_table,
                "u = −K x (Appendix B; python-control lqr). Figs 6–8 use the first row, as the thesis did. The last "
                "columns apply each K to the linearizations recomputed from the two parameter sets."))


# ---------------------------------------------------------------------------- c1 boundary, sweeps

#: the loops whose c1 boundary the table gives: (parameter set, actuator, overrides)
C1_LOOPS = (("Appendix A", "ideal force", ()), ("Table 1", "ideal force", ("plant=cart_pendulum_table1",)),
            ("Appendix A", "DC motor (code Q)", ("actuator=dc_motor_lqr",)))


def c1_table(ctx) -> pd.DataFrame:
    from pipeline.analysis import io_lyapunov as io
    from pipeline.analysis import stability as an
    from pipeline.report.claims import FIG, boundary

    rows = []
    for name, actuator, plant in C1_LOOPS:
        b = boundary(ctx, "controller.c1", plant=plant)
        base = [f"scenario={FIG[11]}", *plant]
        probe_at = (40, 44, 80, 84, 85, 90)
        probes = ctx.memo("c1_probes", {"base": base, "config": ctx.config_hash(Run(tuple(base))),
                                        "probes": list(probe_at)},
                          lambda: {str(c): an.max_real_pole([*base, f"controller.c1={c}"], compose_run) for c in probe_at})
        cfg = ctx.config(Run(tuple(base)))
        rh = (io.c1_boundary_routh_hurwitz(cfg["plant"]["params"], cfg["controller"])["c1"]
              if actuator == "ideal force" else None)
        rows.append({"parameter set": name, "actuator": actuator, "c1 boundary": b["boundary"],
                     "c1 boundary, Routh–Hurwitz closed form": rh, "stable": b["stable_side"],
                     **{f"largest Re(pole) at c1 = {c} [1/s]": v for c, v in probes.items()}})
    return pd.DataFrame(rows)


table(TableItem("c1_boundary", "cart", "c1 stability boundary of (4.19) (k3 = 90, k4 = 16, c2 = 1, c3 = 15)",
                c1_table, "Closed loop linearized at the origin as simulated (pipeline.sim.linearization.closed_loop_poles); "
                          "the boundary is bisected to 1e-4 relative. The Routh–Hurwitz column is the closed form of "
                          "pipeline.analysis.io_lyapunov (the smallest positive root of the quartic's Δ3, a quadratic in "
                          "c1) on the force-input loop; it has no motor. With the DC motor in the loop (6 states) the "
                          "boundary is about half the thesis's 84: the thesis's 'para c1 > 84, o sistema começa a "
                          "oscilar de forma crescente' fits the ideal-force loop only.", digits=5))


def sweeps_table(ctx) -> pd.DataFrame:
    from pipeline.report.claims import OVERSHOOT_FLOOR_M, SWEEPS, counted, sweep_runs

    over = f"cart overshoot [m] (< {OVERSHOOT_FLOOR_M * 1000:g} mm: 0)"
    rows = []
    for key, (_param, *_rest) in SWEEPS.items():
        for run, value in zip(sweep_runs(key), SWEEPS[key][2]):
            res = ctx.result(run)
            m = res.metrics
            rows.append({"gain swept": key, "value": value, "scenario": _rest[0], "outcome": res.outcome,
                         "pendulum settling time [s]": m.get("settling_time_theta"),
                         "cart settling time [s]": m.get("settling_time_x"),
                         over: counted("overshoot_x", m.get("overshoot_x")),
                         "largest θ [deg]": m.get("peak_abs_theta_deg")})
    df = pd.DataFrame(rows)
    df["scenario"] = df["scenario"].map(lambda n: f"Fig. {n}")
    return df


table(TableItem("tuning_sweeps", "cart", "Tuning sweeps (one gain at a time, the others nominal)", sweeps_table,
                "The runs behind claims T2–T6; '—': not settled within the horizon, or the run did not hold. An "
                "overshoot below the floor of conf/report/tuning.yaml (overshoot_floor_m) is shown, and counted, as "
                "0: the integrator's residue of a monotone approach (1e-11–1e-7 m), not an overshoot; the value as "
                "measured is in each run's metrics.json."))
