"""Config -> validated :class:`~pipeline.sim.simulate.Setup` -> simulation result.

This is the single place where a composed config becomes objects; everything
downstream (run, report, sweeps) goes through :func:`build_setup`.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from pipeline.core.validation import ConfigError, checked, choice, flag, mapping, number, plain_name, setting
from pipeline.model.actuators import build_actuator
from pipeline.model.controllers import build_controller
from pipeline.model.delay import Delay
from pipeline.model.delay import from_config as delay_from_config
from pipeline.model.friction import from_config as coulomb_from_config
from pipeline.model.plants import build_model, build_sim_plant
from pipeline.model.sensors import differenced, resolutions, velocity_difference
from pipeline.model.signals import Signal, ceil_count, noise_from_config, signal_from_config
from pipeline.model.track import half_length, stop_kind
from pipeline.setup import config as _config  # noqa: F401  (registers the ${deg:} resolver)
from pipeline.sim.metrics import compute_metrics
from pipeline.sim.metrics import settings as metric_settings
from pipeline.sim.simulate import BATCH_ENGINES, ENGINES, Setup, SimResult, simulate
from pipeline.sim.trajectory import Trajectory

METHODS = ("auto", "RK45", "DOP853", "Radau", "BDF", "LSODA", "RK23")


def integration_method(name: str, actuator) -> str:
    """``sim.method``; ``auto`` is RK45, or LSODA when the actuator declares a stiff loop."""
    if name != "auto":
        return name
    return "LSODA" if getattr(actuator, "stiff", False) else "RK45"


def unresolved_line(exc: BaseException) -> str:
    """An interpolation that does not resolve (``sim.t_end='${nope}'``) as one line naming the key
    that holds it (OmegaConf's ``full_key``, on the message's second line otherwise)."""
    first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
    key = getattr(exc, "full_key", None)
    return f"{key}: does not resolve: {first}" if key else f"config does not resolve: {first}"


def _plain(cfg) -> dict:
    if isinstance(cfg, DictConfig):
        try:
            out = OmegaConf.to_container(cfg, resolve=True)
        except Exception as exc:  # an interpolation that cannot resolve
            raise ConfigError(unresolved_line(exc)) from None
        out.pop("hydra", None)
        return out
    return dict(cfg)


def initial_state(plant_cfg: Mapping[str, Any], names: tuple[str, ...]) -> np.ndarray:
    """``plant.initial_state`` as a vector in the plant's state order (missing states: 0)."""
    given = mapping("plant.initial_state", plant_cfg.get("initial_state"))
    unknown = set(given) - set(names)
    if unknown:
        raise ConfigError(f"plant.initial_state has unknown state(s) {', '.join(sorted(map(str, unknown)))}; "
                          f"states are {', '.join(names)}")
    return np.array([number(f"plant.initial_state.{k}", given.get(k, 0.0)) for k in names])


#: what a scenario section holds (conf/config.yaml's scenario: descriptive, the run directory's name)
SCENARIO_KEYS = ("name", "figure", "source", "title", "claim", "choices")
#: the sections of a run's config: one of them under scenario.* is a scenario file read without its package
ROOT_SECTIONS = frozenset({"plant", "actuator", "controller", "sim", "signals", "metrics", "run", "scenario",
                           "defaults"})
#: what a plant section holds (conf/plant/*.yaml); published_J is the report's (conf/plant/cart_pendulum_quanser_ip02)
PLANT_KEYS = ("name", "param_set", "model", "linear_model", "params", "perturbation", "initial_state", "published_J",
              "coulomb")
SIM_KEYS = ("t_end", "dt_out", "method", "rtol", "atol", "max_step", "fall_angle_deg", "stop_on_fall",
            "max_wall_s", "limits", "engine", "batch_engine", "batch_dt_max")
