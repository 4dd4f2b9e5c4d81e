"""CI figure regression: the data behind each figure and its rendered image.

Every static figure of the report but ``golden.NOT_COVERED`` (the thesis figures, the
motor / two-wheel figures of ``golden.EXTRA``, the linear analyses, tuning sweeps,
control effort and ambiguity figures, the regions of attraction and the robustness study) is computed fresh (runs simulated, no cache; the
figure's ``data(ctx)`` by the report's own code in a ``golden.FigureContext``), then
- its data (each run's trajectory sampled at whole seconds, key metrics; the numbers
  ``data(ctx)`` computed: poles, Bode data, margins, stability maps, sweep metrics, each start's
  class in a region of attraction, each Monte Carlo draw's) is
  compared with ``tests/golden/<id>.json`` within the per-quantity tolerances stored
  in that file, measured by ``make baselines`` from rounding-level perturbations
  (``golden.PERTURBATIONS``; docs/regression.md);
- their image, drawn by the report's own plot function, is compared by pytest-mpl
  with ``tests/baseline/`` (RMS tolerance below). A failure leaves the result, the
  baseline and their difference under ``outputs/test-figures/``.

``make baselines`` regenerates both on purpose (docs/regression.md). The data check
must still bite: a 2 % change of one physical parameter fails it, thesis and motor
figures alike (``test_two_percent_parameter_change_fails``), and the analyses' data
(``test_two_percent_change_fails_figure_data``).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from pipeline.plots.style import SAVE_KWARGS, STYLE
from pipeline.report.figures import render, thesis_title
from pipeline.report.registry import FigureItem
from pipeline.store.compose import resolved_config
from pipeline.testing import golden

ITEMS = {item.id: item for item in golden.items()}
BASELINE_DIR = Path(__file__).parent / "baseline"
#: RMS pixel difference (0-255) tolerated; the pinned stack draws byte-identical images,
#: so this only absorbs anti-aliasing noise, not a moved curve (the golden data catch those)
IMAGE_TOLERANCE = 0.5
#: under pytest-xdist (make test) one worker runs the whole module: the figures are simulated once
pytestmark = pytest.mark.xdist_group("figures")


@pytest.fixture(scope="module")
def simulated():
    cache = {}

    def get(run):   # by overrides: figures label the same run differently
        if run.overrides not in cache:
            cache[run.overrides] = golden.fresh(run)
        return cache[run.overrides]
    return get


@pytest.fixture(scope="module")
def extras(simulated):
    """Each figure's ``data(ctx)``, computed once for the data and the image check (its analyses
    shared between figures, as in the report's memo)."""
    ctx, cache = golden.FigureContext(simulated), {}

    def get(fig_id):
        if fig_id not in cache:
            item = ITEMS[fig_id]
            cache[fig_id] = item.data(ctx) if item.data else {}
        return cache[fig_id]
    return get


@pytest.mark.parametrize("fig_id", sorted(ITEMS))
def test_figure_data_matches_golden(fig_id, simulated, extras):
    path = golden.GOLDEN_DIR / f"{fig_id}.json"
    assert path.exists(), f"no golden data {path}; run `make baselines`"
    stored = json.loads(path.read_text())
    new = golden.entry(ITEMS[fig_id], simulated, extras(fig_id) if golden.records_extra(ITEMS[fig_id]) else None)
    def commands(e):
        return e.get("command") or {k: v["command"] for k, v in e["runs"].items()}
    assert commands(stored) == commands(new)
    diffs = golden.compare_entry(new, stored)
    assert not diffs, f"{fig_id} changed:\n" + "\n".join(diffs)


@pytest.mark.parametrize("fig_id", sorted(ITEMS))
@pytest.mark.mpl_image_compare(baseline_dir="baseline", tolerance=IMAGE_TOLERANCE, style=STYLE,
                               savefig_kwargs=SAVE_KWARGS["png"])
