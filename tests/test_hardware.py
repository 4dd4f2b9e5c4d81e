"""Hardware effects on the ideal loop, each a config switch off by default (docs/hardware.md).

The actuator's force limit (``actuator.force_limit``): the applied force never exceeds it on any
engine, the limit acts (the command exceeds it), and unset it changes nothing, bit for bit.
"""
from __future__ import annotations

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
    from pipeline.sim import compiled

    clip = compiled.COMPILED["actuators.force_clip"]
    rng = np.random.default_rng(0)
    values = np.concatenate((rng.standard_normal(1000) * 10.0 ** rng.integers(-300, 300, 1000),
                             [0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, -5e-324, 1.7976931348623157e308]))
    out = np.array([clip(v, np.inf) for v in values])
    assert out.view(np.int64).tolist() == values.view(np.int64).tolist()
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
