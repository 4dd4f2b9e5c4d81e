"""The controller league (docs/league.md): measurements that are the same for every controller.

- :func:`total_variation_rate`: chattering, the total variation of the command per second.
"""
from __future__ import annotations

import numpy as np


def total_variation_rate(t, u) -> float:
    """``sum |u[i+1] - u[i]| / (t[-1] - t[0])`` on the sampled grid (N/s for a force): the
    chattering measure. On a grid of step ``h`` it misses what happens between two samples, so
    two grids compare only at the same ``h``."""
    t, u = np.asarray(t, float), np.asarray(u, float)
    return float(np.abs(np.diff(u)).sum() / (t[-1] - t[0]))
