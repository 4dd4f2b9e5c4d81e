"""The controller's output applied late (``delay``, pipeline/model/delay.py, docs/hardware.md).

Every engine holds the output read at a grid instant ``t_k`` from ``t_k + tau`` on (0 before the first
arrives): the scipy path and the compiled single run agree to a few ``rtol`` of each column's scale, the
two batch engines to rounding and the batch to the single run to its RK4 truncation error; the command
the trajectory shows at ``t`` is the law of the state at ``t - tau``; bad values are one line.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from pipeline.core.validation import ConfigError
from pipeline.model.delay import Delay
from pipeline.setup.config import compose
from pipeline.setup.scenario import build_setup
from pipeline.sim import compiled
from pipeline.sim import simulate as sim
from pipeline.sim.batch import Runs, simulate_batch
from tests.conftest import in_process, one_line

pytestmark = pytest.mark.xdist_group("computational_delay")

FIG11 = ["scenario=fig11_release_10deg", "sim.t_end=5", "delay.hold=0.005"]
CASES = {
    "lqr": [*FIG11, "controller=lqr", "delay.seconds=0.05"],
    "lqg": [*FIG11, "controller=lqg", "delay.seconds=0.03"],            # the estimator's states: undelayed
    "servo_lqr_sampled": ["scenario=tw_balance_tilt5_zoh", "sim.t_end=3", "delay.samples=2"],
}
#: compiled against scipy, in rtol of each column's scale: measured at most 0.15 (LQG's theta_dot_hat), and
#: each engine against scipy at rtol 1e-11 at most 0.26; ten times that. A 2 % change of the delay (or
#: one sample more) or of the cart's mass moves some column by 2e5 rtol or more (docs/hardware.md)
TOL_RTOL = 3.0


def _setup(*overrides):
    return build_setup(compose(list(overrides))).setup


@pytest.mark.parametrize("name", list(CASES))
def test_the_single_run_engines_agree_with_a_delay(name):
    s = _setup(*CASES[name])
    assert s.delay is not None
    c, q = compiled.simulate_compiled(s), sim.simulate_scipy(s)
    assert (c.engine, q.engine) == ("compiled", "scipy")
    assert (c.outcome, c.message) == (q.outcome, q.message) == ("ok", "")
    a, b = c.trajectory, q.trajectory
    assert list(a.columns) == list(b.columns) and a.shape == b.shape
    for col in b.columns:
        ref = b[col].to_numpy()
        assert np.allclose(a[col].to_numpy(), ref, rtol=0, atol=TOL_RTOL * s.rtol * max(1.0, np.abs(ref).max())), col


@pytest.mark.parametrize("engine", ["compiled", "scipy"])
def test_the_command_at_t_is_the_law_of_the_state_at_t_minus_tau(engine):
    """On the output grid (every row lies on the hold grid), F(t) = -K x(t - tau): the engine's own
    arithmetic against the controller's numpy law on the recorded rows, to rounding (1e-12 of the
    force's scale); 0 exactly before the first output arrives; and not the undelayed law."""
    s = _setup(*CASES["lqr"], f"sim.engine={engine}")
    res = sim.simulate(s)
    assert res.engine == engine
    tr = res.columns
    t, F = np.asarray(tr["t"]), np.asarray(tr["F"])
    x = np.column_stack([tr[k] for k in s.plant.state_names])
    lag = int(round(0.05 / s.dt_out))
    law = np.array([s.controller.output(0.0, np.zeros(0), row, 0.0)[0] for row in x])
    scale = np.abs(F).max()
    assert scale > 5.0
    assert np.all(F[t < 0.05 - 1e-9] == 0.0)
    # (the last row, t_end, ends the last piece and shows the output held on it, as without a delay)
    assert np.allclose(F[lag:-1], law[:-lag - 1], rtol=0, atol=1e-12 * scale)
    assert np.abs(F[lag:] - law[lag:]).max() > 0.1 * scale  # the undelayed law is another signal


