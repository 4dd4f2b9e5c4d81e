"""Coulomb friction with event-based stick-slip (``plant.coulomb``, docs/hardware.md; issue 26 check (b)).

- a cart sliding to rest on Coulomb and viscous friction, its pendulum held by the pivot's static
  friction (the two a rigid body of mass ``m + M``): it stops at the analytic time
  ``(m+M)/Beq ln(1 + Beq v0 / Fk)`` and distance, then stays exactly where it stopped;
- a cart at rest under a force below the breakaway level, its hanging pendulum swinging: ``x`` and
  ``x_dot`` identically constant (no switch at all), on both engines; with a breakaway level below
  the force it needs, it slips;
- Fig. 5's release on 0.3 N of cart friction: the stick, slip (breakaway) and reversal events of
  both engines, the same sequence, at the same times;
- bad values refused in one line; the batch engines hand over; a chattering run ends at
  ``sim.limits.switches``.

Tolerances, measured (``fig05`` 10 s, cart 0.3 N, 31 switches; against scipy at rtol 1e-11): the
engines' switch times lie within 3.6e-7 s of it and their states within 2.4e-7 of each column's
scale; a 1e-12 change of theta0 or halving rtol moves neither by more (3.2e-7 s, 2.4e-7). Bounds:
4e-6 s and 3e-6 (x 10). A 2 % larger friction level moves the switch times by 5.5e-3 s and the
states by 1.6e-3 to 4.2e-3 of their scale; a 2 % heavier cart by 7e-3 s. Sliding to rest: the
stopping time and distance within 1.9e-8 and 1e-8 (relative) of the analytic ones on both engines,
bound 2e-7; a 2 % larger kinetic level moves them by 9e-3 and 5.7e-3.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.core.validation import ConfigError
from pipeline.model.friction import REVERSAL_EVENT, SLIP_EVENT, STICK_EVENT
from pipeline.setup.config import compose
from pipeline.setup.scenario import build_setup
from pipeline.sim.simulate import simulate
from tests.conftest import in_process, one_line

pytestmark = pytest.mark.xdist_group("friction")

RELEASE = ("scenario=fig05_release_5deg", "plant.coulomb.cart=0.3", "sim.t_end=10")
ENGINES = ("compiled", "scipy")


def _setup(*overrides):
    return build_setup(compose(list(overrides))).setup


def _run(*overrides):
    return simulate(_setup(*overrides))


def test_off_by_default_and_the_forms_of_a_level():
    assert _setup("scenario=fig05_release_5deg").coulomb is None
    assert _setup("scenario=tw_balance_tilt5").coulomb is None
    c = _setup("scenario=fig05_release_5deg", "plant.coulomb.cart=0.3").coulomb
    assert c.levels == (0.3, 0.3, 0.0, 0.0) and c.on("cart") and not c.on("pivot")
    c = _setup("scenario=fig05_release_5deg", "plant.coulomb.pivot={kinetic: 0.01, static: 0.02}").coulomb
    assert c.levels == (0.0, 0.0, 0.01, 0.02)
    assert _setup("scenario=fig05_release_5deg", "plant.coulomb.cart={kinetic: 0.2}").coulomb.levels[:2] == (0.2, 0.2)


@pytest.mark.parametrize("override, words", [
    ("plant.coulomb.cart=-1", "plant.coulomb.cart must be > 0"),
    ("plant.coulomb.cart=abc", "plant.coulomb.cart must be a number"),
    ("plant.coulomb.cart=inf", "plant.coulomb.cart must be finite"),
    ("plant.coulomb.pivot={kinetic: 0.5, static: 0.4}", "plant.coulomb.pivot.static=0.4 is below"),
    ("plant.coulomb.cart={static: 0.4}", "plant.coulomb.cart.kinetic is missing"),
    ("plant.coulomb.cart={kinetic: 0.4, breakaway: 1}", "plant.coulomb.cart has unknown key(s): breakaway"),
    ("+plant.coulomb.wheel=1", "plant.coulomb has unknown key(s): wheel"),
])
def test_a_bad_level_is_refused_naming_it(override, words):
    with pytest.raises(ConfigError) as exc:
        _setup("scenario=fig05_release_5deg", override)
    assert str(exc.value).startswith(words) and "\n" not in str(exc.value)


def test_friction_on_a_plant_without_its_model_is_refused(tmp_path):
    with pytest.raises(ConfigError, match=r"^plant\.coulomb: plant two_wheel has no Coulomb friction model"):
        _setup("scenario=tw_balance_tilt5", "+plant.coulomb.cart=0.3")
    with pytest.raises(ConfigError, match=r"^plant\.coulomb: plant cart_pendulum_linear_recomputed has no"):
        _setup("scenario=fig05_release_5deg", "plant.model=linear", "plant.coulomb.cart=0.3")
    out = tmp_path / "run"
    proc = in_process("pipeline.run", "scenario=fig05_release_5deg", "plant.coulomb.cart=-0.3", f"hydra.run.dir={out}")
    one_line(proc, "plant.coulomb.cart")
    assert not out.exists()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_cart_sliding_to_rest_stops_where_coulomb_and_viscous_friction_say(engine):
    """v0 = 0.5 m/s, Fk = 0.5 N, Beq = 5.4: m_t dv/dt = -(Beq v + Fk) with the pendulum held upright by
    the pivot's static friction (it needs m l |dv/dt| <= 0.55 N m < 1 N m), so m_t = m + M."""
    v0, fk = 0.5, 0.5
    res = _run("scenario=fig05_release_5deg", "plant.initial_state.theta=0", f"plant.initial_state.x_dot={v0}",
               f"plant.coulomb.cart={fk}", "plant.coulomb.pivot=1", "sim.t_end=1", f"sim.engine={engine}")
    assert res.engine == engine and res.outcome == "ok"
    p = _setup("scenario=fig05_release_5deg").plant.params
    mt, beq = p.M + p.m, p.Beq
    t_stop = mt / beq * math.log(1 + beq * v0 / fk)
    dist = mt / beq * (v0 - fk / beq * math.log(1 + beq * v0 / fk))
    assert [c for _, c in res.switches] == [STICK_EVENT]     # the cart sticks once; the pivot never slips
    assert res.switches[0][0] == pytest.approx(t_stop, rel=2e-7)
    tr = res.trajectory
    after = tr[tr["t"] > res.switches[0][0]]
    assert after["x"].iloc[0] == pytest.approx(dist, rel=2e-7)
    assert (after["x"] == after["x"].iloc[0]).all() and (after["x_dot"] == 0.0).all()   # exactly
    assert (tr["theta"] == 0.0).all() and (tr["theta_dot"] == 0.0).all()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_cart_at_rest_below_the_breakaway_force_stays_exactly_at_rest(engine):
    """The hanging pendulum swings (0.05 rad) and pushes the cart, with 0.2 N applied: the friction
    that holds the cart stays below 0.28 N, so at a breakaway level of 0.36 N the cart never moves
    (x, x_dot bit for bit their start); at 0.25 N it breaks away."""
    hold = ("scenario=fig05_release_5deg", f"plant.initial_state.theta={math.pi - 0.05!r}",
            "plant.initial_state.x=0.1", "signals.input.kind=constant", "signals.input.offset=0.2", "sim.t_end=5",
            f"sim.engine={engine}")
    res = _run(*hold, "plant.coulomb.cart={kinetic: 0.3, static: 0.36}")
    tr = res.trajectory
    assert res.switches == [] and len(tr) == 501
    assert (tr["x"] == 0.1).all() and (tr["x_dot"] == 0.0).all()
    assert np.ptp(tr["theta"]) > 0.09    # while the pendulum swings
    slips = _run(*hold, "plant.coulomb.cart={kinetic: 0.2, static: 0.25}")
    assert [c for _, c in slips.switches][:1] == [SLIP_EVENT] and np.ptp(slips.trajectory["x"]) > 1e-3


