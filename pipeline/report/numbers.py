"""How the report prints a number: one formatter for every table, claim check and summary cell.

Significant digits by quantity kind (``conf/report/format.yaml``: a default, and kinds picked
by a piece of the column header), at most ``scientific_digits`` in scientific notation; counts
print as integers, whatever dtype pandas gave them (a column of counts that held a gap is float64:
132.0 is the count 132). Full precision stays in the CSV files.
"""
from __future__ import annotations

import functools
import math
from numbers import Integral, Real

import numpy as np
import pandas as pd

from pipeline.setup.config import report_settings

MISSING = "—"


@functools.cache
def settings() -> dict:
    return report_settings("format")


def digits_for(column: str | None = None, digits: int | None = None) -> int:
    """Significant digits of a value in ``column``: ``digits`` if given, else the column's kind, else
    the default."""
    if digits is not None:
        return int(digits)
    s = settings()
    for kind in s.get("kinds") or []:
        if column is not None and kind["match"] in str(column):
            return int(kind["digits"])
    return int(s["significant_digits"])


def is_missing(v) -> bool:
    """None, NaN or pandas' NA."""
    if v is None or v is pd.NA:
        return True
    return isinstance(v, (float, np.floating)) and math.isnan(float(v))


def format_number(v, digits: int | None = None, column: str | None = None) -> str:
    """``v`` as shown: '—' when missing, yes/no for a boolean, an integer for a count (any
    integral number), else ``digits`` significant figures (no float repr noise)."""
    if is_missing(v):
        return MISSING
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, Integral):
        return str(int(v))
    if isinstance(v, Real):
        x = float(v)
        if math.isinf(x):
            return "∞" if x > 0 else "−∞"
        n = digits_for(column, digits)
        if 10 ** n <= abs(x) < 1e15:  # a large value (a count of runs, a time in s): whole units, no exponent
            return str(round(x))
        shown = f"{x:.{n}g}"
        if "e" in shown:   # a residual or a difference: its leading digits are what is read (format.yaml)
            shown = f"{x:.{min(n, int(settings()['scientific_digits']))}g}"
        elif float(shown).is_integer():
            return str(int(float(shown)))
        return shown
    return str(v)


def _integral_column(s: pd.Series) -> bool:
    """A float column that holds counts: every present value integral (e.g. outcome counts after a gap
    was filled with 0)."""
    vals = pd.to_numeric(s, errors="coerce").dropna()
    return (s.dtype.kind == "f" and len(vals) > 0 and bool(np.all(np.isfinite(vals)))
            and bool(np.all(vals == np.round(vals))) and bool(np.all(np.abs(vals) < 2 ** 53)))


def format_frame(df: pd.DataFrame, digits: int | None = None, zero_below: float | None | str = "default",
                 counts: tuple[str, ...] = ()) -> pd.DataFrame:
    """Every cell of ``df`` as display text. ``digits``: the table's significant digits (else by the
    column's kind); ``zero_below``: magnitudes under it print as 0 (``"default"``: format.yaml's);
    ``counts``: columns that are counts (also found on their own: float columns of integral values)."""
    floor = settings().get("zero_below") if zero_below == "default" else zero_below
    out = {}
    for col in df.columns:
        s = df[col]
        as_count = col in counts or _integral_column(s)

        def cell(v, col=col, as_count=as_count):
            if as_count and isinstance(v, Real) and not isinstance(v, (bool, np.bool_)) and not is_missing(v):
                return str(int(round(float(v))))
            if (floor is not None and isinstance(v, Real) and not isinstance(v, (bool, np.bool_, Integral))
                    and not is_missing(v) and abs(float(v)) < floor):
                return "0"
            return format_number(v, digits, col)
        out[col] = [cell(v) for v in s.tolist()]
    return pd.DataFrame(out, columns=df.columns)