def test_zero_samples_of_delay_is_the_sampled_controller():
    """delay.samples=0 on a sampled controller: the output acts at its own instant, as without the key
    (the same engine and arithmetic: to rounding)."""
    on, off = (compiled.simulate_compiled(_setup("scenario=tw_balance_tilt5_zoh", "sim.t_end=2", *ov)).trajectory
               for ov in (["delay.samples=0"], []))
    for col in off.columns:
        assert np.allclose(on[col], off[col], rtol=1e-12, atol=1e-15), col
    late = compiled.simulate_compiled(_setup("scenario=tw_balance_tilt5_zoh", "sim.t_end=2", "delay.samples=1"))
    assert np.abs(late.trajectory["v_l"] - off["v_l"]).max() > 1e-3 * np.abs(off["v_l"]).max()


def test_the_batch_engines_agree_with_a_delay():
    """Outcomes run by run; the compiled and the numpy batch to rounding (measured 3e-16; bound 1e-9 as the
    other batch checks), the batch (RK4 at 5 ms) against single compiled runs to 2e-7 (measured 2.1e-8, the
    RK4's truncation: halving dt moves it 2.0e-8; a 2 % heavier cart moves x by 3.8e-2)."""
    s = _setup(*CASES["lqr"])
    x0 = np.zeros((6, 4))
    x0[:, 2] = np.radians([5.0, 10.0, 20.0, 30.0, -15.0, -25.0])
    x0[:, 3] = [0.0, 0.5, -0.5, 0.0, 1.0, 0.0]
    c = simulate_batch(s, Runs(x0), 0.005, engine="compiled")
    q = simulate_batch(s, Runs(x0), 0.005, engine="numpy")
    assert (c.engine, q.engine) == ("compiled", "numpy")
    assert list(c.outcome) == list(q.outcome)
    assert np.allclose(c.z_final, q.z_final, rtol=0, atol=1e-9)
    single = [compiled.simulate_compiled(replace(s, x0=x)) for x in x0]
    assert [r.outcome for r in single] == list(c.outcome)
    z = np.array([[r.columns[k][-1] for k in s.plant.state_names] for r in single])
    assert np.allclose(c.z_final, z, rtol=0, atol=2e-7)
    # the delay decides: at 0.15 s the starts the loop recovers on time fall
    late = simulate_batch(replace(s, delay=replace(s.delay, shift=0.15)), Runs(x0), 0.005, engine="compiled")
    assert set(c.outcome) == {"ok"} and set(late.outcome) == {"fallen"}


@pytest.mark.parametrize("overrides, key, words", [
    (["delay.samples=1", "delay.seconds=0.1"], "delay.samples", "give one of them"),
    (["delay.seconds=-0.01"], "delay.seconds", "must be >= 0"),
    (["delay.seconds=abc"], "delay.seconds", "must be a number"),
    (["delay.seconds=inf"], "delay.seconds", "must be finite"),
    (["delay.samples=1.5", "controller.sample_time=0.01"], "delay.samples", "must be an integer"),
    (["delay.samples=-1", "controller.sample_time=0.01"], "delay.samples", "must be an integer"),
    (["delay.samples=true", "controller.sample_time=0.01"], "delay.samples", "must be a number"),
    (["delay.samples=2", "controller=lqr"], "delay.samples", "needs a sampled controller"),
    (["delay.seconds=0.05", "delay.hold=0"], "delay.hold", "must be > 0"),
    (["delay.seconds=0.05", "delay.hold=1e-9"], "delay.hold", "held pieces"),
    (["+delay.tau=0.05"], "delay", "unknown key"),
])
def test_a_bad_delay_is_refused_naming_the_key(overrides, key, words):
    base = ["scenario=tw_balance_tilt5"] if "controller.sample_time=0.01" in overrides else [
        "scenario=fig11_release_10deg"]
    with pytest.raises(ConfigError) as exc:
        _setup(*base, *overrides)
    assert str(exc.value).startswith(key) and words in str(exc.value) and "\n" not in str(exc.value)


