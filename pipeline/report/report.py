"""``python -m pipeline.report``: rebuild the whole reproduction under ``outputs/report/``.

Two phases. First every run that any registered item needs is collected and
executed through the cache (misses in parallel, one progress line per run).
Then every item is built from the saved results -- figures, tables, claims,
ambiguities -- each on its own, so one that fails is reported in its section and
the others go on; finally the templates are rendered (``index.html``,
``report.md``) next to ``figures/``, ``tables/``, ``configs/`` and ``report.json``.
"""
from __future__ import annotations

import importlib
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pipeline.core import interrupt
from pipeline.core.io import write_atomic, write_json
from pipeline.report import registry as reg
from pipeline.report.paths import OUT_DIR
from pipeline.store.compose import flush_configs, resolved_config, yaml_of
from pipeline.store.entries import error_line
from pipeline.store.keys import config_hash, data_hash, report_version
from pipeline.store.memo import memo_json, memo_ok
from pipeline.store.paths import CACHE_DIR
from pipeline.store.pool import Runner
from pipeline.store.runs import Run, Task


class _Marks:
    """Wall and CPU seconds of the build's phases, for ``report.json``'s ``timing`` (read by
    ``make bench-report``; the report's pages show none). CPU: this process, and the pool's workers
    once they have ended (``RUSAGE_CHILDREN`` counts a child when it has been waited for)."""

    def __init__(self):
        self.phases: list[dict] = []
        self._wall, self._cpu, self._children = time.perf_counter(), time.process_time(), _children_cpu()

    def __call__(self, name: str) -> None:
        wall, cpu, children = time.perf_counter(), time.process_time(), _children_cpu()
        self.phases.append({"phase": name, "wall": round(wall - self._wall, 3), "cpu_main": round(cpu - self._cpu, 3),
                            "cpu_ended_workers": round(children - self._children, 3)})
        self._wall, self._cpu, self._children = wall, cpu, children


def _children_cpu() -> float:
    try:
        import resource
    except ImportError:  # not on Windows
        return 0.0
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def load_items() -> None:
    for name in reg.ITEM_MODULES:
        importlib.import_module(name)


class Context:
    """What an item sees: cached run results, composed configs, memoized computations."""

    #: a change the analyses apply to what they build: none in the report (the figure regression's, pipeline.testing)
    perturb = None

    def __init__(self, runner: Runner):
        self.runner = runner
        self._configs: dict[Run, dict] = {}

    def result(self, run: Run):
        return self.runner.get(run)

    def config(self, run: Run) -> dict:
        if run not in self._configs:
            self._configs[run] = resolved_config(run.overrides)
        return self._configs[run]

    def config_hash(self, run: Run) -> str:
        return config_hash(self.config(run))

    def analysis_config(self, config_name: str, overrides: tuple[str, ...]) -> dict:
        """The resolved config of an analysis command (``conf/<config_name>.yaml``: roa, robustness)
        under ``overrides``, as plain containers."""
        return resolved_config(overrides, config_name)

    def memo(self, kind: str, payload: Any, compute):
        return memo_json(self.runner.cache_dir, kind, payload, compute)


@dataclass
class Built:
    figures: dict[str, dict] = field(default_factory=dict)
    tables: dict[str, dict] = field(default_factory=dict)
    claims: list[dict] = field(default_factory=list)
    ambiguities: list[dict] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    headline: dict = field(default_factory=dict)


def _runs_of(item, ctx) -> tuple[Run, ...]:
    runs = item.runs
    if callable(runs):
        runs = runs(ctx)
    return tuple(runs.values()) if isinstance(runs, dict) else tuple(runs)


def computation_task(cache_dir: str, name: str) -> str:
    """A prefetch task: one :class:`~pipeline.report.registry.Computation`, memoized in ``cache_dir``."""
    load_items()
    c = reg.COMPUTATIONS[name]
    memo_json(Path(cache_dir), "computed", reg.computation_payload(name), c.compute)
    return f"{name} computed"


def collect_tasks(ctx: Context, built: Built) -> list:
    """The tables' prefetch tasks (:class:`~pipeline.store.runs.Task`) and the computations whose memo is
    missing, run with the runs."""
    tasks = [Task(f"computed {c.name}", c.cost, computation_task, (c.name,)) for c in reg.COMPUTATIONS.values()
             if not memo_ok(ctx.runner.cache_dir, "computed", reg.computation_payload(c.name))]
    for item in reg.TABLES:
        if item.prefetch is not None:
            try:
                tasks += list(item.prefetch(ctx))
            except Exception as exc:  # reported again when the table is built
                built.failures.append(f"table {item.id}: collecting tasks: {error_line(exc)}")
    return tasks