LIMIT_KEYS = ("samples", "pieces", "steps", "runs", "memory", "switches")
#: peak memory of a single run (``python -m pipeline.run``: integration, trajectory, its CSV text) per
#: trajectory value, bytes: measured 89 (cart, 7 columns) and 94 (two-wheel, 11 columns) per row and
#: column from the peak RSS at 2e5 and 1e6 rows (docs/runs.md), rounded up
BYTES_PER_VALUE = 100
#: scipy's floor on rtol (100 machine epsilons): below it solve_ivp warns and raises rtol itself
MIN_RTOL = 100 * np.finfo(float).eps
NOISE_KEYS = ("power", "sample_time", "seed")


def limits(sim: Mapping[str, Any]) -> dict[str, float]:
    """``sim.limits``: the most samples, pieces and solver steps a run may ask for
    (defaults in conf/sim/default.yaml; every one must be given)."""
    lim = mapping("sim.limits", sim.get("limits"), LIMIT_KEYS)
    out = {}
    for k in LIMIT_KEYS:
        if lim.get(k) is None:
            raise ConfigError(f"sim.limits.{k} is missing (conf/sim/default.yaml sets the defaults)")
        out[k] = checked(f"sim.limits.{k}", lim[k], "positive")
    return out


def _count_pieces(t_end: float, signals: dict[str, Signal], noise_ts: dict[str, float],
                  controller_ts: float | None) -> list[tuple[str, float]]:
    """``(key, held pieces it asks for)`` over ``[0, t_end]``, largest first: what
    :meth:`pipeline.sim.simulate.ClosedLoop.breakpoints` would list (an upper bound)."""
    out = [(f"{key}.period", sig.n_breakpoints(t_end)) for key, sig in signals.items()]
    out += [(f"{key}.sample_time", ceil_count(t_end / ts) + 1.0) for key, ts in noise_ts.items()]
    if controller_ts:
        out.append(("controller.sample_time", ceil_count(t_end / controller_ts) + 1.0))
    return sorted(out, key=lambda kv: -kv[1])


def check_work(t_end: float, dt_out: float, max_step: float, pieces: list[tuple[str, float]],
               lim: dict[str, float]) -> None:
    """Refuse, before anything runs, a run asking for more than ``sim.limits``, naming the key."""
    ratio = t_end / dt_out  # inf when it overflows (sim.t_end=1e308): refused below, not floored
    samples = (math.floor(ratio) if math.isfinite(ratio) else ratio) + 1.0
    if samples > lim["samples"]:
        raise ConfigError(f"sim.dt_out={dt_out:g} with sim.t_end={t_end:g} asks for {samples:.3g} trajectory "
                          f"samples, more than sim.limits.samples={lim['samples']:g}; use a larger sim.dt_out "
                          f"or a shorter sim.t_end")
    total = sum(n for _, n in pieces)
    if total > lim["pieces"]:
        key, n = pieces[0]
        raise ConfigError(f"{key}: {n:.3g} held pieces over sim.t_end={t_end:g} s ({total:.3g} in all) exceed "
                          f"sim.limits.pieces={lim['pieces']:g}; use a longer {key.rsplit('.', 1)[-1]} or a "
                          f"shorter sim.t_end")
    if math.isfinite(max_step) and t_end / max_step > lim["steps"]:
        raise ConfigError(f"sim.max_step={max_step:g} with sim.t_end={t_end:g} asks for at least "
                          f"{t_end / max_step:.3g} solver steps, more than sim.limits.steps={lim['steps']:g}")


def check_memory(setup: Setup, lim: dict[str, float]) -> None:
    """Refuse, before it runs, a run whose trajectory would take more than ``sim.limits.memory``
    bytes (rows x columns x :data:`BYTES_PER_VALUE`), naming the keys that ask for it."""
    from pipeline.sim.simulate import column_count

    rows = math.floor(setup.t_end / setup.dt_out) + 1.0
    cols = column_count(setup)
    need = rows * cols * BYTES_PER_VALUE
    if need > lim["memory"]:
        most = lim["memory"] / (cols * BYTES_PER_VALUE)
        raise ConfigError(f"sim.dt_out={setup.dt_out:g} with sim.t_end={setup.t_end:g} asks for {rows:.3g} trajectory "
                          f"rows x {cols} columns, about {need / 1e9:.3g} GB in memory, more than "
                          f"sim.limits.memory={lim['memory']:.3g} B (at most {most:.3g} rows); use a larger "
                          f"sim.dt_out or a shorter sim.t_end, or raise sim.limits.memory")