def test_a_bad_delay_on_the_command_line_writes_nothing(tmp_path):
    out = tmp_path / "run"
    proc = in_process("pipeline.run", "scenario=fig11_release_10deg", "delay.samples=3", f"hydra.run.dir={out}")
    one_line(proc, "delay.samples", "controller.sample_time")
    assert not out.exists()
    proc = in_process("pipeline.run", "scenario=fig11_release_10deg", "delay.hold=0.002", f"hydra.run.dir={out}")
    one_line(proc, "delay.hold")  # read only with delay.seconds on a continuous law: refused, not ignored
    assert not out.exists()


def test_the_league_s_delay_margin_is_the_largest_delay_survived():
    """The league's column for (4.19): recovered by the ROA's rule with the delay one resolution below it,
    not one resolution above; and (4.7), which never settles its cart, survives no delay at all."""
    from pipeline.analysis.league import delay_margin_by_simulation
    from pipeline.analysis.roa import apply_rule
    from pipeline.analysis.roa import settings as roa_settings
    from pipeline.sim.simulate import simulate

    league = compose(config_name="league")["league"]
    d = league["delay"]
    out = delay_margin_by_simulation(["controller=io_lyapunov"], d)
    assert out["delay_bound"] == "" and 0.0 < out["delay_margin"] < d["bracket"][1]
    cfg = compose([f"scenario={d['scenario']}", "controller=io_lyapunov"], config_name="roa")
    built, rule = build_setup(cfg), roa_settings(cfg)

    def recovered(tau):
        s = replace(built.setup, delay=Delay(float(cfg["delay"]["hold"]), tau, "delay.seconds"))
        r = simulate(s)
        frame = pd.DataFrame({"outcome": [r.outcome], **{f"{k}_final": [r.columns[k][-1]] for k in s.plant.state_names}})
        apply_rule(frame, s, rule)
        return bool(frame["recovered"].iloc[0])

    assert recovered(out["delay_margin"] - d["resolution"]) and not recovered(out["delay_margin"] + d["resolution"])
    never = delay_margin_by_simulation(["controller=io_linearization"], d)
    assert never["delay_bound"] == "none" and np.isnan(never["delay_margin"])


# --- velocities by a filtered difference (sensors.velocity=difference) ------------------------------------------

VELOCITY = {
    "lqr": [*FIG11, "controller=lqr", "sensors.velocity=difference"],       # read on delay.hold: 5 ms
    "lqr_noise": ["scenario=fig12_noise_x_square", "controller=lqr", "sim.t_end=5", "delay.hold=0.005",
                  "sensors.velocity=difference"],
    "servo_lqr_sampled": ["scenario=tw_balance_tilt5_zoh", "sim.t_end=3", "sensors.velocity=difference"],
}


@pytest.mark.parametrize("name", list(VELOCITY))
def test_the_single_run_engines_agree_with_differenced_velocities(name):
    """Measured: compiled against scipy at most 0.1 rtol of a column's scale, each against scipy at rtol 1e-11
    at most 0.27; the bound is TOL_RTOL. A 2 % longer filter time constant moves a column by 4e3 rtol or more."""
    s = _setup(*VELOCITY[name])
    assert s.velocity is not None and s.velocity.pairs
    c, q = compiled.simulate_compiled(s), sim.simulate_scipy(s)
    assert (c.outcome, c.message) == (q.outcome, q.message) == ("ok", "")
    a, b = c.trajectory, q.trajectory
    for col in b.columns:
        ref = b[col].to_numpy()
        assert np.allclose(a[col].to_numpy(), ref, rtol=0, atol=TOL_RTOL * s.rtol * max(1.0, np.abs(ref).max())), col