def collect_runs(ctx: Context, built: Built) -> list[Run]:
    runs: list[Run] = []
    for kind, items in (("figure", reg.FIGURES), ("claim", reg.CLAIMS), ("ambiguity", reg.AMBIGUITIES),
                        ("table", reg.TABLES)):
        for item in items:
            try:
                runs += _runs_of(item, ctx)
            except Exception as exc:  # reported again when the item itself is built
                built.failures.append(f"{kind} {item.id}: collecting runs: {error_line(exc)}")
    return list(dict.fromkeys(runs))


#: the files a static figure may be saved in; png is the one the pages embed
FIGURE_FORMATS = ("png", "svg")


def figure_formats() -> tuple[str, ...]:
    """``conf/report/figures.yaml``'s ``formats``: png, and svg unless left out (ConfigError otherwise)."""
    from pipeline.core.validation import ConfigError
    from pipeline.setup.config import report_settings

    formats = report_settings("figures").get("formats")
    if (not isinstance(formats, list) or "png" not in formats or len(set(formats)) != len(formats)
            or not set(formats) <= set(FIGURE_FORMATS)):
        raise ConfigError(f"conf/report/figures.yaml: formats must list png and optionally svg, got {formats!r}")
    return tuple(f for f in FIGURE_FORMATS if f in formats)


def prepare_figure(ctx: Context, item: reg.FigureItem, out: Path) -> tuple[dict, tuple | None]:
    """The figure's entry and, unless its image is up to date, the drawing job
    ``(item, trajectories, extra, base, key, formats)`` for :func:`draw_figure`."""
    from pipeline.report.figures import thesis_title

    entry = {"id": item.id, "section": item.section, "title": item.title, "caption": item.caption,
             "thesis_figure": item.thesis_figure, "media": item.media, "runs": {}, "error": None}
    try:
        trajectories = {}
        for role, run in item.runs.items():
            res = ctx.result(run)
            entry["runs"][role] = {"command": run.command, "config_hash": res.config_hash, "outcome": res.outcome}
            if not res.ok:
                raise RuntimeError(f"run '{role}' failed: {res.error}")
            trajectories[role] = res.trajectory
        main = next(iter(item.runs.values()), None)
        if main is not None and item.thesis_figure is not None:
            scen = ctx.result(main).config["scenario"]
            entry["title"] = thesis_title(item, scen)
            entry["caption"] = entry["caption"] or f"Thesis: {scen['claim']}"
        shown = reg.FigureItem(**{**item.__dict__, "title": entry["title"], "data": None})
        extra = item.data(ctx) if item.data else {}
        base = out / ("animations" if item.media == "animation" else "figures") / item.id
        formats = ("gif",) if item.media == "animation" else figure_formats()
        files = [base.with_suffix(f".{ext}") for ext in formats]
        stamp = base.with_suffix(".key")
        entry.update({p.suffix[1:]: p.relative_to(out).as_posix() for p in files})
        if item.media != "animation":
            entry.setdefault("svg", None)  # formats: [png]
        # the image is a function of the data, the title and the report code: re-draw only if one changed.
        # The runs enter by content (each entry's digest: the sha256 of its verified manifest, which holds
        # the sha256 of its trajectory), so an entry recomputed or changed re-draws its figure.
        key = data_hash({"title": entry["title"], "runs": [ctx.result(r).digest for r in item.runs.values()],
                         "extra": extra, "code": report_version(),
                         **({"formats": list(formats)} if formats != FIGURE_FORMATS else {})})
        entry["cached"] = stamp.exists() and stamp.read_text() == key and all(p.exists() for p in files)
        return entry, None if entry["cached"] else (shown, trajectories, extra, base, key, formats)
    except Exception as exc:
        entry["error"] = error_line(exc)
        entry["traceback"] = traceback.format_exc(limit=4)
        return entry, None


def draw_figure(job: tuple) -> str | None:
    """Draw and save one figure (``png`` and ``svg`` as ``conf/report/figures.yaml`` says, or an animation's
    ``gif``, then the ``.key`` stamp); an error message or None."""
    from pipeline.plots.animation import save_gif
    from pipeline.plots.style import save
    from pipeline.report.figures import render

    item, trajectories, extra, base, key, formats = job
    try:
        drawn = render(item, trajectories, extra)
        if item.media == "animation":
            save_gif(drawn, base.with_suffix(".gif"))
        else:
            save(drawn, base, formats)
            for ext in set(FIGURE_FORMATS) - set(formats):  # an SVG of a build before formats: [png]
                base.with_suffix(f".{ext}").unlink(missing_ok=True)
        write_atomic(base.with_suffix(".key"), key)
        return None
    except Exception as exc:
        return error_line(exc)


