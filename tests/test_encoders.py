"""Encoders (``sensors.resolution``, docs/hardware.md) and the limit cycle their quantization causes
(issue 26, check (c)).

The quantizer rounds to whole counts; off by default; the compiled engine agrees with scipy on a
quantized run. The limit cycle from a 0.02 rad offset (Fig. 11's setup), after the transient
(60-100 s): under the thesis's LQR with true velocities and under LQG (velocities from its Kalman
filter on the quantized x and theta), its peak-to-peak swings and period are the ones measured
(docs/hardware.md), and its amplitude is proportional to the resolution (it vanishes with it).

Tolerances, measured (compiled engine): the spread over a 1e-12 change of theta0, theta0 = 0.021,
the next 40 s, and rtol 1e-9 / 1e-10, against the change a 2 % larger resolution (amplitudes) or a
2 % heavier cart (periods) makes:

| quantity | spread | tolerance | 2 % change |
|---|---|---|---|
| LQR theta_pp | 1e-4 | 5e-4 | 2.0 % (resolution), 0.14 % (M) |
| LQR x_pp | 3.5e-4 | 2e-3 | 2.0 % (resolution), 0.66 % (M) |
| LQR period | 4e-5 | 1e-3 | 0.34 % (M); the resolution leaves it unchanged |
| LQG theta_pp | 1.6e-3 | 5e-3 | 2.0 % (resolution); 0.36 % (M) is within the tolerance |
| LQG period | 1.6e-3 | 3e-3 | 0.9 % (M) |

LQG's x swing varies by 2.5 % over the same perturbations (a 2 % resolution change is not
distinguishable from it): it is reported, not asserted.
"""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from pipeline.analysis.quantization import limit_cycle
from pipeline.core.validation import ConfigError
from pipeline.model.sensors import quantize
from pipeline.setup.config import compose
from pipeline.setup.scenario import build_setup
from pipeline.sim.simulate import simulate
from tests.conftest import in_process, one_line

#: the IP02's encoders from Quanser's own constants (setup_ip01_2_configuration.m), computed here
EC = 1e-2 / 6.01 * 56 / (4 * 1024)   # rack pitch / tooth * position-pinion teeth / counts per turn
EP = 2 * math.pi / (4 * 1024)
BASE = ("scenario=fig11_release_10deg", "plant.initial_state.theta=0.02")


def _setup(*overrides):
    return build_setup(compose([*BASE, *overrides])).setup


def _quantized(controller, k, *extra):
    return _setup(f"controller={controller}", f"+sensors.resolution.x={EC * k!r}",
                  f"+sensors.resolution.theta={EP * k!r}", *extra)


def test_off_by_default_and_the_ip02_preset():
    assert _setup().resolution == ()
    s = _setup("sensors=ip02")
    assert s.resolution[s.plant.index("x")] == pytest.approx(EC, rel=1e-5)      # 6 digits in the yaml
    assert s.resolution[s.plant.index("theta")] == pytest.approx(EP, rel=1e-5)
    assert s.resolution[s.plant.index("x_dot")] == s.resolution[s.plant.index("theta_dot")] == 0.0


def test_the_quantizer_gives_whole_counts_within_half_a_count():
    v = np.random.default_rng(1).uniform(-0.5, 0.5, 10_000)
    q = quantize(v, EP)
    counts = q / EP
    assert np.allclose(counts, np.round(counts), rtol=0, atol=1e-9)
    assert np.all(np.abs(q - v) <= 0.5 * EP * (1 + 1e-12))
    assert quantize(2.5, 1.0) == 3.0 and quantize(-2.5, 1.0) == -2.0   # halves up, on every engine


@pytest.mark.parametrize("value, words", [("0", "must be > 0"), ("-1", "must be > 0"), ("abc", "a number"),
                                          ("inf", "finite")])
def test_a_bad_resolution_is_refused_naming_it(value, words):
    with pytest.raises(ConfigError, match=r"^sensors\.resolution\.x ") as exc:
        _setup(f"+sensors.resolution.x={value}")
    assert words in str(exc.value) and "\n" not in str(exc.value)


def test_a_resolution_of_no_state_is_refused(tmp_path):
    with pytest.raises(ConfigError, match=r"^sensors\.resolution\.x: not a state of two_wheel"):
        build_setup(compose(["scenario=tw_balance_tilt5", "sensors=ip02"]))
    out = tmp_path / "run"
    proc = in_process("pipeline.run", *BASE, "+sensors.resolution.alpha=1e-3", f"hydra.run.dir={out}")
    one_line(proc, "sensors.resolution.alpha")
    assert not out.exists()