def test_figure_image(fig_id, simulated, extras):
    item = ITEMS[fig_id]
    trajectories = {role: simulated(run)[0] for role, run in item.runs.items()}
    title = item.title
    if item.thesis_figure is not None:
        title = thesis_title(item, resolved_config(item.runs["simulated"].overrides)["scenario"])
    shown = FigureItem(**{**item.__dict__, "title": title, "data": None})
    return render(shown, trajectories, extras(fig_id))


def test_every_figure_is_covered_or_says_why():
    """A figure added to the report joins the regression (golden data and an image baseline) unless
    it is named in golden.NOT_COVERED with the reason; animations are left out as a kind."""
    from pipeline.report.registry import FIGURES

    assert all(f.id in ITEMS or f.id in golden.NOT_COVERED or f.media == "animation" for f in FIGURES)
    assert set(golden.NOT_COVERED) <= {f.id for f in FIGURES} and all(golden.NOT_COVERED.values())
    assert not set(golden.NOT_COVERED) & set(ITEMS)
    for fig_id, item in ITEMS.items():
        assert (baseline := BASELINE_DIR / f"test_figure_image_{fig_id}.png").exists(), f"no image {baseline}"
        if golden.records_extra(item):
            assert "extra" in json.loads((golden.GOLDEN_DIR / f"{fig_id}.json").read_text()), fig_id


def test_flatten():
    """A figure's data as golden quantities: numeric lists whole, mixed lists per entry, trajectories sampled."""
    df = pd.DataFrame({"t": [0.0, 0.5, 1.0], "theta": [0.1, 0.2, 0.3]})
    flat = golden.flatten({"a": {"poles": [[-1.0, 2.0], [-1.0, -2.0]], "n": 3}, "v": [0.5, None], "s": "x",
                           "run": df, "w": float("nan"), "e": ()})
    assert flat == {"a.poles": [-1.0, 2.0, -1.0, -2.0], "a.n": 3, "v[0]": 0.5, "v[1]": None, "s": "x",
                    "run.samples.t": [0.0, 1.0], "run.samples.theta": [0.1, 0.3], "run.n_samples": 3, "w": "nan",
                    "e": []}
    nominal = {"values": flat}
    moved = json.loads(json.dumps(nominal))
    moved["values"]["a.poles"][1] += 1e-9
    tol = golden.tolerances(nominal, {"m": moved}, None)["values"]
    assert tol["a.poles"] == {"atol": pytest.approx(1e-8), "spread": pytest.approx(1e-9), "by": "m", "rule": "factor"}
    assert tol["a.n"] == tol["v[1]"] == tol["s"] == tol["run.n_samples"] == {"exact": True}
    assert tol["v[0]"]["rule"] == "floor"
    record = {**nominal, "tolerances": {"values": tol}}
    assert golden.compare(moved, record) == []
    far = json.loads(json.dumps(moved))
    far["values"]["a.poles"][1] += 1e-7
    far["values"]["a.n"] = 4
    del far["values"]["s"]
    assert [d.split(":")[0] for d in golden.compare(far, record)] == [
        "quantities added [], removed ['s']", "values.a.poles [1]", "values.a.n", "values.s"]
    with pytest.raises(golden.IllConditioned):
        golden.tolerances(nominal, {"m": far}, None)


