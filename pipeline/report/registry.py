"""What the report is made of: registries of small items, filled by the item modules.

The reporter's core (:mod:`pipeline.report.report`) knows only these types. A new
part of the reproduction (the DC-motor actuator, the two-wheel plant, regions of
attraction) adds a module that appends to the lists below -- figures, tables,
claims, ambiguities, and a :class:`Section` for each new heading -- and is named in
:data:`ITEM_MODULES`; nothing else changes.

Every item computes from run results (:class:`~pipeline.store.runs.RunResult`,
whose trajectory is the saved CSV) at report time; nothing is typed in.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from pipeline.store.runs import Run, Task  # noqa: F401  (Task: the type prefetch returns)

#: modules whose import registers report items, in order
ITEM_MODULES: list[str] = [
    "pipeline.report.figures",
    "pipeline.report.tables",
    "pipeline.report.claims",
    "pipeline.report.ambiguities",   # imports motor and two_wheel (whose entries it lists)
    "pipeline.report.motor",
    "pipeline.report.two_wheel",
    "pipeline.report.beyond",
    "pipeline.report.effort",
    "pipeline.report.animations",
    "pipeline.report.linear",
    "pipeline.report.consistency",
    "pipeline.report.law419",
    "pipeline.report.symbolic",
    "pipeline.report.swing_up",
    "pipeline.report.league",
    "pipeline.report.delay",
    "pipeline.report.quantization",
    "pipeline.report.friction",
    "pipeline.report.identification",
]

VERDICTS = ("reproduced", "partly", "not reproduced", "failed")


@dataclass
class Section:
    """A heading of the report. ``kind`` picks the template block; ``key`` selects the
    registered items whose ``section`` equals it."""

    key: str
    title: str
    kind: str  # figures | tables | claims | ambiguities | provenance
    intro: str = ""


@dataclass
class FigureItem:
    """A figure: a function of saved trajectories (``{role: DataFrame}``), never of a live run."""

    id: str
    section: str
    title: str
    runs: Mapping[str, Run]
    #: ``plot(trajectories, item, extra) -> matplotlib Figure``; ``extra = data(ctx)``
    plot: Callable[[Mapping[str, pd.DataFrame], FigureItem, dict], Any]
    caption: str = ""
    thesis_figure: int | None = None
    #: extra data the plot needs that is not a trajectory (computed at report time)
    data: Callable[[Any], dict] | None = None
    #: ``figure``: ``plot`` returns a matplotlib Figure, saved as PNG + SVG under ``figures/``;
    #: ``animation``: it returns :class:`pipeline.plots.animation.Frames`, saved as a GIF under ``animations/``
    media: str = "figure"
    #: its drawing time relative to a typical figure's, for the order the pool draws them in (longest
    #: first, so that the build does not end waiting on one long figure); nothing else depends on it
    cost: float = 1.0


@dataclass
class TableItem:
    id: str
    section: str
    title: str
    build: Callable[[Any], pd.DataFrame]  # ctx -> DataFrame
    note: str = ""
    runs: tuple[Run, ...] = ()
    #: significant digits of every number shown (None: by the column's quantity kind,
    #: conf/report/format.yaml; pipeline.report.numbers). The CSV keeps full precision.
    digits: int | None = None
    #: magnitudes below this print as 0 ("default": conf/report/format.yaml's zero_below; None: never)
    zero_below: float | str | None = "default"
    #: older spelling of ``digits`` ("{:.5g}" -> 5), still read so that a table written for it keeps working
    float_format: str | None = None
    #: ``ctx -> [Task]``: computations run alongside the runs (first phase) that fill the cache
    #: for ``build``, e.g. a bisection whose runs depend on each other
    prefetch: Callable[[Any], tuple] | None = None


@dataclass
class Check:
    """One measured condition of a claim, with the rule that judges it."""

    name: str
    value: Any
    passed: bool
    criterion: str


@dataclass
class Verdict:
    verdict: str
    checks: list[Check] = field(default_factory=list)
    summary: str = ""
    figures: tuple[str, ...] = ()

    @staticmethod
    def from_checks(checks: list[Check], summary: str = "", figures: tuple[str, ...] = ()) -> Verdict:
        """All checks pass: reproduced; none: not reproduced; some: partly."""
        n = sum(c.passed for c in checks)
        verdict = "reproduced" if n == len(checks) else "not reproduced" if n == 0 else "partly"
        return Verdict(verdict, checks, summary, figures)


@dataclass
class ClaimItem:
    """A statement of the thesis that a simulation can test."""

    id: str
    section: str
    source: str          # where in the thesis
    quote_pt: str        # the thesis's words
    text_en: str
    method: str          # how it is measured, in words
    evaluate: Callable[[Any], Verdict]  # ctx -> Verdict
    #: runs to prefetch (in parallel) before evaluating; or ``ctx -> runs`` when they
    #: depend on a computed value (e.g. a stability boundary)
    runs: tuple[Run, ...] | Callable[[Any], tuple[Run, ...]] = ()
    figure: int | None = None


@dataclass
class AmbiguityItem:
    """A place where the sources are silent or contradict themselves."""

    id: str
    section: str
    topic: str
    sources: str         # what the sources say
    chosen: str          # the reading the pipeline uses (and its config)
    alternative: str     # the other reading (and its overrides)
    evaluate: Callable[[Any], str] | None = None  # ctx -> what changes, with numbers
    runs: tuple[Run, ...] | Callable[[Any], tuple[Run, ...]] = ()
    not_run: str = ""    # why the alternative is not run, when it is not
    figures: tuple[str, ...] = ()


SECTIONS: list[Section] = []
FIGURES: list[FigureItem] = []
TABLES: list[TableItem] = []
CLAIMS: list[ClaimItem] = []
AMBIGUITIES: list[AmbiguityItem] = []


def _add(registry: list, item):
    if any(x.id == item.id for x in registry):
        raise ValueError(f"duplicate report item id {item.id!r}")
    registry.append(item)
    return item


def figure(item: FigureItem) -> FigureItem:
    return _add(FIGURES, item)


def table(item: TableItem) -> TableItem:
    return _add(TABLES, item)


def claim(item: ClaimItem) -> ClaimItem:
    return _add(CLAIMS, item)


def ambiguity(item: AmbiguityItem) -> AmbiguityItem:
    return _add(AMBIGUITIES, item)


@dataclass(frozen=True)
class Computation:
    """A computation of the report that reads no run (an identification, the symbolic check, a bisection
    on its own runs): ``compute() -> JSON-able``, a module-level function of ``conf/`` and the code only.
    The report computes it in a worker of its first phase, beside the runs, and memoizes it like a run's
    analysis (keyed on its name, all of ``conf/`` and the science code); the items read it back with
    :func:`computed`, as JSON gives it (lists, not arrays; None for a NaN). ``cost``: rough CPU seconds,
    so that the long ones start first. ``depends``: ``() -> JSON-able``, what else the value depends on
    (e.g. whether an optional package is installed), part of the memo's key."""

    name: str
    compute: Callable[[], Any]
    cost: float
    depends: Callable[[], Any] | None = None