def start_figures(ctx: Context, items, out: Path) -> tuple[dict[str, dict], dict]:
    """Every figure's entry (in the order of ``items``); the ones to redraw are started in the runner's
    pool, longest first (:attr:`~pipeline.report.registry.FigureItem.cost`), and drawn while the report
    builds its claims and tables. Finish with :func:`finish_figures`."""
    entries, pending = {}, {}
    for item in sorted(items, key=lambda item: -item.cost):
        entry, job = prepare_figure(ctx, item, out)
        entries[item.id] = entry
        if job is not None:
            pending[item.id] = ctx.runner.submit(draw_figure, job)
    return {item.id: entries[item.id] for item in items}, pending


def finish_figures(entries: dict[str, dict], pending: dict) -> dict[str, dict]:
    for fid, fut in pending.items():
        try:
            err = fut.result()
        except Exception as exc:  # the pool itself failed (a worker died)
            err = error_line(exc)
        if err:
            entries[fid]["error"] = err
    return entries


def build_figure(ctx: Context, item: reg.FigureItem, out: Path) -> dict:
    entry, job = prepare_figure(ctx, item, out)
    if job is not None:
        entry["error"] = draw_figure(job)
    return entry


def build_table(ctx: Context, item: reg.TableItem, out: Path) -> dict:
    from pipeline.report.tables import table_digits, write_table

    entry = {"id": item.id, "section": item.section, "title": item.title, "note": item.note, "error": None}
    try:
        df = item.build(ctx)
        if df.attrs.get("conclusion"):  # words a table computes from its own cells
            entry["note"] = f"{item.note} Conclusion: {df.attrs['conclusion']}" if item.note else df.attrs["conclusion"]
        paths = write_table(df, out / "tables" / item.id, table_digits(item), item.zero_below)
        entry.update({k: p.relative_to(out).as_posix() for k, p in paths.items()})
        entry["markdown"] = paths["md"].read_text()
        entry["html"] = paths["html"].read_text()
    except Exception as exc:
        entry["error"] = error_line(exc)
        entry["traceback"] = traceback.format_exc(limit=4)
    return entry


def build_claim(ctx: Context, item: reg.ClaimItem) -> dict:
    entry = {"id": item.id, "section": item.section, "source": item.source, "quote_pt": item.quote_pt,
             "text_en": item.text_en, "method": item.method, "figure": item.figure, "error": None}
    try:
        v = item.evaluate(ctx)
        if v.verdict not in reg.VERDICTS:
            raise ValueError(f"unknown verdict {v.verdict!r}")
        entry.update(verdict=v.verdict, summary=v.summary, figures=list(v.figures),
                     checks=[{"name": c.name, "value": c.value, "passed": bool(c.passed), "criterion": c.criterion}
                             for c in v.checks])
    except Exception as exc:
        entry.update(verdict="failed", summary=error_line(exc), checks=[], figures=[], error=error_line(exc))
    return entry


def build_ambiguity(ctx: Context, item: reg.AmbiguityItem) -> dict:
    entry = {k: getattr(item, k) for k in ("id", "section", "topic", "sources", "chosen", "alternative", "not_run")}
    entry.update(figures=list(item.figures), error=None, changes=None, runs=[])
    try:
        entry["runs"] = [{"label": r.label, "command": r.command} for r in _runs_of(item, ctx)]
        if item.evaluate is not None:
            entry["changes"] = item.evaluate(ctx)
    except Exception as exc:
        entry["error"] = error_line(exc)
    return entry


def build(out: Path | str = OUT_DIR, cache_dir: Path | str = CACHE_DIR, n_jobs: int | None = None,
          progress=print) -> dict:
    """Build the report; returns the summary written to ``report.json``. Its ~40 Hydra
    compositions share one initialisation and one reading of ``conf/`` (and so do the pool's
    workers, forked inside the session)."""
    from pipeline.setup.config import composition_session

    with composition_session():
        return _build(Path(out), cache_dir, n_jobs, progress)


