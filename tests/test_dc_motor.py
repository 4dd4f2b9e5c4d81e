"""DC motor (3.31-3.36), motor LQR (Appendix C) and the motor-in-the-loop actuator."""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from omegaconf import OmegaConf

from pipeline.analysis.supply_voltage import CLOSED_LOOP, min_supply_voltage
from pipeline.cli.linearize import linearization_report
from pipeline.core.validation import ConfigError
from pipeline.model.actuators import DCMotorLQR, build_actuator
from pipeline.model.plants.base import LinearPlant
from pipeline.model.plants.dc_motor import DCMotor, DCMotorParams, steady_state, torque_integrator_system
from pipeline.setup.config import CONF_DIR, compose
from pipeline.setup.scenario import build_setup, run

#: Appendix A, `Setup` lines 23-30, typed in from the thesis
APPENDIX_A = {"Ra": 34.2387, "La": 0.0363, "Kg": 0.0122, "Kt": 0.0122, "Bm": 9.6319e-7, "Jm": 3.5428e-7,
              "Keng": 48.0, "wheel_diameter": 6.8e-2}


@functools.cache
def _run(*overrides: str):
    return run(compose(list(overrides)))


def test_defaults_and_configs_are_appendix_a():
    assert vars(DCMotorParams()) == APPENDIX_A
    for path, key in (("actuator/dc_motor_lqr.yaml", "motor"), ("plant/dc_motor.yaml", "params")):
        cfg = OmegaConf.to_container(OmegaConf.load(CONF_DIR / path))[key]
        assert {k: float(v) for k, v in cfg.items()} == APPENDIX_A, path


def test_published_weightings_are_the_two_variants():
    code = compose(["actuator=dc_motor_lqr"])["actuator"]
    text = compose(["actuator=dc_motor_lqr_text"])["actuator"]
    assert list(code.Q) == [1e8, 1e-5, 100] and code.R == 1e-2     # Appendix C lines 15-16
    assert list(text.Q) == [1e-8, 1e-5, 100] and text.R == 1e-2     # (4.20)-(4.21)
    assert code.v_max is None and text.v_max is None


@pytest.mark.parametrize("va, tl", [(12.0, 0.0), (-5.0, 0.0), (6.0, 2e-3)])
def test_steady_state_closed_form(va, tl):
    p = DCMotorParams()
    motor = DCMotor(p)
    w, i = steady_state(p, va, tl)
    # the closed form is an equilibrium of (3.36) ...
    assert np.allclose(motor.dynamics(0.0, (w, i), (va,), load_torque=tl), 0.0, atol=1e-9)
    # ... and the armature and rotor balances (3.31)-(3.33) hold there
    assert va == pytest.approx(p.Ra * i + p.Kg * w)
    assert p.Kt * i == pytest.approx(p.Bm * w + tl)


def test_motor_alone_settles_on_the_closed_form():
    """``plant=dc_motor`` under a constant 12 V through the ordinary simulator."""
    result, metrics, built = _run("plant=dc_motor", "signals.input.kind=constant", "signals.input.offset=12",
                                  "sim.t_end=2")
    assert result.outcome == "ok"
    w, i = steady_state(built.model.params, 12.0)
    # slowest pole -15.2 rad/s: 2 s are 30 time constants
    assert result.trajectory["omega"].iloc[-1] == pytest.approx(w, rel=1e-6)
    assert result.trajectory["ia"].iloc[-1] == pytest.approx(i, rel=1e-6)
    assert w == pytest.approx(805.2, abs=0.1)  # 12 Kt / (Ra Bm + Kt Kg), by hand


@pytest.mark.parametrize("actuator", ["dc_motor_lqr", "dc_motor_lqr_text"])
def test_motor_lqr_gain_solves_the_riccati_equation(actuator):
    built = build_setup(compose([f"actuator={actuator}"]))
    d = built.setup.actuator.design
    A1, B1 = torque_integrator_system(DCMotorParams())
    Q, R = d["Q"], np.atleast_2d(d["R"])
    P, K = d["P"], np.atleast_2d(d["K"])
    residual = A1.T @ P + P @ A1 - P @ B1 @ np.linalg.solve(R, B1.T) @ P + Q
    assert np.max(np.abs(residual)) < 1e-6 * np.max(np.abs(Q))
    assert np.allclose(P, P.T) and np.all(np.linalg.eigvalsh(P) > 0)
    assert np.allclose(K, np.linalg.solve(R, B1.T @ P))
    assert np.all(np.linalg.eigvals(A1 - B1 @ K).real < 0)
    # Kalman's return-difference identity at s -> 0: the gain on a pure integrator of a
    # plant with G(0) != 0 is sqrt(q_z / R), independent of the rest of Q
    assert abs(d["K1m"]) == pytest.approx(math.sqrt(Q[0, 0] / R[0, 0]), rel=1e-5)


