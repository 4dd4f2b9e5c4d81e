"""No override is silently ignored: per scenario family, every plant, controller, actuator, sim and
signal key either changes the run (its trajectory or metrics.json) or is refused in one line naming it
(pipeline.setup.scenario.check_overrides_read, build_setup's known-key checks). docs/bad-input.md.

Each key is changed as a user would change it: a number by 2 %, a choice to another option, a flag
flipped, a budget or limit to a value the run exceeds, an unset (null) key to a typical value."""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import pipeline
from pipeline.core.validation import ConfigError

FAMILIES = {  # each on a short horizon (the PWM step acts at t_a = 0.5 s)
    "cart_ideal": ("scenario=fig09_step_reference", "sim.t_end=0.5"),                # (4.19), nonlinear plant
    "cart_motor": ("scenario=fig11_release_10deg", "actuator=dc_motor_lqr", "sim.t_end=0.5"),  # DC motor + its LQR
    "linear_printed": ("scenario=fig06_lqr_linear_theta5", "sim.t_end=0.5"),         # the printed (4.1) + LQR
    "two_wheel": ("scenario=tw_balance_tilt5", "sim.t_end=0.5"),                     # servo LQR, the robot
    "open_loop": ("scenario=fig05_release_5deg", "sim.t_end=0.5"),                   # no controller
    "two_wheel_open_loop": ("scenario=tw_pwm_step_open_loop", "sim.t_end=1.0"),      # PWM step, no controller
}
SHORT = ()
#: labels and identities, not settings: the model type (a different plant), the law, the actuator
SKIPPED = {"plant.name", "controller.name", "actuator.name", "plant.param_set"}
#: values a change is probed with where 2 % or a flip is no change a run could show. A limit, a budget or
#: a guard acts only when reached: it is probed with a value the run reaches (a tuple: overrides together)
PROBES = {
    "sim.limits.samples": 1, "sim.limits.runs": 1, "sim.limits.memory": 1,
    "sim.limits.pieces": ("sim.limits.pieces=0.5", "signals.input.kind=step", "signals.input.amplitude=0.1"),
    "sim.limits.steps": ("sim.limits.steps=1", "sim.max_step=0.001"),   # t_end / max_step steps asked for
    "sim.stop_on_fall": None,                                            # flipped, with a fall at 1 deg below
    "controller.cos_guard": 0.99999,                                     # (4.7)/(4.19) undefined past |theta| 0.26 deg
    "actuator.speed_state": "theta_dot",
    "sim.max_wall_s": 1e-9, "sim.max_step": 1e-3, "sim.t_end": 0.4, "sim.dt_out": 0.02, "sim.rtol": 1e-4,
    "sim.atol": 1e-5, "sim.method": "RK23", "sim.fall_angle_deg": 1.0, "sim.engine": "scipy",
    "sim.batch_engine": "numpy", "plant.model": None, "plant.linear_model": None, "controller.linear_model": None,
    "controller.sample_time": 0.004, "controller.discretization": "dlqr", "controller.variant": "4.18",
    "actuator.v_max": 5.0, "actuator.variant": "mine", "actuator.source": "mine", "actuator.force_limit": 1.0,
    "plant.perturbation.fraction": 0.02, "plant.perturbation.seed": 1, "plant.perturbation.params": "[M]",
}
OTHER = {"nonlinear": "linear", "linear": "nonlinear", "printed": "recomputed", "recomputed": "printed"}
SIGNAL_FIELDS = ("kind", "amplitude", "offset", "t0", "period", "area", "width")


def _leaves(prefix: str, value) -> list[tuple[str, object]]:
    if isinstance(value, dict) and value and not prefix.endswith(("Q", "R")):
        return [kv for k, v in value.items() for kv in _leaves(f"{prefix}.{k}", v)]
    return [(prefix, value)]


def _changed(key: str, value) -> tuple[str, ...] | None:
    """The overrides that change ``key`` from ``value`` (None: the family has nothing to change there)."""
    probe = PROBES.get(key)
    if isinstance(probe, tuple):
        return probe
    if probe is not None:
        return (f"{key}={probe}",)
    if key == "sim.stop_on_fall":
        return (f"{key}={str(not value).lower()}", "sim.fall_angle_deg=1")
    one = _one(key, value)
    return None if one is None else (one,)


