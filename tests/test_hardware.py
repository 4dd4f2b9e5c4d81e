"""Hardware effects, each a config switch off by default (docs/hardware.md).

The actuator's force limit (``actuator.force_limit``): the applied force never exceeds it on any
engine, the limit acts (the command exceeds it), and unset it changes nothing, bit for bit. The
track's end stops (``track.half_length``): a run ends ``track_limit`` where the endless track's run
reaches the stop, on every engine.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.core.validation import ConfigError
from pipeline.model import actuators as act
from pipeline.setup.config import compose
from pipeline.setup.scenario import build_setup, run
from tests.conftest import in_process, one_line

#: Fig. 11's LQR release commands up to 8.6 N at t = 0: a limit of 5 N is reached and held a while
LIMIT = 5.0


def _setup(*overrides):
    return build_setup(compose(["scenario=fig11_release_10deg", "sim.t_end=3", *overrides])).setup


@pytest.mark.parametrize("engine", ["compiled", "scipy"])
def test_the_applied_force_never_exceeds_the_limit(engine):
    result, metrics, _ = run(compose(["scenario=fig11_release_10deg", "sim.t_end=3",
                                      f"actuator.force_limit={LIMIT}", f"sim.engine={engine}"]))
    traj = result.trajectory
    assert result.engine == engine and result.outcome == "ok"
    assert np.abs(traj["F_applied"]).max() <= LIMIT          # exactly: a clip, no tolerance
    assert np.abs(traj["F"]).max() > 1.5 * LIMIT              # the command asks for more: the limit acts
    clipped = np.abs(traj["F"]) > LIMIT
    assert clipped.sum() >= 5 and np.all(np.abs(traj["F_applied"][clipped]) == LIMIT)
    free = ~clipped
    assert np.array_equal(traj["F_applied"][free], traj["F"][free])


def test_the_batch_engines_clip_alike():
    """The compiled batch kernel and the numpy batch (its own ClosedLoop code) on starts the
    limit decides: the same outcomes run by run, final states to rounding; with the limit some
    starts the unlimited loop recovers fall."""
    from pipeline.sim.batch import Runs, simulate_batch

    x0 = np.zeros((8, 4))
    x0[:, 2] = np.radians([10.0, 20.0, 30.0, 40.0, -25.0, -35.0, 15.0, -45.0])
    x0[:, 3] = [0.0, 0.5, -0.5, 0.0, 1.0, 0.0, -1.0, 0.0]
    limited, free = _setup(f"actuator.force_limit={LIMIT}"), _setup()
    c = simulate_batch(limited, Runs(x0), 0.005, engine="compiled")
    q = simulate_batch(limited, Runs(x0), 0.005, engine="numpy")
    u = simulate_batch(free, Runs(x0), 0.005, engine="compiled")
    assert (c.engine, q.engine) == ("compiled", "numpy")
    assert list(c.outcome) == list(q.outcome)
    assert np.allclose(c.z_final, q.z_final, rtol=1e-9, atol=1e-9, equal_nan=True)
    assert np.sum(u.outcome == "ok") > np.sum(c.outcome == "ok") > 0


def test_no_limit_is_the_identity_bit_for_bit():
    """``force_limit: null`` clips to +/- inf in the compiled engines: every float, signed zeros,
    infinities and NaN come through unchanged; the scipy path hands the command on as it is."""
    import numba

    clip = numba.njit(act.force_clip)
    rng = np.random.default_rng(0)
    values = np.concatenate((rng.standard_normal(1000) * 10.0 ** rng.integers(-300, 300, 1000),
                             [0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, -5e-324, 1.7976931348623157e308]))
    out = np.array([clip(v, np.inf) for v in values])
    assert out.view(np.int64).tolist() == values.view(np.int64).tolist()
    # what the compiled engines run without a limit: the same as the clip at inf, on both inputs
    unlimited = numba.njit(act.ideal_unlimited)
    for v, w in zip(values, values[::-1]):
        f0, f1, da0, da1, out0, out1, _ = unlimited(None, 0.0, 0.0, v, w, (np.inf,))
        got, clipped = np.array([f0, f1, out0, out1]), np.array([clip(v, np.inf), clip(w, np.inf)] * 2)
        assert got.view(np.int64).tolist() == clipped.view(np.int64).tolist() and (da0, da1) == (0.0, 0.0)
    s = _setup()
    assert s.actuator.force_limit is None and s.actuator.output_names == ()
    u = np.array([3.0])
    assert s.actuator.apply(0.0, None, u, None)[0] is u


@pytest.mark.parametrize("value, words", [
    ("0", "must be > 0"), ("-3", "must be > 0"), ("abc", "must be a number"), ("true", "must be a number"),
    ("inf", "must be finite"), ("nan", "must be finite"),
])
def test_a_bad_limit_is_refused_naming_the_key(value, words):
    with pytest.raises(ConfigError, match=r"^actuator\.force_limit ") as exc:
        _setup(f"actuator.force_limit={value}")
    assert words in str(exc.value) and "\n" not in str(exc.value)


def test_a_bad_limit_on_the_command_line_writes_nothing(tmp_path):
    out = tmp_path / "run"
    proc = in_process("pipeline.run", "scenario=fig11_release_10deg", "actuator.force_limit=-1",
                      f"hydra.run.dir={out}")
    one_line(proc, "actuator.force_limit")
    assert not out.exists()


def test_the_limit_is_an_ideal_actuator_key_only():
    with pytest.raises(ConfigError, match="actuator has unknown key"):
        _setup("actuator=dc_motor_lqr", "+actuator.force_limit=5")
    assert act.Ideal(2.0, ("v_l", "v_r")).output_names == ("v_l_applied", "v_r_applied")


# --- track end stops (track.half_length, conf/track) -----------------------------------------------

def test_no_track_by_default_and_the_ip02_preset():
    assert math.isinf(_setup().track)
    assert _setup("track=ip02").track == pytest.approx(0.814 / 2)


@pytest.mark.parametrize("engine", ["compiled", "scipy"])
def test_an_end_stop_ends_the_run_where_the_endless_track_reaches_it(engine):
    """Fig. 9's 0.5 m step on a track with stops at +/- 0.3 m: the run ends ``track_limit`` when the
    cart reaches 0.3 m; the same run on an endless track, integrated to that instant, is at 0.3 m
    there (the stops change nothing before they are reached), to 100 rtol of the scale as
    test_compiled bounds the engines' differences."""
    stop = 0.3
    limited, _, _ = run(compose(["scenario=fig09_step_reference", "sim.t_end=3", f"track.half_length={stop}",
                                 f"sim.engine={engine}"]))
    assert (limited.outcome, limited.message) == ("track_limit", "cart reached the track's end stop")
    assert 1.0 < limited.t_event < 2.0 and limited.trajectory["t"].iloc[-1] == limited.t_event
    endless, _, _ = run(compose(["scenario=fig09_step_reference", f"sim.t_end={limited.t_event!r}",
                                 f"sim.engine={engine}"]))
    assert endless.outcome == "ok"
    tol = 100 * 1e-7
    assert endless.trajectory["x"].iloc[-1] == pytest.approx(stop, abs=tol)
    assert limited.trajectory["x"].iloc[-1] == pytest.approx(stop, abs=tol)
    assert np.abs(endless.trajectory["x"].iloc[:-1]).max() < stop  # not reached before
    # a stop 2 % nearer is reached earlier, by more than the tolerance
    nearer, _, _ = run(compose(["scenario=fig09_step_reference", "sim.t_end=3", f"track.half_length={0.98 * stop}",
                                f"sim.engine={engine}"]))
    assert nearer.outcome == "track_limit" and nearer.t_event < limited.t_event - 1e3 * tol


