"""The controller league (docs/league.md): sliding mode, LQG, the scorecard."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import pipeline
from pipeline.analysis.league import total_variation_rate
from pipeline.core.validation import ConfigError
from pipeline.model.controllers.sliding_mode import ackermann_surface
from pipeline.setup.config import compose
from pipeline.setup.scenario import build_setup, composed
from pipeline.sim.linearization import closed_loop_poles
from tests.conftest import in_process, one_line

pytestmark = pytest.mark.xdist_group("league")
LEAGUE = compose(config_name="league").league


def _setup(*overrides):
    return build_setup(composed(list(overrides))).setup


# --- sliding mode ---------------------------------------------------------------------------

def test_the_ackermann_utkin_surface_has_the_chosen_sliding_eigenvalues():
    """Ackermann & Utkin (1998): k' = e_n' P1(A) gives k'B = 1 and, under the equivalent control
    u_eq = -k'A x, the motion x' = (A - B k'A) x on s = 0 has the roots of P1; the n-th eigenvalue
    is 0, the direction s itself (s' = 0)."""
    s = _setup("scenario=fig11_release_10deg", "controller=sliding_mode")
    A, B = s.controller.model.jacobian()
    poles = [-2.0, -3.0, -4.0]
    k = ackermann_surface(A, B, poles)
    assert abs(k @ B.ravel() - 1.0) < 1e-12
    eig = np.sort(np.linalg.eigvals(A - np.outer(B.ravel(), k @ A)).real)
    assert np.allclose(eig, [-4.0, -3.0, -2.0, 0.0], rtol=0, atol=1e-9)
    moved = np.sort(np.linalg.eigvals(A - np.outer(B.ravel(), ackermann_surface(A, B, [-2.04, -3.0, -4.0]) @ A)).real)
    assert np.max(np.abs(moved - [-4.0, -3.0, -2.0, 0.0])) > 1e-2   # a 2 % change of one pole shows


@pytest.mark.parametrize("plant", ["cart_pendulum", "cart_pendulum_table1"])
def test_the_nonlinear_sliding_law_linearizes_to_the_surface_poles_and_the_layer_pole(plant):
    """The law runs on the model's affine terms (3.30); linearized at the upright (finite differences of
    the right-hand side the engines integrate) its loop has the sliding poles and -eta / phi.
    Tolerance: the finite differences leave 2.0e-10 (measured, both parameter sets); 10x that. A 2 %
    change of a sliding pole moves its eigenvalue by 0.04."""
    s = _setup("scenario=fig11_release_10deg", "controller=sliding_mode", f"plant={plant}")
    c = s.controller
    expected = np.sort([*c.poles, -c.eta / c.phi])
    got = np.sort(closed_loop_poles(s).real)
    assert np.max(np.abs(got - expected)) < 2e-9
    assert abs(expected[0] - (-10.0)) < 1e-12 and c.eta / c.phi == pytest.approx(10.0)  # conf's 2 / 0.2


def test_chattering_falls_as_the_boundary_layer_widens_and_comes_from_the_noise():
    """Total variation of F per second on Fig. 12 (noise on the measured x): each wider layer chatters
    less; without the noise (Fig. 9) the law does not chatter at any width (the plant is ideal and
    continuous): measured 7.7 / 1.8 / 0.80 N/s with noise, 0.35 / 0.35 / 0.19 without."""
    ch = LEAGUE.chattering
    noisy, quiet = [], []
    for phi in (0.01, 0.1, 1.0):
        for scenario, out in ((ch.scenario, noisy), ("fig09_step_reference", quiet)):
            r = pipeline.run(scenario, "controller=sliding_mode", f"controller.boundary_layer={phi}",
                             f"sim.dt_out={ch.dt_out}")
            assert r.metrics["outcome"] == "ok" and r.metrics["engine"] == "compiled"
            out.append(total_variation_rate(r.trajectory["t"], r.trajectory["F"]))
    assert noisy[0] > 2 * noisy[1] > 2 * noisy[2]
    assert all(n > 2 * q for n, q in zip(noisy, quiet))
    assert max(quiet) < 0.5


@pytest.mark.parametrize("override, key", [
    ("controller.sliding_poles=[-1,-2]", "controller.sliding_poles"),
    ("controller.sliding_poles=[-1,-2,3]", "controller.sliding_poles"),
    ("controller.boundary_layer=0", "controller.boundary_layer"),
    ("controller.eta=-1", "controller.eta"),
    ("controller.b_guard=1.5", "controller.b_guard"),
    ("controller=swing_up_catch controller.catch_angle=1.0", "controller.catch_angle"),
    ("controller=swing_up_catch controller.force_max=0", "controller.force_max"),
    ("controller=mpc controller.horizon=0", "controller.horizon"),
    ("controller=mpc controller.u_max=-1", "controller.u_max"),
    ("controller=mpc controller.va_max=12", "controller.va_max"),         # an ideal actuator: no motor
    ("controller=mpc actuator=dc_motor_lqr controller.va_max=-1", "controller.va_max"),
    ("controller=lqg controller.measurement_noise=[1e-6]", "controller.measurement_noise"),
])
def test_bad_league_controller_settings_name_their_key(override, key):
    first, *rest = override.split()
    ctrl = [first, *rest] if first.startswith("controller=") else ["controller=sliding_mode", first]
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        _setup("scenario=fig11_release_10deg", *ctrl)


def test_total_variation_rate_of_a_known_signal():
    t = np.linspace(0.0, 2.0, 2001)
    assert total_variation_rate(t, np.sin(2 * np.pi * t)) == pytest.approx(4.0, rel=1e-5)  # 4 per period


# --- LQG ------------------------------------------------------------------------------------

def _matched(got, expected) -> float:
    """The largest distance of ``expected``'s poles from ``got``'s, each used once, relative to the largest pole."""
    got = list(got)
    worst = 0.0
    for p in expected:
        i = int(np.argmin([abs(p - q) for q in got]))
        worst = max(worst, abs(p - got.pop(i)))
    return worst / np.max(np.abs(expected))


@pytest.mark.parametrize("plant", ["cart_pendulum", "cart_pendulum_table1"])
def test_lqg_separation_the_loop_s_poles_are_the_controller_s_and_the_estimator_s(plant):
    """Separation principle: plant (A, B, C) and observer-based controller interconnected by python-control
    have eig(A - B K) (ct.lqr) and eig(A - L C) (ct.lqe), to 1e-9 (measured: 2e-14). The engines' own
    right-hand side, linearized by finite differences, has them too: measured 2.7e-12, tolerance 3e-11.
    A 2 % change of the process noise moves an estimator pole by far more (asserted)."""
    s = _setup("scenario=fig13_noise_x_theta_square", "controller=lqg", f"plant={plant}")
    d = s.controller.linear_design()
    union = np.concatenate([d["poles_controller"], d["poles_estimator"]])
    assert len(union) == 8 and np.all(union.real < 0)
    assert _matched(d["poles_closed_design"], union) < 1e-9
    assert _matched(closed_loop_poles(s), union) < 3e-11
    moved = _setup("scenario=fig13_noise_x_theta_square", "controller=lqg", f"plant={plant}",
                   "controller.process_noise=0.0102").controller.linear_design()["poles_estimator"]
    assert _matched(moved, d["poles_estimator"]) > 1e-4


def test_lqg_reads_no_velocity():
    """The law and the estimator read only y[0] = x and y[2] = theta (3.30) of the measured state."""
    c = _setup("scenario=fig13_noise_x_theta_square", "controller=lqg").controller
    rng = np.random.default_rng(1)
    xc, y = rng.normal(size=4), rng.normal(size=4)
    y2 = y.copy()
    y2[[1, 3]] = rng.normal(size=2) * 100
    assert np.array_equal(c.output(0.0, xc, y, 0.3), c.output(0.0, xc, y2, 0.3))
    assert np.array_equal(c.update(0.0, xc, y, 0.3), c.update(0.0, xc, y2, 0.3))
    y2[0] += 1e-3
    assert not np.array_equal(c.update(0.0, xc, y, 0.3), c.update(0.0, xc, y2, 0.3))


@pytest.mark.parametrize("scenario", ["fig12_noise_x_square", "fig13_noise_x_theta_square"])
def test_lqg_runs_compiled_as_scipy_does_on_figs_12_and_13(scenario):
    """Four estimator states in the compiled engine (CompiledLaw.vector): the same trajectory as the scipy
    reference within test_compiled's rule (TOL_FACTOR * rtol of each column's scale); the pendulum held."""
    from tests.test_compiled import _compare

    c, _ = _compare(_setup(f"scenario={scenario}", "controller=lqg"))
    assert c.outcome == "ok"
    assert {"x_hat", "theta_dot_hat"} <= set(c.trajectory.columns)


@pytest.mark.parametrize("case", ["params", "noise"])
def test_lqg_batches_run_compiled_as_the_numpy_batch_does(case):
    """The compiled batch kernel holds the four estimator states (CompiledLaw.vector): the Monte Carlo's
    per-run plant parameters (Fig. 9, ±30 %) and per-run noise (Fig. 13) give the numpy batch's outcomes
    (a fall among them, its event refined), final states, event times and records within
    test_compiled's batch rule (1e-9; measured: identical, the same operations in the same order).
    A 2 % change of the process noise moves the states by 1.5e-4."""
    from pipeline.model.plants import perturbation, perturbed_params
    from pipeline.sim.batch import Runs, simulate_batch

    def batch(*extra, engine="compiled"):
        if case == "noise":
            s = _setup("scenario=fig13_noise_x_theta_square", "controller=lqg", "sim.t_end=4", *extra)
            runs = Runs(np.tile(s.x0, (3, 1)), noise_seeds={"x": [23341, 5, 6], "theta": [23342, 7, 8]})
            return simulate_batch(s, runs, 0.005, record=True, engine=engine)
        built = build_setup(composed(["scenario=fig09_step_reference", "controller=lqg", "sim.t_end=5", *extra]))
        pert = perturbation({"name": "cart_pendulum", "perturbation": {"fraction": 0.3, "seed": 0}})
        params = [perturbed_params(built.model.params, pert[0], seed, pert[2]) for seed in range(4)]
        x0 = np.tile(built.setup.x0, (4, 1))
        x0[3, 2] = np.radians(80.0)  # a start the estimate (from 0) cannot catch: the fall event, refined
        runs = Runs(x0, params=params, make_plant=type(built.model))
        return simulate_batch(built.setup, runs, 0.005, record=True, engine=engine)

    c, q = batch(), batch(engine="numpy")
    assert (c.engine, q.engine) == ("compiled", "numpy") and c.z_final.shape[1] == 8
    assert list(c.outcome) == list(q.outcome) == ["ok"] * 3 + ([] if case == "noise" else ["fallen"])
    assert np.allclose(c.z_final, q.z_final, rtol=1e-9, atol=1e-9)
    assert np.allclose(c.t_event, q.t_event, rtol=1e-9, atol=1e-12, equal_nan=True)
    assert np.allclose(c.rec, q.rec, rtol=1e-9, atol=1e-9, equal_nan=True)
    moved = batch("controller.process_noise=0.0102")
    assert not np.allclose(moved.z_final, c.z_final, rtol=1e-9, atol=1e-9)


# --- the scorecard --------------------------------------------------------------------------

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "custom_controller"
#: a small league: what is asserted holds at any size
SMALL = ('league.roa=["roa.grid.theta.n=5","roa.grid.theta_dot.n=5","roa.line.step=0.5","roa.progress=false"]',
         "league.monte_carlo.n=8", "league.monte_carlo.fractions=[0.2]", "league.force_limit=6.0")


def test_a_user_controller_is_a_row_of_the_league_cli(tmp_path, monkeypatch):
    """docs/extending.md's controller from outside the package (examples/custom_controller: pole placement,
    its module on the path, its yaml in a config folder) added with --row next to a built-in row; every
    column filled, the same measurement as a plain run of the same config."""
    monkeypatch.syspath_prepend(str(EXAMPLE))
    out = tmp_path / "league"
    proc = in_process("pipeline.cli.league", "--rows", "(4.19)", "--row", "poles=controller=pole_placement",
                      "--config-dir", str(EXAMPLE / "conf"), "--out", str(out), *SMALL)
    assert proc.returncode == 0, proc.stderr[-2000:]
    card = pd.read_csv(out / "scorecard.csv")
    assert card["row"].tolist() == ["(4.19)", "poles"]
    assert {"scorecard.json", "scorecard.png", "scorecard.svg"} <= {p.name for p in out.iterdir()}
    for col in ("roa_fraction", "roa_bounded_fraction", "peak_Va", "motor_outcome", "mc_20", "mc_20_lo", "mc_20_hi",
                "rms_F", "peak_F", "rms_theta_deg", "rms_x_err", "delay_margin"):
        assert card[col].notna().all(), col
    assert ((card["mc_20_lo"] <= card["mc_20"]) & (card["mc_20"] <= card["mc_20_hi"])).all()
    mine = card.set_index("row").loc["poles"]
    metrics = pipeline.run(LEAGUE.effort_scenario, "controller=pole_placement", config_dir=EXAMPLE / "conf").metrics
    assert mine["peak_F"] == pytest.approx(metrics["peak_abs_F"], rel=1e-5)   # the CSV's 6 digits
    assert "poles" in proc.stdout


@pytest.mark.parametrize("args, words", [
    (("--row", "nolabel"), ("--row", "LABEL=")),
    (("--row", "(4.19)=controller=lqr"), ("--row", "already")),
    (("--rows", "nosuchrow"), ("nosuchrow", "league.rows")),
    (("league.rows.bad=3",), ("league.rows.bad",)),
    (("--rows", "MPC", "league.not_applicable.MPC.bogus=why"), ("league.not_applicable.MPC", "bogus")),
    (("--rows", "MPC", "league.supply.tol=0"), ("league.supply.tol",)),
])
def test_bad_league_input_is_one_line_and_writes_nothing(tmp_path, args, words):
    out = tmp_path / "league"
    one_line(in_process("pipeline.cli.league", "--out", str(out), *args), *words)
    assert not out.exists()



def test_the_supply_column_is_a_bracket_of_runs_that_hold_and_fall():
    """The least supply with the motor on Fig. 9 (the LQR's row): a run at v_min holds, one at v_fail
    falls, v_fail < v_min <= the unlimited run's peak |Va|, and they lie within league.supply.tol."""
    from pipeline.analysis.league import score_part

    out = score_part("supply", ["controller=lqr"], LEAGUE)
    lo, hi = out["v_fail_supply"], out["v_min_supply"]
    assert 0 < lo < hi <= out["peak_Va"] + 1e-12 and hi - lo <= LEAGUE.supply.tol
    base = [LEAGUE.effort_scenario, "controller=lqr", *LEAGUE.motor_overrides]
    assert pipeline.run(*base, f"actuator.v_max={hi!r}").metrics["outcome"] == "ok"
    assert pipeline.run(*base, f"actuator.v_max={lo!r}").metrics["outcome"] != "ok"
    assert out["motor_outcome"] == "ok" and out["supply_v"] > hi   # the thesis LQR holds at the assumed 12 V


def test_a_row_s_columns_that_do_not_apply_are_empty_and_say_why():
    """MPC and swing-up + catch are rows: the parts of league.not_applicable are not measured (their
    columns empty, the reason in not_applicable), the others are; the swing-up also on its own task from
    hanging (caught at 3.1 s, as test_the_cart_is_swung_up_caught_... measures on the same run)."""
    from pipeline.analysis.league import parts, scorecard

    assert parts(LEAGUE, "MPC") == ["runs"]
    assert parts(LEAGUE, "swing-up + catch") == ["mc_10", "mc_20", "mc_30", "runs", "supply", "delay", "hanging"]
    league = compose(list(SMALL), config_name="league").league
    card = scorecard(league, only=["swing-up + catch"]).iloc[0]
    assert "roa_fraction" not in card and "fall angle" in card["not_applicable"]
    # its mode switch does not broadcast over a numpy batch, but the compiled batch kernel runs it
    assert "mc:" not in card["not_applicable"] and 0.0 <= card["mc_20"] <= 1.0
    assert card["hanging_caught_s"] == pytest.approx(3.1, abs=0.05) and card["hanging_upright_at_end"]
    assert card["hanging_peak_x"] <= 0.4 and card["hanging_peak_F"] <= 6.0 + 1e-12
    assert card["effort_outcome"] == "ok" and card["v_min_supply"] > 0


def test_a_multirun_sweep_is_one_row_per_job_and_collects_again(tmp_path):
    """``-m controller=lqr,io_lyapunov``: Hydra's sweep, one row per job labelled by its swept value, each
    job's row in jobs/<n>/row.json; the scorecard is theirs, and --collect rebuilds the same CSV from the
    job files alone. A job's number is a plain run's (Fig. 9's peak force)."""
    out = tmp_path / "sweep"
    proc = in_process("pipeline.cli.league", "-m", "--out", str(out), "controller=lqr,io_lyapunov", *SMALL)
    assert proc.returncode == 0, proc.stderr[-2000:]
    card = pd.read_csv(out / "scorecard.csv")
    assert card["row"].tolist() == ["controller=lqr", "controller=io_lyapunov"]
    assert sorted(p.parent.name for p in (out / "jobs").glob("*/row.json")) == ["0", "1"]
    peak = pipeline.run(LEAGUE.effort_scenario, "controller=io_lyapunov").metrics["peak_abs_F"]
    assert card.loc[1, "peak_F"] == pytest.approx(peak, rel=1e-5)
    first = (out / "scorecard.csv").read_bytes()
    one_line(in_process("pipeline.cli.league", "--collect", str(out)), "--out", "exists")   # nothing overwritten
    for f in out.glob("scorecard.*"):
        f.unlink()
    assert in_process("pipeline.cli.league", "--collect", str(out)).returncode == 0
    assert (out / "scorecard.csv").read_bytes() == first


@pytest.mark.parametrize("args, words", [
    (("-m", "controller=lqr"), ("-m", "no sweep")),
    (("-m", "--rows", "MPC", "--", "controller=lqr,lqg"), ("-m", "--rows")),
    (("-m", "controller=lqr,,=lqg"), ("-m",)),
    (("--collect", "."), ("--collect", "no job rows")),
])
def test_bad_multirun_input_is_one_line_and_writes_nothing(tmp_path, args, words):
    out = tmp_path / "sweep"
    args = tuple(str(tmp_path) if a == "." else a for a in args)
    one_line(in_process("pipeline.cli.league", "--out", str(out), *args), *words)
    assert not out.exists()


def test_an_earlier_scorecard_is_not_overwritten(tmp_path):
    """A second league into the same --out is refused in one line before anything runs; the first
    scorecard is left as it was."""
    out = tmp_path / "league"
    out.mkdir()
    earlier = out / "scorecard.csv"
    earlier.write_text("row\nmine\n")
    one_line(in_process("pipeline.cli.league", "--rows", "(4.19)", "--out", str(out), *SMALL), "--out", "exists")
    assert earlier.read_text() == "row\nmine\n"
    assert [p.name for p in out.iterdir()] == ["scorecard.csv"]

def test_the_bootstrap_interval_covers_the_rate_and_shrinks_with_n():
    from pipeline.analysis.league import bootstrap_interval

    rng = np.random.default_rng(3)
    small, big = rng.random(40) < 0.7, rng.random(4000) < 0.7
    lo, hi = bootstrap_interval(small, 2000, 0.95, 0)
    assert lo < small.mean() < hi and 0.15 < hi - lo < 0.4       # ~ 2 * 1.96 * sqrt(0.21 / 40) = 0.28
    lo2, hi2 = bootstrap_interval(big, 2000, 0.95, 0)
    assert hi2 - lo2 < 0.05 and lo2 < 0.7 < hi2
    assert bootstrap_interval([True] * 10, 100, 0.95, 0) == (1.0, 1.0)


# --- MPC ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def mpc():
    return _setup("scenario=fig11_release_10deg", "controller=mpc").controller


def test_mpc_with_no_constraint_active_is_the_dlqr(mpc):
    """Small states: no bound reached over the horizon, and the QP's first input is -K_dlqr e (the
    terminal cost is the DARE's P) to 1e-8 (measured 5e-11 at OSQP's eps 1e-10). K_dlqr of Q[0] x 1.02
    differs from it by more than 1e-4 on the same states."""
    rng = np.random.default_rng(0)
    bumped = _setup("scenario=fig11_release_10deg", "controller=mpc", "controller.Q=[1.02,1,1,1]").controller
    worst = moved = 0.0
    for _ in range(30):
        e = 0.01 * rng.standard_normal(4)
        u = mpc.first_input(e, 0.0)
        assert abs(u) < mpc.u_max
        worst = max(worst, abs(u - float(-(mpc.K @ e)[0])))
        moved = max(moved, abs(u - float(-(bumped.K @ e)[0])))
    assert worst < 1e-8 and moved > 1e-4
    assert mpc.relaxed == mpc.failed == 0


def test_mpc_bounds_the_force_where_the_dlqr_would_not(mpc):
    e = np.array([0.0, 0.0, 0.5, 0.0])                 # 29 deg: -K_dlqr e is far past u_max
    assert abs(float((mpc.K @ e)[0])) > 2 * mpc.u_max
    assert abs(mpc.first_input(e, 0.0)) == pytest.approx(mpc.u_max, abs=1e-9)


def test_the_armature_voltage_rows_are_the_motor_s_steady_state():
    """Va = a F + b x_dot ((3.31) at constant current, through the drive) against dc_motor.steady_state, the
    closed form of (3.36) at rest under a voltage and a load torque: the same Va to 1e-12 relative
    (measured 1.8e-16 at most); Ra 2 % off moves it by 3.6e-3 relative or more."""
    from pipeline.model.controllers.mpc import armature_voltage
    from pipeline.model.plants.dc_motor import steady_state

    s = _setup("scenario=fig11_release_10deg", "controller=mpc", "actuator=dc_motor_lqr", "actuator.v_max=12.0")
    p = s.actuator.motor.params
    n = p.drive_ratio
    a, b = armature_voltage(p.Ra, p.Kt, p.Kg, n)
    a2, b2 = armature_voltage(1.02 * p.Ra, p.Kt, p.Kg, n)
    for va, load in ((12.0, 0.0), (12.0, 2e-3), (-5.0, -1e-3)):
        omega, ia = steady_state(p, va, load)
        force, speed = n * p.Kt * ia, omega / n
        assert abs(a * force + b * speed - va) < 1e-12 * abs(va)
        if load:
            assert abs(a2 * force + b2 * speed - va) > 1e-3 * abs(va)
    assert s.controller.voltage[3] == 12.0   # the supply of the motor it drives (actuator.v_max)


def test_mpc_bounds_the_armature_voltage_the_force_asks_for():
    """With the supply at 3 V the first input keeps |a u0 + b x_dot0| <= 3 V (OSQP's eps 1e-10: measured
    1.04e-10 V over; bar 1e-6 V) where the force bound alone would ask for more (a moving cart: the back-EMF),
    and the bound binds: the input lies on it."""
    c = _setup("scenario=fig11_release_10deg", "controller=mpc", "actuator=dc_motor_lqr", "actuator.v_max=3.0").controller
    free = _setup("scenario=fig11_release_10deg", "controller=mpc", "actuator=dc_motor_lqr").controller
    assert free.voltage is None
    a, b, iv, va = c.voltage
    bound = 0
    for e in (np.array([0.0, 0.3, 0.2, 0.0]), np.array([0.0, -0.2, -0.1, 0.5]), np.array([0.1, 0.0, 0.05, 0.0])):
        u, u_free = c.first_input(e, 0.0), free.first_input(e, 0.0)
        assert abs(a * u + b * e[iv]) <= va + 1e-6
        if abs(a * u_free + b * e[iv]) > va + 1e-3:
            bound += 1
            assert abs(a * u + b * e[iv]) == pytest.approx(va, abs=1e-6)
    assert bound >= 2 and c.failed == 0


def test_mpc_keeps_force_and_track_on_fig_9():
    """Fig. 9's 0.5 m reference lies past the 0.4 m track: the cart stops short of the track's end and
    the force never exceeds u_max (runs on scipy, sampled every 20 ms; a note says why)."""
    r = pipeline.run("fig09_step_reference", "controller=mpc")
    tr, c = r.trajectory, r.metrics["controller"]
    assert r.metrics["outcome"] == "ok" and r.metrics["engine"] == "scipy"
    assert tr["F"].abs().max() <= c["u_max"] + 1e-12
    assert 0.39 < tr["x"].abs().max() <= c["x_max"]


# --- swing-up and catch ---------------------------------------------------------------------

#: from hanging at rest (Fig. 5's open-loop scenario with the controller and the start replaced)
SWING = ("controller=swing_up_catch", f"plant.initial_state.theta={np.pi!r}", "sim.t_end=20")


def _swings(tr, until):
    """1 + the reversals of theta_dot before ``until``."""
    s = np.sign(tr.loc[tr["t"] < until, "theta_dot"].to_numpy())
    s = s[s != 0]
    return 1 + int(np.sum(s[1:] != s[:-1]))


def test_the_cart_is_swung_up_caught_and_held_within_the_track_and_the_force_bound():
    """Hanging at rest -> upright and held: caught once (the mode never drops back), the cart within
    +-0.4 m and |F| <= force_max throughout, upright and the cart home at the end. Measured: caught at
    3.1 s after 5 swings, |x| <= 0.339 m."""
    r = pipeline.run("fig05_release_5deg", *SWING)
    tr, c = r.trajectory, r.metrics["controller"]
    assert r.metrics["engine"] == "compiled"
    caught = tr["mode"].to_numpy() > 0.5
    first = int(np.argmax(caught))
    assert caught.any() and caught[first:].all()
    t_catch = float(tr["t"].iloc[first])
    assert 1.0 < t_catch < 10.0 and 3 <= _swings(tr, t_catch) <= 8
    assert tr["x"].abs().max() <= 0.4 and tr["F"].abs().max() <= c["force_max"] + 1e-12
    end = tr.iloc[-1]
    assert abs(np.degrees(np.arctan2(np.sin(end["theta"]), np.cos(end["theta"])))) < 0.5
    assert abs(end["theta_dot"]) < 0.01 and abs(end["x"]) < 0.05


def test_the_catch_box_lies_inside_the_catching_lqr_s_region_of_attraction():
    """The project's ROA map (pipeline.analysis.roa, its rule) of the catching LQR (Q = I4, R = 1 on the
    recomputed Jacobian: controller=lqr_recomputed) recovers every start of a 5 x 5 grid over the box."""
    from pipeline.analysis.roa import region_of_attraction

    c = _setup("scenario=fig05_release_5deg", *SWING).controller.settings
    a, w = c["catch_angle"], c["catch_rate"]
    lqr = _setup("scenario=fig11_release_10deg", "controller=lqr_recomputed").controller
    assert np.allclose(lqr.K.ravel(), _setup("scenario=fig05_release_5deg", *SWING).controller.K, rtol=1e-12)
    grid, _, summary = region_of_attraction(composed([
        "controller=lqr_recomputed", f"roa.grid.theta.min={-a!r}", f"roa.grid.theta.max={a!r}", "roa.grid.theta.n=5",
        f"roa.grid.theta_dot.min={-w!r}", f"roa.grid.theta_dot.max={w!r}", "roa.grid.theta_dot.n=5",
        "roa.line.step=0.1", "roa.line.max=0.2", "roa.progress=false"], config_name="roa"))
    assert len(grid) == 25 and grid["recovered"].all()


def test_with_the_appendix_a_motor_at_12_v_the_swing_up_does_not_reach_the_upright():
    """A finding: through the motor and its LQR (Appendix C) at the assumed 12 V, no catch in 20 s."""
    r = pipeline.run("fig05_release_5deg", *SWING, "actuator=dc_motor_lqr", "actuator.v_max=12.0")
    assert not (r.trajectory["mode"] > 0.5).any()
    assert r.trajectory["Va"].abs().max() <= 12.0 + 1e-9


def test_the_least_force_finding_goes_to_a_row_that_does_fig9_s_task():
    """A row that leaves the cart short of Fig. 9's reference (MPC stops at its track, docs/league.md)
    peaks lower by not doing the task: the finding names the least force among the rows that settle the
    cart at the reference, and the lower ones beside it as not getting there."""
    import numpy as np
    import pandas as pd

    from pipeline.analysis.league import COLUMNS
    from pipeline.report.league import findings

    base = {c: np.nan for c in COLUMNS} | {"roa_fraction": 0.5, "rms_theta_deg": 0.2, "mc_30": 1.0,
                                           "motor_outcome": "ok", "supply_v": 12.0}
    card = pd.DataFrame([{**base, "row": "short", "peak_F": 0.4, "v_min_supply": 2.0},  # no settling time
                         {**base, "row": "slow", "peak_F": 2.0, "settling_x": 6.0, "v_min_supply": 16.0},
                         {**base, "row": "lean", "peak_F": 1.5, "settling_x": 8.0, "v_min_supply": 15.0},
                         {**base, "row": "late", "peak_F": 3.0, "v_min_supply": 17.0},
                         {**base, "row": "idle", "peak_F": 0.0, "roa_fraction": 0.0}])   # the cart never settles
    said = dict(findings(card).itertuples(index=False))
    assert said["lowest peak force on Fig. 9"] == (
        "lean: 1.5 N, of the rows that settle the cart at the reference within the horizon; "
        "lower, without settling the cart there: short 0.4 N")
    assert said["least supply with the motor on Fig. 9"] == (
        "lean: 15 V (bisected to 0.25 V), of the rows that settle the cart at the reference within the horizon; "
        "slow 16 V; without settling the cart there: short 2 V, late 17 V")
    assert said["fastest cart on Fig. 9"].startswith("slow: 6 s")
    assert said["Fig. 9 through the motor at the assumed 12 V"] == "short, slow, lean, late hold"
    card.loc[card["row"] == "late", "motor_outcome"] = "fallen"
    assert dict(findings(card).itertuples(index=False))["Fig. 9 through the motor at the assumed 12 V"] == (
        "short, slow, lean hold; late ends fallen")
    alone = dict(findings(card[card["row"] != "short"]).itertuples(index=False))
    assert alone["lowest peak force on Fig. 9"] == "lean: 1.5 N, of the rows that settle the cart at the reference within the horizon"