def _one(key: str, value) -> str | None:
    if isinstance(value, bool):
        return f"{key}={str(not value).lower()}"
    if isinstance(value, str):
        return f"{key}={OTHER[value]}" if value in OTHER else None
    if isinstance(value, (int, float)):
        return f"{key}={value * 1.02 if value else 0.01!r}"
    if isinstance(value, list) and all(isinstance(v, (int, float)) for v in value):
        return f"{key}=[{','.join(repr(v * 1.02) for v in value)}]"
    return None


@functools.cache
def _nominal(family: str):
    return pipeline.run(None, *FAMILIES[family], *SHORT)


def _keys(family: str) -> list[tuple[str, str]]:
    cfg = pipeline.compose(None, *FAMILIES[family], *SHORT)
    out = []
    for section in ("plant", "controller", "actuator", "sim"):
        for key, value in _leaves(section, cfg.get(section) or {}):
            if key not in SKIPPED and (ov := _changed(key, value)) is not None:
                out.append((key, ov))
    for name in ("reference", "input"):
        sig = cfg["signals"][name]
        for f in SIGNAL_FIELDS:
            if f == "kind":  # a square wave of some amplitude, where the signal was none or of no amplitude
                kind = "square" if sig["kind"] != "square" else "step"
                out.append((f"signals.{name}.kind", (f"signals.{name}.kind={kind}",)
                            + (() if sig["amplitude"] else (f"signals.{name}.amplitude=0.3",))))
            else:
                out.append((f"signals.{name}.{f}", (f"signals.{name}.{f}={sig[f] * 1.02 if sig[f] else 0.3!r}",)))
    return out


CASES = [(family, key, ov) for family in FAMILIES for key, ov in _keys(family)]


def _differs(a, b) -> bool:
    if a.metrics != b.metrics or list(a.columns) != list(b.columns) or len(a.columns["t"]) != len(b.columns["t"]):
        return True
    return any(not np.array_equal(a.columns[c], b.columns[c], equal_nan=True) for c in a.columns)


@pytest.mark.parametrize("family, key, override", CASES, ids=[f"{f}-{k}" for f, k, _ in CASES])
def test_every_key_changes_the_run_or_is_refused(family, key, override):
    try:
        changed = pipeline.run(None, *FAMILIES[family], *SHORT, *override)
    except ConfigError as exc:  # refused: one line that names the key
        line = str(exc)
        assert "\n" not in line and (key in line or key.rsplit(".", 1)[0] in line), line
        return
    assert _differs(changed, _nominal(family)), f"{' '.join(override)} ran and changed nothing"


def test_the_families_cover_each_kind_of_run():
    kinds = {f: (r.config["plant"]["name"], r.config["plant"]["model"], r.config["controller"]["name"],
                 r.config["actuator"]["name"]) for f in FAMILIES if (r := _nominal(f))}
    assert {k[3] for k in kinds.values()} == {"ideal", "dc_motor_lqr", "pwm_driver"}
    assert {k[2] for k in kinds.values()} >= {"io_lyapunov", "lqr", "servo_lqr", "none"}
    assert ("cart_pendulum", "linear", "lqr", "ideal") in kinds.values() and len(CASES) > 150


def test_a_plant_parameter_on_the_printed_model_is_refused_with_the_way_to_use_it():
    """Figs 6-8 simulate the printed (4.1), which has no parameters: M=2 gave Fig. 6 unchanged."""
    with pytest.raises(ConfigError, match=r"^plant\.params\.M=2\.0 would change nothing: .*printed.*"
                                          r"plant\.linear_model=recomputed controller\.linear_model=recomputed"):
        pipeline.run("fig06_lqr_linear_theta5", "plant.params.M=2.0")
    nominal = pipeline.run("fig06_lqr_linear_theta5", "plant.linear_model=recomputed",
                           "controller.linear_model=recomputed", *SHORT)
    heavy = pipeline.run("fig06_lqr_linear_theta5", "plant.linear_model=recomputed",
                         "controller.linear_model=recomputed", "plant.params.M=2.0", *SHORT)
    assert heavy.metrics["controller"]["K"] != nominal.metrics["controller"]["K"]  # the hint does what it says


def test_no_thesis_scenario_sets_a_key_its_run_does_not_read():
    """The package's own scenarios, checked as if each key they set were an override."""
    from omegaconf import OmegaConf

    from pipeline.setup.config import CONF_DIR
    from pipeline.setup.scenario import check_overrides_read

    for name in pipeline.scenarios():
        body = OmegaConf.to_container(OmegaConf.load(CONF_DIR / "scenario" / f"{name}.yaml"))
        body.pop("defaults", None)
        keys = [f"{k}=x" for section in ("plant", "controller", "actuator", "sim", "signals")
                for k, _ in _leaves(section, body.get(section) or {}) if body.get(section)]
        check_overrides_read(pipeline.compose(name), keys)