def test_the_batch_engines_stop_alike_and_a_start_beyond_a_stop_ends_at_once():
    """Region-of-attraction starts on a 0.2 m track: compiled batch and numpy batch agree run by
    run (outcome, event time, final state); a start beyond a stop is ``track_limit`` at t = 0; the
    ROA's classes give the stops a class of their own."""
    import pandas as pd

    from pipeline.analysis.roa import CLASSES, classes
    from pipeline.sim.batch import Runs, simulate_batch

    s = _setup("controller=lqr", "track.half_length=0.2")
    x0 = np.zeros((8, 4))
    x0[:, 2] = np.radians([5.0, 10.0, 20.0, 30.0, -15.0, -25.0, 2.0, 0.0])
    x0[:, 3] = [0.0, 0.5, -0.5, 0.0, 1.0, 0.0, 0.0, 0.0]
    x0[6, 0], x0[7, 0] = 0.19, -0.25  # near a stop; beyond one
    c = simulate_batch(s, Runs(x0), 0.005, engine="compiled")
    q = simulate_batch(s, Runs(x0), 0.005, engine="numpy")
    assert (c.engine, q.engine) == ("compiled", "numpy")
    assert list(c.outcome) == list(q.outcome)
    assert {"ok", "track_limit"} <= set(c.outcome) and c.outcome[7] == "track_limit" and c.t_event[7] == 0.0
    assert np.allclose(c.t_event, q.t_event, rtol=1e-9, atol=1e-12, equal_nan=True)
    assert np.allclose(c.z_final, q.z_final, rtol=1e-9, atol=1e-9, equal_nan=True)
    stopped = c.outcome == "track_limit"
    # the state where the event was found: the end of the refinement's finest sub-step holding it
    # (dt / 8**3), so past the stop by at most the cart's speed times that sub-step
    xf, vf = c.z_final[stopped & (c.t_event > 0), 0], c.z_final[stopped & (c.t_event > 0), 1]
    past = np.abs(xf) - 0.2
    assert xf.size >= 2 and np.all(past >= 0) and np.all(past <= np.abs(vf) * 0.005 / 8 ** 3)
    frame = pd.DataFrame({"outcome": c.outcome, "recovered": np.zeros(len(x0), bool)})
    assert set(np.array(CLASSES)[classes(frame)][stopped]) == {"track_limit"}


