"""The headline table (``id="summary"``, first on the page): each row reads its numbers from
the report's own built claims and tables (``conf/report/summary.yaml``), and its verdict by the
rule the row names. No number of the pipeline is typed here or in the config; nothing is computed
but counts, maxima and comparisons of what the claims and tables already hold.
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from pipeline.report.numbers import format_number
from pipeline.setup.config import report_settings

VERDICT_WORDS = ("reproduced", "partly", "not reproduced")
RULES = {
    "claims": "the listed claims' verdicts combined (all reproduced → reproduced, none → not reproduced, "
              "else partly)",
    "checks": "the named check in each listed claim (all pass → reproduced, none → not reproduced, else partly)",
    "fraction_true": "all entries true → reproduced, none → not reproduced, else partly",
    "all_true": "all entries true → reproduced, else not reproduced",
    "at_most": "every value ≤ the source's → reproduced, none → not reproduced, else partly",
    "below_zero": "the largest real part < 0 (a stable loop) → reproduced, else not reproduced",
    "source_set": "the source's own parameter set matches every entry → reproduced; another set does → partly "
                  "(the numbers are reproduced, not their stated origin); none → not reproduced",
    "none": "beyond the source: no verdict",
}


class NotBuilt(KeyError):
    """A claim or table the row reads is not part of this build (a partial build): the row is
    shown as such, not counted a failure."""


def _combine(flags: list[bool]) -> str:
    if flags and all(flags):
        return "reproduced"
    return "not reproduced" if not any(flags) else "partly"


class Results:
    """The built claims (by id) and tables (read back from their CSVs, full precision)."""

    def __init__(self, claims: list[dict], tables: dict[str, dict], out: Path):
        self.claims = {c["id"]: c for c in claims}
        self.tables, self.out, self._frames = tables, Path(out), {}

    def frame(self, tid: str, where: dict | None = None) -> pd.DataFrame:
        if tid not in self.tables:
            raise NotBuilt(f"table {tid} is not in this build")
        t = self.tables[tid]
        if t.get("error"):
            raise RuntimeError(f"table {tid} failed: {t['error']}")
        if tid not in self._frames:
            self._frames[tid] = pd.read_csv(self.out / t["csv"])
        df = self._frames[tid]
        for col, v in (where or {}).items():
            df = df[df[col].astype(str) == str(v)]
        if df.empty:
            raise KeyError(f"table {tid}: no row with {where}")
        return df

    def claim(self, cid: str) -> dict:
        if cid not in self.claims:
            raise NotBuilt(f"claim {cid} is not in this build")
        return self.claims[cid]

    def check(self, cid: str, name: str) -> dict:
        c = self.claim(cid)
        for k in c.get("checks") or []:
            if k["name"] == name:
                return k
        raise KeyError(f"claim {cid}: no check {name!r} ({c.get('verdict')})")


def _fmt(v, digits: int | None) -> str:
    """The report's one number formatter (pipeline.report.numbers); text that is a number is read as one."""
    if isinstance(v, str):
        try:
            v = float(v)
        except ValueError:
            return v
    return format_number(v, digits)


def _bool_col(s: pd.Series) -> pd.Series:
    return s.map(lambda v: v if isinstance(v, bool) else str(v).strip().lower() == "true")


def read(res: Results, spec: dict) -> str:
    """One reader of ``conf/report/summary.yaml`` as display text."""
    if "text" in spec:
        return spec["text"]
    label, fmt = spec.get("label", ""), spec.get("digits")
    if "claim" in spec:
        value = _fmt(res.check(spec["claim"], spec["check"])["value"], fmt)
    else:
        df = res.frame(spec["table"], spec.get("where"))
        if "count_true" in spec:
            b = _bool_col(df[spec["count_true"]])
            value = f"{int(b.sum())} of {len(b)}"
        elif "max_abs" in spec:
            value = _fmt(df[spec["max_abs"]].abs().max(), fmt)
        elif "columns" in spec:
            row = df.iloc[0]
            value = "[" + ", ".join(_fmt(row[c], fmt) for c in spec["columns"]) + "]"
        else:
            vals = df[spec["column"]]
            if "label_column" in spec:
                value = "; ".join(f"{lab} {_fmt(v, fmt)}" for lab, v in zip(df[spec["label_column"]], vals))
            else:
                value = ", ".join(_fmt(v, fmt) for v in vals)
    return f"{label}: {value}" if label else value