def _build(out: Path, cache_dir: Path | str, n_jobs: int | None, progress) -> dict:
    from pipeline.report import provenance, render

    t0 = time.perf_counter()
    marks = _Marks()
    load_items()
    marks("items_loaded")
    with Runner(cache_dir, n_jobs=n_jobs, progress=progress) as runner:
        ctx = Context(runner)
        built = Built()
        # the long tasks start first and keep the workers busy while the runs are composed here
        tasks = collect_tasks(ctx, built)
        runner.start(tasks)
        runs = collect_runs(ctx, built)
        progress(f"report: {len(runs)} runs, {len(tasks)} tasks ({runner.cache_dir}/)")
        runner.run_all(runs)
        t_runs = time.perf_counter()
        marks("runs_and_tasks")
        progress(f"report: building {len(reg.FIGURES)} figures, {len(reg.TABLES)} tables, {len(reg.CLAIMS)} claims, "
                 f"{len(reg.AMBIGUITIES)} ambiguities")
        figures, drawing = start_figures(ctx, reg.FIGURES, out)
        for item in reg.CLAIMS:
            built.claims.append(build_claim(ctx, item))
        for item in reg.AMBIGUITIES:
            built.ambiguities.append(build_ambiguity(ctx, item))
        for item in reg.TABLES:
            built.tables[item.id] = build_table(ctx, item, out)
        marks("claims_ambiguities_tables")
        # configs of every run, by hash, for the provenance section (written while figures are drawn)
        results = list(runner.results.values())
        for res in results:
            if res.config is not None:
                path = out / "configs" / f"{res.config_hash[:16]}.yaml"
                if not path.exists():
                    write_atomic(path, yaml_of(res.config))
        built.figures = finish_figures(figures, drawing)
        marks("figures_waited")
        task_seconds = dict(runner.task_seconds)
    marks("pool_closed")  # the workers' CPU seconds are counted here, when they have ended
    interrupt.check()  # an interrupt recorded as an item's failure on the way: nothing is rendered
    from pipeline.report.headline import headline, story

    built.headline = headline(built.claims, built.tables, out)
    built.headline["story"] = story(built.claims, built.tables, out)
    built.failures += built.headline["errors"]
    for kind, entries in (("figure", built.figures.values()), ("table", built.tables.values()),
                          ("ambiguity", built.ambiguities)):
        built.failures += [f"{kind} {e['id']}: {e['error']}" for e in entries if e.get("error")]
    built.failures += [f"claim {c['id']}: {c['error']}" for c in built.claims if c.get("error")]
    summary = {
        "environment": provenance.environment(),
        "runs": provenance.run_rows(results),
        "headline": built.headline["rows"],
        "story": built.headline["story"],
        "claims": built.claims, "ambiguities": built.ambiguities,
        "figures": built.figures,
        "tables": {k: {kk: vv for kk, vv in v.items() if kk not in ("html", "markdown")} for k, v in
                   built.tables.items()},
        "failures": sorted(set(built.failures)),
        "timing": {"runs_seconds": t_runs - t0, "total_seconds": None,
                   "simulated": sum(1 for r in results if not r.cached and r.ok),
                   "cached": sum(1 for r in results if r.cached),
                   "tasks": task_seconds},
    }
    render.render_report(out, summary, built, reg.SECTIONS)
    flush_configs()
    marks("rendered")
    summary["timing"]["total_seconds"] = time.perf_counter() - t0
    summary["timing"]["phases"] = marks.phases
    write_json(out / "report.json", summary)
    verdicts = [c["verdict"] for c in built.claims]
    progress(f"report: {out / 'index.html'} — claims: " + ", ".join(f"{verdicts.count(v)} {v}" for v in reg.VERDICTS
                                                                    if verdicts.count(v))
             + f"; {len(summary['failures'])} failure(s); {summary['timing']['total_seconds']:.1f} s")
    for f in summary["failures"]:
        progress(f"  FAILED {f}")
    return summary


def build_one_figure(figure_id: str, out: Path | str = OUT_DIR, cache_dir: Path | str = CACHE_DIR,
                     n_jobs: int | None = None, progress=print) -> int:
    """Re-render one registered figure (its runs from the cache, simulated if missing)."""
    load_items()
    items = {f.id: f for f in reg.FIGURES}
    if figure_id not in items:
        print(f"error: --figure: unknown figure {figure_id!r}; figures are {', '.join(items)}", file=sys.stderr)
        return 2
    with Runner(cache_dir, n_jobs=n_jobs, progress=progress) as runner:
        entry = build_figure(Context(runner), items[figure_id], Path(out))
    if entry["error"]:
        progress(f"error: figure {figure_id}: {entry['error']}")
        return 1
    progress(f"{figure_id}: " + ", ".join(str(Path(out) / entry[k]) for k in ("png", "svg", "gif") if k in entry))
    return 0
