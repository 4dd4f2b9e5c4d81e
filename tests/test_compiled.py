"""The compiled engine (pipeline.sim.compiled) against the scipy reference (simulate_scipy).

Tolerance: both engines control the local error to ``rtol`` (1e-7) relative + ``atol``
absolute per step; over a run the global errors of either are a modest multiple of
that (observed: <= 2 rtol on the non-stiff loops, ~30 rtol where scipy runs LSODA on
the stiff motor loop). The two trajectories may therefore differ by the sum of both
global errors: allowed ``TOL_FACTOR * rtol`` of each column's scale ``max(1, max |ref|)``,
which any modelling difference (a wrong sign, a missing term, a signal held from the
wrong piece) exceeds by orders of magnitude. Event times: the same bound on the time.
"""
from __future__ import annotations

import inspect

import numpy as np
import pytest

from pipeline.model import actuators as act
from pipeline.model.controllers import feedback_linearization as fl
from pipeline.model.plants import cart_pendulum as cp
from pipeline.model.plants import two_wheel as tw
from pipeline.setup.config import compose as hydra_compose
from pipeline.setup.config import scenario_names
from pipeline.setup.scenario import build_setup, run
from pipeline.sim import compiled
from pipeline.sim import simulate as sim

TOL_FACTOR = 100


def compose(name, overrides=()):
    return hydra_compose([f"scenario={name}", *overrides])


def _compare(setup, tol_factor=TOL_FACTOR):
    c = compiled.simulate_compiled(setup)
    q = sim.simulate_scipy(setup)
    assert c.engine == "compiled" and q.engine == "scipy"
    assert (c.outcome, c.message) == (q.outcome, q.message)
    tol = tol_factor * setup.rtol
    if q.t_event is not None:
        assert c.t_event == pytest.approx(q.t_event, abs=tol * max(1.0, q.t_event))
    a, b = c.trajectory, q.trajectory
    assert list(a.columns) == list(b.columns)
    assert a.shape == b.shape
    # the output grid exactly; an event's row at its time (within the tolerance)
    assert np.array_equal(a["t"].to_numpy()[:-1], b["t"].to_numpy()[:-1])
    for col in a.columns:
        ref = b[col].to_numpy()
        scale = max(1.0, float(np.nanmax(np.abs(ref)))) if ref.size else 1.0
        assert np.allclose(a[col].to_numpy(), ref, rtol=0, atol=tol * scale, equal_nan=True), col
    return c, q


@pytest.mark.parametrize("name", scenario_names())
def test_every_scenario_matches_scipy(name):
    setup = build_setup(compose(name)).setup
    assert compiled.supports(setup) is None
    _compare(setup)


@pytest.mark.parametrize("name, overrides, outcome", [
    ("fig09_step_reference", ["actuator=dc_motor_lqr", "sim.t_end=6"], "ok"),            # stiff motor loop
    ("fig13_noise_x_theta_square", ["actuator=dc_motor_lqr", "actuator.v_max=2.0"], "singular"),
    ("fig11_release_10deg", ["controller=io_linearization", "sim.t_end=5"], "ok"),
    ("fig11_release_10deg", ["plant.initial_state.theta=1.5"], "singular"),
    ("fig05_release_5deg", ["sim.stop_on_fall=true"], "fallen"),
    ("tw_push", ["plant.initial_state.theta_dot=12", "plant.initial_state.psi_dot=3"], "fallen"),
    ("fig11_release_10deg", ["plant.initial_state.theta=1.6"], "fallen"),   # a start past the fall angle
    ("fig09_step_reference", ["sim.t_end=1", "sim.dt_out=0.3"], "ok"),      # t_end off the grid: still a row
])
def test_outcomes_and_events_match_scipy(name, overrides, outcome):
    c, _ = _compare(build_setup(compose(name, overrides)).setup)
    assert c.outcome == outcome