def verdict(res: Results, rule: dict) -> tuple[str, str, str]:
    """``(verdict, rule text, what the row applies it to)`` of one row: the rule's text is one
    footnote for every row of its kind (:data:`RULES`), the row's own claims, check or threshold
    the third."""
    kind = rule["rule"]
    if kind == "none":
        return "—", RULES[kind], ""
    if kind == "claims":
        vs = [res.claim(c)["verdict"] for c in rule["claims"]]
        v = vs[0] if len(set(vs)) == 1 else _combine([x == "reproduced" for x in vs])
        return v, RULES[kind], ", ".join(rule["claims"])
    if kind == "checks":
        parts = []
        for side in ("ideal", "motor"):
            if rule.get(side):
                flags = [bool(res.check(c, rule["check"])["passed"]) for c in rule[side]]
                parts.append(f"{_combine(flags)} ({'ideal force' if side == 'ideal' else 'motor'})")
        return "; ".join(parts), RULES[kind], f"'{rule['check']}'"
    if kind == "source_set":
        df = res.frame(rule["table"])
        if _bool_col(df[rule["source_column"]]).all():
            return "reproduced", RULES[kind], ""
        others = [c for c in rule["other_columns"] if _bool_col(df[c]).all()]
        return ("partly" if others else "not reproduced"), RULES[kind], ""
    df = res.frame(rule["table"], rule.get("where"))
    col = df[rule["column"]]
    side = f" ({rule['side']})" if rule.get("side") else ""
    if kind in ("fraction_true", "all_true"):
        flags = list(_bool_col(col))
        v = _combine(flags) if kind == "fraction_true" else ("reproduced" if all(flags) else "not reproduced")
        return v + side, RULES[kind], ""
    if kind == "at_most":
        flags = [bool(x <= rule["threshold"]) for x in pd.to_numeric(col)]
        return _combine(flags) + side, RULES[kind], f"the source's value: {rule['threshold']:g}"
    if kind == "below_zero":
        return ("reproduced" if float(col.max()) < 0 else "not reproduced") + side, RULES[kind], ""
    raise ValueError(f"conf/report/summary.yaml: unknown verdict rule {kind!r}")


def headline(claims: list[dict], tables: dict[str, dict], out: Path) -> dict:
    """``{"rows": [...], "errors": [...]}``: every row of ``conf/report/summary.yaml``; a row that
    cannot be read shows its error in place."""
    res = Results(claims, tables, out)
    rows, errors = [], []
    for spec in report_settings("summary")["rows"]:
        row = {"result": spec["result"], "link": spec["link"], "source": spec["source"], "error": None, "basis": ""}
        try:
            row["ideal"] = [read(res, r) for r in spec.get("ideal") or []]
            row["motor"] = [read(res, r) for r in spec.get("motor") or []]
            row["verdict"], row["rule"], row["basis"] = verdict(res, spec["verdict"])
        except NotBuilt as exc:
            row.update(ideal=[], motor=[], verdict="—", rule="", error=f"not built: {exc.args[0]}")
        except Exception as exc:  # reported in the row, the build goes on
            row.update(ideal=[], motor=[], verdict="failed", rule="", error=f"{type(exc).__name__}: {exc}")
            errors.append(f"summary row {spec['result']!r}: {row['error']}")
        rows.append(row)
    return {"rows": rows, "errors": errors}


def _peaks(res: Results, cids: tuple[str, ...]) -> list[float]:
    name = "peaks at the reference changes ≈ ±15° (deg)"
    return [float(v) for c in cids for v in str(res.check(c, name)["value"]).split(",")]


