"""Render the report's templates (``report_templates/*.j2``, Jinja2) into ``outputs/report/``.

``report.md`` is one page; the HTML is split into :data:`PAGES` (index.html the summary, one page per
part) with a navigation bar. index.html's table of contents and report.md's list the summary, then
every section registered in :data:`pipeline.report.registry.SECTIONS` (in
:data:`~pipeline.report.registry.ORDER`), so a new section is listed without touching the templates; an
HTML page's lists its own sections. Every anchor a page links to exists (HTML ``id``, on its page or,
rewritten by :func:`link_across`, on another; in Markdown an ``<a id>`` before the heading).
"""
from __future__ import annotations

import os
import re
from pathlib import Path

from jinja2 import Environment, FileSystemLoader, StrictUndefined, select_autoescape

from pipeline.core.io import write_atomic
from pipeline.report.numbers import format_number
from pipeline.report.provenance import PERF_DOC
from pipeline.report.tables import md_cell
from pipeline.setup.config import data_dir, report_settings

TEMPLATES = data_dir("report_templates")


def anchor(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


def _sections(summary: dict, built, sections) -> list[dict]:
    by_kind = {
        "figures": list(built.figures.values()),
        "tables": list(built.tables.values()),
        "claims": built.claims,
        "ambiguities": built.ambiguities,
    }
    out, seen = [], {"summary", "toc", "sources"}
    for s in sections:
        items = [i for i in by_kind.get(s.kind, []) if i["section"] == s.key]
        if s.kind != "provenance" and not items:
            continue
        a = anchor(s.title)
        if a in seen:  # two headings with one title: the anchor names the kind as well
            a = anchor(f"{s.kind} {s.key} {s.title}")
        seen.add(a)
        out.append({"key": s.key, "kind": s.kind, "title": s.title, "intro": s.intro, "anchor": a,
                    "entries": items})
    return out


#: The HTML pages, in the navigation bar's order: (file, title, the sections (kind, key) on it). index.html is
#: the summary; every other section of registry.ORDER is on exactly one page (tests/test_report_render.py).
PAGES = (
    ("index.html", "Summary", ()),
    ("thesis.html", "Thesis figures and claims",
     (("figures", "thesis"), ("tables", "cart"), ("claims", "cart"), ("figures", "tuning"), ("tables", "consistency"))),
    ("motor.html", "DC motor", (("figures", "motor"), ("tables", "motor"), ("claims", "motor"), ("figures", "effort"),
                                ("tables", "effort"), ("figures", "animations"))),
    ("linear.html", "Linear analyses", (("tables", "law419"), ("figures", "law419"), ("figures", "linear"),
                                        ("tables", "linear"))),
    ("two-wheel.html", "Two-wheel", (("figures", "two_wheel"), ("tables", "two_wheel"))),
    ("beyond.html", "Beyond the thesis", (("figures", "beyond"), ("tables", "beyond"))),
    ("ambiguities.html", "Ambiguities", (("ambiguities", "cart"),)),
    ("provenance.html", "Provenance", (("provenance", "provenance"),)),
)


def page_of(kind: str, key: str) -> str:
    """The HTML page a section is on."""
    return next(f for f, _, on in PAGES if (kind, key) in on)


def link_across(pages: dict[str, str]) -> dict[str, str]:
    """Each page's ``href="#x"`` whose ``x`` is on another page rewritten to ``other.html#x``."""
    ids = {name: set(re.findall(r'\bid="([^"]+)"', html)) for name, html in pages.items()}
    home = {}
    for name in pages:
        for i in ids[name]:
            home.setdefault(i, name)

    def fix(name, m):
        target = m.group(1)
        if target in ids[name] or target not in home:
            return m.group(0)
        return f'href="{home[target]}#{target}"'
    return {name: re.sub(r'href="#([^"]+)"', lambda m, n=name: fix(n, m), html) for name, html in pages.items()}


def render_report(out: Path, summary: dict, built, sections) -> None:
    env = Environment(loader=FileSystemLoader(str(TEMPLATES)), undefined=StrictUndefined,
                      autoescape=select_autoescape(["html.j2"]), trim_blocks=True, lstrip_blocks=True)
    env.filters["fmt"] = format_number
    env.filters["md_cell"] = md_cell
    shown = _sections(summary, built, sections)
    placed = {f["id"] for s in shown if s["kind"] == "figures" for f in s["entries"]}
    # figures drawn in a figures section: elsewhere (an ambiguity) they are linked, not drawn twice;
    # one shown only in ambiguities is drawn at its first (the template adds it to ``placed``)
    context = {"sections": shown, "summary": summary,
               "figures": built.figures, "env": summary["environment"],
               "documents": report_settings("sources")["documents"],  # the sources, cited
               "performance_doc": Path(os.path.relpath(PERF_DOC, out)).as_posix()}
    write_atomic(out / "report.md", env.get_template("report.md.j2").render(**context, placed=set(placed)))
    pages_nav = [{"file": f, "title": t} for f, t, _ in PAGES]
    html = {}
    for name, title, _ in PAGES:
        mine = [s for s in shown if page_of(s["kind"], s["key"]) == name]
        if name != "index.html" and not mine:
            continue
        html[name] = env.get_template("report.html.j2").render(
            **{**context, "sections": mine}, all_sections=shown, is_index=name == "index.html", page=name,
            page_title=title, pages=[p for p in pages_nav if p["file"] == "index.html" or any(
                page_of(s["kind"], s["key"]) == p["file"] for s in shown)], placed=set(placed))
    for name, text in link_across(html).items():
        write_atomic(out / name, text)