def check_batch_work(t_end: float, dt: float | None, dt_key: str, lim: dict[str, float]) -> None:
    """Refuse a batch (ROA grid, Monte Carlo) whose fixed step ``dt`` asks for more than
    ``sim.limits.steps`` steps per run, naming ``dt_key``, before anything is allocated. (The number
    of runs is checked where the runs are counted: ``sim.limits.runs``.)"""
    if dt is not None and t_end / dt > lim["steps"]:
        raise ConfigError(f"{dt_key}={dt:g} with sim.t_end={t_end:g} asks for {t_end / dt:.3g} steps per run, "
                          f"more than sim.limits.steps={lim['steps']:g}; use a larger {dt_key} (or null: the "
                          f"largest <= 5 ms that fits the signals)")


def check_runs(n: float, key: str, max_runs: float, what: str) -> None:
    """Refuse ``n`` runs in one batch beyond ``max_runs`` (``sim.limits.runs``), naming ``key``,
    before their starts are allocated."""
    if n > max_runs:
        raise ConfigError(f"{key}: {what} {n:.3g} runs, more than sim.limits.runs={max_runs:g}; "
                          f"ask for fewer, or raise sim.limits.runs")


def _size_notes(t_end: float, dt_out: float, signals: dict[str, Signal], noise_ts: dict[str, float],
                controller_ts: float | None) -> list[str]:
    """Sizes that are legal but mean a part of the configuration does nothing (recorded, not refused)."""
    notes = []
    if abs(round(t_end / dt_out) * dt_out - t_end) > 1e-9 * t_end:
        notes.append(f"sim.t_end={t_end:g} is no multiple of sim.dt_out={dt_out:g}: the last row (t_end) "
                     f"follows the one before it by less than dt_out")
    for key, sig in signals.items():
        if sig.kind in ("step", "square", "impulse") and sig.t0 >= t_end:
            notes.append(f"{key}.t0={sig.t0:g} is not before sim.t_end={t_end:g}: the {sig.kind} never acts")
        elif sig.kind == "impulse" and sig.t0 + sig.width > t_end:
            notes.append(f"{key}: the impulse ends after sim.t_end={t_end:g}: only part of its area acts")
    for key, ts in noise_ts.items():
        if ts >= t_end:
            notes.append(f"{key}.sample_time={ts:g} is not shorter than sim.t_end={t_end:g}: the noise is one "
                         f"constant offset over the run")
    if controller_ts and controller_ts >= t_end:
        notes.append(f"controller.sample_time={controller_ts:g} is not shorter than sim.t_end={t_end:g}: the "
                     f"controller acts once")
    return notes


@dataclass
class Built:
    """A validated run: the setup plus the nominal model the controller was designed on."""

    setup: Setup
    model: Any
    cfg: dict
    #: remarks on legal but degenerate sizes (see :func:`_size_notes`), copied into metrics.json
    notes: list[str] = field(default_factory=list)


