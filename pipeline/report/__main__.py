"""``python -m pipeline.report [--figure ID] [--jobs N] [--out DIR] [--cache DIR]``."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pipeline.report.cache import CACHE_DIR
from pipeline.report.report import OUT_DIR, build, build_one_figure


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m pipeline.report", description=__doc__)
    p.add_argument("--out", type=Path, default=OUT_DIR, help="report directory (default %(default)s)")
    p.add_argument("--cache", type=Path, default=CACHE_DIR, help="run cache (default %(default)s)")
    p.add_argument("--jobs", type=int, default=None, help="parallel simulations (default: all cores)")
    p.add_argument("--figure", metavar="ID", help="re-render one figure (e.g. fig09) into OUT/figures/ and stop")
    args = p.parse_args(argv)
    if args.figure:
        return build_one_figure(args.figure, args.out, args.cache, args.jobs)
    summary = build(args.out, args.cache, args.jobs)
    return 1 if summary["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
