"""CI figure regression: the data behind each figure and its rendered image.

The thesis figures (Figs 4-13) and the motor / two-wheel figures of
``golden.EXTRA`` are simulated fresh (no cache), then
- their data (each run's trajectory sampled at whole seconds, key metrics) is
  compared with ``tests/golden/<id>.json`` within the per-quantity tolerances stored
  in that file, measured by ``make baselines`` from rounding-level perturbations
  (``golden.PERTURBATIONS``; docs/regression.md);
- their image, drawn by the report's own plot function, is compared by pytest-mpl
  with ``tests/baseline/`` (RMS tolerance below). A failure leaves the result, the
  baseline and their difference under ``outputs/test-figures/``.

``make baselines`` regenerates both on purpose (docs/regression.md). The data check
must still bite: a 2 % change of one physical parameter fails it, thesis and motor
figures alike (``test_two_percent_parameter_change_fails``).
"""
from __future__ import annotations

import json
import math

import pytest

from pipeline.plots.style import SAVE_KWARGS, STYLE
from pipeline.report import golden
from pipeline.report.cache import resolved_config
from pipeline.report.figures import render, thesis_title
from pipeline.report.registry import FigureItem
from pipeline.report.report import Context

ITEMS = {item.id: item for item in golden.items()}
#: RMS pixel difference (0-255) tolerated; the pinned stack draws byte-identical images,
#: so this only absorbs anti-aliasing noise, not a moved curve (the golden data catch those)
IMAGE_TOLERANCE = 0.5
#: under pytest-xdist (make test) one worker runs the whole module: the figures are simulated once
pytestmark = pytest.mark.xdist_group("figures")


@pytest.fixture(scope="module")
def simulated():
    cache = {}

    def get(run):
        if run not in cache:
            cache[run] = golden.fresh(run)
        return cache[run]
    return get


@pytest.mark.parametrize("fig_id", sorted(ITEMS))
def test_figure_data_matches_golden(fig_id, simulated):
    path = golden.GOLDEN_DIR / f"{fig_id}.json"
    assert path.exists(), f"no golden data {path}; run `make baselines`"
    stored = json.loads(path.read_text())
    new = golden.entry(ITEMS[fig_id], simulated)
    def commands(e):
        return e.get("command") or {k: v["command"] for k, v in e["runs"].items()}
    assert commands(stored) == commands(new)
    diffs = golden.compare_entry(new, stored)
    assert not diffs, f"{fig_id} changed:\n" + "\n".join(diffs)


@pytest.mark.parametrize("fig_id", sorted(ITEMS))
@pytest.mark.mpl_image_compare(baseline_dir="baseline", tolerance=IMAGE_TOLERANCE, style=STYLE,
                               savefig_kwargs=SAVE_KWARGS["png"])
def test_figure_image(fig_id, simulated):
    item = ITEMS[fig_id]
    trajectories = {role: simulated(run)[0] for role, run in item.runs.items()}
    title = item.title
    if item.thesis_figure is not None:
        title = thesis_title(item, resolved_config(item.runs["simulated"].overrides)["scenario"])
    # data() of these figures reads configs only (e.g. the driver's voltage limit), never a run
    extra = item.data(Context(runner=None)) if item.data else {}
    shown = FigureItem(**{**item.__dict__, "title": title, "data": None})
    return render(shown, trajectories, extra)


def test_golden_tolerances_are_stated():
    """Every golden quantity has a measured tolerance, and every file says how it was measured."""
    names = {p.name for p in golden.PERTURBATIONS}
    for fig_id in ITEMS:
        stored = json.loads((golden.GOLDEN_DIR / f"{fig_id}.json").read_text())
        prov = stored["provenance"]
        assert {p["name"] for p in prov["perturbations"]} == names and all(p["what"] for p in prov["perturbations"])
        assert prov["safety_factor"] == golden.SAFETY_FACTOR >= 2
        assert prov["floor"] == {"ulps_of_magnitude": golden.FLOOR_ULPS, "abs": golden.FLOOR_ABS}
        assert prov["date"] and prov["method"] and {"python", "numpy", "scipy", "control"} <= set(prov["versions"])
        for role, record in golden.run_records(stored).items():
            tol = record["tolerances"]
            for section, key, value in golden.quantities(record):
                slot = golden._tol_slot(tol, section, key)
                where = f"{fig_id} {role} {golden._name(section, key)}"
                assert slot is not None, f"{where}: no tolerance"
                if section == "n_samples" or not (section == "samples" or golden._is_number(value)):
                    assert slot == {"exact": True}, where
                    continue
                assert slot["by"] in names | {None} and slot["spread"] >= 0, where
                assert slot["atol"] >= golden.SAFETY_FACTOR * slot["spread"], where
                if section == "metrics" and key.startswith("settling"):
                    assert slot["atol"] >= 1.5 * 0.01 - 1e-12, where   # one sample of the 0.01 s grid, and a half
                else:
                    assert slot["atol"] >= golden.floor(value), where
                    assert slot["rule"] == ("factor" if golden.SAFETY_FACTOR * slot["spread"] >= golden.floor(value)
                                            else "floor"), where
            assert len(tol["segments"]) == len(record["segments"]), fig_id