def test_the_engines_agree_on_the_stick_slip_events_of_a_release():
    """Fig. 5's release on 0.3 N: 31 switches (breakaways, sticks, reversals), the same on both engines,
    at the same times within 4e-6 s; the states within 3e-6 of their scale (measured: module doc)."""
    runs = {e: _run(*RELEASE, f"sim.engine={e}") for e in ENGINES}
    (c, s) = runs.values()
    codes = [k for _, k in s.switches]
    assert [k for _, k in c.switches] == codes and len(codes) == 31
    assert {STICK_EVENT, SLIP_EVENT, REVERSAL_EVENT} == set(codes)
    tc, ts = (np.array([t for t, _ in r.switches]) for r in (c, s))
    assert np.max(np.abs(tc - ts)) < 4e-6
    for col in ("x", "x_dot", "theta", "theta_dot"):
        ref = s.trajectory[col].to_numpy()
        assert np.max(np.abs(c.trajectory[col].to_numpy() - ref)) < 3e-6 * np.ptp(ref), col
    heavier = _run(*RELEASE, "plant.coulomb.cart=0.306")
    th = np.array([t for t, _ in heavier.switches])
    assert th.size == tc.size and np.max(np.abs(th - tc)) > 1e-3   # a 2 % change is far outside the bound


