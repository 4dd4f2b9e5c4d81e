"""Energy swing-up after Åström & Furuta (2000) on the ideal pivot-driven pendulum
(pipeline/analysis/swing_up.py, conf/report/swing_up.yaml, docs/swing-up.md)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.analysis import swing_up as S
from pipeline.core.validation import ConfigError
from pipeline.model.controllers.energy_swing_up import energy_control, pendulum_energy
from pipeline.setup.config import report_settings

SET = report_settings("swing_up")
pytestmark = pytest.mark.xdist_group("swing_up")


def test_the_one_swing_boundary_is_the_paper_s_four_thirds():
    """The paper: one swing suffices for n >= 4/3; the issue's bar: within 0.01."""
    assert abs(S.one_swing_boundary(SET) - 4.0 / 3.0) <= 0.01


def test_the_boundary_agrees_with_its_closed_form():
    """docs/swing-up.md: in the last quarter the kinetic energy -1 + 2n - n sin - cos is >= 0 iff
    2n - 1 >= sqrt(n^2 + 1); the bisection's bracket half-width is the tolerance."""
    closed = next(n for n in np.arange(1.0, 2.0, 1e-6) if 2 * n - 1 >= math.sqrt(n * n + 1))
    assert abs(closed - 4.0 / 3.0) < 2e-6
    assert abs(S.one_swing_boundary(SET) - closed) <= SET["boundary"]["tol"] + 1e-6


def test_the_staircase_steps_down_and_does_not_depend_on_the_step_size():
    coarse = S.staircase(SET)
    fine = S.staircase(dict(SET, max_step=SET["max_step"] / 10))
    assert coarse["swings"].tolist() == fine["swings"].tolist()
    sw = coarse["swings"].to_numpy()
    assert (np.diff(sw) <= 0).all()                      # more authority, never more swings
    assert sw[0] >= 5 and sw[-1] == 1                    # n = 0.2: many swings; n = 2: one
    assert set(coarse.loc[coarse["n"] >= 4 / 3, "swings"]) == {1}
    assert set(coarse.loc[(coarse["n"] > 0.6) & (coarse["n"] < 4 / 3), "swings"]) == {2}


def test_the_law_never_lowers_the_energy_below_the_upright():
    """dE/dt = -(u/g) theta_dot cos(theta) >= 0 under the law while E < E0: every state."""
    g = SET["g"]
    rng = np.random.default_rng(0)
    for th, w in zip(rng.uniform(-math.pi, math.pi, 2000), rng.uniform(-6, 6, 2000)):
        E = pendulum_energy(th, w, math.sqrt(g / SET["l"]))
        u = energy_control(E, 0.0, SET["k"], 1.0 * g, w, math.cos(th))
        if E < 0:
            assert -(u / g) * w * math.cos(th) >= 0.0


def test_a_small_gain_leaves_the_bang_bang_regime():
    """The 4/3 result is for u at its bound until E is near E0: with k = 100 the pendulum at n = 1.45
    (above 4/3) still reverses once before it is up -- what docs/swing-up.md says of a small k."""
    assert S.swings(1.45, SET) == 1
    assert S.swings(1.45, dict(SET, k=100.0)) == 2


def test_the_method_is_one_of_solve_ivp_s_and_an_unknown_one_names_its_key():
    """conf/report/swing_up.yaml's method: LSODA counts what RK45 counts (two values across the 4/3
    boundary and the many-swing end), and a name solve_ivp does not have is refused by key."""
    for n in (0.2, 1.3, 1.4):
        assert S.swings(n, SET) == S.swings(n, dict(SET, method="RK45"))
    with pytest.raises(ConfigError, match=r"conf/report/swing_up.yaml: method must be one of .*'rk4'"):
        S.swings(1.4, dict(SET, method="rk4"))