def build_setup(cfg) -> Built:
    """Validate ``cfg`` and build the run; raises :class:`ConfigError` with one line.

    Nothing is simulated here, and nothing big is allocated before :func:`check_work`
    has checked the run's size against ``sim.limits``.
    """
    c = _plain(cfg)
    scenario = mapping("scenario", c.get("scenario"))
    check_scenario_section(scenario)
    mapping("run", c.get("run"), ("overwrite",))
    if "name" in scenario:  # the run directory's name (hydra.run.dir): refused before the run writes there
        plain_name("scenario.name", scenario["name"])
    plant_cfg = mapping("plant", c.get("plant"), PLANT_KEYS)
    sim = mapping("sim", c.get("sim"), SIM_KEYS)
    t_end = checked("sim.t_end", sim.get("t_end"), "positive")
    dt_out = checked("sim.dt_out", setting(sim, "dt_out", "sim"), "positive")
    if dt_out > t_end:
        raise ConfigError(f"sim.dt_out={dt_out:g} is longer than sim.t_end={t_end:g}: the trajectory would be "
                          f"the initial row and the end; make sim.dt_out <= sim.t_end")
    max_step = sim.get("max_step")
    max_step = math.inf if max_step is None else checked("sim.max_step", max_step, "positive")
    lim = limits(sim)
    wall = sim.get("max_wall_s")
    wall = math.inf if wall is None else checked("sim.max_wall_s", wall, "positive")
    rtol = checked("sim.rtol", setting(sim, "rtol", "sim"), "positive")
    if rtol < MIN_RTOL:
        raise ConfigError(f"sim.rtol={rtol:g} is below scipy's floor {MIN_RTOL:.3g} (it would be raised silently)")
    if rtol >= 1:  # an error of 100 % controls nothing: fig09 with rtol=1e308 'fell' at 0.12 s
        raise ConfigError(f"sim.rtol={rtol:g} must be < 1 (a relative tolerance of 100 % or more controls nothing)")
    stop_on_fall = flag("sim.stop_on_fall", setting(sim, "stop_on_fall", "sim"))

    sig = mapping("signals", c.get("signals"), ("reference", "input", "noise", "pwm"))
    signals = {key: signal_from_config(sig.get(key), f"signals.{key}") for key in ("reference", "input")}
    noise_cfg = {k: v for k, v in mapping("signals.noise", sig.get("noise")).items() if v is not None}
    noise_ts = {f"signals.noise.{k}": checked(f"signals.noise.{k}.sample_time",
                                              mapping(f"signals.noise.{k}", v, NOISE_KEYS).get("sample_time"),
                                              "positive") for k, v in noise_cfg.items()}

    model = build_model(plant_cfg)
    actuator = build_actuator(c.get("actuator"), model)
    plant = actuator.plant_for(build_sim_plant(plant_cfg, model))
    controller = build_controller(mapping("controller", c.get("controller")), plant_cfg, model)
    delay = delay_from_config(c.get("delay"), controller.sample_time)
    velocity = None
    if differenced(c.get("sensors"), plant):  # read on the controller's grid, as a delay of 0 reads it
        if delay is None:
            hold = None if controller.sample_time else checked(
                "delay.hold", setting(mapping("delay", c.get("delay")), "hold", "delay"), "positive")
            delay = Delay(float(controller.sample_time or hold), 0.0, "sensors.velocity=difference")
        velocity = velocity_difference(c.get("sensors"), plant, delay.period)
    pieces = _count_pieces(t_end, {f"signals.{k}": v for k, v in signals.items()}, noise_ts, controller.sample_time)
    if delay is not None:  # the grid's instants and their outputs' arrivals
        key = "delay.hold" if not controller.sample_time else "controller.sample_time"
        pieces = sorted([*pieces, (key, 2.0 * ceil_count(t_end / delay.period) + 2.0)], key=lambda kv: -kv[1])
    check_work(t_end, dt_out, max_step, pieces, lim)
    noise = {}
    for state, spec in noise_cfg.items():
        if state not in plant.state_names:
            raise ConfigError(f"signals.noise.{state}: not a state of {plant.name} "
                              f"({', '.join(plant.state_names)})")
        noise[state] = noise_from_config(spec, f"signals.noise.{state}", t_end)
    method = choice("sim.method", setting(sim, "method", "sim"), METHODS)
    x0 = initial_state(plant_cfg, plant.state_names)
    track = half_length(c.get("track"), plant)
    inelastic = stop_kind(c.get("track"), track, x0[plant.index(plant.cart_state)] if plant.cart_state else 0.0) \
        == "inelastic"
    setup = Setup(
        plant=plant, controller=controller, actuator=actuator,
        x0=x0, t_end=t_end,
        reference=signals["reference"], input=signals["input"], noise=noise,
        resolution=resolutions(c.get("sensors"), plant),
        delay=delay,
        velocity=velocity,
        dt_out=dt_out,
        method=integration_method(method, actuator), method_explicit=method != "auto",
        rtol=rtol,
        atol=checked("sim.atol", setting(sim, "atol", "sim"), "positive"),
        max_step=max_step,
        fall_angle=math.radians(checked("sim.fall_angle_deg", setting(sim, "fall_angle_deg", "sim"), "positive")),
        stop_on_fall=stop_on_fall,
        track=math.inf if inelastic else track,
        coulomb=coulomb_from_config(plant_cfg.get("coulomb"), plant, track if inelastic else 0.0),
        max_switches=lim["switches"],
        max_wall_s=wall,
        engine=choice("sim.engine", setting(sim, "engine", "sim"), ENGINES),
        batch_engine=choice("sim.batch_engine", setting(sim, "batch_engine", "sim"), BATCH_ENGINES),
        batch_dt_max=checked("sim.batch_dt_max", setting(sim, "batch_dt_max", "sim"), "positive"),
    )
    check_memory(setup, lim)
    metric_settings(c.get("metrics"))  # refused now, not after the simulation
    notes = _size_notes(t_end, dt_out, {f"signals.{k}": v for k, v in signals.items()}, noise_ts,
                        controller.sample_time)
    return Built(setup, model, c, notes)


