"""Hydra configuration: the ``conf/`` directory, resolvers and programmatic composition.

``${deg:5}`` in a config is 5 degrees in radians (states are radians everywhere;
the thesis states its angles in degrees). ``${pwm_volts:Gu,mu,Vb,Vo}`` is the
motor voltage ``Gu (mu Vb - Vo)`` of a PWM duty, eq. (7) of the two-wheel document.
``${rod_inertia:${.m},${.l}}`` is a thin rod's inertia about its centre, ``m (2 l)^2 / 12`` (the thesis's
Appendix A ``J``; ``conf/plant/cart_pendulum.yaml``).
``${report_grid:k3}`` is the report's sweep grid of that gain (``conf/report/tuning.yaml``)
as a sweeper's comma list, so a CLI sweep and the report share one grid.
"""
from __future__ import annotations

import contextlib
import functools
import math
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from pipeline.core.validation import ConfigError

_PACKAGE = Path(__file__).resolve().parents[1]
#: the repository's top when the package runs from its checkout (``pyproject.toml`` and ``conf/`` beside
#: ``pipeline/``), else None: an installed wheel, which carries its data in the package
CHECKOUT = _PACKAGE.parent if (_PACKAGE.parent / "pyproject.toml").is_file() and (_PACKAGE.parent / "conf").is_dir() else None


def data_dir(name: str) -> Path:
    """``<name>/`` (``conf``, ``report_templates``, ``docs``) at the top of the checkout, or, in an
    installed wheel, its copy in the package (``pipeline/<name>``: pyproject.toml maps one to the other)."""
    return CHECKOUT / name if CHECKOUT is not None else _PACKAGE / name


CONF_DIR = data_dir("conf")


def _pwm_volts(duty, mu, Vb, Vo) -> float:
    """``${pwm_volts:Gu,mu,Vb,Vo}``: the voltage of a PWM duty, Rocha (2019) eq. (7)."""
    from pipeline.model.plants.two_wheel import pwm_voltage

    if not -1.0 <= float(duty) <= 1.0:
        raise ValueError(f"the PWM duty Gu (signals.pwm.Gu) must be in [-1, 1], got {duty!r}")
    return pwm_voltage(float(duty), float(mu), float(Vb), float(Vo))


def _report_grid(key: str) -> str:
    """``${report_grid:k3}``: ``conf/report/tuning.yaml``'s ``sweeps.<key>.grid`` as ``"12,15,..."``."""
    return ",".join(f"{v:g}" for v in report_settings("tuning")["sweeps"][key]["grid"])


def _roa_shard(shard, shards) -> str:
    """``${roa_shard:${roa.shard},${roa.shards}}``: ``/shard-<k>-of-<N>`` (a run directory's tail), or ``""`` unsharded.

    Also the tail of a sharded Monte Carlo's directories (``robustness.shard``)."""
    return "" if str(shards) == "1" else f"/shard-{shard}-of-{shards}"


def _venv_dir() -> str:
    """``${venv_dir:}``: the running interpreter's environment (``sys.prefix``), an absolute path:
    a cluster job activates the environment the sweep was submitted from."""
    import sys

    return sys.prefix


def _rod_inertia(m, l) -> float:
    """``${rod_inertia:m,l}``: ``m (2 l)^2 / 12``, Appendix A's ``J`` (see ``cart_pendulum.rod_inertia``)."""
    from pipeline.model.plants.cart_pendulum import rod_inertia

    J = rod_inertia(float(m), float(l))
    if not math.isfinite(J):  # l = 1e308: name the parameters it comes from, not the derived J
        raise ValueError(f"plant.params.J = m (2 l)^2 / 12 overflows for plant.params.m={m}, plant.params.l={l}")
    return J


def _register_resolvers() -> None:
    if not OmegaConf.has_resolver("rod_inertia"):
        OmegaConf.register_new_resolver("rod_inertia", _rod_inertia)
    if not OmegaConf.has_resolver("report_grid"):
        OmegaConf.register_new_resolver("report_grid", _report_grid)
    if not OmegaConf.has_resolver("deg"):
        OmegaConf.register_new_resolver("deg", lambda v: math.radians(float(v)))
    if not OmegaConf.has_resolver("roa_shard"):
        OmegaConf.register_new_resolver("roa_shard", _roa_shard)
    if not OmegaConf.has_resolver("venv_dir"):
        OmegaConf.register_new_resolver("venv_dir", _venv_dir)
    if not OmegaConf.has_resolver("pwm_volts"):
        OmegaConf.register_new_resolver("pwm_volts", _pwm_volts)


_register_resolvers()


@functools.cache
def _hydra_own_groups() -> tuple[str, ...]:
    """The groups of Hydra's own defaults list (``hydra.conf.HydraConf``: output, launcher, sweeper, help,
    ..., those with a default choice): their configs fill only the ``hydra`` node."""
    from hydra.conf import HydraConf

    return tuple(f"hydra/{g}" for entry in HydraConf().defaults for g, choice in entry.items() if choice is not None)


