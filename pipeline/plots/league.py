"""The league's bar chart (:mod:`pipeline.analysis.league`): one panel per scorecard column."""
from __future__ import annotations

import numpy as np
import pandas as pd

#: the panels: column, axis label, the column's interval (lo, hi) or None
PANELS = (("roa_fraction", "ROA: recovered, cart settled (%)", None),
          ("roa_bounded_fraction", "ROA, force bounded (%)", None),
          ("mc_10", "Monte Carlo ±10 %: success (%)", ("mc_10_lo", "mc_10_hi")),
          ("mc_20", "Monte Carlo ±20 %: success (%)", ("mc_20_lo", "mc_20_hi")),
          ("mc_30", "Monte Carlo ±30 %: success (%)", ("mc_30_lo", "mc_30_hi")),
          ("rms_F", "Fig. 9: RMS force (N)", None), ("peak_F", "Fig. 9: peak |F| (N)", None),
          ("settling_x", "Fig. 9: cart settling (s)", None), ("peak_Va", "Fig. 9, motor: peak |Va| (V)", None),
          ("v_min_supply", "Fig. 9, motor: least supply (V)", None),
          ("rms_theta_deg", "noise: RMS θ (deg)", None), ("rms_x_err", "noise: RMS x (m)", None),
          ("delay_margin", "delay margin, by simulation (s)", None))
PERCENT = ("roa_fraction", "roa_bounded_fraction", "mc_10", "mc_20", "mc_30")


def bars(table: pd.DataFrame):
    """Horizontal bars, a panel per column of :data:`PANELS` that ``table`` has; a row whose value is NaN
    (the cart not settled within the horizon) is marked 'n/a'; the Monte Carlo panels carry the
    bootstrap intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [p for p in PANELS if p[0] in table]
    ncol = 3
    nrow = -(-len(panels) // ncol)
    labels = table["row"].tolist()
    y = np.arange(len(labels))
    fig, axs = plt.subplots(nrow, ncol, figsize=(11, (0.32 * len(labels) + 1.2) * nrow), sharey=True,
                            constrained_layout=True, squeeze=False)
    for ax, (col, name, ci) in zip(axs.ravel(), panels):
        scale = 100.0 if col in PERCENT else 1.0
        v = table[col].to_numpy(float) * scale
        ax.barh(y, np.nan_to_num(v), color="#1565c0")
        if ci is not None and all(c in table for c in ci):
            lo, hi = (table[c].to_numpy(float) * scale for c in ci)
            ax.errorbar(v, y, xerr=np.vstack((v - lo, hi - v)), fmt="none", ecolor="k", capsize=2, lw=0.8)
        for i in np.flatnonzero(~np.isfinite(v)):
            ax.text(0, y[i], " n/a", va="center", fontsize=7)
        if col in PERCENT:
            ax.set_xlim(0, 100)
        ax.set_xlabel(name, fontsize=8)
        ax.set_yticks(y, labels, fontsize=8)
        ax.invert_yaxis() if ax is axs.ravel()[0] else None
    for ax in axs.ravel()[len(panels):]:
        ax.set_visible(False)
    return fig