def run(cfg) -> tuple[SimResult, dict, Built]:
    """Build, simulate and measure one configured run."""
    built = build_setup(cfg)
    result = simulate(built.setup)
    result.notes[:0] = built.notes
    metrics = compute_metrics(result, built.setup, built.cfg.get("metrics") or {})
    return result, metrics, built


@dataclass
class RunRecord:
    """One run as ``python -m pipeline.run`` writes it: ``columns`` (``trajectory.csv``;
    :attr:`trajectory` is their DataFrame), ``metrics`` (``metrics.json``) and the resolved ``config``."""

    columns: Trajectory
    metrics: dict
    config: dict

    @property
    def trajectory(self):
        """The trajectory as a pandas DataFrame (built on first use)."""
        return self.columns.frame()


def run_record(cfg) -> RunRecord:
    """:func:`run`, with the metrics completed as ``metrics.json`` holds them (scenario name,
    the controller's and the actuator's description)."""
    result, metrics, built = run(cfg)
    metrics = {"scenario": built.cfg["scenario"]["name"], **metrics,
               "controller": built.setup.controller.describe(), "actuator": built.setup.actuator.describe()}
    return RunRecord(result.columns, metrics, built.cfg)


def linearization_report(cfg) -> dict:
    """What ``linearization.json`` holds (see :mod:`pipeline.cli.linearize`): the analytic and
    the python-control linear model of the configured plant at its upright equilibrium, the
    source's printed matrices where it prints any, open-loop poles, the controller's design
    (gain, design and closed-loop poles), the actuator's, and the closed loop as simulated."""
    from pipeline.core.io import complex_list
    from pipeline.model.plants import PLANTS
    from pipeline.sim import linearization as lin

    built = build_setup(cfg)
    c, model = built.cfg, built.model
    plant_cfg, ctrl_cfg = c["plant"], c.get("controller") or {}
    ss = lin.analytic(model)
    with np.errstate(all="ignore"):
        num = lin.numeric(model)
    if not all(np.all(np.isfinite(M)) for M in (ss.A, ss.B, num.A, num.B)):
        raise ConfigError("plant.params: the linearization (A, B) is not finite for these parameters")
    out = {
        "plant": model.name, "param_set": plant_cfg.get("param_set"),
        "params": dict(vars(model.params)) if hasattr(model.params, "__dataclass_fields__") else None,
        "state_names": list(model.state_names), "input_names": list(model.input_names),
        "output_names": list(model.output_names),
        "A": ss.A, "B": ss.B, "C": ss.C, "D": ss.D,
        "numeric": {"A": num.A, "B": num.B, "max_abs_diff_A": float(np.max(np.abs(num.A - ss.A))),
                    "max_abs_diff_B": float(np.max(np.abs(num.B - ss.B)))},
        "poles_open": complex_list(np.linalg.eigvals(ss.A)),
    }
    printed = PLANTS[model.name][2]
    if printed is not None:
        out["printed"] = {"A": printed[0], "B": printed[1], "A_minus_printed": ss.A - printed[0],
                          "B_minus_printed": ss.B - printed[1]}
    ctrl = built.setup.controller
    out["controller"] = ctrl.describe()
    design = ctrl.linear_design()  # K, poles, ... of a linear design (lqr, servo_lqr); None otherwise
    if design is not None:
        out.update({k: complex_list(v) if k.startswith("poles") else v for k, v in design.items()})
    actuator = built.setup.actuator.linearization()  # e.g. the motor LQR's A1, B1, K, poles
    if actuator is not None:
        out["actuator"] = actuator
    if not built.setup.controller.sample_time and ctrl_cfg.get("name") != "none":
        out["poles_closed_loop"] = complex_list(lin.closed_loop_poles(built.setup))
    return out


