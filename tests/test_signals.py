"""Signals: the shapes the scenarios rely on, and Simulink's band-limited white noise statistics."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.model.signals import BandLimitedWhiteNoise, Signal


def test_square_wave_starts_high_and_switches_every_half_period():
    sq = Signal(kind="square", amplitude=0.5, period=20.0)
    assert [sq(t) for t in (0.0, 9.99, 10.0, 19.99, 20.0, 35.0)] == [0.5, 0.5, -0.5, -0.5, 0.5, -0.5]
    assert sq.breakpoints(40.0) == [0.0, 10.0, 20.0, 30.0, 40.0]


def test_step_and_impulse():
    st = Signal(kind="step", amplitude=2.0, offset=1.0, t0=1.0)
    assert (st(0.5), st(1.0), st(9.0)) == (1.0, 3.0, 3.0)
    imp = Signal(kind="impulse", area=0.1, width=0.01, t0=0.5)
    ts = np.linspace(0, 1, 100001)
    assert np.trapezoid([imp(t) for t in ts], ts) == pytest.approx(0.1, rel=1e-3)
    assert imp.integral(1.0) == pytest.approx(0.1)


def test_band_limited_noise_has_variance_power_over_ts_and_is_held():
    n = BandLimitedWhiteNoise(power=1e-6, sample_time=0.1, seed=23341, t_end=20000.0)
    assert np.var(n.samples) == pytest.approx(1e-6 / 0.1, rel=0.03)
    assert n(0.0) == n(0.0999) != n(0.1)
    again = BandLimitedWhiteNoise(power=1e-6, sample_time=0.1, seed=23341, t_end=1.0)
    assert again(0.55) == n(0.55)  # a seed is a realization, reproducible
    assert BandLimitedWhiteNoise(1e-6, 0.1, 7, 1.0)(0.55) != n(0.55)


@pytest.mark.parametrize("sig", [Signal(), Signal("constant", offset=0.3), Signal("step", amplitude=0.5, t0=1.0, offset=0.1),
                                 Signal("square", amplitude=0.5, period=2.0, t0=0.5),
                                 Signal("impulse", area=0.2, width=0.1, t0=1.0)])
def test_the_signal_on_many_instants_is_the_signal_at_each(sig):
    """``at`` (the engines read the reference and input at every piece's midpoint with it) gives the
    values of calling the signal at each instant, its breakpoints and their neighbours included:
    bit for bit, since its filled kinds do no arithmetic on t and the others are those calls."""
    edges = np.array([0.0, 0.5, 1.0, 1.1, 1.5, 2.5])
    ts = np.concatenate((np.linspace(-1.0, 5.0, 1001), edges, np.nextafter(edges, -np.inf), np.nextafter(edges, np.inf)))
    got = sig.at(ts)
    assert got.dtype == float and got.shape == ts.shape
    assert np.array_equal(got, [sig(t) for t in ts])
