"""The input delay the thesis's LQR loop survives (pipeline/analysis/delay.py, conf/report/delay.yaml)."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.analysis import delay as D
from pipeline.model.controllers.lqr import design_lqr
from pipeline.model.plants.cart_pendulum import PRINTED_A, PRINTED_B
from pipeline.setup.config import report_settings

SET = report_settings("delay")
K = design_lqr(PRINTED_A, PRINTED_B, np.eye(4), 1.0)[0]
pytestmark = pytest.mark.xdist_group("delay")


@pytest.fixture(scope="module")
def simulated():
    return D.critical_delay(PRINTED_A, PRINTED_B, K, SET)


def test_the_simulated_critical_delay_is_the_delay_margin(simulated):
    """The issue's check: PM / omega_c (61.6 deg at 10.4 rad/s, about 0.103 s) within 5 %."""
    m = D.delay_margin(PRINTED_A, PRINTED_B, K)
    assert (round(m["pm_deg"], 1), round(m["w_c"], 1)) == (61.6, 10.4)
    assert abs(simulated - m["tau"]) / m["tau"] <= SET["max_relative_difference"]


def test_two_percent_either_side_of_it_decays_and_grows(simulated):
    assert D.decays(PRINTED_A, PRINTED_B, K, 0.98 * simulated, SET)
    assert not D.decays(PRINTED_A, PRINTED_B, K, 1.02 * simulated, SET)


def _two_delays_exact(tau, x0):
    """x(tau) and x(2 tau) by the method of steps, exactly (matrix exponentials): on [0, tau] the input is
    -K x0; on [tau, 2 tau] it is -K y with y(t) = x(t - tau) obeying the first interval's dynamics."""
    from scipy.linalg import expm

    A, BK, n = PRINTED_A, PRINTED_B @ K, 4
    first = np.zeros((n + 1, n + 1))
    first[:n, :n], first[:n, n] = A, -BK @ x0
    x1 = (expm(first * tau) @ np.r_[x0, 1.0])[:n]
    second = np.zeros((2 * n + 1, 2 * n + 1))
    second[:n, :n], second[:n, n:2 * n] = A, -BK
    second[n:2 * n, n:2 * n], second[n:2 * n, 2 * n] = A, -BK @ x0
    x2 = (expm(second * tau) @ np.r_[x1, x0, 1.0])[:n]
    return x1, x2


def test_the_scheme_converges_to_the_method_of_steps(simulated):
    """Against the exact solution over two delays: the error falls as the step's square (the half-step
    delayed state is a mean of two grid values), so halving the step divides it by about 4."""
    tau, x0 = 0.1, np.asarray(SET["x0"], float)
    exact = np.concatenate(_two_delays_exact(tau, x0))
    first, second = [], []
    for n in (SET["steps_per_delay"], 2 * SET["steps_per_delay"]):
        t, x = D.delayed_response(PRINTED_A, PRINTED_B, K, tau, x0, 2 * tau, n)
        first.append(np.abs(x[n] - exact[:4]).max())
        second.append(np.abs(x[2 * n] - exact[4:]).max())
    assert 14.0 < first[0] / first[1] < 18.0       # the first delay: plain RK4 on a constant input, h^4
    assert 3.5 < second[0] / second[1] < 4.5       # the second: the half-step mean, h^2
    # the critical delay does not move with the step: the same bisection at twice the steps
    assert abs(D.critical_delay(PRINTED_A, PRINTED_B, K, dict(SET, steps_per_delay=2 * SET["steps_per_delay"]))
               - simulated) <= SET["tol"]


def test_the_engine_finds_the_same_critical_delay(simulated):
    """Check (a) of issue 26 in the project's engine: the printed (4.1) loop run with delay.seconds, the
    output held on delay.hold, bisected on the same rule. Within 5 % of PM / omega_c; and the hold's
    average lag of half a hold accounts for the difference to the exact-delay simulation above, to the two
    bisections' resolution (measured: 2.2e-5 s at a 1 ms hold, 1.2e-5 s at 0.5 ms)."""
    from pipeline.setup.config import compose
    from pipeline.setup.scenario import build_setup

    built = build_setup(compose([f"scenario={SET['engine_scenario']}"]))
    hold = float(built.cfg["delay"]["hold"])
    out = D.engine_critical_delay(built.setup, SET, hold)
    m = D.delay_margin(PRINTED_A, PRINTED_B, K)
    assert out["engine"] == "compiled"
    assert abs(out["tau"] - m["tau"]) / m["tau"] <= SET["max_relative_difference"]
    assert abs(out["tau"] + hold / 2 - simulated) <= 2 * SET["tol"]
    assert out["tau"] < simulated - hold / 4  # the lag is there: the engine's number is lower