@contextmanager
def config_error(overrides: list[str] = ()):
    """Hydra's composition errors (unknown key, unknown choice, bad override syntax, a group set to
    a number) as a one-line :class:`ConfigError`, for callers of the Python API."""
    import yaml
    from hydra.errors import HydraException
    from omegaconf.errors import InterpolationResolutionError, OmegaConfBaseException

    from pipeline.setup.config import group_value_line

    try:
        yield
    except yaml.YAMLError as exc:  # a malformed config file (a user's scenario)
        from pipeline.setup.config import yaml_error_line

        raise ConfigError(yaml_error_line(exc)) from None
    except (HydraException, OmegaConfBaseException) as exc:
        if isinstance(exc, InterpolationResolutionError):
            raise ConfigError(unresolved_line(exc)) from exc
        line = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        line = package_line(line) or line
        override = getattr(exc, "override", None)  # a parse error names the override, not the key
        raise ConfigError(f"override {override!r}: {line}" if override and override not in line else line) from exc
    except ValueError as exc:
        if type(exc) is not ValueError:  # a ConfigError, or another library's own error: as it is
            raise
        # composing runs no task: Hydra's check of a group override's value (`sim=5`) is the plain one
        raise ConfigError(group_value_line(list(overrides), str(exc).strip().splitlines()[0])) from exc


def composed(overrides: list[str], config_name: str = "config") -> DictConfig:
    """The config of ``overrides`` as a command sees it: a composition error is one :class:`ConfigError`
    naming the override (:func:`config_error`), and a top-level key no config defines is refused
    (``+t_end=5``; ``pipeline.setup.config.check_root_keys``), as on the command line."""
    with config_error(overrides):
        cfg = _config.compose(overrides, config_name=config_name)
    _config.check_root_keys(cfg, config_name)
    return cfg


# -- overrides a run would ignore ------------------------------------------------------------

#: the fields each signal kind reads (model/signals.Signal.__call__); the others change nothing
SIGNAL_READS = {"none": (), "constant": ("offset",), "step": ("amplitude", "offset", "t0"),
                "square": ("amplitude", "offset", "t0", "period"), "impulse": ("t0", "area", "width")}
#: laws whose output does not depend on the reference (OpenLoop; (4.7) leaves the cart free)
REFERENCE_FREE = ("none", "io_linearization")
#: the configs of pipeline.run and pipeline.linearize (a batch command reads its own sections)
CHECKED_CONFIGS = ("config", "linearize")


def check_scenario_section(scenario: Mapping) -> None:
    """``scenario.*`` holds only its descriptive keys; a run section there is a scenario file read
    without its ``# @package _global_`` line (its ``sim.t_end`` would land in ``scenario.sim``)."""
    landed = sorted(set(map(str, scenario)) & ROOT_SECTIONS)
    if landed:
        raise ConfigError(f"scenario has key(s) {', '.join(landed)}: the scenario file's first line must be "
                          f"'# @package _global_' (without it its sections land under scenario.* and are not read)")
    mapping("scenario", scenario, SCENARIO_KEYS)


def package_line(message: str) -> str | None:
    """Hydra's error for a scenario file without ``# @package _global_`` whose defaults list overrides a
    group (``Could not override 'controller@scenario.controller'``) as the line that says what to write."""
    import re

    hit = re.search(r"In '(scenario/[^']+)': Could not override '(\w+)@scenario\.\w+'", message)
    if hit is None:
        return None
    return (f"{hit.group(1)}: the scenario file's first line must be '# @package _global_' (without it its "
            f"'override /{hit.group(2)}: ...' cannot apply)")