COMPUTATIONS: dict[str, Computation] = {}


def computation(name: str, compute: Callable[[], Any], cost: float,
                depends: Callable[[], Any] | None = None) -> Callable[[Any], Any]:
    """Register a :class:`Computation`; returns ``ctx -> its value`` (:func:`computed`)."""
    if name in COMPUTATIONS:
        raise ValueError(f"duplicate report computation {name!r}")
    COMPUTATIONS[name] = Computation(name, compute, cost, depends)
    return lambda ctx: computed(ctx, name)


def computation_payload(name: str) -> dict:
    """What a computation's memo is keyed on besides the science code: its name, ``conf/`` and its
    ``depends``."""
    from pipeline.store.keys import conf_version

    c = COMPUTATIONS[name]
    return {"name": name, "conf": conf_version(), **({"depends": c.depends()} if c.depends else {})}


def computed(ctx, name: str) -> Any:
    """The value of the computation ``name``: from the context's memo (computed there if missing)."""
    return ctx.memo("computed", computation_payload(name), COMPUTATIONS[name].compute)


#: The report's headings, in order: the one place the order is declared. A module registers
#: its sections with :func:`section` in any order; they are kept sorted by this list.
ORDER = (("figures", "thesis"), ("tables", "cart"), ("claims", "cart"), ("figures", "tuning"),
         ("figures", "motor"), ("tables", "motor"), ("claims", "motor"), ("tables", "consistency"),
         ("tables", "law419"), ("figures", "law419"),
         ("figures", "effort"), ("tables", "effort"), ("figures", "animations"),
         ("figures", "linear"), ("tables", "linear"),
         ("figures", "two_wheel"), ("tables", "two_wheel"),
         ("figures", "beyond"), ("tables", "beyond"),
         ("ambiguities", "cart"), ("provenance", "provenance"))


def section(item: Section) -> Section:
    if any(s.key == item.key and s.kind == item.kind for s in SECTIONS):
        raise ValueError(f"duplicate section {item.kind}:{item.key}")
    if (item.kind, item.key) not in ORDER:
        raise ValueError(f"section {item.kind}:{item.key} is not in registry.ORDER")
    SECTIONS.append(item)
    SECTIONS.sort(key=lambda s: ORDER.index((s.kind, s.key)))
    return item


section(Section("thesis", "Reproductions of thesis Figures 4–13", "figures",
                "The thesis's figures are not available here, only its text: each figure below is this pipeline's "
                "reproduction, simulated from its scenario config and drawn from the saved trajectory (cart position "
                "x [m] and pendulum angle θ [deg] against time, the reference dashed — a layout of this project, "
                "since the thesis's cannot be seen), and is judged against the text's description of the thesis "
                "figure (the claims below), not against its image."))
section(Section("cart", "Tables", "tables"))
section(Section("cart", "Claims of the thesis, checked", "claims",
                "Each statement of the text that a simulation can test, with the number measured and a verdict "
                "computed by the stated rule when the report is built: all checks pass → reproduced; some → "
                "partly; none → not reproduced."))
section(Section("tuning", "Tuning sweeps", "figures"))
section(Section("cart", "Ambiguity register", "ambiguities",
                "Every place the sources are silent or contradict themselves: the reading the pipeline uses, "
                "the alternative, and — run where it can be — what changes between them."))
section(Section("provenance", "Provenance", "provenance"))