@pytest.mark.parametrize("engine, encoders", [("compiled", "ip02"), ("scipy", "none")])
def test_the_law_reads_the_filtered_difference_of_the_readings(engine, encoders):
    """With a row at every instant of the 5 ms grid, F(t_k) is the LQR of the reading at t_k whose velocities
    are v_k = v_{k-1} + a ((p_k - p_{k-1}) / T - v_{k-1}), a = T / (tau_f + T), recomputed here from the
    recorded rows (the encoders' counts of them with sensors=ip02): to rounding of the force's scale."""
    from pipeline.model.sensors import quantize

    s = _setup(*VELOCITY["lqr"], "sim.dt_out=0.005", f"sensors={encoders}", f"sim.engine={engine}")
    res = sim.simulate(s)
    assert res.engine == engine and res.outcome == "ok"
    tr = res.columns
    y = np.column_stack([tr[k] for k in s.plant.state_names])
    for i, step in enumerate(s.resolution):
        if step:
            y[:, i] = quantize(y[:, i], step)
    T, tau = 0.005, compose(["sensors=ip02"])["sensors"]["velocity_filter"]
    a = T / (tau + T)
    for p, v in ((0, 1), (2, 3)):
        est = np.zeros(len(y))
        for k in range(1, len(y)):
            est[k] = est[k - 1] + a * ((y[k, p] - y[k - 1, p]) / T - est[k - 1])
        y[:, v] = est
    law = np.array([s.controller.output(0.0, np.zeros(0), row, 0.0)[0] for row in y])
    F = np.asarray(tr["F"])
    assert np.allclose(F[:-1], law[:-1], rtol=0, atol=1e-12 * np.abs(F).max())
    true = np.array([s.controller.output(0.0, np.zeros(0), np.array([tr[k][j] for k in s.plant.state_names]), 0.0)[0]
                     for j in range(len(F))])
    assert np.abs(F - true).max() > 0.05 * np.abs(F).max()  # the difference is not the true velocity


def test_lqg_reads_no_velocity_so_the_filter_changes_nothing():
    runs = [compiled.simulate_compiled(_setup(*FIG11, "controller=lqg", "sensors.velocity=difference",
                                              f"sensors.velocity_filter={tau}")).trajectory for tau in (0.005, 0.0)]
    for col in runs[0].columns:
        assert np.allclose(runs[0][col], runs[1][col], rtol=1e-12, atol=1e-15), col


def test_the_batch_engines_agree_with_differenced_velocities():
    s = _setup(*VELOCITY["lqr"])
    x0 = np.zeros((5, 4))
    x0[:, 2] = np.radians([5.0, 10.0, 20.0, -15.0, -30.0])
    c = simulate_batch(s, Runs(x0), 0.005, engine="compiled")
    q = simulate_batch(s, Runs(x0), 0.005, engine="numpy")
    assert (c.engine, q.engine) == ("compiled", "numpy") and list(c.outcome) == list(q.outcome)
    assert np.allclose(c.z_final, q.z_final, rtol=0, atol=1e-9)
    single = [compiled.simulate_compiled(replace(s, x0=x)) for x in x0]
    assert [r.outcome for r in single] == list(c.outcome)
    z = np.array([[r.columns[k][-1] for k in s.plant.state_names] for r in single])
    assert np.allclose(c.z_final, z, rtol=0, atol=2e-7)


@pytest.mark.parametrize("overrides, key, words", [
    (["sensors.velocity=maybe"], "sensors.velocity", "true (the true velocities) or difference"),
    (["sensors.velocity=false"], "sensors.velocity", "true (the true velocities) or difference"),
    (["sensors.velocity=difference", "sensors.velocity_filter=-0.01"], "sensors.velocity_filter", ">= 0"),
    (["sensors.velocity=difference", "sensors.velocity_filter=abc"], "sensors.velocity_filter", "a number"),
    (["sensors.velocity=difference", "plant=dc_motor", "controller=none"], "sensors.velocity",
     "no position with a velocity"),
])
def test_bad_velocity_settings_are_refused_naming_the_key(overrides, key, words):
    base = [] if "plant=dc_motor" in overrides else ["scenario=fig11_release_10deg"]
    with pytest.raises(ConfigError) as exc:
        _setup(*base, *overrides)
    assert str(exc.value).startswith(key) and words in str(exc.value) and "\n" not in str(exc.value)


def test_the_filter_without_the_difference_is_refused(tmp_path):
    out = tmp_path / "run"
    proc = in_process("pipeline.run", "scenario=fig11_release_10deg", "sensors.velocity_filter=0.01",
                      f"hydra.run.dir={out}")
    one_line(proc, "sensors.velocity_filter", "sensors.velocity=difference")
    assert not out.exists()