def test_tolerance_rule():
    """max(factor x spread, floor); settling times at least a grid sample; exact quantities exact."""
    nominal = {"samples": {"t": [0.0, 1.0], "x": [1.0, 2.0]}, "n_samples": 101, "segments": [{"reference": 0.5}],
               "metrics": {"outcome": "ok", "settling_time_x": 0.5, "settling_time_theta": None, "peak_abs_F": 3.0}}
    moved = json.loads(json.dumps(nominal))
    moved["samples"]["x"][1] += 1e-9
    moved["metrics"]["peak_abs_F"] -= 1e-13
    moved["metrics"]["settling_time_x"] = 0.51
    tol = golden.tolerances(nominal, {"a": nominal, "b": moved}, dt_out=0.01)
    assert tol["samples"]["x"] == {"atol": pytest.approx(1e-8), "spread": pytest.approx(1e-9), "by": "b",
                                   "rule": "factor"}
    assert tol["samples"]["t"]["atol"] == golden.FLOOR_ABS and tol["samples"]["t"]["rule"] == "floor"
    assert tol["metrics"]["peak_abs_F"]["atol"] == pytest.approx(1e-12)
    assert tol["metrics"]["settling_time_x"]["atol"] == pytest.approx(0.1 + 0.005)   # factor x one flipped sample
    assert tol["metrics"]["outcome"] == tol["metrics"]["settling_time_theta"] == tol["n_samples"] == {"exact": True}
    assert tol["segments"][0]["reference"]["atol"] == golden.FLOOR_ABS
    record = {**nominal, "tolerances": tol}
    assert golden.compare(moved, record) == [] and golden.worst_ratio(moved, record)[0] == pytest.approx(0.1)
    far = json.loads(json.dumps(moved))
    far["samples"]["x"][1] += 1e-7
    far["metrics"]["settling_time_x"] = 0.62
    assert [d.split(":")[0] for d in golden.compare(far, record)] == ["samples.x at t = 1 s", "metrics.settling_time_x"]
    for change in ({"outcome": "fallen"}, {"settling_time_theta": 3.0}):
        with pytest.raises(golden.IllConditioned):
            golden.tolerances(nominal, {"c": {**nominal, "metrics": {**nominal["metrics"], **change}}}, 0.01)
    assert math.isinf(golden.worst_ratio({**moved, "n_samples": 100}, record)[0])


#: a physical parameter changed by 2 %: the cart's viscous damping 5.4 -> 5.3 N s/m
TWO_PERCENT = "plant.params.Beq=5.3"


@pytest.mark.parametrize("fig_id", ["fig09", "motor_fig09", "motor_fig12"])
def test_two_percent_parameter_change_fails(fig_id, simulated):
    """The data check still bites: a 2 % change of Beq is far outside the measured tolerances, in
    the thesis figure and in the DC motor's run (``motor_fig09``'s ideal run is ``fig09``'s), also
    with measurement noise and a square reference (``motor_fig12``)."""
    stored = json.loads((golden.GOLDEN_DIR / f"{fig_id}.json").read_text())
    new = golden.entry(ITEMS[fig_id], lambda run: simulated(run.with_overrides(TWO_PERCENT)))
    diffs = golden.compare_entry(new, stored)
    assert diffs
    for role, record in golden.run_records(stored).items():
        ratio, where = golden.worst_ratio(golden.run_records(new)[role], record)
        assert ratio > 100, f"{fig_id} {role}: a 2 % change moves {where} only {ratio:.3g} tolerances"
        assert any(d.startswith(f"{role}: " if role else "samples.") for d in diffs), (fig_id, role)
