"""The thesis figures (Figs 4-13) in the report's registry, and :func:`render`: every figure
of the report, the tests' images and the baselines are drawn by a function of
:mod:`pipeline.plots` under :data:`pipeline.plots.style.STYLE` and saved by
:func:`pipeline.plots.style.save`.
"""
from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

from pipeline.plots.style import styled
from pipeline.plots.thesis import thesis_layout
from pipeline.report.registry import FigureItem, figure
from pipeline.setup.config import thesis_figures
from pipeline.store.runs import scenario_run


def render(item: FigureItem, trajectories: Mapping[str, pd.DataFrame], extra: dict | None = None):
    """The figure of ``item`` drawn from ``trajectories`` under :data:`STYLE`."""
    return styled(item.plot, trajectories, item, extra or {})


def thesis_title(item: FigureItem, scenario: dict) -> str:
    """A thesis figure's title, from its scenario config's ``scenario.title``."""
    return item.title or f"Fig. {item.thesis_figure} — {scenario['title']}"


# Figures 4-13: one per scenario config with a thesis figure number (scenario.figure); title and caption
# come from the config.
for _num, _name in thesis_figures().items():
    figure(FigureItem(id=f"fig{_num:02d}", section="thesis", title="", caption="",
                      runs={"simulated": scenario_run(_name)}, plot=thesis_layout, thesis_figure=_num))