def test_compiled_code_is_the_model_functions():
    """One definition per equation: the engine compiles the model modules' own functions."""
    modules = {"cart_pendulum": cp, "two_wheel": tw, "actuators": act, "feedback_linearization": fl}
    for key, fn in compiled.MODEL_FUNCTIONS.items():
        mod, name = key.split(".")
        assert getattr(modules[mod], name) is fn
        assert compiled.COMPILED[key].py_func is fn
    # and the classes (the scipy path) call them: a changed function changes both paths
    src = {m: inspect.getsource(mod) for m, mod in modules.items()}
    assert "affine_terms(s, c, x[1], x[3]" in src["cart_pendulum"]
    assert "state_derivative(sin_cos(psi)[0], *self.h_terms(psi)" in src["two_wheel"]
    assert "motor_drive(omega, xa[1], va" in src["actuators"]
    assert "lyapunov_term(y[0] - r" in src["feedback_linearization"]
    # no equation typed a second time in the engine
    engine = inspect.getsource(compiled)
    for fragment in ("(alpha * s) ** 2", "c1 - h1 * b", "Kt * ia", "(nu - f4) / g4", "- c2 * g2"):
        assert fragment not in engine, fragment


def test_fallback_to_scipy_is_recorded():
    result, metrics, _ = run(compose("fig11_release_10deg", ["sim.method=DOP853", "sim.t_end=1"]))
    assert result.engine == metrics["engine"] == "scipy"
    assert any("sim.engine=compiled: sim.method=DOP853" in n for n in metrics["notes"])
    result, metrics, _ = run(compose("fig11_release_10deg", ["sim.t_end=1"]))
    assert metrics["engine"] == "compiled" and "notes" not in metrics
    result, metrics, _ = run(compose("fig11_release_10deg", ["sim.engine=scipy", "sim.t_end=1"]))
    assert metrics["engine"] == "scipy" and "notes" not in metrics


def test_blowup_constant_is_the_simulators():
    assert compiled.BLOWUP == sim.BLOWUP


def test_wall_budget_ends_a_compiled_run():
    setup = build_setup(compose("fig12_noise_x_square", ["actuator=dc_motor_lqr", "sim.max_wall_s=0.001"])).setup
    res = compiled.simulate_compiled(setup)
    assert res.outcome == "solver_failed" and "sim.max_wall_s = 0.001 s spent" in res.message
    assert res.t_event < setup.t_end


# both cases on one xdist worker: the first compiles the parallel batch kernel (the longest
# compilation of the engine on a fresh clone), the second loads it instead of compiling it again
@pytest.mark.xdist_group("compiled_batch")
@pytest.mark.parametrize("controller", ["io_lyapunov", "lqr"])
def test_batch_engines_agree_on_roa_starts(controller):
    """A sample of the ROA grid's starts (conf/roa/grid/cart_theta): the compiled batch gives the
    numpy batch's outcomes run by run (the same RK4, step and event rules) and their final states to
    rounding; a few starts also through the single-run engines."""
    from dataclasses import replace

    from pipeline.analysis.roa import grid_axes, grid_starts
    from pipeline.sim.batch import Runs, simulate_batch, simulate_each

    cfg = hydra_compose([f"controller={controller}"], config_name="roa")
    s = build_setup(cfg).setup
    starts = grid_starts(grid_axes(cfg.roa.grid, s.plant), s.plant, s.x0)
    idx = np.sort(np.random.default_rng(1).choice(len(starts), 300, replace=False))
    runs = Runs(starts[idx])
    c = simulate_batch(s, runs, engine="compiled")
    q = simulate_batch(s, runs)
    assert (c.engine, q.engine) == ("compiled", "numpy")
    assert list(c.outcome) == list(q.outcome)
    assert len(set(c.outcome)) > 1  # the sample straddles the region's boundary
    assert np.allclose(c.z_final, q.z_final, rtol=1e-9, atol=1e-9, equal_nan=True)
    assert np.allclose(c.t_event, q.t_event, rtol=1e-9, atol=1e-12, equal_nan=True)
    few = Runs(starts[idx[::30]])
    each = simulate_each(replace(s, dt_out=1.0), few)
    assert list(each["outcome"]) == list(c.outcome[::30])