def test_class_columns():
    """A region's per-start classes are one exact quantity each, a changed start reported by count;
    the analysis' wall time is left out."""
    extra = {"lqr": {"grid": {"theta0": [-1.0, 0.0, 1.0], "outcome": ["fallen", "ok", "ok"],
                              "recovered": [False, True, False]}, "summary": {"seconds": 1.5, "n_starts": 3}}}
    flat = golden.flatten(extra)
    assert flat == {"lqr.grid.theta0": [-1.0, 0.0, 1.0], "lqr.grid.outcome": ["fallen", "ok", "ok"],
                    "lqr.grid.recovered": [False, True, False], "lqr.summary.n_starts": 3}
    nominal = {"values": flat}
    tol = golden.tolerances(nominal, {"m": nominal}, None)["values"]
    assert tol["lqr.grid.outcome"] == tol["lqr.grid.recovered"] == {"exact": True}
    record = {**nominal, "tolerances": {"values": tol}}
    moved = json.loads(json.dumps(nominal))
    moved["values"]["lqr.grid.outcome"][0] = "ok"
    moved["values"]["lqr.grid.recovered"][0] = True
    assert golden.compare(moved, record) == [
        "values.lqr.grid.outcome: 1 of 3 differ ([0] 'ok' != 'fallen')",
        "values.lqr.grid.recovered: 1 of 3 differ ([0] True != False)"]
    assert math.isinf(golden.worst_ratio(moved, record)[0])
    with pytest.raises(golden.IllConditioned, match="1 of 3 differ"):
        golden.tolerances(nominal, {"m": moved}, None)


def test_golden_tolerances_are_stated():
    """Every golden quantity has a measured tolerance, and every file says how it was measured."""
    names = {p.name for p in golden.PERTURBATIONS}
    for fig_id in ITEMS:
        stored = json.loads((golden.GOLDEN_DIR / f"{fig_id}.json").read_text())
        prov = stored["provenance"]
        if "extra" in stored:
            _extra_tolerances_stated(fig_id, stored["extra"], names)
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


def _extra_tolerances_stated(fig_id, record, names):
    for section, key, value in golden.quantities(record):
        slot = golden._tol_slot(record["tolerances"], section, key)
        where = f"{fig_id} data {key}"
        assert section == "values" and slot is not None, where
        if golden._is_exact(section, value):
            assert slot == {"exact": True}, where
            continue
        assert slot["by"] in names | {None} and slot["spread"] >= 0, where
        assert slot["atol"] >= golden.SAFETY_FACTOR * slot["spread"], where
        if slot["rule"] == "grid":   # a sweep's or the robustness draws' settling times, read on the 0.01 s grid
            assert slot["atol"] >= 1.5 * 0.01 - 1e-12, where
            assert str(record["values"].get("metric", "")).startswith("settling") or ".settling_time" in key, where
        else:
            assert slot["atol"] >= golden.floor(value), where
            assert slot["rule"] == ("factor" if golden.SAFETY_FACTOR * slot["spread"] >= golden.floor(value)
                                    else "floor"), where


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


#: 2 % of the pendulum's pivot-to-centre distance l = 0.239 m. Beq, the check above, does not reach the
#: (4.19) loop's linearization: the feedback linearization cancels it exactly (tuning sweeps and
#: stability maps move by < 0.01 tolerance); l changes its internal dynamics and every LQR model.
TWO_PERCENT_L = "plant.params.l=0.24378"


#: the same for the two-wheeled robot: its axle-to-centre-of-mass distance L = 0.072 m, +2 %
TWO_PERCENT_L_TWO_WHEEL = "plant.params.L=0.07344"


@pytest.mark.parametrize("fig_id", ["bode_lqr", "poles_io_lyapunov", "tuning_sweep_c1", "tuning_c1_boundary",
                                    "effort_fig09"])
def test_two_percent_change_fails_figure_data(fig_id, simulated):
    """The figures' computed data bite too: a 2 % change of l moves the LQR loop's Bode data and margins,
    the root locus of (4.19), a tuning sweep's metrics (its runs) and the c1 stability boundary with the
    runs on both sides by more than 100 tolerances; the effort figure's runs move, its supply lines
    (the motor's) do not."""
    item = ITEMS[fig_id]
    stored = json.loads((golden.GOLDEN_DIR / f"{fig_id}.json").read_text())
    new = golden.entry(item, lambda run: simulated(run.with_overrides(TWO_PERCENT_L)),
                       item.data(golden.FigureContext(simulated, overrides=(TWO_PERCENT_L,))))
    diffs = golden.compare_entry(new, stored)
    for role, record in golden.run_records(stored).items():
        ratio, where = golden.worst_ratio(golden.run_records(new)[role], record)
        assert ratio > 100, f"{fig_id} {role}: a 2 % change moves {where} only {ratio:.3g} tolerances"
    ratio, where = golden.worst_ratio(new["extra"], stored["extra"])
    if fig_id.startswith("effort"):
        assert ratio == 0 and diffs and not any(d.startswith("data: ") for d in diffs), (fig_id, ratio, where)
    else:
        assert ratio > 100 and any(d.startswith("data: ") for d in diffs), f"{fig_id}: {where} moves {ratio:.3g} tol"


