"""Controllers: LQR optimality, exact linearization (4.7), the Lyapunov law (4.17)-(4.19)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.model.controllers import lqr_design
from pipeline.model.controllers.lqr import design_lqr
from pipeline.model.plants.cart_pendulum import PRINTED_A, PRINTED_B
from pipeline.setup.config import compose
from pipeline.setup.scenario import build_setup, run
from pipeline.sim.linearization import closed_loop_poles


@pytest.mark.parametrize("which", ["printed", "recomputed"])
def test_lqr_gain_solves_the_riccati_equation(appendix_a, which):
    A, B = (PRINTED_A, PRINTED_B) if which == "printed" else appendix_a.jacobian()
    Q, R = np.diag([1.0, 2.0, 3.0, 0.5]), np.array([[0.7]])
    K, P, poles = design_lqr(A, B, Q, R)
    residual = A.T @ P + P @ A - P @ B @ np.linalg.solve(R, B.T) @ P + Q   # (2.17)
    assert np.max(np.abs(residual)) < 1e-8 * max(1.0, np.abs(P).max())
    np.testing.assert_allclose(K, np.linalg.solve(R, B.T @ P), rtol=1e-10)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A - B @ K)), np.sort_complex(poles), rtol=1e-8)
    assert np.all(np.linalg.eigvals(P) > 0) and poles.real.max() < 0


def test_a_design_asked_again_is_the_first_one_and_a_changed_weight_is_a_new_one():
    # design_lqr keeps this process's designs by their exact problem: a copy each time, never a stale one
    first = design_lqr(PRINTED_A, PRINTED_B, np.eye(4), 1.0)
    first[0][0, 0] = 99.0  # a caller changing what it got does not change the next answer
    again = design_lqr(PRINTED_A, PRINTED_B, np.eye(4), 1.0)
    assert again[0][0, 0] == pytest.approx(-1.0, abs=1e-9)  # Q = I, R = 1: exactly -1 (below)
    changed = design_lqr(PRINTED_A, PRINTED_B, np.diag([1.02, 1.0, 1.0, 1.0]), 1.0)  # 2 % on q11
    assert changed[0][0, 0] == pytest.approx(-np.sqrt(1.02), abs=1e-9)  # the position gain is -sqrt(q11 / r)


def test_lqr_config_uses_printed_or_recomputed_model(appendix_a):
    cfg = compose(["controller=lqr"])
    printed = lqr_design(cfg["controller"], cfg["plant"], appendix_a)
    recomputed = lqr_design({**cfg["controller"], "linear_model": "recomputed"}, cfg["plant"], appendix_a)
    np.testing.assert_array_equal(printed["A"], PRINTED_A)
    assert np.abs(printed["K"] - recomputed["K"]).max() > 1.0
    # Q = I, R = 1: the position gain of an LQR with unit weight on x and u is exactly -1 here
    assert printed["K"][0, 0] == pytest.approx(-1.0, abs=1e-9)


def test_io_linearization_makes_theta_obey_its_closed_form():
    """Under (4.7) alone: theta_ddot + k4 theta_dot + k3 theta = 0 exactly (nonlinear plant)."""
    k3, k4, th0 = 90.0, 16.0, math.radians(10)
    res, m, _ = run(compose(["controller=io_linearization", f"plant.initial_state.theta={th0}", "sim.t_end=3"]))
    t = res.trajectory["t"].to_numpy()
    # underdamped roots -a +/- jw of s^2 + k4 s + k3
    a, w = k4 / 2, math.sqrt(k3 - k4 ** 2 / 4)
    theta_exact = th0 * np.exp(-a * t) * (np.cos(w * t) + a / w * np.sin(w * t))
    assert m["outcome"] == "ok"
    np.testing.assert_allclose(res.trajectory["theta"].to_numpy(), theta_exact, atol=1e-7)
    # the zero dynamics (4.9) are a free double integrator: the cart keeps drifting
    assert abs(res.trajectory["x_dot"].iloc[-1]) > 1e-3


def test_variant_418_controls_the_cart_exactly_and_loses_the_pendulum():
    """(4.18) makes x_ddot = -(c1 e1 + c3 x2)/c2 exactly (nu cancels), so theta is unregulated."""
    res, m, _ = run(compose(["scenario=fig09_step_reference", "controller.variant=4.18", "sim.t_end=5"]))
    traj = res.trajectory
    c1, c2, c3, xd = 10.0, 1.0, 15.0, 0.5
    r1, r2 = np.roots([c2, c3, c1])
    a = np.linalg.solve([[1, 1], [r1, r2]], [0 - xd, 0])
    t = traj["t"].to_numpy()
    x_exact = xd + a[0] * np.exp(r1 * t) + a[1] * np.exp(r2 * t)
    np.testing.assert_allclose(traj["x"].to_numpy(), x_exact, atol=1e-6)
    assert m["outcome"] in ("fallen", "singular") and m["t_event"] < 5


def test_c1_above_84_destabilizes_the_lyapunov_loop():
    """Ch. 5: 'for c1 > 84 the system starts to oscillate with growing amplitude'."""
    def max_real(c1):
        return closed_loop_poles(build_setup(compose(["controller=io_lyapunov", f"controller.c1={c1}"])).setup).real.max()
    assert max_real(10) < 0 and max_real(83) < 0
    assert max_real(86) > 0
    assert abs(max_real(84)) < 0.01  # the crossing is at c1 ~ 84 with the Appendix A parameters


def test_linear_and_nonlinear_agree_for_small_angles():
    common = ["controller=lqr", "controller.linear_model=recomputed", "plant.initial_state.theta=0.005",
              "plant.initial_state.x=0.01", "sim.t_end=10"]
    nonlin, _, _ = run(compose(common))
    linear, _, _ = run(compose(common + ["plant.model=linear", "plant.linear_model=recomputed"]))
    for col, scale in (("x", 0.01), ("theta", 0.005)):
        diff = np.abs(nonlin.trajectory[col] - linear.trajectory[col]).max()
        assert diff < 2e-3 * scale, col
    # ... and part ways at large angles
    big, _, _ = run(compose(["controller=lqr", "controller.linear_model=recomputed", "plant.initial_state.theta=0.6"]))
    big_lin, _, _ = run(compose(["controller=lqr", "controller.linear_model=recomputed", "plant.initial_state.theta=0.6",
                                 "plant.model=linear", "plant.linear_model=recomputed"]))
    n = min(len(big.trajectory), len(big_lin.trajectory))
    assert np.abs(big.trajectory["theta"][:n] - big_lin.trajectory["theta"][:n]).max() > 0.01