def test_metrics_json_counts_and_times_the_events():
    import pipeline

    r = pipeline.run("fig05_release_5deg", *RELEASE[1:])
    cart = r.metrics["coulomb"]["cart"]
    assert (cart["kinetic"], cart["static"]) == (0.3, 0.3) and "pivot" not in r.metrics["coulomb"]
    assert cart["stick_events"] + cart["slip_events"] + cart["reversal_events"] == 31
    for kind in ("stick", "slip", "reversal"):
        assert cart[f"{kind}_events"] == len(cart[f"{kind}_times"]) > 0
    assert cart["slip_times"][0] < cart["stick_times"][0]     # released at rest: it breaks away first


@pytest.mark.parametrize("engine", ENGINES)
def test_a_run_past_the_switch_limit_ends_solver_failed(engine):
    res = _run(*RELEASE, "sim.limits.switches=3", f"sim.engine={engine}")
    assert res.outcome == "solver_failed" and "sim.limits.switches=3" in res.message
    assert len(res.switches) <= 4


def test_the_batches_hand_over():
    """The compiled batch kernel hands a friction run to the numpy batch (the engines' note); the numpy
    batch says it does not broadcast, so the region of attraction runs its starts one at a time, and
    called directly it refuses rather than integrate without the switches."""
    from pipeline.sim import compiled_batch
    from pipeline.sim.batch import Runs, broadcasts, simulate_batch

    s = _setup(*RELEASE, "controller=lqr", "sim.t_end=1")
    assert "plant.coulomb" in compiled_batch.batch_supports(s, Runs(np.zeros((2, 4))))
    assert "Coulomb friction" in broadcasts(s)
    with pytest.raises(ConfigError, match=r"^plant\.coulomb: the batch engines"):
        simulate_batch(s, Runs(np.zeros((2, 4))), 0.005, engine="numpy")


STOP = ("scenario=fig05_release_5deg", "plant.initial_state.theta=0", "plant.initial_state.x_dot=0.5",
        "plant.params.g=0", "plant.params.Beq=0", "plant.params.Bp=0", "track.half_length=0.3", "track.stop=inelastic",
        "sim.t_end=3")


@pytest.mark.parametrize("engine", ENGINES)
def test_the_inelastic_stop_holds_the_cart_and_the_pendulum_swings_on(engine):
    """No gravity, no damping: the cart coasts at 0.5 m/s, its pendulum upright, into the stop at 0.3 m
    (t = 0.6 s); the impulse that stops it leaves p_theta = (m l^2 + J) theta_dot - m l cos(theta) x_dot
    (3.17) unchanged, so the pendulum turns on at theta_dot = -(m l / (m l^2 + J)) 0.5 for good while the
    cart is held (exactly at 0.3 m, at rest), the stop pushing back until theta passes -pi, where holding
    the cart would take a pull: released at 0.6 + pi / |theta_dot|."""
    res = _run(*STOP, f"sim.engine={engine}")
    p = _setup("scenario=fig05_release_5deg").plant.params
    rate = -p.m * p.l / (p.m * p.l ** 2 + p.J) * 0.5
    t_release = 0.6 + math.pi / abs(rate)
    from pipeline.model.friction import IMPACT_EVENT, RELEASE_EVENT

    assert [c for _, c in res.switches] == [IMPACT_EVENT, RELEASE_EVENT]
    assert res.switches[0][0] == pytest.approx(0.6, abs=1e-9)
    assert res.switches[1][0] == pytest.approx(t_release, rel=1e-6)
    tr = res.trajectory
    held = tr[(tr["t"] > 0.6 + 1e-6) & (tr["t"] < t_release)]
    assert len(held) > 150 and (held["x"] == 0.3).all() and (held["x_dot"] == 0.0).all()
    assert np.allclose(held["theta_dot"], rate, rtol=1e-9, atol=0)
    assert tr["x"].max() <= 0.3 and tr[tr["t"] > t_release + 0.05]["x"].iloc[-1] < 0.3  # it leaves the stop


def test_the_inelastic_stop_needs_the_stops_and_a_start_between_them():
    with pytest.raises(ConfigError, match=r"^track\.stop=inelastic needs the end stops"):
        _setup("scenario=fig05_release_5deg", "track.stop=inelastic")
    with pytest.raises(ConfigError, match=r"^track\.stop=inelastic: the start plant\.initial_state\.x=0\.5 is not"):
        _setup("scenario=fig05_release_5deg", "track=ip02", "track.stop=inelastic", "plant.initial_state.x=0.5")
    with pytest.raises(ConfigError, match=r"^track\.stop must be one of"):
        _setup("scenario=fig05_release_5deg", "track=ip02", "track.stop=elastic")
    s = _setup("scenario=fig09_step_reference", "track=ip02", "track.stop=inelastic")
    assert s.coulomb.stop == 0.407 and s.track == math.inf   # no terminal stop event: the run goes on