def test_compiled_and_scipy_agree_on_a_quantized_run():
    """LQR on the IP02's encoders, 5 s: the states agree to 4e-5 (positions) and 1.2e-3 (velocities)
    of their scale, as scipy at rtol 1e-7 does with scipy at 1e-11; a 2 % heavier cart moves them by
    3e-3 and 1.4e-2. (The force jumps by K times a count where a crossing falls between the engines'
    steps, so it is compared through the states it drives.)"""
    runs = {e: simulate(_setup("controller=lqr", "sensors=ip02", "sim.t_end=5", f"sim.engine={e}"))
            for e in ("compiled", "scipy")}
    assert [r.engine for r in runs.values()] == ["compiled", "scipy"]
    c, s = (r.trajectory for r in runs.values())
    for col, tol in (("x", 3e-4), ("theta", 3e-4), ("x_dot", 5e-3), ("theta_dot", 5e-3)):
        ref = s[col].to_numpy()
        assert np.max(np.abs(c[col].to_numpy() - ref)) <= tol * np.max(np.abs(ref)), col


def _cycle(setup):
    res = simulate(setup)
    assert res.outcome == "ok" and res.engine == "compiled"
    tr = res.trajectory
    return limit_cycle(tr["t"], tr["x"], tr["theta"], 60.0)


@functools.cache
def _cycle_of(controller, k):
    return _cycle(_quantized(controller, k, "sim.t_end=100"))


def test_the_lqr_limit_cycle():
    """On the IP02's encoders: about one pendulum count peak to peak (1.0391 counts), the cart 2.94 mm
    (129 cart counts), a period of 2.3533 s."""
    lc = _cycle_of("lqr", 1.0)
    assert lc["n_periods"] >= 15
    assert lc["theta_pp"] == pytest.approx(1.5940e-3, rel=5e-4)
    assert lc["x_pp"] == pytest.approx(2.9368e-3, rel=2e-3)
    assert lc["period"] == pytest.approx(2.3533, rel=1e-3)


def test_the_lqg_limit_cycle():
    """Velocities from the Kalman filter on the quantized x and theta: a larger and slower cycle than
    the LQR's, 1.385 pendulum counts peak to peak, a period of 5.09 s."""
    lc = _cycle_of("lqg", 1.0)
    assert lc["n_periods"] >= 6
    assert lc["theta_pp"] == pytest.approx(2.1245e-3, rel=5e-3)
    assert lc["period"] == pytest.approx(5.090, rel=3e-3)


@pytest.mark.parametrize("controller", ["lqr", "lqg"])
def test_the_cycle_scales_with_the_resolution(controller):
    """Encoders 64 times finer: the swing 64 times smaller (to 0.1 %: theta_pp x 64 = 1.59418e-3 against
    1.59402e-3 under LQR, 2.12307e-3 against 2.12514e-3 under LQG), the period the same; and without
    them (the next test) no cycle at all."""
    fine, ip02 = _cycle_of(controller, 1 / 64), _cycle_of(controller, 1.0)
    assert 64 * fine["theta_pp"] == pytest.approx(ip02["theta_pp"], rel=5e-3)
    assert fine["period"] == pytest.approx(ip02["period"], rel=3e-3)


def test_without_encoders_there_is_no_cycle():
    """The same LQR run with the exact measurement: the offset decays, nothing is left at 60 s."""
    lc = _cycle(_setup("controller=lqr", "sim.t_end=100"))
    assert lc["theta_pp"] < 1e-3 * EP and lc["x_pp"] < 1e-3 * 2.9368e-3


def test_both_batch_engines_quantize_as_the_single_run_does():
    """The compiled batch kernel and the numpy batch quantize the measurement with the same
    ``quantize``, the same RK4 on the same 5 ms grid: the same outcomes, final states to rounding
    (measured: 3e-13 of each column's scale; the starts moved by 1e-12 of theta move the numpy batch's
    ends 5e-9, so the bound 1e-10 tells rounding from any change of the loop). Both end within 9e-5 m
    and 2e-5 rad of the adaptive single runs at 3 s; the quantization itself moves the end by 2e-3 m
    and 5e-4 rad."""
    from dataclasses import replace

    from pipeline.sim.batch import Runs, simulate_batch

    x0 = np.zeros((3, 4))
    x0[:, 2] = [0.02, -0.05, 0.1]
    s = _setup("controller=lqr", "sensors=ip02", "sim.t_end=3")
    c = simulate_batch(s, Runs(x0), 0.005, engine="compiled")
    q = simulate_batch(s, Runs(x0), 0.005, engine="numpy")
    assert c.engine == "compiled" and q.engine == "numpy"
    assert list(c.outcome) == list(q.outcome) == ["ok"] * 3
    scale = np.abs(q.z_final).max(axis=0) + 1e-300
    assert np.all(np.abs(c.z_final - q.z_final) <= 1e-10 * scale)
    single = np.array([simulate(replace(s, x0=x)).trajectory.iloc[-1][["x", "theta"]].to_numpy(float)
                       for x in x0])
    for r in (c, q):
        assert np.all(np.abs(r.z_final[:, 0] - single[:, 0]) < 2e-4)
        assert np.all(np.abs(r.z_final[:, 2] - single[:, 1]) < 5e-5)