def without_hydra_node(overrides) -> list[str]:
    """``overrides`` and the deletion (``~hydra/<group>``, the override grammar's) of each group of Hydra's own
    defaults list the overrides neither choose nor set a value in (``hydra/launcher=...``,
    ``hydra.launcher.n_jobs=4``). :func:`compose` drops the ``hydra`` node those groups fill
    (``return_hydra_config=False``), so the config is the same, composed in less CPU (Hydra still
    builds the node's structured schema; the saving: docs/performance.md)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    overrides = list(overrides)
    # Hydra's own parser: a group's key without its package (hydra/launcher@hydra.launcher=basic), a value's path
    keys = [o.key_or_group.replace(".", "/") for o in OverridesParser.create().parse_overrides(overrides)]
    return [*overrides, *(f"~{g}" for g in _hydra_own_groups() if not any(k == g or k.startswith(f"{g}/") for k in keys))]


def compose(overrides: list[str] | tuple[str, ...] = (), config_name: str = "config") -> DictConfig:
    """The config ``python -m pipeline.run <overrides>`` would see (without ``hydra.*``: composed
    :func:`without_hydra_node`).

    Inside :func:`composition_session` Hydra is initialised once for all of them."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from pipeline.setup.conf_source import register as register_conf_source  # Hydra: only where it composes

    overrides = without_hydra_node(overrides)
    register_conf_source(str(CONF_DIR))
    if _SESSION["hydra"] is not None and GlobalHydra.instance().hydra is _SESSION["hydra"]:
        return hydra_compose(config_name=config_name, overrides=overrides)
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return hydra_compose(config_name=config_name, overrides=overrides)


#: the open :func:`composition_session`: its Hydra instance (None: none open)
_SESSION: dict = {"hydra": None}


