"""The report's presentation: the one number formatter, the table of contents, collapsible
commands, anchors that work in both pages, and the rules of the rewritten claims (T3, C06)."""
from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from pipeline.report import claims as cl
from pipeline.report import registry as reg
from pipeline.report import report as rp
from pipeline.report.numbers import format_frame, format_number, settings

# ---------------------------------------------------------------------------- numbers


def test_format_number_significant_digits_counts_and_missing():
    assert format_number(73.11999999999999) == "73.12"        # 100 * 0.7312: no float repr
    assert format_number(73.11999999999999, column="recovered (%)") == "73.1"   # a share: 3 digits
    assert format_number(15.528962213879188, column="holds at [V]") == "15.53"
    assert format_number(132) == "132" and format_number(np.int64(12002)) == "12002"
    assert format_number(12002.0) == "12002"                   # not 1.2e+04
    assert format_number(None) == "—" and format_number(float("nan")) == "—"
    assert format_number(True) == "yes" and format_number(np.bool_(False)) == "no"
    assert format_number(4.027e-08) == "4.03e-08"              # a small value keeps its exponent, 3 digits
    # issue 23's example, Table 1 − Appendix A for J at the params table's 6 digits: not -3.40006e-05
    assert format_number(-3.40006e-05, digits=6) == "-3.4e-05"
    assert format_number(8.8098e-05, digits=6) == "8.81e-05" and format_number(0.56755, digits=6) == "0.56755"
    assert format_number(2.5e-05, digits=2) == "2.5e-05"       # fewer digits asked: fewer given
    assert format_number("ok") == "ok"


def test_format_frame_prints_counts_as_ints_and_solver_zeros_as_zero():
    df = pd.DataFrame({"outcome fallen": [132, np.nan], "value": [0.1 + 0.2, 1.5e-15], "name": ["a", "b"]})
    df["outcome fallen"] = df["outcome fallen"].fillna(0)   # float64 now: 132.0, 0.0
    shown = format_frame(df)
    assert shown["outcome fallen"].tolist() == ["132", "0"]
    assert shown["value"].tolist() == ["0.3", "0"]            # 1.5e-15 < format.yaml's zero_below
    assert settings()["zero_below"] > 1.5e-15
    assert format_frame(df, zero_below=None)["value"].tolist() == ["0.3", "1.5e-15"]
    assert shown["name"].tolist() == ["a", "b"]


# ---------------------------------------------------------------------------- T3 and C06 rules

def _t3_like(monkeypatch, raw, side):
    """The k4 sweep's rule on given numbers (grid and nominal of conf/report/tuning.yaml)."""
    grid = cl.SWEEPS["k4"][2]
    data = {"param": "k4", "grid": grid, "metric": "overshoot_x", "raw": raw,
            "values": [cl.counted("overshoot_x", v) for v in raw], "floor": cl.OVERSHOOT_FLOOR_M,
            "side": side, "outcomes": ["ok"] * len(grid), "ylabel": "cart overshoot [m]", "nominal": 16.0,
            "scenario": "fig09"}
    monkeypatch.setattr(cl, "sweep_data", lambda ctx, key: data)
    return cl._sweep_verdict(None, "k4")


def test_t3_solver_zeros_are_no_overshoot_and_no_trend_is_claimed(monkeypatch):
    # an overshoot only at the largest gain, integrator residue elsewhere; peak θ falls monotonically
    raw = [8.8e-05, 2.9e-05, 4.0e-08, 2.6e-11, 1.6e-11, 0.0205]
    side = [6.39, 5.48, 4.34, 3.35, 2.94, 2.26]
    v = _t3_like(monkeypatch, raw, side)
    checks = {c.name: c for c in v.checks}
    assert not checks["monotone trend (Spearman ρ)"].passed
    assert v.verdict == "partly"
    assert "no monotone trend with k4" in v.summary and "falls with k4 (" not in v.summary.split(".")[0]
    assert "0 (< 1 mm)" in v.summary                        # the residue is shown as none, with the floor
    assert "peak |θ|: falls with k4" in v.summary and "6.4° at k4 = 10" in v.summary


def test_sweep_rule_still_finds_a_monotone_overshoot(monkeypatch):
    v = _t3_like(monkeypatch, [0.0, 0.004, 0.01, 0.02, 0.03, 0.05], [5.0] * 6)
    assert v.verdict == "reproduced" and "cart overshoot [m]: rises with k4" in v.summary
    assert "peak |θ|" not in v.summary                      # a constant side quantity is not reported


class _Ctx:
    def __init__(self, settle_x):
        t = np.linspace(0.0, 30.0, 3001)
        x = 0.1 * t * np.exp(-t / 3.0)                      # out and back, no crossing
        th = np.radians(5.0) * np.exp(-t / 0.3)
        self.res = SimpleNamespace(ok=True, error=None, trajectory=pd.DataFrame({"t": t, "x": x, "theta": th}),
                                   metrics={"settling_time_x": settle_x, "settling_time_theta": 1.0})

    def result(self, run):
        return self.res


