"""Issue 10, section 2, classes 1-7: bad input is one line ``error: <key> ...`` and exit 2 with
nothing written, or a correctly recorded outcome -- never a traceback, a hang or a wrong result.

CLI cases run ``python -m pipeline.run``/``pipeline.cli.linearize`` in a subprocess (with a timeout,
so a hang fails instead of blocking); recorded outcomes are checked in-process (faster).
See docs/bad-input.md.
"""
from __future__ import annotations

import math
import re
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pipeline.core.validation import ConfigError
from pipeline.setup.config import compose
from pipeline.setup.scenario import build_setup, run
from pipeline.sim.simulate import MIN_PULSE_WIDTH, simulate
from tests.conftest import in_process

ROOT = Path(__file__).resolve().parent.parent
PI = "3.141592653589793"


def cli(module: str, *args: str, out: Path, real: bool = True) -> subprocess.CompletedProcess:
    if not real:  # the same main() in this process: no interpreter start-up
        return in_process(module, *args, f"hydra.run.dir={out}")
    return subprocess.run([sys.executable, "-m", module, *args, f"hydra.run.dir={out}"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)


#: CLI cases that keep a real process: the one that used to hang (the timeout ends a regression) and the
#: linearize command; the others call the command's main() in-process (tests/conftest.py: in_process)
REAL_PROCESS = {"signals.reference.period", "plant.params.M"}


def assert_refused(proc: subprocess.CompletedProcess, key: str, out: Path) -> None:
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and lines[0].startswith("error: ") and key in lines[0], proc.stderr
    assert "internal" not in lines[0], lines[0]  # a bad value, not a bug
    assert not out.exists() or not any(out.iterdir())


def refused(overrides: list[str], key: str) -> str:
    """In-process: build_setup raises a one-line ConfigError naming ``key``; returns the message."""
    with pytest.raises(ConfigError) as info:
        build_setup(compose(overrides))
    msg = str(info.value)
    assert key in msg and "\n" not in msg, msg
    return msg


# --- one subprocess per class: the whole CLI contract ------------------------------------------

@pytest.mark.parametrize("module,args,key", [
    ("pipeline.cli.run", ["plant.params.l=1e308"], "plant.params.l"),                                     # 1
    ("pipeline.cli.linearize", ["plant.params.M=1e300"], "plant.params.M"),                               # 1
    ("pipeline.cli.run", ["scenario=fig06_lqr_linear_theta5", "controller.R=1e-300"], "controller.R"),   # 2
    ("pipeline.cli.run", ["scenario=fig10_square_reference", "signals.reference.period=1e-9"],          # 3 (hung)
     "signals.reference.period"),
    ("pipeline.cli.run", ["sim.dt_out=100"], "sim.dt_out"),                                               # 6
    ("pipeline.cli.run", ["sim.stop_on_fall='false'"], "sim.stop_on_fall"),                              # 7
], ids=["overflow", "linearize-overflow", "riccati", "pieces", "dt_out", "quoted-bool"])
def test_cli_refuses_in_one_line_and_writes_nothing(tmp_path, module, args, key):
    out = tmp_path / "run"
    t = time.monotonic()
    assert_refused(cli(module, *args, out=out, real=key in REAL_PROCESS), key, out)
    assert time.monotonic() - t < 30  # refused before anything runs


@pytest.mark.parametrize("name", ['"../../escaped"', '"a/b"', '".."', '""', "null"])
def test_a_scenario_name_that_is_not_one_path_component_is_refused(tmp_path, monkeypatch, name):
    # scenario.name is the run directory's name (hydra.run.dir: outputs/runs/${scenario.name}/...): a
    # quoted "../../escaped" would put the run beside outputs/, outside outputs/runs
    monkeypatch.chdir(tmp_path)
    proc = in_process("pipeline.cli.run", "scenario=fig09_step_reference", f"scenario.name={name}", "sim.t_end=1")
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: scenario.name must be a plain name"), proc.stderr
    assert not (tmp_path / "escaped").exists() and not (tmp_path / "a").exists()
    assert not any((tmp_path / "outputs").rglob("*.json"))  # no run written anywhere under outputs/ either
    ok = in_process("pipeline.cli.run", "scenario=fig09_step_reference", 'scenario.name="my run"', "sim.t_end=1")
    assert ok.returncode == 0 and len(list((tmp_path / "outputs" / "runs" / "my run").glob("*/metrics.json"))) == 1


def test_cli_records_a_start_past_the_fall_angle(tmp_path):
    import json

    out = tmp_path / "run"
    proc = cli("pipeline.cli.run", f"plant.initial_state.theta={PI}", out=out, real=False)
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / "metrics.json").read_text())
    assert (m["outcome"], m["t_event"]) == ("fallen", 0.0)


