"""Report items: the energy swing-up of Åström & Furuta (2000) on the ideal pendulum, against the
paper's one-swing bound n = 4/3 (pipeline/analysis/swing_up.py, conf/report/swing_up.yaml)."""
from __future__ import annotations

import pandas as pd

from pipeline.analysis.swing_up import one_swing_boundary, staircase
from pipeline.plots.swing_up import staircase_plot
from pipeline.report import registry as reg
from pipeline.setup.config import report_settings

SETTINGS = report_settings("swing_up")


def _compute() -> dict:
    """The staircase and the bisected boundary: the figure and the table both show them."""
    d = staircase(SETTINGS)
    return {"n": d["n"].tolist(), "swings": [None if pd.isna(v) else int(v) for v in d["swings"]],
            "boundary": one_swing_boundary(SETTINGS)}


_data = reg.computation("swing_up", _compute, cost=4.0)


def _table(ctx) -> pd.DataFrame:
    b = _data(ctx)["boundary"]
    return pd.DataFrame([{"quantity": "smallest n with one swing", "paper": 4.0 / 3.0, "computed": b,
                          "difference": b - 4.0 / 3.0, "bisection tolerance": SETTINGS["boundary"]["tol"]}])


_NOTE = ("The ideal pendulum J_p θ̈ − m g l sin θ + m u l cos θ = 0 driven by its pivot's acceleration u, "
         "u = sat_{n g}(k (E − E0) sign(θ̇ cos θ)) with the energy normalized by m g l (hanging −2, upright 0), "
         f"k = {SETTINGS['k']:g}, from hanging at rest (sign(0) taken as +1). A swing ends where θ̇ reverses. "
         "Åström & Furuta's result: one swing suffices for n ≥ 4/3. docs/swing-up.md.")

reg.figure(reg.FigureItem("swing_up_staircase", "beyond", "Energy swing-up: swings against the bound n g", {},
                          staircase_plot, data=_data, caption=_NOTE))
reg.table(reg.TableItem("swing_up_boundary", "beyond", "Energy swing-up: the one-swing boundary against the paper's 4/3",
                        _table, digits=6, note=_NOTE))