def test_fig09_runs_with_the_motor_in_the_loop():
    result, metrics, built = _run("scenario=fig09_step_reference", "actuator=dc_motor_lqr")
    traj, act = result.trajectory, built.setup.actuator
    assert isinstance(act, DCMotorLQR) and built.setup.method == "LSODA"
    assert {"Va", "ia", "F_delivered", "F"} <= set(traj.columns)
    assert result.outcome == "ok"
    assert traj["x"].iloc[-1] == pytest.approx(0.5, abs=2e-3)
    # force at the wheel = (Keng/r) Kt ia (3.33b through gear and wheel)
    n = 48 / 0.034
    assert np.allclose(traj["F_delivered"], n * 0.0122 * traj["ia"])
    for name in ("Va", "ia", "F_delivered"):
        assert metrics[f"peak_abs_{name}"] == pytest.approx(traj[name].abs().max())
    # unlimited voltage: the motor LQR asks for more than a 12 V supply gives
    assert metrics["peak_abs_Va"] > 12


def test_fast_motor_loop_reproduces_the_ideal_actuator():
    ideal, _, built = _run("scenario=fig09_step_reference", "sim.t_end=8")
    assert built.setup.method == "RK45"
    errors = []
    for q in ("[1e10,1e-5,100]", "[1e12,1e-5,100]", "[1e14,1e-5,1]"):
        res, m, _ = _run("scenario=fig09_step_reference", "sim.t_end=8", "actuator=dc_motor_lqr", f"actuator.Q={q}")
        assert res.outcome == "ok"
        diff = (res.trajectory[["x", "theta"]] - ideal.trajectory[["x", "theta"]]).abs().max()
        errors.append(float(diff.max()))
    assert errors[0] > errors[1] > errors[2]
    assert errors[-1] < 1e-3  # m and rad, on a 0.5 m move
    # and the wheel delivers what the controller asked for (after t = 0: the current cannot jump)
    later = res.trajectory.iloc[1:]
    assert np.allclose(later["F_delivered"], later["F"], atol=5e-3 * later["F"].abs().max())


@pytest.mark.parametrize("v_max", [12.0, 16.0])
def test_voltage_limit_is_never_exceeded(v_max):
    result, metrics, _ = _run("scenario=fig09_step_reference", "actuator=dc_motor_lqr", f"actuator.v_max={v_max}")
    va = result.trajectory["Va"].abs()
    assert va.max() <= v_max + 1e-12
    assert va.max() == pytest.approx(v_max)  # the clip acted (unlimited peak is above 16 V)


def test_text_weighting_fails_and_says_so():
    """(4.20)'s integral weight 1e-8 gives K1m = 1e-3: the torque loop never builds up."""
    result, metrics, _ = _run("scenario=fig09_step_reference", "actuator=dc_motor_lqr_text")
    assert result.outcome != "ok"
    assert metrics["peak_abs_F_delivered"] < 0.2 * metrics["peak_abs_F"]


def test_reflected_inertia_and_friction():
    n2 = (48 / 0.034) ** 2
    plain = build_setup(compose(["scenario=fig09_step_reference", "actuator=dc_motor_lqr"]))
    heavy = build_setup(compose(["scenario=fig09_step_reference", "actuator=dc_motor_lqr",
                                 "actuator.reflect_inertia=true"]))
    p0, p1 = plain.setup.plant.params, heavy.setup.plant.params
    assert p1.M - p0.M == pytest.approx(3.5428e-7 * n2) and p1.M - p0.M == pytest.approx(0.706, abs=1e-3)
    assert p1.Beq - p0.Beq == pytest.approx(9.6319e-7 * n2)
    assert heavy.setup.controller.model.params.M == p0.M  # the controller keeps its nominal model
    with pytest.raises(ConfigError, match="reflect_inertia"):
        build_setup(compose(["scenario=fig07_lqr_linear_x05", "actuator=dc_motor_lqr",
                             "actuator.reflect_inertia=true"]))
    linear = build_setup(compose(["scenario=fig07_lqr_linear_x05", "actuator=dc_motor_lqr"]))
    assert isinstance(linear.setup.plant, LinearPlant)


