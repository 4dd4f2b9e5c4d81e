"""``python -m pipeline.report [--figure ID] [--jobs N] [--out DIR] [--cache DIR] [--force]``."""
from __future__ import annotations

import sys
from pathlib import Path

from pipeline.core import interrupt
from pipeline.core.arguments import ArgumentParser, path_arg
from pipeline.report import stamp
from pipeline.report.paths import CACHE_DIR, OUT_DIR

#: a hidden file the report writes into ``--out`` before anything else: the folder is a report's
MARK = ".pendulum-report"
#: the option that lets ``--out`` name a non-empty folder that holds no report of this project
REPLACE_FOREIGN = "--replace-foreign"


def is_report_dir(out: Path) -> bool:
    """Whether ``out`` holds (the start of) a report of this project: its mark, a build stamp, or a
    ``report.json`` with the report's sections (a report built before the mark existed)."""
    if (out / MARK).is_file() or (out / stamp.STAMP).is_file():
        return True
    try:
        import json

        summary = json.loads((out / "report.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(summary, dict) and {"environment", "claims", "figures"} <= set(summary)


def check_out(out: Path, replace_foreign: bool) -> None:
    """``--out`` must be new, empty, or a report's (:func:`is_report_dir`): the report writes
    ``index.html``, ``report.md``, ``report.json``, ``figures/``, ``tables/``, ``configs/`` and
    would replace a user's files of those names. ``--replace-foreign`` allows it anyway."""
    from pipeline.core.validation import ConfigError

    if replace_foreign or not out.is_dir() or is_report_dir(out):
        return
    held = sorted(p.name for p in out.iterdir())
    if held:
        shown = ", ".join(held[:3]) + (", ..." if len(held) > 3 else "")
        raise ConfigError(f"--out: {out} is not empty ({shown}) and holds no report of this project; choose "
                          f"a new or empty directory, or add {REPLACE_FOREIGN} to write the report into it")


def _refused(args) -> int:
    """2 (after one line on stderr) when ``--jobs``, a directory, ``conf/report/figures.yaml``'s
    formats or ``conf/report/supply.yaml``'s first bracket cannot be used, before anything is built
    or written; else 0. Not on the up-to-date path, which writes nothing."""
    from pipeline.core.arguments import capped_jobs
    from pipeline.core.io import writable_dir
    from pipeline.core.validation import ConfigError

    try:
        from pipeline.report.report import figure_formats

        if args.jobs is not None and args.jobs < 1:
            raise ConfigError(f"--jobs must be >= 1 (or left out: all cores), got {args.jobs}")
        if args.jobs is not None:
            args.jobs = capped_jobs(args.jobs)
        for key, path in (("--out", args.out), ("--cache", args.cache)):
            writable_dir(path, key)
        check_out(args.out, args.replace_foreign)
        figure_formats()
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


@interrupt.command("the runs finished so far stay in the cache; the report is rebuilt in full by the next build")
def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m pipeline.report",
                       description="Build the whole report -- every figure, table, claim and verdict -- into --out "
                                   "(index.html, report.md, figures/); the runs are cached in --cache, and an "
                                   "unchanged report is not rebuilt (docs/report.md, docs/cache.md).")
    p.add_argument("--out", type=path_arg, default=OUT_DIR, help="report directory (default %(default)s)")
    p.add_argument("--cache", type=path_arg, default=CACHE_DIR, help="run cache (default %(default)s)")
    p.add_argument("--jobs", type=int, default=None, help="parallel simulations (default: all cores)")
    p.add_argument("--figure", metavar="ID", help="re-render one figure (e.g. fig09) into OUT/figures/ and stop")
    p.add_argument("--force", action="store_true", help="rebuild even if the build stamp says nothing changed")
    p.add_argument(REPLACE_FOREIGN, action="store_true",
                   help="let --out name a non-empty folder that holds no report (its index.html, ... are replaced)")
    args = p.parse_args(argv)
    if args.figure is not None:  # --figure "" is an unknown figure, not the whole report
        from pipeline.report.report import build_one_figure

        return _refused(args) or build_one_figure(args.figure, args.out, args.cache, args.jobs)
    # the heavy imports (numpy, pandas, Hydra, the registry) only when something has to be built
    key = stamp.input_key()
    if not args.force and stamp.up_to_date(args.out, key):
        print(f"report: {args.out / 'index.html'} is up to date (inputs and files match "
              f"{args.out / stamp.STAMP}); nothing rebuilt")
        return 0
    if _refused(args):
        return 2
    from pipeline.core.io import write_failure
    from pipeline.report.report import build

    try:
        stamp.clear(args.out)
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / MARK).write_text("a report of pendulum-repro (python -m pipeline.report) is written here\n")
        summary = build(args.out, args.cache, args.jobs)
    except OSError as exc:  # a full disk, a directory made read-only during the build
        print(f"error: --out: {write_failure(args.out, exc)}; the report there is incomplete "
              "(the next build redoes it)", file=sys.stderr)
        return 2
    if summary["failures"]:
        return 1
    stamp.write(args.out, key)
    return 0


def exit_now(code: int) -> None:
    """End the process with ``code`` once stdout and stderr are flushed, without Python's teardown of
    the modules a build imported (numba's LLVM, matplotlib, pandas, python-control), which one core
    spends after the report is written (docs/performance.md). The build has closed every file it wrote
    and its pool; the exit handlers left (logging's, the pools', numba's) have nothing to write."""
    import logging
    import os

    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (BrokenPipeError, ValueError):  # the reader went away, or the stream is closed
            pass
    os._exit(code)


if __name__ == "__main__":
    exit_now(main())