def unread_keys(cfg, config_name: str = "config") -> dict[str, str]:
    """The keys of ``cfg`` that the command of ``config_name`` does not read, each with why: setting one
    changes nothing. Read from the config alone (nothing is built); a value that is itself invalid is left
    to :func:`build_setup`."""
    from pipeline.model.plants import PLANTS

    c = _plain(cfg)
    plant, ctrl = c.get("plant") or {}, c.get("controller") or {}
    out: dict[str, str] = {}
    if config_name == "linearize":
        for key in ("sim", "signals", "metrics", "delay"):
            out[key] = "pipeline.linearize simulates nothing (it reads plant, controller and actuator)"
        return out
    kind, which = plant.get("model"), plant.get("linear_model")
    if kind == "nonlinear":
        out["plant.linear_model"] = "read only with plant.model=linear; this run integrates the nonlinear model"
    law, design = ctrl.get("name"), ctrl.get("linear_model")
    law_reads_params = law in ("io_linearization", "io_lyapunov") or (
        law in ("lqr", "servo_lqr") and design != "printed")
    if kind == "linear" and which == "printed" and not law_reads_params:
        why = ("the run simulates the printed linear model (plant.model=linear, plant.linear_model=printed)"
               + (" and designs K on it (controller.linear_model=printed)" if law in ("lqr", "servo_lqr") else "")
               + ": it has no parameters; add plant.linear_model=recomputed"
               + (" controller.linear_model=recomputed" if law in ("lqr", "servo_lqr") else "")
               + " to simulate (and design on) the Jacobian of plant.params")
        out["plant.params"] = out["plant="] = why  # `plant=<set>` (the group's choice) chooses parameters too
    pert = plant.get("perturbation") or {}
    if isinstance(pert, Mapping) and pert.get("fraction") in (0, 0.0, None):
        for key in ("seed", "params"):
            out[f"plant.perturbation.{key}"] = "read only with plant.perturbation.fraction > 0"
    if law == "servo_lqr" and ctrl.get("sample_time") is None:
        out["controller.discretization"] = "read only by a sampled controller (controller.sample_time set)"
    delay, sensors = c.get("delay") or {}, c.get("sensors") or {}
    diff = isinstance(sensors, Mapping) and sensors.get("velocity") == "difference"
    if isinstance(delay, Mapping) and ((delay.get("seconds") is None and not diff) or ctrl.get("sample_time") is not None):
        out["delay.hold"] = ("read only by a continuous law (no controller.sample_time) with delay.seconds or "
                             "sensors.velocity=difference")
    if not diff:
        out["sensors.velocity_filter"] = "read only with sensors.velocity=difference"
    if law in REFERENCE_FREE:
        out["signals.reference"] = (f"controller={law} reads no reference (the reference acts only through "
                                    f"the controller)")
    for name in ("reference", "input"):
        sig = (c.get("signals") or {}).get(name) or {}
        reads = SIGNAL_READS.get(sig.get("kind")) if isinstance(sig, Mapping) else None
        if reads is None:
            continue
        for field_name in ("amplitude", "offset", "t0", "period", "area", "width"):
            if field_name not in reads:
                out.setdefault(f"signals.{name}.{field_name}",
                               f"a {sig['kind']} signal reads {', '.join(reads) or 'nothing'}"
                               + (f" (set signals.{name}.kind)" if not reads else ""))
    plant_cls = (PLANTS.get(plant.get("name")) or (None, None))[1]
    if plant_cls is not None and plant_cls.angle_state is None:
        for key in ("fall_angle_deg", "stop_on_fall"):
            out[f"sim.{key}"] = f"plant {plant.get('name')} has no angle that could fall"
    coulomb, track = plant.get("coulomb") or {}, c.get("track") or {}
    if isinstance(coulomb, Mapping) and all(coulomb.get(e) is None for e in ("cart", "pivot")) \
            and not (isinstance(track, Mapping) and track.get("stop") == "inelastic"):
        out["sim.limits.switches"] = "read only with Coulomb friction (plant.coulomb) or track.stop=inelastic"
    out["plant.published_J"] = "read by the report only (ambiguity A01), not by a run"
    for key in ("batch_engine", "batch_dt_max", "limits.runs"):
        out[f"sim.{key}"] = "read by the batch commands (roa, robustness), not by a single run"
    return out


