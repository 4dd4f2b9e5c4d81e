"""CI figure regression: the data behind each thesis figure and its rendered image.

Each figure is simulated fresh (no cache), then
- its data (trajectory sampled at whole seconds, key metrics) is compared with
  ``tests/golden/<id>.json`` within the tolerances stored in that file;
- its image, drawn by the report's own plot function, is compared by pytest-mpl
  with ``tests/baseline/`` (RMS tolerance below). A failure leaves the result, the
  baseline and their difference under ``outputs/test-figures/``.

``make baselines`` regenerates both on purpose (see README, "The report").
"""
from __future__ import annotations

import json

import pytest

from pipeline.report import golden
from pipeline.report.cache import resolved_config
from pipeline.report.figures import SAVE_KWARGS, STYLE, render, thesis_title
from pipeline.report.registry import FigureItem

ITEMS = {item.id: item for item in golden.thesis_items()}
#: RMS pixel difference (0-255) tolerated; the pinned stack draws byte-identical images,
#: so this only absorbs anti-aliasing noise, not a moved curve (the golden data catch those)
IMAGE_TOLERANCE = 0.5


@pytest.fixture(scope="module")
def simulated():
    cache = {}

    def get(fig_id):
        if fig_id not in cache:
            cache[fig_id] = golden.fresh(ITEMS[fig_id].runs["simulated"])
        return cache[fig_id]
    return get


@pytest.mark.parametrize("fig_id", sorted(ITEMS))
def test_figure_data_matches_golden(fig_id, simulated):
    path = golden.GOLDEN_DIR / f"{fig_id}.json"
    assert path.exists(), f"no golden data {path}; run `make baselines`"
    stored = json.loads(path.read_text())
    assert stored["command"] == ITEMS[fig_id].runs["simulated"].command
    diffs = golden.compare(golden.figure_data(*simulated(fig_id)), stored)
    assert not diffs, f"{fig_id} changed:\n" + "\n".join(diffs)


@pytest.mark.parametrize("fig_id", sorted(ITEMS))
@pytest.mark.mpl_image_compare(baseline_dir="baseline", tolerance=IMAGE_TOLERANCE, style=STYLE,
                               savefig_kwargs=SAVE_KWARGS["png"])
def test_figure_image(fig_id, simulated):
    df, _ = simulated(fig_id)
    item = ITEMS[fig_id]
    scenario = resolved_config(item.runs["simulated"].overrides)["scenario"]
    shown = FigureItem(**{**item.__dict__, "title": thesis_title(item, scenario)})
    return render(shown, {"simulated": df})


def test_golden_tolerances_are_stated():
    for fig_id in ITEMS:
        stored = json.loads((golden.GOLDEN_DIR / f"{fig_id}.json").read_text())
        assert set(stored["tolerances"]) == set(golden.TOLERANCES)