# --- class 1: overflowing or degenerate parameters ----------------------------------------------

@pytest.mark.parametrize("overrides,key", [
    (["plant.params.l=1e308"], "plant.params.l"),
    (["plant.params.M=1e300"], "plant.params.M"),
    (["plant.params.m=1e-300", "plant.params.l=1e-300"], "plant.params."),
    (["plant.params.M=1e-20", "plant.params.J=0"], "mass matrix"),      # a massless cart, point pendulum
    (["scenario=tw_balance_tilt5", "plant.params.M=1e300"], "plant.params.M"),
    (["scenario=tw_balance_tilt5", "plant.params.Kt=0"], "plant.params.Kt"),
    (["scenario=fig09_step_reference", "actuator=dc_motor_lqr", "actuator.motor.Jm=1e-320"],
     "actuator.motor"),
])
def test_degenerate_parameters_are_refused(overrides, key):
    refused(overrides, key)


def test_open_loop_two_wheel_without_torque_is_still_a_run():
    # Kt = 0 is a model (unpowered motors); only a controller that needs the input refuses it
    result, metrics, _ = run(compose(["scenario=tw_pwm_step_open_loop", "plant.params.Kt=0", "sim.t_end=0.2"]))
    assert metrics["outcome"] in ("ok", "fallen")


# --- class 2: Riccati equation with no stabilising solution -------------------------------------

@pytest.mark.parametrize("overrides,key,why", [
    (["scenario=fig06_lqr_linear_theta5", "controller.R=1e-300"], "controller.R", "ill-conditioned"),
    (["scenario=fig07_lqr_linear_x05", "controller.linear_model=recomputed", "controller.R=1e-300"],
     "controller.R", "ill-conditioned"),
    (["scenario=tw_balance_tilt5", "controller.Q=[0,0,0,0,0]"], "controller.Q", "not detectable"),
    (["scenario=tw_balance_tilt5_zoh", "controller.sample_time=100"], "controller.sample_time", "overflow"),
    (["scenario=tw_balance_tilt5_zoh", "controller.sample_time=100", "controller.discretization=dlqr"],
     "controller.sample_time", "overflow"),
    (["scenario=tw_balance_tilt5_zoh", "controller.sample_time=0.5"], "controller.sample_time", "sampled loop"),
    (["scenario=fig09_step_reference", "actuator=dc_motor_lqr", "actuator.Q=[0,0,0]"], "actuator.Q",
     "not detectable"),
    (["scenario=fig09_step_reference", "actuator=dc_motor_lqr", "actuator.R=1e-300"], "actuator.R",
     "ill-conditioned"),
])
def test_riccati_without_stabilising_solution_is_refused(overrides, key, why):
    assert why in refused(overrides, key)


def test_valid_designs_still_build():
    # badly scaled but valid: the text's motor weights, the sampled two-wheel, dlqr
    for ov in (["scenario=fig09_step_reference", "actuator=dc_motor_lqr_text"],
               ["scenario=tw_balance_tilt5_zoh", "controller.discretization=dlqr"],
               ["scenario=tw_balance_tilt5_zoh", "controller.sample_time=0.1"],
               ["scenario=fig08_lqr_linear_theta5_x05"]):
        build_setup(compose(ov))


# --- class 3: work that would exhaust memory or time --------------------------------------------

@pytest.mark.parametrize("overrides,key", [
    (["sim.t_end=1e9"], "sim.limits.samples"),
    (["sim.dt_out=1e-9"], "sim.dt_out"),
    (["scenario=fig12_noise_x_square", "signals.noise.x.sample_time=1e-9"], "signals.noise.x.sample_time"),
    (["scenario=fig10_square_reference", "signals.reference.period=1e-9"], "signals.reference.period"),
    (["sim.max_step=1e-9"], "sim.max_step"),
    (["scenario=tw_balance_tilt5_zoh", "controller.sample_time=1e-7"], "controller.sample_time"),
    (["sim.limits.samples=10"], "sim.limits.samples"),
])
def test_oversized_work_is_refused_before_it_runs(overrides, key):
    t = time.monotonic()
    refused(overrides, key)
    assert time.monotonic() - t < 5