@pytest.mark.parametrize("overrides, words", [
    (["track.half_length=0"], "track.half_length must be > 0"),
    (["track.half_length=-0.4"], "track.half_length must be > 0"),
    (["track.half_length=abc"], "track.half_length must be a number"),
    (["+track.length=1"], "track has unknown key(s): length"),
    (["scenario=tw_balance_tilt5", "track.half_length=0.4"], "track.half_length: plant two_wheel has no cart"),
])
def test_a_bad_track_is_refused_naming_the_key(overrides, words):
    with pytest.raises(ConfigError) as exc:
        build_setup(compose(["scenario=fig11_release_10deg", *overrides]))
    assert words in str(exc.value) and "\n" not in str(exc.value)


# --- anti-windup of the motor LQR's torque integral (actuator.anti_windup) --------------------------

#: Fig. 11's release under the motor at 18 V: 4 V below the supply it needs without anti-windup
#: (22.0 V, the report's supply table) and 4 V above the one it needs with it (13.8 V, docs/hardware.md)
SUPPLY = 18.0


@pytest.mark.parametrize("engine", ["compiled", "scipy"])
def test_conditional_integration_keeps_a_clipped_motor_run_up(engine):
    """At 18 V the wound-up integral drops the pendulum (singular, at the guard); held while the
    voltage clips, the same run recovers; and at 12 V, where the voltage stays clipped from 0.1 s to
    the fall, both fall at the same time: the supply, not the windup, is short there."""
    out = {}
    for aw, v in (("none", SUPPLY), ("conditional", SUPPLY), ("none", 12.0), ("conditional", 12.0)):
        result, metrics, _ = run(compose(["scenario=fig11_release_10deg", "actuator=dc_motor_lqr", "sim.t_end=8",
                                          f"actuator.v_max={v}", f"actuator.anti_windup={aw}", f"sim.engine={engine}"]))
        out[aw, v] = result
        assert result.engine == engine and np.abs(result.trajectory["Va"]).max() <= v
    assert out["none", SUPPLY].outcome == "singular" and out["conditional", SUPPLY].outcome == "ok"
    traj = out["conditional", SUPPLY].trajectory  # recovering: the swing decays (about 2x in 3 s, as unlimited)
    early, late = (traj["theta"].abs()[(traj["t"] >= a) & (traj["t"] < b)].max() for a, b in ((2, 4), (6, 8)))
    assert late < 0.5 * early
    assert out["none", 12.0].outcome == out["conditional", 12.0].outcome == "singular"
    assert out["conditional", 12.0].t_event == pytest.approx(out["none", 12.0].t_event, abs=1e-3)