def story(claims: list[dict], tables: dict[str, dict], out: Path) -> list[str]:
    """The first screen in prose: what was reproduced, and the findings that matter most, each sentence read
    from the built claims and tables (a sentence whose source is not in this build is left out)."""
    res = Results(claims, tables, out)
    verdicts = [c["verdict"] for c in claims]
    said = [f"Of the {len(verdicts)} statements of the thesis a simulation can check, "
            f"{verdicts.count('reproduced')} are reproduced, {verdicts.count('partly')} partly and "
            f"{verdicts.count('not reproduced')} not (the claims sections; the summary table below groups them)."]

    def sentence(make):
        try:
            said.append(make())
        except (KeyError, ValueError, RuntimeError):  # a partial build, or a claim that failed: left out
            pass

    def linear_model():
        df = res.frame("matrices_41")
        n = len(df)
        t1 = int(_bool_col(df["Table 1 rounds to printed (3 s.f.)"]).sum())
        q = int(_bool_col(df["Quanser IP02+weight, LONG_24IN, J = 0 rounds to printed (3 s.f.)"]).sum())
        return (f"The linear model (4.1), which the thesis says it computed from its Table 1, matches {t1} of Table 1's "
                f"{n} entries but {q} of {n} of Quanser's published IP02 cart with the 24-inch pendulum and no "
                "pendulum inertia — most likely what the thesis used (A01).")

    def peaks_and_c1():
        ideal, motor = _peaks(res, ("C12", "C13")), _peaks(res, ("C12m", "C13m"))
        c1 = res.frame("c1_boundary", {"parameter set": "Appendix A"}).set_index("actuator")["c1 boundary"]
        return (f"The ±15° peaks of Figs 12–13 appear only with the DC motor in the loop ({min(motor):.1f}–"
                f"{max(motor):.1f}°; {min(ideal):.1f}–{max(ideal):.1f}° with the ideal force), but the motor also "
                f"moves the c1 stability limit from {c1['ideal force']:.4g} to {c1['DC motor (code Q)']:.4g}, so the "
                "thesis's 'c1 > 84' fits only the ideal force: no single loop configuration reproduces both (the "
                "consistency table).")

    def law():
        df = res.frame("law_419")
        k = df.iloc[0]
        gains = ", ".join(f"{float(k[c]):.2f}" for c in df.columns[1:5])
        return ("The law (4.19) the thesis simulates is not the input–output linearization it derives: it subtracts "
                f"ν3, the pendulum keeps gravity and the cart's error, near the origin it is the state feedback "
                f"K_eq = [{gains}], and its Lyapunov function rises (section 'The law (4.19) itself').")

    def supply():
        from pipeline.report.motor import SUPPLY_V

        df = res.frame("min_supply_voltage", {"actuator": "dc_motor_lqr"})
        v = pd.to_numeric(df["holds at [V]"])
        return (f"With Appendix A's motor in the loop each scenario needs a supply of {v.min():.3g}–{v.max():.3g} V; "
                f"the thesis states none (the report compares with an assumed {SUPPLY_V:g} V).")

    def regions():
        from pipeline.report.motor import SUPPLY_V

        # the rows by roa_summary's "bounded by" (the words conf/report/summary.yaml selects by too)
        rows = [res.frame("roa_summary", w).iloc[0] for w in (
            {"loop": "cart io_lyapunov"}, {"bounded by": "force (ideal, clipped)"},
            {"bounded by": "supply voltage (DC motor)"})]
        at_rest = [float(r["largest recovered angle at rest (± deg)"]) for r in rows]
        return (f"Bounded as a real cart is, (4.19) catches far less: from rest it recovers up to ±{at_rest[0]:.3g}° "
                f"with the thesis's unbounded ideal force, ±{at_rest[1]:.3g}° with that force clipped to "
                f"{rows[1]['bound']} (what Appendix A's motor gives at stall from the assumed {SUPPLY_V:g} V), and "
                f"±{at_rest[2]:.3g}° through the motor itself (the regions of attraction).")

    for make in (linear_model, peaks_and_c1, law, supply, regions):
        sentence(make)
    return said