@pytest.mark.parametrize("settle_x, verdict", [(17.95, "partly"), (4.0, "reproduced")])
def test_c06_tests_rapidamente_by_the_stated_threshold(settle_x, verdict):
    v = cl._lqr_case(_Ctx(settle_x), 6)
    rapid = next(c for c in v.checks if c.name.startswith("cart returns rapidly"))
    assert rapid.passed is (settle_x <= cl.CHOICES["rapid_return_s"])
    assert "a choice" in rapid.criterion
    assert v.verdict == verdict


def test_noise_thresholds_are_stated_as_choices():
    for key in ("small_tracking_rms_m", "small_angle_rms_deg", "rapid_return_s"):
        assert cl.CHOICES[key] > 0
    import inspect
    src = inspect.getsource(cl.verdict_noise)
    assert src.count("a choice") >= 2


# ---------------------------------------------------------------------------- rendered pages

class _Page(HTMLParser):
    """ids, links, the TOC's links, <code> text with whether it sits inside <details>, table cells."""

    def __init__(self):
        super().__init__()
        self.ids, self.links, self.toc, self.codes, self.cells = [], [], [], [], []
        self._details = self._nav = 0
        self._code = self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.append(a["id"])
        if tag == "details":
            self._details += 1
        if tag == "nav" and a.get("id") == "toc":
            self._nav += 1
        href = a.get("href", "")
        if tag == "a" and "#" in href and re.fullmatch(r"([\w.-]+\.html)?#[^#]+", href):
            target = href.split("#", 1)[1]
            self.links.append((href.split("#", 1)[0], target))
            if self._nav:
                self.toc.append(target)
        if tag == "code":
            self._code = ["", self._details > 0]
        if tag == "td":
            self._cell = ""

    def handle_endtag(self, tag):
        if tag == "details":
            self._details -= 1
        if tag == "nav" and self._nav:
            self._nav -= 1
        if tag == "code" and self._code is not None:
            self.codes.append(tuple(self._code))
            self._code = None
        if tag == "td" and self._cell is not None:
            self.cells.append(self._cell)
            self._cell = None

    def handle_data(self, data):
        if self._code is not None:
            self._code[0] += data
        if self._cell is not None:
            self._cell += data


@pytest.fixture(scope="module")
def small_build(tmp_path_factory):
    rp.load_items()
    figs = {f.id: f for f in reg.FIGURES}
    claims = {c.id: c for c in reg.CLAIMS}
    tables = {t.id: t for t in reg.TABLES}
    mp = pytest.MonkeyPatch()
    mp.setattr(reg, "FIGURES", [figs["fig09"]])
    mp.setattr(reg, "CLAIMS", [claims["C09"]])
    mp.setattr(reg, "TABLES", [tables["matrices_41"], tables["params"]])
    # two entries showing one figure: drawn once (in its section), linked from both
    mp.setattr(reg, "AMBIGUITIES", [reg.AmbiguityItem(a, "cart", "a topic", "sources", "chosen", "other",
                                                      figures=("fig09",)) for a in ("AX", "AY")])
    tmp = tmp_path_factory.mktemp("render")
    out = tmp / "report"
    try:
        summary = rp.build(out, tmp / "cache", n_jobs=1, progress=lambda s: None)
    finally:
        mp.undo()
    pages = {}
    for path in sorted(out.glob("*.html")):
        pages[path.name] = _Page()
        pages[path.name].feed(path.read_text())
    return summary, out, pages


def _all_html(out) -> str:
    return "".join(p.read_text() for p in sorted(out.glob("*.html")))


def test_the_html_is_split_into_pages_with_a_navigation_bar(small_build):
    summary, out, pages = small_build
    from pipeline.report.render import PAGES

    assert "index.html" in pages and len(pages) >= 3                 # the summary, thesis figures, provenance
    for name in pages:
        html = (out / name).read_text()
        assert html.count('<nav class="pages"') == 1
        assert all(f'href="{other}"' in html or other == name for other in pages)   # every page in the bar
    index = (out / "index.html").read_text()
    assert "<img" not in index and 'id="summary"' in index           # the summary page has no figure
    on_pages = [on for _, _, on in PAGES]
    for key in reg.ORDER:                                              # every section is on exactly one page
        assert sum(key in on for on in on_pages) == 1, key