def test_limits_are_read_from_the_config():
    build_setup(compose(["sim.dt_out=1e-5", "sim.t_end=1", "sim.limits.samples=2e5"]))
    refused(["sim.dt_out=1e-5", "sim.t_end=1", "sim.limits.samples=5e4"], "sim.limits.samples")
    refused(["+sim.limits.rows=5"], "sim.limits")


def test_wall_clock_budget_ends_a_long_piece_as_solver_failed():
    # one piece (no breakpoints), a stiff high-gain loop: the budget stops it inside the piece
    built = build_setup(compose(["scenario=fig06_lqr_linear_theta5", "controller.R=1e-12"]))
    s = replace(built.setup, max_wall_s=0.5)
    t = time.monotonic()
    res = simulate(s)
    assert time.monotonic() - t < 10
    assert res.outcome == "solver_failed" and "sim.max_wall_s" in res.message
    assert 0 < res.t_event < s.t_end and res.trajectory["t"].iloc[-1] == pytest.approx(res.t_event)


def test_wall_clock_budget_between_pieces():
    s = replace(build_setup(compose(["scenario=fig12_noise_x_square"])).setup, max_wall_s=1e-9)
    res = simulate(s)
    assert res.outcome == "solver_failed" and "sim.max_wall_s" in res.message


def test_default_budget_is_in_the_config():
    assert build_setup(compose([])).setup.max_wall_s == compose([])["sim"]["max_wall_s"] > 0


# --- class 4: starts outside the checks ---------------------------------------------------------

@pytest.mark.parametrize("overrides", [
    [f"plant.initial_state.theta={PI}"],
    [f"plant.initial_state.theta=-{PI}", "controller=lqr"],
    ["scenario=tw_balance_tilt5", f"plant.initial_state.psi={PI}"],
    ["scenario=fig06_lqr_linear_theta5", f"plant.initial_state.theta={PI}"],
])
def test_start_past_the_fall_angle_is_fallen_at_zero(overrides):
    result, metrics, _ = run(compose(overrides))
    assert (result.outcome, result.t_event) == ("fallen", 0.0)
    assert len(result.trajectory) == 1 and result.trajectory["t"].iloc[0] == 0.0


def test_start_past_the_fall_angle_without_stop_on_fall_runs_on():
    result, _, _ = run(compose([f"plant.initial_state.theta={PI}", "sim.stop_on_fall=false", "sim.t_end=1"]))
    assert (result.outcome, result.t_event) == ("fallen", 0.0)
    assert result.trajectory["t"].iloc[-1] == 1.0


def test_start_beyond_the_blowup_guard_is_solver_failed():
    result, _, _ = run(compose(["plant.initial_state.x_dot=1e200"]))
    assert result.outcome == "solver_failed" and result.t_event == 0.0 and "blow-up" in result.message


def test_a_run_ending_outside_the_fall_angle_is_fallen():
    # starts inside, ends outside (open loop from 5 deg): fallen whatever stop_on_fall says
    for stop in ("true", "false"):
        result, metrics, _ = run(compose(["plant.initial_state.theta=0.1", "sim.t_end=3",
                                          f"sim.stop_on_fall={stop}"]))
        assert result.outcome == "fallen" and 0 < result.t_event < 3


# --- class 5: inputs the solver cannot see ------------------------------------------------------

@pytest.mark.parametrize("width", ["1e-15", "1e-9", "1e-7"])
def test_a_narrow_impulse_is_delivered_as_its_momentum(width):
    result, metrics, built = run(compose(["scenario=fig04_impulse", f"signals.input.width={width}",
                                          "sim.t_end=30"]))
    p = built.setup.plant.params
    area = built.setup.input.area
    assert float(width) < MIN_PULSE_WIDTH and any("delivered" in n for n in metrics["notes"])
    # the cart ends at impulse / Beq (momentum balance), as with the 10 ms pulse of Fig. 4
    assert metrics["final_state"]["x"] == pytest.approx(area / p.Beq, rel=1e-3)
    # right after t0 the velocities are the jump M(theta)^-1 [impulse, 0]: x_dot = (m l^2 + J) impulse / d0
    traj = run(compose(["scenario=fig04_impulse", f"signals.input.width={width}", "sim.t_end=1e-3",
                        "sim.dt_out=1e-5"]))[0].trajectory
    plant = built.setup.plant
    assert traj["x_dot"].iloc[0] == 0.0  # the row at t0: the state before the pulse
    assert traj["x_dot"].iloc[1] == pytest.approx(plant._beta / plant._d0 * area, rel=1e-3)


