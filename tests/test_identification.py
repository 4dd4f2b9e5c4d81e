"""Friction identification from a trajectory (pipeline/analysis/identification.py, `identify`)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from pipeline.analysis import identification as I
from pipeline.setup.config import conf_settings
from tests.conftest import in_process

CONF = conf_settings("identify.yaml")
SET, CHECK = CONF["identify"], CONF["check"]
pytestmark = pytest.mark.xdist_group("identification")


@pytest.fixture(scope="module")
def measured():
    return I.simulated_experiment(SET, CHECK["truth"], CHECK["noise"], CHECK["seed"])


@pytest.fixture(scope="module")
def identified(measured):
    return I.identify(measured, SET)


def test_the_round_trip_finds_beq_and_bp_within_the_bounds(identified):
    """A Fig. 5 release simulated with Beq = 4.0, Bp = 0.004 and noise on x (1e-4 m) and theta
    (1e-3 rad), fitted from the thesis's 5.4 and 0.0024: within 5 % and 10 %."""
    assert identified["identifiable"]
    for k, truth in CHECK["truth"].items():
        assert abs(identified["params"][k]["value"] - truth) / truth <= CHECK["bounds"][k]


def test_the_standard_errors_are_honest(identified):
    """The truth inside +-3 standard errors, and the residuals at the noise's own level (a misfit
    would show as residuals above it and shrink nothing)."""
    for k, truth in CHECK["truth"].items():
        lo, hi = identified["params"][k]["within_3_se"]
        assert lo <= truth <= hi
    for c in ("x", "theta"):
        assert 0.9 < identified["residual_rms"][c] / CHECK["noise"][c] < 1.1


def test_what_the_data_cannot_tell_apart_gets_no_number(measured):
    """J against l in a free response: no value, the reason instead (the Jacobian at the start shows it)."""
    out = I.identify(measured, dict(SET, params=["J", "l"], max_evaluations=4))
    assert not out["identifiable"]
    assert all(v["value"] is None and "not identifiable" in v["why"] for v in out["params"].values())


def test_the_command_writes_identified_json_and_overwrites_nothing(tmp_path, measured):
    csv = tmp_path / "release.csv"
    measured[measured["t"] <= 5.0].to_csv(csv, index=False)
    out = tmp_path / "out"
    r = in_process("pipeline.cli.identify", str(csv), "--out", str(out))
    assert r.returncode == 0, r.stderr
    data = json.loads((out / "release" / "identified.json").read_text())
    assert set(data["params"]) == {"Beq", "Bp"} and data["engine"] == "compiled"
    again = in_process("pipeline.cli.identify", str(csv), "--out", str(out))
    assert again.returncode == 2 and "exists" in again.stderr and len(again.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("change, expect", [
    (lambda d: d.drop(columns="theta"), "no column(s) theta"),
    (lambda d: d.assign(t=d["t"] ** 1.01), "evenly spaced"),
    (lambda d: d.assign(F=1.0), "column F is not zero"),
    (lambda d: d.assign(x=np.where(d.index == 3, np.nan, d["x"])), "not finite"),
])
def test_a_bad_measurement_is_one_line_and_nothing_written(tmp_path, measured, change, expect):
    csv = tmp_path / "bad.csv"
    change(measured.head(50).copy()).to_csv(csv, index=False)
    r = in_process("pipeline.cli.identify", str(csv), "--out", str(tmp_path / "out"))
    assert r.returncode == 2 and expect in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_only_plant_overrides_are_taken(tmp_path, measured):
    csv = tmp_path / "m.csv"
    measured.head(50).to_csv(csv, index=False)
    r = in_process("pipeline.cli.identify", str(csv), "--out", str(tmp_path / "out"), "sim.t_end=3")
    assert r.returncode == 2 and "plant overrides only" in r.stderr


def test_the_coulomb_friction_switched_on_is_fitted_too():
    """Coulomb friction on the cart switched on by the overrides (its level the fit's start, 0.3 N) is
    fitted with Beq and Bp: a 3 s release simulated with Beq = 4.0, Bp = 0.004 and 0.2 N, the check's
    noise, gives 3.9988 +- 0.0014, 0.0039999 +- 7e-7 and 0.19988 +- 0.00023 N (measured), each truth
    inside +-3 standard errors; a friction the overrides leave off is not fitted."""
    truth = {**CHECK["truth"], "coulomb.cart": 0.2}
    data = I.simulated_experiment(SET, truth, CHECK["noise"], CHECK["seed"])
    out = I.identify(data[data["t"] <= 3.0].reset_index(drop=True), SET, ["plant.coulomb.cart=0.3"])
    assert out["identifiable"] and set(out["params"]) == {"Beq", "Bp", "coulomb.cart"}
    for k, v in truth.items():
        lo, hi = out["params"][k]["within_3_se"]
        assert lo <= v <= hi and abs(out["params"][k]["value"] - v) / v <= 0.01, k
    with pytest.raises(I.ConfigError, match=r"^identify\.params: coulomb\.pivot is fitted only where"):
        I.identify(data, dict(SET, params=["Beq", "coulomb.pivot"]))
