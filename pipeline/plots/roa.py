"""The region-of-attraction heatmap (:mod:`pipeline.analysis.roa`) and the atomic PNG + SVG save."""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.analysis.roa import CLASSES, classes
from pipeline.core.io import replacing

COLOURS = ("#2e7d32", "#f9a825", "#c62828", "#6a1b9a", "#212121", "#1565c0")


def heatmap(frames: Mapping[str, pd.DataFrame], summaries: Mapping[str, dict] | None = None):
    """One panel per controller: outcome over the first two grid axes (deg for the angle).

    With a third grid axis, the colour is the fraction of its values recovered from.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    summaries = summaries or {}
    n = len(frames)
    cols = min(n, 4)
    rows = int(np.ceil(n / cols))
    # one panel: wide enough for the classes' legend below it
    fig, axs = plt.subplots(rows, cols, figsize=(max(3.6 * cols + 0.6, 5.6), 3.3 * rows + 0.9), squeeze=False,
                            sharex=True, sharey=True, constrained_layout=True)
    fraction_mode = False
    for ax, (label, f) in zip(axs.flat, frames.items()):
        summ = summaries.get(label, {})
        names = list(summ.get("axes") or [c[:-1] for c in f.columns if c.endswith("0") and f[c].nunique() > 1])
        a, b = names[0], names[1]
        xa, xb = np.unique(f[f"{a}0"]), np.unique(f[f"{b}0"])
        angle = summ.get("angle_state", a)
        deg = lambda name, v: np.degrees(v) if name == angle else v  # noqa: E731
        if len(names) > 2:
            fraction_mode = True
            z = f.groupby([f"{a}0", f"{b}0"])["recovered"].mean().unstack().to_numpy().T
            # rasterized: the SVG embeds one image instead of a path per cell (10x smaller, 3x faster)
            mesh = ax.pcolormesh(deg(a, xa), deg(b, xb), z, cmap="Greens", vmin=0, vmax=1, shading="nearest",
                                 rasterized=True)
        else:
            z = pd.Series(classes(f), index=pd.MultiIndex.from_arrays([f[f"{a}0"], f[f"{b}0"]])
                          ).unstack().to_numpy().T
            ax.pcolormesh(deg(a, xa), deg(b, xb), z, cmap=ListedColormap(COLOURS),
                          norm=BoundaryNorm(np.arange(len(CLASSES) + 1) - 0.5, len(CLASSES)), shading="nearest",
                          rasterized=True)
        title = label
        if summ:
            title += (f"\n{100 * summ['fraction_recovered']:.0f} % recovered, "
                      f"|{symbol(a)}₀| ≤ {summ['largest_recoverable_abs_angle_deg']:.1f}° at rest")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(axis_label(a, deg(a, 1.0) != 1.0))
        ax.set_ylabel(axis_label(b, deg(b, 1.0) != 1.0))
    for ax in list(axs.flat)[n:]:
        ax.set_visible(False)
    if fraction_mode:
        fig.colorbar(mesh, ax=axs, label="fraction of the third axis recovered", shrink=0.8)
    else:
        # the end stop's class only where a track has them (a finite track.half_length) and a start reached one
        stops = any((f["outcome"] == "track_limit").any() for f in frames.values())
        shown = [(c, k) for c, k in zip(COLOURS, CLASSES) if k != "track_limit" or stops]
        fig.legend(handles=[Patch(color=c, label=k) for c, k in shown],
                   loc="outside lower center", ncol=min(len(shown), 2 * cols + 1), fontsize=8)  # 1 panel: 2 rows
    return fig


#: a state's symbol on an axis (the report's other figures write θ, not "theta")
SYMBOLS = {"theta": "θ", "theta_dot": "θ̇", "psi": "ψ", "psi_dot": "ψ̇", "x": "x", "x_dot": "ẋ"}


def symbol(name: str) -> str:
    return SYMBOLS.get(name, name)


def axis_label(name: str, degrees: bool) -> str:
    """``θ₀ [deg]``, ``θ̇₀ [rad/s]``, ``x₀ [m]``: a start's axis as every other figure labels its unit."""
    unit = "deg" if degrees else ("rad/s" if name.endswith("_dot") and name.startswith(("theta", "psi"))
                                  else "m/s" if name == "x_dot" else "m" if name == "x" else "")
    return f"{symbol(name)}₀" + (f" [{unit}]" if unit else "")


def save_figure(fig, stem: Path) -> None:
    import matplotlib.pyplot as plt

    from pipeline.plots.style import SAVE_KWARGS, STYLE

    stem.parent.mkdir(parents=True, exist_ok=True)
    for ext in ("png", "svg"):  # a unique temporary name per writer, renamed into place
        # no date in the metadata and a fixed hash salt for the SVG's ids: identical runs, identical bytes
        with replacing(stem.with_suffix(f".{ext}"), suffix=f".tmp.{ext}") as tmp, \
                plt.rc_context({"svg.hashsalt": STYLE["svg.hashsalt"]}):
            fig.savefig(tmp, format=ext, dpi=130, bbox_inches="tight", **SAVE_KWARGS[ext])
    plt.close(fig)