def test_narrow_impulse_matches_a_resolved_one():
    narrow = run(compose(["scenario=fig04_impulse", "signals.input.width=1e-12", "sim.t_end=2"]))[1]
    wide = run(compose(["scenario=fig04_impulse", "signals.input.width=1e-5", "sim.t_end=2"]))[1]
    for k in ("x", "x_dot", "theta", "theta_dot"):
        assert narrow["final_state"][k] == pytest.approx(wide["final_state"][k], rel=1e-3, abs=1e-6)


def test_narrow_impulse_at_a_later_time_through_the_motor():
    # t0 = 1 s (t0 + 1e-15 == t0 in floats) and through the DC motor's loop: the jump goes through
    # the closed loop's own equations (here the torque integrator), not only the plant
    res = run(compose(["scenario=fig09_step_reference", "actuator=dc_motor_lqr", "sim.t_end=2",
                       "signals.input.kind=impulse", "signals.input.area=0.1", "signals.input.width=1e-15",
                       "signals.input.t0=1"]))[0]
    base = run(compose(["scenario=fig09_step_reference", "actuator=dc_motor_lqr", "sim.t_end=2"]))[0]
    assert res.outcome == "ok"
    assert not np.allclose(res.trajectory["x"].iloc[-1], base.trajectory["x"].iloc[-1], atol=1e-6)


# --- class 6: contradictory sizes ---------------------------------------------------------------

def test_dt_out_longer_than_t_end_is_refused():
    refused(["sim.dt_out=100"], "sim.dt_out")
    refused(["sim.rtol=1e-20"], "sim.rtol")
    refused(["sim.rtol=1e308"], "sim.rtol=1e+308 must be < 1")  # audit 7: it ran, and 'fell' at 0.12 s


def test_legal_but_degenerate_sizes_are_noted():
    _, metrics, _ = run(compose(["scenario=fig09_step_reference", "sim.t_end=1", "sim.dt_out=0.3",
                                 "signals.reference.t0=5"]))
    notes = " ".join(metrics["notes"])
    assert "sim.dt_out" in notes and "signals.reference.t0" in notes
    assert metrics["t_final"] == 1.0  # the end is always a row


# --- class 7: loose types -----------------------------------------------------------------------

@pytest.mark.parametrize("overrides,key", [
    (["sim.stop_on_fall=maybe"], "sim.stop_on_fall"),
    (["sim.stop_on_fall='false'"], "sim.stop_on_fall"),
    (["sim.stop_on_fall=1"], "sim.stop_on_fall"),
    (["scenario=fig09_step_reference", "actuator=dc_motor_lqr", "actuator.speed_state=theta"],
     "actuator.speed_state"),
    (["scenario=fig09_step_reference", "actuator=dc_motor_lqr", "actuator.reflect_inertia='true'"],
     "actuator.reflect_inertia"),
    (["scenario=tw_balance_tilt5", "actuator.limit=yes"], "actuator.limit"),
    (["sim.method=true"], "sim.method"),
    (["controller=lqr", "controller.Q=[true,1,1,1]"], "controller.Q"),
    (["+sim.t_ned=5"], "sim"),
    (["plant.initial_state=5"], "plant.initial_state"),
    (["signals.input=5"], "signals.input"),
    (["+signals.noise.x=5"], "signals.noise.x"),
    (["+signals.noise.x={power:1,sample_time:0.1,seed:1,colour:red}"], "signals.noise.x"),
    (["+signals.noise.x={power:1,sample_time:0.1,seed:1.5}"], "signals.noise.x.seed"),
])
def test_loose_types_are_refused(overrides, key):
    refused(overrides, key)


def test_real_booleans_are_accepted():
    assert build_setup(compose(["sim.stop_on_fall=false"])).setup.stop_on_fall is False
    assert math.isfinite(build_setup(compose([])).setup.fall_angle)