def _override_key(override: str) -> str | None:
    """The config key an override sets (``+plant.params.M=2`` -> ``plant.params.M``); None for ``hydra.*``."""
    key = override.partition("=")[0].lstrip("+~").strip()
    return None if not key or key.startswith("hydra") else key


def _unread_match(key: str, unread: dict[str, str]) -> str | None:
    for prefix, why in unread.items():
        # "<group>=": that group's choice only (plant=<set>), not its keys (plant.model)
        if key == prefix.rstrip("=") if prefix.endswith("=") else key == prefix or key.startswith(prefix + "."):
            return why
    return None


def _file_keys(path, sections=("plant", "controller", "actuator", "sim", "signals")) -> list[str]:
    """The keys a scenario file sets in the run's sections (its defaults list aside), as dotted paths."""
    body = OmegaConf.to_container(OmegaConf.load(path), resolve=False)
    out: list[str] = []

    def walk(prefix: str, value) -> None:
        if isinstance(value, dict) and value:
            for k, v in value.items():
                walk(f"{prefix}.{k}", v)
        else:
            out.append(prefix)

    for section in sections:
        if isinstance(body, dict) and isinstance(body.get(section), dict):
            walk(section, body[section])
    return out


def check_overrides_read(cfg, overrides, config_name: str = "config", search_dirs=()) -> None:
    """:class:`ConfigError` for an override that sets a key the command does not read (:func:`unread_keys`):
    ``scenario=fig06_lqr_linear_theta5 plant.params.M=2`` would run the printed model (4.1) unchanged.

    With ``search_dirs`` (the config folders, the package's and a user's), the chosen scenario file's own
    keys are checked too, except where an override sets the same section (``signals.input.kind=none``
    on a scenario whose file sets the input's amplitude is the user's choice, not a mistake)."""
    if config_name not in CHECKED_CONFIGS:
        return
    unread = None
    set_by_override: set[str] = set()
    choice = None
    for override in overrides:
        key = _override_key(str(override))
        if key == "scenario":
            choice = str(override).partition("=")[2].strip()
            _check_scenario_named(cfg, choice)
        if key is None or key == "scenario":
            continue
        set_by_override.add(".".join(key.split(".")[:2]))
        unread = unread_keys(cfg, config_name) if unread is None else unread
        why = _unread_match(key, unread)
        if why is not None:
            raise ConfigError(f"{override} would change nothing: {why}")
    if config_name != "config":  # a scenario's horizon and signals are for its runs, not for linearize
        return
    path = next((p for d in search_dirs if choice and (p := Path(d) / "scenario" / f"{choice}.yaml").is_file()), None)
    if path is None:
        return
    unread = unread_keys(cfg, config_name) if unread is None else unread
    for key in _file_keys(path):
        if ".".join(key.split(".")[:2]) in set_by_override or key.split(".")[0] in set_by_override:
            continue
        why = _unread_match(key, unread)
        if why is not None:
            raise ConfigError(f"{key} (set in {path}) would change nothing: {why}")


def _check_scenario_named(cfg, choice: str) -> None:
    """A chosen scenario file that sets no ``scenario.name`` would be filed under conf/config.yaml's ``adhoc``."""
    if choice in ("", "null", "adhoc"):
        return
    scenario = (cfg.get("scenario") or {}) if isinstance(cfg, Mapping) else {}
    check_scenario_section(scenario)
    if scenario.get("name") == "adhoc":
        raise ConfigError(f"scenario={choice}: the scenario file sets no scenario.name (its runs would be filed "
                          f"under outputs/runs/adhoc); write 'scenario: {{name: {choice}, ...}}' in it")
