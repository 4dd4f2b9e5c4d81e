"""Linear analyses (pipeline.analysis.poles, frequency, external): poles, margins, bandwidth, limits."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.analysis import external as ext
from pipeline.analysis import frequency as fr
from pipeline.analysis import poles as po
from pipeline.analysis.stability import stability_boundary
from pipeline.model.plants.cart_pendulum import PRINTED_A, PRINTED_B
from pipeline.setup.config import compose, report_settings, to_plain
from pipeline.setup.scenario import build_setup

#: Control Tutorials for MATLAB & Simulink, Inverted Pendulum: State-Space Methods for Controller
#: Design, the LQR with Q = C'C, R = 1 (as quoted in issue 12)
CTMS_K = [-1.0000, -1.6567, 18.6854, 3.4594]


def plain(*overrides):
    return to_plain(compose(list(overrides)))


@pytest.fixture(scope="module")
def fig11():
    return plain("scenario=fig11_release_10deg")


# ---------------------------------------------------------------------------- external check

def test_ctms_conf_holds_the_published_gain():
    assert report_settings("external")["ctms_lqr"]["published_K"] == CTMS_K


def test_ctms_plant_is_the_tutorials_state_space():
    """The thesis's Jacobian with the tutorial's parameters is the tutorial's own A, B
    (p = I (M+m) + M m l², its linearized equations; phi = theta, Bp = 0)."""
    cfg = plain("plant=cart_pendulum_ctms")
    A, B = build_setup(cfg).setup.plant.jacobian()
    M, m, b, I, g, l = 0.5, 0.2, 0.1, 0.006, 9.8, 0.3
    p = I * (M + m) + M * m * l ** 2
    A_ctms = np.array([[0, 1, 0, 0], [0, -(I + m * l ** 2) * b / p, m ** 2 * g * l ** 2 / p, 0], [0, 0, 0, 1],
                       [0, -m * l * b / p, m * g * l * (M + m) / p, 0]])
    B_ctms = np.array([[0], [(I + m * l ** 2) / p], [0], [m * l / p]])
    np.testing.assert_allclose(A, A_ctms, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(B, B_ctms, rtol=1e-12, atol=1e-12)


def test_pipeline_lqr_reproduces_the_ctms_gain():
    e = report_settings("external")["ctms_lqr"]
    d = ext.lqr_gain_check(plain(*e["overrides"]), CTMS_K, 4, e["solver_tol"])
    assert d["all_passed"], d
    assert np.max(np.abs(np.array(d["K"]) - CTMS_K)) <= 5e-5
    assert d["rounded"] == CTMS_K


def test_gain_check_fails_on_a_wrong_gain():
    e = report_settings("external")["ctms_lqr"]
    wrong = [-1.0, -1.6567, 18.6854, 3.4604]  # last entry off by 1e-3
    d = ext.lqr_gain_check(plain(*e["overrides"]), wrong, 4, e["solver_tol"])
    assert d["passed"] == [True, True, True, False] and not d["all_passed"]


# ---------------------------------------------------------------------------- margins

def _triple_pole(gain):
    """L(s) = gain / (s + 1)³ in companion form."""
    A = np.array([[0.0, 1, 0], [0, 0, 1], [-1, -3, -3]])
    B = np.array([[0.0], [0], [1]])
    return A, B, np.array([[gain, 0.0, 0.0]])


def test_margins_of_a_textbook_loop():
    """2/(s+1)³: phase crossover at √3 rad/s where |L| = 2/8, so GM = 4 (Routh: stable for k < 4)."""
    A, B, K = _triple_pole(2.0)
    m = fr.margins(fr.loop_transfer(A, B, K))
    assert m["gm_high"] == pytest.approx(4.0, rel=1e-6)
    assert m["gm_low"] is None
    assert m["w_phase_crossover"][0] == pytest.approx(np.sqrt(3.0), rel=1e-6)
    # gain crossover: |L| = 1 at w = sqrt(2^(2/3) - 1); PM = 180 - 3 atan(w)
    w = np.sqrt(2 ** (2 / 3) - 1)
    assert m["w_gain_crossover"] == pytest.approx(w, rel=1e-6)
    assert m["pm_deg"] == pytest.approx(180 - 3 * np.degrees(np.arctan(w)), rel=1e-6)
    k_min, k_max = fr.stable_gain_range(A, B, K)
    assert k_min is None and k_max == pytest.approx(4.0, rel=1e-5)


def test_lqr_loop_has_kalmans_margins_on_its_design_model():
    K = fr.lqr_loops(plain("scenario=fig06_lqr_linear_theta5"), np.logspace(-2, 3, 50))
    d = K["design"]
    assert d["open_loop_unstable_poles"] == 1
    assert d["pm_deg"] >= 60.0
    assert d["sm"] >= 1.0 - 1e-9
    assert d["k_min"] <= 0.5 and d["k_max"] is None
    # python-control's gain-reduction margin and the eigenvalue bisection agree
    assert d["gm_low"] == pytest.approx(d["k_min"], rel=1e-5)


def test_bode_phase_is_read_against_minus_180():
    A, B, K = _triple_pole(2.0)
    b = fr.bode(fr.loop_transfer(A, B, K), [1e-3, np.sqrt(3.0), 1e3])
    assert b["phase_deg"][1] == pytest.approx(-180.0, abs=1e-6)
    assert b["mag_db"][1] == pytest.approx(20 * np.log10(0.25), abs=1e-9)


# ---------------------------------------------------------------------------- poles

def test_design_poles_are_eig_a_minus_bk_on_the_printed_model():
    import control as ct

    d = po.lqr_pole_sets(plain("scenario=fig06_lqr_linear_theta5", "plant.model=nonlinear"))
    K, _, E = ct.lqr(PRINTED_A, PRINTED_B, np.eye(4), 1)
    np.testing.assert_allclose(d["K"], K.ravel(), rtol=1e-10)
    assert po.pole_distance(np.array(d["design"]) @ [1, 1j], E) < 1e-9
    # the nonlinear plant linearized numerically = the analytic Jacobian with the same K
    assert d["simulated_vs_recomputed"] < 1e-6
    A, B = build_setup(plain()).setup.plant.jacobian()
    assert po.pole_distance(np.array(d["recomputed"]) @ [1, 1j], np.linalg.eigvals(A - B @ K)) < 1e-9


def test_state_gain_round_trips_an_lqr_and_linearizes_419(fig11):
    s = build_setup(plain("scenario=fig06_lqr_linear_theta5", "plant.model=nonlinear")).setup
    np.testing.assert_allclose(fr.state_gain(s), s.controller.K, rtol=1e-6, atol=1e-8)
    s = build_setup(fig11).setup
    A, B = s.plant.jacobian()
    assert po.pole_distance(po.closed_poles(A, B, fr.state_gain(s)), po.loop_poles(fig11)) < 1e-4


def test_root_locus_crosses_at_84(fig11):
    rl = po.root_locus(fig11, "controller.c1", [10.0, 83.0, 85.0])
    assert rl["max_real"][0] < 0 and rl["max_real"][1] < 0 < rl["max_real"][2]
    assert len(rl["re"][0]) == 4
    # the crossing is a complex pair (the growing *oscillation* of ch. 5)
    at = np.array(rl["re"][2]) + 1j * np.array(rl["im"][2])
    assert abs(at[np.argmax(at.real)].imag) > 1.0


def test_c2_lower_limit(fig11):
    grid = report_settings("tuning")["boundary_grids"]["controller.c2"]
    b = stability_boundary(["scenario=fig11_release_10deg"], "controller.c2", grid, 1.0, tol=1e-4)
    assert b["stable_side"] == "above"
    assert 0.5 < b["boundary"] < 0.75
    # at the limit a pole sits on the imaginary axis
    assert abs(po.loop_poles(fig11, {"controller.c2": b["boundary"]}).real.max()) < 1e-2


def test_stability_map_and_its_stable_fraction(fig11):
    m = po.stability_map(fig11, "controller.k3", [1.0, 90.0], "controller.k4", [1.0, 16.0])
    assert m["max_real"][1][1] == pytest.approx(float(po.loop_poles(fig11).real.max()), abs=1e-9)
    assert m["max_real"][1][1] < 0 < m["max_real"][0][0]
    synthetic = {"grid1": [1, 2, 3], "max_real": [[1, 1], [-1, 1], [-1, 1]]}
    assert po.stable_fraction(synthetic) == pytest.approx(2 / 6)


def test_with_values_refuses_an_unknown_key(fig11):
    with pytest.raises(KeyError, match="controller.c9"):
        po.with_values(fig11, {"controller.c9": 1.0})


# ---------------------------------------------------------------------------- motor loop

def test_motor_torque_loop_bandwidth():
    cfg = plain("scenario=fig09_step_reference", "actuator=dc_motor_lqr")
    design = build_setup(cfg).setup.actuator.design
    T = fr.torque_loop(design)
    assert po.pole_distance(np.linalg.eigvals(T.A), design["poles"]) < 1e-6 * np.max(np.abs(design["poles"]))
    m = fr.motor_loop(cfg, [1.0])
    assert m["dc_gain"] == pytest.approx(1.0, abs=1e-9)
    # python-control's -3 dB is exact: |T(j bw)| = 10^(-3/20) (not 1/sqrt 2), evaluated here from the matrices
    w = m["bandwidth"]
    h = (T.C @ np.linalg.solve(1j * w * np.eye(3) - T.A, T.B))[0, 0]
    assert abs(h) == pytest.approx(10 ** (-3 / 20), rel=1e-7)


# ---------------------------------------------------------------------------- figures

def test_linear_figures_draw_their_data():
    from types import SimpleNamespace

    from pipeline.plots import linear as pl
    from pipeline.plots.style import plt, styled

    item = SimpleNamespace(title="t")
    fig = styled(pl.pole_map, {}, item, {"sets": {"a": [[-1, 0], [-2, 1]], "b": [[-1, 0]]}})
    assert len(fig.axes[0].lines) >= 2
    rl = {"param": "controller.c1", "grid": [1, 2], "re": [[-1, -2], [0.1, -2]], "im": [[1, 0], [1, 0]],
          "max_real": [-1, 0.1], "boundary": 1.9, "boundary_poles": [[0, 1]], "nominal": 1.0,
          "nominal_poles": [[-1, 1]], "claimed": 2.0}
    fig2 = styled(pl.root_locus_plot, {}, item, rl)
    bode = {"omega": [1, 10], "mag_db": [0, -20], "phase_deg": [-90, -150]}
    fig3 = styled(pl.bode_plot, {}, item, {"loops": {"L": {"bode": bode, "w_gain_crossover": 1.0}}})
    sm = {"p1": "controller.k3", "p2": "controller.k4", "grid1": [1, 10, 100], "grid2": [1, 10, 100],
          "max_real": [[1, 1, 1], [1, -1, -1], [1, -1, -1]], "point": (90, 16), "limits": {"x": (10, 16)}}
    fig4 = styled(pl.stability_map_plot, {}, item, sm)
    assert fig4.axes[0].get_xscale() == "log"
    for f in (fig, fig2, fig3, fig4):
        plt.close(f)


# ---------------------------------------------------------------------------- the report's rules

def test_report_rules_judge_the_limits_and_the_lqr_guarantee():
    from pipeline.report import linear as rl

    def b(value, side):
        return {"boundary": value, "stable_side": side}

    c1, c2, k3 = (rl.LIMITS[p][2] for p in ("controller.c1", "controller.c2", "controller.k3"))
    assert c1(b(84.006, "below"), 10.0) and not c1(b(80.0, "below"), 10.0) and not c1(b(84.0, "above"), 10.0)
    assert c2(b(0.55, "above"), 1.0) and not c2(b(1.2, "above"), 1.0) and not c2(b(None, None), 1.0)
    assert k3(b(10.3, "above"), 90.0) and not k3(b(95.0, "above"), 90.0)
    ok = {"pm_deg": 61.6, "k_min": 0.488, "k_max": None, "sm": 1.02}
    assert rl._guarantee(ok) == "holds"
    for bad in ({"pm_deg": 50.0}, {"k_min": 0.6}, {"k_max": 100.0}, {"sm": 0.9}):
        assert rl._guarantee({**ok, **bad}) == "VIOLATED"