def test_the_toc_lists_every_section_and_its_anchors_exist(small_build):
    summary, out, pages = small_build
    page = pages["index.html"]
    ids = {i for p in pages.values() for i in p.ids}
    from pipeline.report.render import _sections

    built = SimpleNamespace(figures=summary["figures"], tables=summary["tables"], claims=summary["claims"],
                            ambiguities=summary["ambiguities"])
    sections = _sections(summary, built, reg.SECTIONS)
    assert {s["kind"] for s in sections} >= {"figures", "tables", "claims", "provenance"}
    assert page.toc[:2] == ["sources", "summary"]
    assert page.toc[2:] == [s["anchor"] for s in sections]          # every section, in registry order
    every = [i for p in pages.values() for i in p.ids if i != "toc"]
    assert len(every) == len(set(every))                              # no id twice, over all pages
    assert _all_html(out).count('<img src="figures/fig09.png"') == 1
    assert "amb-AX" in page.toc or "amb-AX" in ids
    assert set(page.toc) <= ids
    md = (out / "report.md").read_text()
    for a in page.toc:
        assert f'<a id="{a}"></a>' in md and f"(#{a})" in md
    # the sources cited bibliographically, not as a path outside the repository
    for page_text in (md, (out / "index.html").read_text()):
        assert "Universidade Federal de Ouro Preto" in page_text and "Rocha, Rodrigo (October 2019)" in page_text
        assert "shared/seeds" not in page_text


def test_summary_links_work_in_both_pages(small_build):
    summary, out, pages = small_build
    md_ids = set(re.findall(r'<a id="([^"]+)"></a>', (out / "report.md").read_text()))
    ids = {name: set(p.ids) for name, p in pages.items()}
    built_rows = [r for r in summary["headline"] if r["error"] is None]
    assert built_rows
    for r in built_rows:
        target = r["link"].lstrip("#")
        assert any(target in i for i in ids.values()), r["link"]
        assert target in md_ids, r["link"]
    for name, page in pages.items():                                 # every link of every HTML page resolves
        for file, target in page.links:
            assert target in ids[file or name], (name, file, target)
    for link in re.findall(r"\]\(#([^)]+)\)", (out / "report.md").read_text()):   # and of the Markdown
        assert link in md_ids, link


def test_run_commands_are_inside_details(small_build):
    summary, out, pages = small_build
    commands = {r["command"] for r in summary["runs"]}
    shown = [(text, inside) for page in pages.values() for text, inside in page.codes if text in commands]
    assert shown and all(inside for _, inside in shown)
    md = (out / "report.md").read_text()
    for cmd in commands:
        for m in re.finditer(re.escape(f"`{cmd}`"), md):
            before = md[:m.start()]
            assert before.rfind("<details>") > before.rfind("</details>"), cmd


def test_no_table_cell_prints_a_float_repr(small_build):
    summary, out, pages = small_build
    digits = max(6, settings()["significant_digits"])   # the largest a table asks for (params: 6)
    number = re.compile(r"^[−-]?(\d+)\.?(\d*)(e[+-]?\d+)?$")
    for cell in (c for page in pages.values() for c in page.cells):
        m = number.match(cell.strip())
        if m:
            sig = len((m.group(1) + m.group(2)).lstrip("0"))
            assert sig <= (settings()["scientific_digits"] if m.group(3) else digits), cell
            assert not cell.strip().endswith(".0"), cell               # counts print as ints


def test_thesis_figures_are_labelled_reproductions(small_build):
    summary, out, pages = small_build
    html = _all_html(out)
    assert "only its text" in html and "Reproduction of thesis Fig. 9" in html
    assert "reproduction of thesis Fig. 9" in html                     # the claim's link
    assert "Reproduction of thesis Fig. 9" in (out / "report.md").read_text()


def test_timings_are_linked_from_provenance_not_shown(small_build):
    """The benchmark numbers live in docs/performance.md; the provenance page links that file (the link resolves
    from the output folder) and no page of the science report carries a timing table."""
    from pipeline.report.provenance import PERF_DOC

    summary, out, pages = small_build
    assert "bench" not in {t.id for t in reg.TABLES}
    prov = (out / "provenance.html").read_text()
    hrefs = re.findall(r'href="([^"#]*performance\.md)"', prov)
    assert len(hrefs) == 1 and (out / hrefs[0]).resolve() == PERF_DOC.resolve()
    md_links = re.findall(r"\]\(([^)#]*performance\.md)\)", (out / "report.md").read_text())
    assert len(md_links) == 1 and (out / md_links[0]).resolve() == PERF_DOC.resolve()
    assert "make bench" not in _all_html(out).replace(prov, "")
    assert json.loads((out / "report.json").read_text())["failures"] == []


def test_markdown_tables_keep_their_columns(small_build):
    """A '|' inside a cell (max |x|, |Va|) is escaped: every row of every Markdown table, the embedded tables
    and the page's own, has as many cell borders as its header."""
    summary, out, pages = small_build
    border = re.compile(r"(?<!\\)\|")
    texts = [(out / "report.md").read_text()] + [p.read_text() for p in (out / "tables").glob("*.md")]
    tables = 0
    for text in texts:
        block = []
        for line in text.splitlines() + [""]:
            if line.startswith("|"):
                block.append(line)
                continue
            if block:
                tables += 1
                widths = {len(border.findall(row)) for row in block}
                assert len(widths) == 1, block[:3]
            block = []
    assert tables >= 4
    assert "peak \\|θ\\|" in (out / "report.md").read_text()       # C09's summary, escaped