def test_anti_windup_is_identity_unset_and_holds_only_into_the_clip():
    """The guard itself: inside the limits, or integrating back out of them, dz/dt passes unchanged."""
    k = (1.0e5, -2.6e-5, 71.9)  # Appendix C's K1m, K2m (conf/actuator/dc_motor_lqr.yaml's design)
    free = lambda z: -(k[0] * z)  # noqa: E731 - omega = ia = 0
    for z, dz, held in ((-2e-4, -1.0, True),    # Va = +20 V > 12 V, integrating drives it higher: held
                        (-2e-4, +1.0, False),   # driving it back down: integrates
                        (-1e-4, -1.0, False),   # Va = 10 V within the limit: integrates
                        (2e-4, +1.0, True)):    # Va = -20 V, driven lower: held
        assert abs(free(z)) != 12.0
        assert act.conditional_integration(dz, z, 0.0, 0.0, *k, 12.0) == (0.0 if held else dz)


@pytest.mark.parametrize("overrides, words", [
    (["actuator.anti_windup=conditional"], "actuator.anti_windup=conditional needs a supply limit actuator.v_max"),
    (["actuator.anti_windup=clamp", "actuator.v_max=12"], "actuator.anti_windup must be one of"),
])
def test_a_bad_anti_windup_is_refused_naming_the_key(overrides, words):
    with pytest.raises(ConfigError) as exc:
        build_setup(compose(["scenario=fig11_release_10deg", "actuator=dc_motor_lqr", *overrides]))
    assert words in str(exc.value) and "\n" not in str(exc.value)


#: the engines' agreement with the integral's switch on: the guard makes dz/dt jump, and both
#: adaptive solvers lose accuracy crossing it. Measured on Fig. 11 at 18 V over 3 s, against the
#: compiled engine at rtol 1e-11: the compiled run at rtol 1e-7 within 6.2e-5 of each column's
#: scale, scipy's LSODA within 1.4e-5 (without the switch: 3e-7 and 7e-6); the two within 7.4e-5.
#: A 2 % change of v_max moves every column by 9e-3 or more of its scale.
SWITCH_TOL = 1e-3


def test_the_engines_agree_across_the_integrals_switch():
    from pipeline.sim import compiled, simulate

    base = ["scenario=fig11_release_10deg", "actuator=dc_motor_lqr", "sim.t_end=3", "actuator.anti_windup=conditional"]
    q = simulate.simulate_scipy(build_setup(compose([*base, f"actuator.v_max={SUPPLY}"])).setup).trajectory
    for v, agree in ((SUPPLY, True), (1.02 * SUPPLY, False)):
        c = compiled.simulate_compiled(build_setup(compose([*base, f"actuator.v_max={v}"])).setup).trajectory
        assert list(c.columns) == list(q.columns) and len(c) == len(q)
        within = [np.allclose(c[k], q[k], rtol=0, atol=SWITCH_TOL * max(1.0, np.abs(q[k]).max()))
                  for k in ("x", "x_dot", "theta", "theta_dot", "ia", "Va")]
        assert all(within) if agree else not any(within), v