@pytest.mark.parametrize("override, key", [
    ("actuator.v_max=-1", "actuator.v_max"), ("actuator.Q=[1,2]", "actuator.Q"),
    ("actuator.motor.Ra=-3", "actuator.motor.Ra"), ("actuator.R=0", "actuator.R"),
    ("actuator.reflect_inertia=maybe", "actuator.reflect_inertia"),
    ("actuator.speed_state=theta_dotx", "actuator.speed_state"),
])
def test_bad_actuator_values_fail_in_one_line(override, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")) as exc:
        build_setup(compose(["actuator=dc_motor_lqr", override]))
    assert "\n" not in str(exc.value)


def test_dc_motor_needs_a_force_driven_cart():
    with pytest.raises(ConfigError, match="speed_state"):
        build_actuator({"name": "dc_motor_lqr", "Q": [1, 1, 1], "R": 1}, DCMotor(DCMotorParams()))


@pytest.mark.parametrize("scenario", CLOSED_LOOP)
@pytest.mark.parametrize("actuator", ["dc_motor_lqr", "dc_motor_lqr_text"])
def test_every_closed_loop_scenario_takes_either_actuator(scenario, actuator):
    built = build_setup(compose([f"scenario={scenario}", f"actuator={actuator}"]))
    assert isinstance(built.setup.actuator, DCMotorLQR) and built.setup.controller.name == "io_lyapunov"


def test_linearization_json_has_the_motor_loop():
    rep = linearization_report(compose(["scenario=fig09_step_reference", "actuator=dc_motor_lqr"]))
    act = rep["actuator"]
    A1, B1 = torque_integrator_system(DCMotorParams())
    assert np.allclose(act["A1"], A1) and np.allclose(act["B1"], B1)
    K = np.asarray(act["K"])
    assert K.shape == (3,) and K[0] == act["K1m"] and np.allclose(K[1:], act["K2m"])
    poles = np.array([p["re"] + 1j * p["im"] for p in act["poles_motor_loop"]])
    assert np.allclose(np.sort_complex(poles), np.sort_complex(np.linalg.eigvals(A1 - B1 @ K[None, :])))
    # the whole loop (cart + motor + IO controller) has 4 + 2 states
    assert len(rep["poles_closed_loop"]) == 6
    assert "actuator" not in linearization_report(compose(["scenario=fig09_step_reference"]))


def test_min_supply_voltage_bisection():
    short = ("sim.t_end=6",)  # the clipped runs that fail do so within 2 s
    row = min_supply_voltage("fig09_step_reference", "dc_motor_lqr", short, tol=3.0)
    assert row["outcome_unlimited"] == "ok"
    assert 0 < row["v_fail"] < row["v_min"] <= row["peak_Va_unlimited"]
    assert row["v_min"] - row["v_fail"] <= 3.0
    ok, _, _ = _run("scenario=fig09_step_reference", "actuator=dc_motor_lqr", *short,
                    f"actuator.v_max={row['v_min']!r}")
    bad, _, _ = _run("scenario=fig09_step_reference", "actuator=dc_motor_lqr", *short,
                     f"actuator.v_max={row['v_fail']!r}")
    assert ok.outcome == "ok" and bad.outcome != "ok"
    text = min_supply_voltage("fig09_step_reference", "dc_motor_lqr_text", short, tol=3.0)
    assert text["v_min"] is None and "unlimited" in text["note"] and text["runs"] == 1


def test_bisection_rounds_bracket_a_threshold():
    """The round-based bisection (shared by the CLI and the report) on a known monotone criterion:
    every row's bracket ends straddle its threshold, narrower than tol; the probe is tried first."""
    from pipeline.analysis.supply_voltage import Bracket, bisect

    thresholds = {"a": 15.31, "b": 33.8, "c": 7.0}
    tried = []

    def evaluate(todo):
        tried.append(sorted(todo))
        return [{"outcome": "ok" if v >= thresholds[k] else "fallen", "v": v} for k, v in todo]

    brackets = {k: Bracket(40.0, {"outcome": "ok"}, lower=12.0) for k in thresholds}
    bisect(brackets, evaluate, 0.05)
    assert tried[0] == [("a", 12.0), ("b", 12.0), ("c", 12.0)]
    for k, b in brackets.items():
        assert b.lo < thresholds[k] <= b.hi and b.hi - b.lo <= 0.05
        assert b.at_hi["v"] == b.hi
    assert brackets["c"].lo < 12.0  # the probe held, so the bracket became [0, 12]


def test_the_motor_lag_leaves_a_lightly_damped_pair():
    """Why Figs 12-13 peak near ±15° only with the motor: its loop's slowest pole (≈ −1.9 1/s) is
    slow against the pendulum loop (√k3 ≈ 9.5 rad/s), and the loop's least-damped pair drops from
    ζ ≈ 0.56 (ideal force) to ζ ≈ 0.03."""
    from pipeline.analysis.stability import least_damped_pair

    ideal = least_damped_pair(["scenario=fig12_noise_x_square"])
    motor = least_damped_pair(["scenario=fig12_noise_x_square", "actuator=dc_motor_lqr"])
    assert ideal["zeta"] > 0.4 and 0 < motor["zeta"] < 0.05
    assert motor["re"] < 0  # lightly damped, still stable
    built = build_setup(compose(["scenario=fig12_noise_x_square", "actuator=dc_motor_lqr"]))
    slowest = max(p["re"] for p in built.setup.actuator.linearization()["poles_motor_loop"])
    assert -2.5 < slowest < -1.5


@pytest.mark.parametrize("scenario, overrides", [("fig11_release_10deg", ()),
                                                 ("fig13_noise_x_theta_square", ("actuator.reflect_inertia=true",))])
def test_a_supply_runs_config_is_the_one_the_override_composes(scenario, overrides):
    # the table composes a row once and sets actuator.v_max on a copy (supply_voltage._run)
    import copy

    from pipeline.analysis import supply_voltage as sv
    from pipeline.setup.config import to_plain
    from pipeline.setup.scenario import composed

    cfg = copy.deepcopy(sv._base(scenario, "dc_motor_lqr", overrides))
    cfg.actuator.v_max = 13.25
    assert to_plain(cfg) == to_plain(composed(sv.overrides_for(scenario, "dc_motor_lqr", overrides, 13.25)))