# --- found by the bad-input audit (session 7) ---------------------------------------------------

@pytest.mark.parametrize("args,key", [
    # an interpolation that fails: the override list itself was resolved (internal InterpolationKeyError)
    (["sim.t_end='${nope}'"], "sim.t_end: does not resolve"),
    (["plant.params.M='${deg:abc}'"], "plant.params.M: does not resolve"),
    (["plant.params.M='${plant.params.M}'"], "plant.params.M: does not resolve"),
    # a horizon whose sample count overflows (math.floor(inf)): the limit's key, not an internal OverflowError
    (["sim.t_end=1e308"], "sim.limits.samples"),
    (["scenario=fig10_square_reference", "sim.t_end=1e308", "sim.dt_out=1e302"], "signals.reference.period"),
    (["scenario=fig12_noise_x_square", "sim.t_end=1e308", "sim.dt_out=1e302"], "signals.noise.x.sample_time"),
    # null read as the code's default: the step of fig09 vanished (outcome ok, the cart never moved)
    (["signals.reference.amplitude=null"], "signals.reference.amplitude must be a number, got None"),
    (["signals.reference.t0=null"], "signals.reference.t0 must be a number"),
    (["actuator=dc_motor_lqr", "actuator.motor.Ra=null"], "actuator.motor.Ra must be a number, got None"),
], ids=["interp-missing", "interp-resolver", "interp-recursive", "t_end-overflow", "square-overflow",
        "noise-overflow", "signal-null", "t0-null", "motor-null"])
def test_audit_run_refusals(tmp_path, args, key):
    out = tmp_path / "run"
    assert_refused(cli("pipeline.cli.run", "scenario=fig09_step_reference", *args, out=out, real=False), key, out)


def test_an_interpolation_that_resolves_is_kept_as_typed(tmp_path):
    out = tmp_path / "run"
    proc = cli("pipeline.cli.run", "scenario=fig09_step_reference", "sim.t_end=0.5",
               "plant.initial_state.theta='${deg:10}'", out=out, real=False)
    assert proc.returncode == 0, proc.stderr
    assert "${deg:10}" in (out / "overrides.yaml").read_text()
    assert "theta: 0.17453292519943" in (out / "config.yaml").read_text()  # resolved: 10 deg in rad


def test_rows_on_a_breakpoint_are_found_without_a_rows_by_pieces_matrix():
    """fig12 with sim.t_end=1e4 (1e5 rows, 1e5 noise pieces, within sim.limits) was killed by the
    machine: the compiled engine built the rows x breakpoints distance matrix (80 GB). The rows near a
    breakpoint are those the matrix found; and a run of 2000 pieces stays small (the matrix: 32 MB)."""
    import tracemalloc

    from pipeline.sim.compiled import near_edges

    rng = np.random.default_rng(0)
    edges = np.unique(np.round(rng.uniform(0, 10, 50), 3))
    t = np.sort(np.concatenate((rng.uniform(0, 10, 200), edges[::3], edges[::5] + 5e-10, [0.0, 10.0])))
    matrix = np.flatnonzero(np.min(np.abs(t[:, None] - edges[None, :]), axis=1) < 1e-9)
    assert list(near_edges(t, edges, 1e-9)) == list(matrix) and matrix.size >= len(edges[::3])
    s = build_setup(compose(["scenario=fig12_noise_x_square", "sim.t_end=200", "sim.dt_out=0.1"])).setup
    simulate(replace(s, t_end=1.0))  # compiled before the measurement
    tracemalloc.start()
    try:
        res = simulate(s)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert res.engine == "compiled" and len(res.trajectory) == 2001
    assert peak < 16e6, f"{peak / 1e6:.0f} MB"  # measured: under 1 MB


@pytest.mark.parametrize("key", ["sim.dt_out", "sim.rtol", "sim.atol", "sim.method", "sim.engine", "sim.batch_engine",
                                 "sim.fall_angle_deg", "sim.stop_on_fall", "signals.input.kind"])
def test_a_deleted_setting_is_named_not_filled_in_by_code(key):
    """conf/ holds every default once: a setting deleted from the config (``~sim.rtol``) is an error
    naming it, not a second default in code."""
    with pytest.raises(ConfigError, match=rf"^{re.escape(key)} is missing"):
        build_setup(compose([f"~{key}"]))
