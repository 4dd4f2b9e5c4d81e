"""Report item: the equations of motion derived by machine against the hand-typed ones
(:mod:`pipeline.analysis.symbolic`, settings in ``conf/report/symbolic.yaml``)."""
from __future__ import annotations

import pandas as pd

from pipeline.analysis.symbolic import symbolic_check
from pipeline.model.plants import build_model
from pipeline.report import registry as reg
from pipeline.setup.config import compose, report_settings

SETTINGS = report_settings("symbolic")


def _params(overrides):
    return build_model(compose(list(overrides))["plant"]).params


def _table(ctx) -> pd.DataFrame:
    rows = _checked(ctx)
    if rows is None:
        return pd.DataFrame([{"equation": "all", "comparison": "not run: sympy (the `test` extra) is not installed",
                              "states": 0, "largest relative error": float("nan")}])
    out = pd.DataFrame(rows)
    out["within bound"] = out["largest relative error"] <= SETTINGS["max_relative_error"]
    return out


def _has_sympy() -> bool:
    """sympy is the test extra's: the installed wheel's core has none."""
    import importlib.util

    return importlib.util.find_spec("sympy") is not None


def _compute() -> list[dict] | None:
    """The check's rows; None without sympy."""
    if not _has_sympy():
        return None
    s = SETTINGS
    return symbolic_check(_params(s["cart"]["overrides"]), _params(s["two_wheel"]["overrides"]), s["states"], s["seed"],
                          {"cart": s["cart"]["box"], "two_wheel": s["two_wheel"]["box"]}).to_dict("records")


# keyed on sympy's presence: a "not run" stored without it is not read back once it is installed
_checked = reg.computation("symbolic_check", _compute, cost=3.0, depends=_has_sympy)


reg.table(reg.TableItem(
    "symbolic_check", "beyond", "Equations of motion derived by machine (sympy) against the model's own",
    _table, digits=2, zero_below=None,
    note="Accelerations from each Lagrangian, differentiated by sympy and evaluated in extended precision, against the "
         "hand-typed model functions that every engine runs, at random states and inputs (conf/report/symbolic.yaml). "
         "Relative error: |derived − typed| / max(|derived|, |typed|, Σ|terms|/|denominator|), the last being the size "
         "of what a near-zero acceleration cancels from. Rocha (2019) starts from torque equations (1)–(2) and states no "
         "Lagrangian; the one used is the NXTway-GS robot's (Yamamoto 2008), with (3)–(4) as its generalized forces. "
         "docs/symbolic.md."))