@pytest.mark.parametrize(("fig_id", "kind", "loop", "change"), [
    ("roa_cart", "roa", "io_linearization", TWO_PERCENT_L),
    ("roa_two_wheel", "roa", "two_wheel servo_lqr", TWO_PERCENT_L_TWO_WHEEL),
    ("roa_cart_bounded", "roa", "io_lyapunov, force clipped at ±6.04 N", TWO_PERCENT_L),
    ("robustness_cart", "robustness", "io_lyapunov", TWO_PERCENT_L)])
def test_two_percent_change_fails_analysis_data(fig_id, kind, loop, change, extras):
    """The regions of attraction and the robustness study bite too: the figure's data with one loop
    computed under a 2 % change of the pendulum length (one loop only, to save the test's CPU; the other
    loops as stored) fail the figure's data check: starts change class (an exact quantity: an infinite
    ratio), the largest recoverable angle and the fraction recovered move (roa), the draws' peak
    angles move by more than 100 tolerances (robustness). docs/regression.md gives every loop's change."""
    from pipeline.report import beyond

    stored = json.loads((golden.GOLDEN_DIR / f"{fig_id}.json").read_text())
    changed = {**extras(fig_id), loop: beyond._analysis(golden.FigureContext(overrides=(change,)), kind, loop)}
    new = golden.entry(ITEMS[fig_id], extra=changed)
    diffs = golden.compare_entry(new, stored)
    assert diffs and all(d.startswith(f"data: values.{loop}.") for d in diffs), diffs
    ratio, where = golden.worst_ratio(new["extra"], stored["extra"])
    assert ratio > 100, f"{fig_id}: {where} moves {ratio:.3g} tol"
    if kind == "roa":   # 2 of io_linearization's 625 starts recovered, 4 of the robot's fallen
        assert any(" of 625 differ (" in d for d in diffs), diffs
        assert any(d.startswith(f"data: values.{loop}.summary.fraction_recovered") for d in diffs), diffs


def test_a_narrow_figure_is_saved_min_width_px_wide_by_the_report_and_by_the_image_tests(tmp_path):
    """``styled`` raises a narrow figure's DPI so its PNG is ``conf/report/figures.yaml: min_width_px``
    wide, through the report's ``save`` and through ``savefig`` under :data:`STYLE` (how pytest-mpl saves
    the image tests'); the figure's own DPI (100) would give 420 px. It rests on matplotlib reading
    ``Figure._original_dpi`` for ``dpi="figure"`` (docs/architecture.md, "Library internals")."""
    import matplotlib.pyplot as plt
    from PIL import Image

    from pipeline.plots.style import DPI, MIN_WIDTH_PX, save, styled

    def narrow():
        fig, ax = plt.subplots(figsize=(4.2, 3.0))
        ax.plot([0, 1], [0, 1])
        return fig

    assert 4.2 * DPI < MIN_WIDTH_PX
    save(styled(narrow), tmp_path / "report", ("png",))
    fig = styled(narrow)
    with plt.style.context(STYLE, after_reset=True):
        fig.savefig(tmp_path / "mpl.png", **SAVE_KWARGS["png"])
    plt.close(fig)
    for name in ("report.png", "mpl.png"):
        assert Image.open(tmp_path / name).size[0] == MIN_WIDTH_PX, name