@contextlib.contextmanager
def composition_session():
    """Within the block, :func:`compose` uses one Hydra initialisation (the report composes ~40
    group sets) instead of one each. The compositions are Hydra's own and equal those outside a
    session (tests/test_report.py). Re-entrant; a process forked inside the block (the report's
    pool) inherits it."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from pipeline.setup.conf_source import register as register_conf_source

    if _SESSION["hydra"] is not None:
        yield
        return
    register_conf_source(str(CONF_DIR))
    GlobalHydra.instance().clear()
    init = initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3")
    _SESSION["hydra"] = GlobalHydra.instance().hydra
    try:
        yield
    finally:
        _SESSION["hydra"] = None
        init.__exit__(None, None, None)


@functools.cache
def root_keys(config_name: str = "config") -> frozenset[str]:
    """The top-level keys a command's config may hold: what its root configs (``conf/config.yaml``,
    ``conf/<config_name>.yaml``) define, as sections of their own or as the config groups of their
    defaults lists (``plant: cart_pendulum``, ``roa/grid: cart_theta``), and ``hydra``."""
    keys = {"hydra"}
    for name in {"config", config_name}:
        root = OmegaConf.to_container(OmegaConf.load(CONF_DIR / f"{name}.yaml"))
        for entry in root.pop("defaults", []):
            if isinstance(entry, dict):  # a group's choice; a plain string is a config, or _self_
                keys |= {str(group).removeprefix("override ").strip().lstrip("/").split("/")[0] for group in entry}
        keys |= set(root)
    return frozenset(keys)


def check_root_keys(cfg, config_name: str = "config") -> None:
    """:class:`ConfigError` for a top-level key no config defines: Hydra accepts ``+name=value`` at the
    root, and nothing would read it (``+t_end=5`` would leave the horizon as it was, silently)."""
    unknown = sorted(set(cfg) - root_keys(config_name))
    if unknown:
        raise ConfigError(f"unknown top-level key(s): {', '.join(unknown)}; the config's sections are "
                          f"{', '.join(sorted(root_keys(config_name) - {'hydra'}))}")


def _group_value_not_a_name(override: str) -> bool:
    """``sim=5``: a top-level key (a config group) set to a number or boolean, not an option name."""
    key, sep, value = override.partition("=")
    if not sep or "." in key or key.startswith(("hydra", "+", "~")):
        return False
    return value.strip().lower() in ("true", "false", "null") or value.replace(".", "", 1).lstrip("-").isdigit()


def group_value_line(overrides: list[str], message: str) -> str:
    """A plain ``ValueError`` of Hydra's composition, which names no override, as one line naming
    them: a config group set to a number (``sim=5``: "Config group override must be a string or a
    list"), else the overrides that do not parse alone (a 5000-digit number: Python's int limit),
    else every override (``controller.Q.x=5``: a list index that is not a number)."""
    groups = [o for o in overrides if _group_value_not_a_name(o)]
    if groups and "Config group override" in message:
        return f"{', '.join(groups)}: {message} (a group takes one of its option names)"
    named = _unparsable(overrides) or [o for o in overrides if not o.startswith("hydra.")] or overrides
    shown = [o if len(o) <= 80 else f"{o[:60]}... ({len(o)} characters)" for o in named]
    return f"override {', '.join(shown)}: {message}"


def _unparsable(overrides: list[str]) -> list[str]:
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser, bad = OverridesParser.create(), []
    for o in overrides:
        try:
            parser.parse_override(o)
        except Exception:  # noqa: BLE001 - whatever the parser raises, this override is the one
            bad.append(o)
    return bad


def yaml_error_line(exc: BaseException) -> str:
    """A config file that is not YAML OmegaConf reads (a syntax error, a duplicate key, a tag such as
    ``!!python/object/apply``, which the safe loader refuses: nothing in a config file runs) as one
    line naming the file and line: ``conf/scenario/my.yaml line 4: found duplicate key t_end``."""
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    where = "a config file"
    if mark is not None and getattr(mark, "name", None):
        name = Path(str(mark.name))
        with contextlib.suppress(ValueError):
            name = name.resolve().relative_to(CONF_DIR.parent)
        where = f"{name} line {mark.line + 1}"
    problem = getattr(exc, "problem", None) or (str(exc).strip().splitlines() or [type(exc).__name__])[0]
    context = getattr(exc, "context", None)
    problem = " ".join(str(problem).split())
    return f"{where}: {problem}" + (f" ({' '.join(str(context).split())})" if context else "") + \
        "; fix or remove the file"


def load_yaml(path: Path):
    """``OmegaConf.load(path)``; a file that is not YAML it can read is a :class:`ConfigError`
    (:func:`yaml_error_line`), not yaml's exception."""
    import yaml

    try:
        return OmegaConf.load(path)
    except yaml.YAMLError as exc:
        raise ConfigError(yaml_error_line(exc)) from None


def check_config_dir(folder) -> None:
    """:class:`ConfigError` for a user's config file with the path of one of the package's (``plant/
    cart_pendulum.yaml``): Hydra finds the package's first (``--config-dir`` and ``config_dir=`` put the
    user's folder after ``conf/``), so the user's file would be ignored."""
    folder = Path(folder).resolve()
    if folder == CONF_DIR:
        return
    for path in sorted(folder.rglob("*.yaml")):
        rel = path.relative_to(folder)
        if (CONF_DIR / rel).is_file():
            raise ConfigError(f"{path}: the package has conf/{rel.as_posix()}, which Hydra reads first, so this "
                              f"file would be ignored; give it a name of its own")


def searchpath_override(config_dir) -> str:
    """``hydra.searchpath=[file://<config_dir>]``: a user's config folder added to the search path
    after ``conf/`` (what ``--config-dir`` does on the command line), so its groups and the
    package's are both available. :class:`ConfigError` naming ``config_dir`` if it is no folder."""
    d = Path(config_dir).expanduser().resolve()
    if not d.is_dir():
        raise ConfigError(f"config_dir: {str(config_dir)!r} is not a folder (a folder of Hydra groups such as "
                          f"scenario/, plant/: docs/own-pendulum.md)")
    check_config_dir(d)  # a file named like one of conf/'s would be shadowed by it
    quoted = str(d).replace("\\", "\\\\").replace("'", "\\'")
    return f"hydra.searchpath=['file://{quoted}']"


def scenario_names(config_dir=None) -> list[str]:
    """Every scenario config, by file name (the package's, and ``config_dir``'s ``scenario/``)."""
    dirs = [CONF_DIR] + ([Path(config_dir).expanduser()] if config_dir is not None else [])
    return sorted({p.stem for d in dirs for p in (d / "scenario").glob("*.yaml")})


def to_plain(cfg: DictConfig) -> dict:
    """Resolved config as plain Python containers (no ``hydra`` key)."""
    out = OmegaConf.to_container(cfg, resolve=True)
    out.pop("hydra", None)
    return out


@functools.cache
def conf_settings(path: str) -> dict:
    """``conf/<path>``, a settings file that is not a Hydra group of the run config, as plain containers."""
    return OmegaConf.to_container(OmegaConf.load(CONF_DIR / path), resolve=True)


def report_settings(name: str) -> dict:
    """``conf/report/<name>.yaml`` as plain containers: the report's grids and rules."""
    return conf_settings(f"report/{name}.yaml")


@functools.cache
def thesis_figures() -> dict[int, str]:
    """Thesis figure number -> the scenario that reproduces it: ``conf/report/thesis.yaml``, each one
    checked against its file's ``scenario.figure`` (a copy with the same number is not a thesis figure)."""
    out = {}
    for fig, name in report_settings("thesis")["figures"].items():
        path = CONF_DIR / "scenario" / f"{name}.yaml"
        if not path.is_file():
            raise ConfigError(f"conf/report/thesis.yaml: figures.{fig}: no scenario {name} in conf/scenario/")
        found = (load_yaml(path).get("scenario") or {}).get("figure")
        if found != fig:
            raise ConfigError(f"conf/report/thesis.yaml: figures.{fig}: {name}'s scenario.figure is {found!r}, not {fig}")
        out[int(fig)] = name
    return dict(sorted(out.items()))
