"""The law (4.19) itself: what it does to the loop near the origin, in closed form
(:mod:`pipeline.analysis.io_lyapunov`): its equivalent gain beside the LQR gain, the linearized loop's
poles, the c1 boundary by Routh–Hurwitz (table 'c1_boundary'), and the Lyapunov function (4.12) along
Figs 9 and 11, which (4.15) says never rises.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.analysis import io_lyapunov as io
from pipeline.analysis.poles import closed_poles
from pipeline.plots.linear import lyapunov_plot
from pipeline.report.claims import R
from pipeline.report.motor import law_419
from pipeline.report.registry import FigureItem, Section, TableItem, figure, section, table
from pipeline.store.runs import Run

GAIN_COLUMNS = ("on e1 = x − x_ref [N/m]", "on ẋ [N s/m]", "on θ [N/rad]", "on θ̇ [N s/rad]")


def _poles_words(p) -> str:
    p = sorted(np.asarray(p, complex), key=lambda z: (z.real, z.imag))
    return ", ".join(f"{z.real:.3g}" + (f" {'+' if z.imag > 0 else '−'} {abs(z.imag):.3g}j" if abs(z.imag) > 1e-9 else "")
                     for z in p)


def gains_table(ctx) -> pd.DataFrame:
    from pipeline.model.controllers import lqr_design
    from pipeline.model.plants import build_model, linear_matrices

    d = law_419(ctx, 9)
    rows = [{"law": "(4.19) at the origin, K_eq (closed form)", **dict(zip(GAIN_COLUMNS, d["K_eq"])),
             "closed-loop poles, linearized [1/s]": _poles_words(d["poles"])}]
    lqr_cfg = ctx.config(Run(("controller=lqr",)))
    model = build_model(lqr_cfg["plant"])
    K = lqr_design(lqr_cfg["controller"], lqr_cfg["plant"], model)["K"]
    A, B = linear_matrices(lqr_cfg["plant"], model, "recomputed", "plant.linear_model")
    rows.append({"law": "LQR, Appendix B (printed (4.1), Q = I₄, R = 1)", **dict(zip(GAIN_COLUMNS, np.ravel(K))),
                 "closed-loop poles, linearized [1/s]": _poles_words(closed_poles(A, B, K)) + " (on the Jacobian)"})
    return pd.DataFrame(rows)


def lyapunov_data(ctx) -> dict:
    curves = {}
    for n in (9, 11):
        res = ctx.result(R(n))
        df, ctrl = res.trajectory, ctx.config(R(n))["controller"]
        v = io.lyapunov_v(df["x"] - df["x_ref"], df["x_dot"], ctrl["c1"], ctrl["c2"])
        rise = io.lyapunov_rise(df["t"], v)
        curves[f"Fig. {n}"] = {"t": df["t"].tolist(), "V": np.asarray(v).tolist(), **rise}
    return {"curves": curves}


section(Section(
    "law419", "The law (4.19) itself", "tables",
    "(4.10) adds ν3 to the linearizing input; (4.19) subtracts it, since (4.18) 'elimina o sinal de controle ν'. "
    "Substituting (4.17): u' = 2 (ν − f4)/g4 + f2/g2 + (c1 e1 + c3 x2)/(c2 g2), so θ̈ = 2ν − (m g l sin θ − Bp θ̇)/"
    "(m l² + J) + (m l cos θ/(m l² + J)) (c1 e1 + c3 x2)/c2 and ẍ = 2 f2 + 2 (g2/g4)(ν − f4) + (c1 e1 + c3 x2)/c2 "
    "(pipeline/analysis/io_lyapunov.py). It is not input–output linearizing: the angle keeps gravity and the cart's "
    "error, ν enters doubled. And the cart gets +(c1 e1 + c3 x2)/c2 where (4.16) asks for −(c1 e1 + c3 x2)/c2, so "
    "V̇ = −c3 x2² (4.15) does not hold along its trajectories (figure 'lyapunov_v'). Near the origin the law is a "
    "linear state feedback; its gain and the loop's poles are beside the LQR's below; the c1 boundary by "
    "Routh–Hurwitz, in closed form, is in table 'c1_boundary'."))
section(Section("law419", "The law (4.19): V(t) along Figs 9 and 11", "figures"))

table(TableItem(
    "law_419", "law419", "(4.19)'s equivalent gain at the origin beside the LQR gain (u = −K [e1, ẋ, θ, θ̇])",
    gains_table,
    "K_eq: the closed form of pipeline.analysis.io_lyapunov.equivalent_gain (Appendix A parameters, k3 = 90, k4 = 16, "
    "c1 = 10, c2 = 1, c3 = 15), tested equal to the controller's code differentiated at the origin. Its e1 and ẋ "
    "gains are negative: on its own the law pushes the cart away from the reference, and only the coupling through "
    "the pendulum brings it back (the slow pair). The LQR row is Figs 6–8's K (table 'lqr_gains') on the Jacobian "
    "of Appendix A.", runs=(R(9), R(11))))

figure(FigureItem(
    "lyapunov_v", "law419", "(4.12)'s V = c1 e1²/2 + c2 ẋ²/2 along Figs 9 and 11: it rises", runs={},
    plot=lyapunov_plot, data=lyapunov_data,
    caption="(4.15) would make V̇ = −c3 ẋ² ≤ 0, so V never rises; with (4.19) it does (marked: the largest rise). "
            "Computed from the saved trajectories of fig09 and fig11 (e1 = x − x_ref, x2d = 0)."))
