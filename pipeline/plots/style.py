"""The one fixed figure style, and how a figure is saved.

Every figure of the report, the tests' images and the baselines are drawn under
:data:`STYLE` (a fixed rcParams set on top of matplotlib's defaults, Agg, fixed DPI, a
fixed SVG hash salt, no dates in the metadata), so that the same data give the same
bytes on every machine with the pinned plotting stack.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

# Agg, the file backend (no window, the same on every machine), unless a notebook chose its inline
# backend (``%matplotlib inline``), which shows each figure as an image; saving is Agg's either way
if "inline" not in str(matplotlib.get_backend(auto_select=False) or ""):
    matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

from pipeline.core.io import replacing  # noqa: E402

DPI = 100


def _min_width_px() -> int:
    from pipeline.setup.config import report_settings

    return int(report_settings("figures")["min_width_px"])


#: the narrowest PNG the report embeds (conf/report/figures.yaml): a narrower figure is saved at a higher DPI
MIN_WIDTH_PX = _min_width_px()


STYLE = {
    "figure.figsize": (7.0, 5.0),
    "figure.dpi": DPI,
    "savefig.dpi": "figure",   # the figure's own DPI: styled() raises it so the PNG is MIN_WIDTH_PX wide
    "font.family": "DejaVu Sans",   # ships with matplotlib: no system font enters the image
    "font.size": 10,
    "axes.grid": True,
    "grid.alpha": 0.4,
    "lines.linewidth": 1.4,
    "legend.fontsize": 8,
    "legend.framealpha": 0.8,
    "svg.hashsalt": "pendulum-repro",
    "svg.fonttype": "path",
    "path.simplify": True,
    # a title at the top of its axes (y = 1), where matplotlib's automatic placement leaves every
    # title of the report (no tick labels on top, no y offset text under a title: the same bytes),
    # without re-measuring the y axis's ticks for each titled axes in each draw (png and svg both)
    "axes.titley": 1.0,
}


#: metadata without dates or versions: the bytes depend only on the drawing
SAVE_KWARGS = {"png": {"metadata": {"Software": None}}, "svg": {"metadata": {"Date": None, "Creator": None}}}


COLORS = ("C0", "C3", "C2", "C1", "C4")


def save(fig, base: Path, formats: tuple[str, ...] = ("png", "svg")) -> dict[str, Path]:
    """``base.png`` and ``base.svg`` (``formats``), each written to a unique temporary name beside it
    and renamed into place (two reports saving the same figure at once both succeed); closes the figure.
    A figure with a layout engine is laid out once, before the first format: every format keeps its
    axes' positions."""
    base.parent.mkdir(parents=True, exist_ok=True)
    out = {}
    try:
        with plt.style.context(STYLE, after_reset=True):
            if fig.get_layout_engine() is not None:
                # laid out once here, the engine then removed: with it, each savefig would draw the figure
                # twice (a draw without rendering to lay it out, then the real one, which lays it out again),
                # for each format; the same bytes (docs/performance.md)
                fig.draw_without_rendering()
                fig.set_layout_engine(None)
            for ext in formats:
                path = base.with_suffix(f".{ext}")
                with replacing(path) as tmp:
                    fig.savefig(tmp, format=ext, **SAVE_KWARGS[ext])
                out[ext] = path
    finally:
        plt.close(fig)
    return out


def styled(plot, *args):
    """``plot(*args)`` (a function returning a figure) drawn under :data:`STYLE`."""
    with plt.style.context(STYLE, after_reset=True):
        fig = plot(*args)
    if isinstance(fig, matplotlib.figure.Figure):
        dpi = max(DPI, MIN_WIDTH_PX / fig.get_figwidth())
        fig.set_dpi(dpi)
        # savefig(dpi="figure") reads the DPI the figure was created with, not the one set after
        # (a matplotlib internal: docs/architecture.md, "Library internals")
        fig._original_dpi = dpi
    return fig