def test_the_thin_rod_inertia_follows_m_and_l_and_a_measured_one_replaces_it():
    """conf/plant/cart_pendulum.yaml: J = 1/12 m L^2 with L = 2 l (Appendix A, Setup lines 5-7)."""
    p = pipeline.compose("fig09_step_reference")["plant"]["params"]
    assert p["J"] == 1 / 12 * 0.16985 * 0.478 ** 2 == 0.0032340006166666664  # the thesis's number, unchanged
    longer = pipeline.compose("fig09_step_reference", "plant.params.l=0.3")["plant"]["params"]
    assert longer["J"] == pytest.approx(0.16985 * 0.6 ** 2 / 12, rel=4 * np.finfo(float).eps)
    heavier = pipeline.compose("fig09_step_reference", "plant.params.m=0.2")["plant"]["params"]
    assert heavier["J"] == pytest.approx(0.2 * 0.478 ** 2 / 12, rel=4 * np.finfo(float).eps)
    assert pipeline.compose("fig09_step_reference", "plant.params.J=0.0041")["plant"]["params"]["J"] == 0.0041
    with pytest.raises(ConfigError, match="plant.params.l=1e"):
        pipeline.run("fig09_step_reference", "plant.params.l=1e308")
    assert math.isclose(pipeline.compose(None, "plant=cart_pendulum_table1")["plant"]["params"]["J"], 0.0032)


def test_an_empty_or_repeated_perturbation_list_is_refused():
    """params=[] perturbed every parameter (`given or default`) while config.yaml recorded []; [M, M]
    drew two factors and kept one."""
    base = ("fig09_step_reference", "plant.perturbation.fraction=0.1", "sim.t_end=0.1")
    with pytest.raises(ConfigError, match=r"plant\.perturbation\.params=\[\] perturbs nothing"):
        pipeline.run(*base, "plant.perturbation.params=[]")
    with pytest.raises(ConfigError, match=r"plant\.perturbation\.params names M more than once"):
        pipeline.run(*base, "plant.perturbation.params=[M,M]")
    assert pipeline.run(*base, "plant.perturbation.params=[M]").metrics["outcome"] == "ok"


def test_a_copied_scenario_cannot_take_a_thesis_figure(tmp_path, monkeypatch):
    """conf/report/thesis.yaml names each figure's scenario: a copy with the same scenario.figure (a user's
    zz_my_fig09_tweak.yaml, last in file order) does not become the report's Fig. 9."""
    import shutil

    from pipeline.setup import config

    conf = tmp_path / "conf"
    shutil.copytree(config.CONF_DIR, conf)
    body = (conf / "scenario" / "fig09_step_reference.yaml").read_text()
    (conf / "scenario" / "zz_my_fig09_tweak.yaml").write_text(
        body.replace("name: fig09_step_reference", "name: zz_my_fig09_tweak").replace("amplitude: 0.5", "amplitude: 3"))
    monkeypatch.setattr(config, "CONF_DIR", conf)
    config.thesis_figures.cache_clear()
    config.conf_settings.cache_clear()
    try:
        assert config.thesis_figures()[9] == "fig09_step_reference" and len(config.thesis_figures()) == 10
        (conf / "report" / "thesis.yaml").write_text("figures: {9: zz_my_fig09_tweak, 10: fig09_step_reference}\n")
        config.thesis_figures.cache_clear()
        config.conf_settings.cache_clear()
        with pytest.raises(ConfigError, match=r"figures\.10: fig09_step_reference's scenario\.figure is 9, not 10"):
            config.thesis_figures()
    finally:
        config.thesis_figures.cache_clear()
        config.conf_settings.cache_clear()


def test_the_supply_voltage_table_refuses_an_override_its_runs_would_not_read():
    """Its overrides reach every run of the table: one they do not read is refused as by pipeline.run."""
    from pipeline.analysis.supply_voltage import min_supply_voltage

    with pytest.raises(ConfigError, match=r"signals\.reference\.period=3 would change nothing: a step signal"):
        min_supply_voltage("fig09_step_reference", "dc_motor_lqr", ["signals.reference.period=3"], 0.25)
