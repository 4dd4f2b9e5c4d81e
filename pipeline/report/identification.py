"""Report items: the thesis's Beq and Bp identified back from a simulated experiment
(pipeline/analysis/identification.py, conf/identify.yaml's ``check``, docs/identification.md)."""
from __future__ import annotations

import pandas as pd

from pipeline.analysis.identification import identify, simulated_experiment
from pipeline.plots.identification import residuals_plot
from pipeline.report import registry as reg
from pipeline.setup.config import conf_settings

CONF = conf_settings("identify.yaml")


def _compute() -> dict:
    """The table and the figure both show it."""
    s, c = CONF["identify"], CONF["check"]
    return identify(simulated_experiment(s, c["truth"], c["noise"], c["seed"]), s)


_identified = reg.computation("identification", _compute, cost=8.0)


def _table(ctx) -> pd.DataFrame:
    out, c = _identified(ctx), CONF["check"]
    rows = []
    for k, truth in c["truth"].items():
        p = out["params"][k]
        lo, hi = p["within_3_se"]
        rows.append({"parameter": k, "simulated with": truth, "fit started at": out["start"][k],
                     "identified": p["value"], "standard error": p["standard_error"],
                     "relative error": (p["value"] - truth) / truth, "bound": c["bounds"][k],
                     "truth within ±3 s.e.": lo <= truth <= hi})
    return pd.DataFrame(rows)


_NOTE = (f"Fig. 5's release (open loop, θ0 = 5°) simulated with the values in the first column, Gaussian noise of "
         f"{CONF['check']['noise']['x']:g} m on x and {CONF['check']['noise']['theta']:g} rad on θ added (seed "
         f"{CONF['check']['seed']}), then fitted by `pendulum-repro identify` from the thesis's values: simulation-error "
         "least squares (scipy least_squares, the compiled engine), the start x0, θ0 fitted with them; standard errors "
         "from the Jacobian, s² (JᵀJ)⁻¹. conf/identify.yaml, docs/identification.md.")

reg.table(reg.TableItem("identification", "beyond", "Friction identified from a simulated release", _table, digits=4,
                        note=_NOTE))
reg.figure(reg.FigureItem("identification_residuals", "beyond", "Identification residuals: simulated − measured", {},
                          residuals_plot, data=_identified, caption=_NOTE))
