"""What laying a figure out once saves: the report's figures that have a layout engine (constrained
layout), each drawn from a run cache and saved as PNG and SVG -- by ``pipeline.plots.style.save`` (laid
out once, then the engine removed) and by plain ``savefig`` calls with the engine kept (each savefig then
draws the figure twice, laying it out in both) -- alternated over rounds in this process; CPU seconds of
each arm, and whether the PNG bytes agree.

    python scripts/bench_layout.py CACHE_DIR [ROUNDS]

``CACHE_DIR``: a run cache a report has filled (``outputs/cache`` after ``make report``).
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import matplotlib.pyplot as plt

from pipeline.plots.style import SAVE_KWARGS, STYLE, save
from pipeline.report import registry as reg
from pipeline.report import report as rp
from pipeline.report.figures import render
from pipeline.setup.config import composition_session
from pipeline.store.pool import Runner


def _save_per_format(fig, base: Path) -> None:
    """PNG and SVG as ``save`` writes them, the layout engine kept (``save`` before 2026-12-25)."""
    base.parent.mkdir(parents=True, exist_ok=True)
    with plt.style.context(STYLE, after_reset=True):
        for ext in ("png", "svg"):
            fig.savefig(base.with_suffix(f".{ext}"), format=ext, **SAVE_KWARGS[ext])
    plt.close(fig)


def main(cache: str, rounds: int = 3) -> None:
    with composition_session(), tempfile.TemporaryDirectory() as tmp:
        rp.load_items()
        with Runner(cache, n_jobs=1, progress=None) as runner:
            ctx = rp.Context(runner)
            jobs = {}
            for item in reg.FIGURES:
                if item.media == "animation":
                    continue
                _, job = rp.prepare_figure(ctx, item, Path(tmp) / "prep")
                if job is None:
                    continue
                fig = render(*job[:3])
                if fig.get_layout_engine() is not None:
                    jobs[item.id] = job
                plt.close(fig)
            cpu: dict[str, list[float]] = {"once": [], "per format": []}
            for r in range(rounds):
                for arm in ("once", "per format") if r % 2 == 0 else ("per format", "once"):
                    t = time.process_time()
                    for fid, (shown, trajectories, extra, *_) in jobs.items():
                        fig = render(shown, trajectories, extra)
                        (save if arm == "once" else _save_per_format)(fig, Path(tmp) / arm / fid)
                    cpu[arm].append(round(time.process_time() - t, 3))
            same = all((Path(tmp) / "once" / f"{f}.png").read_bytes() == (Path(tmp) / "per format" / f"{f}.png").read_bytes()
                       for f in jobs)
    print(f"{time.strftime('%Y-%m-%d %H:%M')}: {len(jobs)} figures with a layout engine ({', '.join(jobs)}); "
          f"CPU s per round, laid out once: {cpu['once']}; per format: {cpu['per format']}; PNG bytes the same: {same}")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 3)
