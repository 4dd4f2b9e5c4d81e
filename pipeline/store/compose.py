"""A run's config, composed exactly as ``python -m pipeline.run <overrides>`` composes it, fast
(and an analysis's: ``config_name`` ``roa``, ``robustness``, ... as its command composes it).

Composition is Hydra's own, split the way Hydra splits it: the group choices (``scenario=``,
``plant=``, ...) build the defaults list and are composed once per distinct set, then the value
overrides are applied to a copy: parsed by Hydra's public overrides parser and set with
``OmegaConf.update`` under Hydra's command-line rules (:func:`_apply`) -- the result equals
``pipeline.setup.config.compose`` (a test checks this) at a fraction of the cost. Both the group
compositions and the resolved configs are kept in the process and, once a run store names its
directory (:func:`use_cache_dir`), on disk behind a checksum, keyed by
:func:`~pipeline.store.keys.conf_version`, which keeps a no-change report fast.
"""
from __future__ import annotations

import copy
import functools
import json
from collections.abc import Iterable
from pathlib import Path

from omegaconf import DictConfig, OmegaConf, open_dict

from pipeline.core.io import write_atomic
from pipeline.setup.config import CONF_DIR, compose, to_plain
from pipeline.store.entries import error_line, warn
from pipeline.store.keys import FORMAT, code_version, conf_version, sha

#: config groups of conf/ (an override of one of these changes the defaults list)
GROUPS = frozenset(p.name for p in CONF_DIR.iterdir() if p.is_dir()) | {"hydra"}


#: where compositions are kept on disk (:func:`use_cache_dir`, the run store's); None: in this process
#: only, so a command without a run store (``pendulum-repro identify``, ``league``) writes nothing
_COMPOSE: dict = {"dir": None}


def use_cache_dir(cache_dir: Path) -> None:
    """Keep compositions under ``cache_dir/compose`` (with the runs they belong to)."""
    new = Path(cache_dir) / "compose"
    if new != _COMPOSE["dir"]:
        _PLAIN.flush()
        _COMPOSE["dir"] = new
        _PLAIN.table = None
        _group_config.cache_clear()



def _sealed(text: str) -> str:
    """``text`` behind a first line holding its sha256 (see :func:`_unseal`)."""
    return f"# sha256:{sha(text)}\n{text}"


def _unseal(sealed: str) -> str:
    """The text :func:`_sealed` wrapped; ``ValueError`` if it was truncated or altered."""
    head, _, text = sealed.partition("\n")
    if head != f"# sha256:{sha(text)}":
        raise ValueError("failed its checksum")
    return text


@functools.cache
def _group_config(group_overrides: tuple[str, ...], config_name: str = "config") -> DictConfig:
    """Hydra's composition of ``conf/<config_name>.yaml`` under the group choices, kept on disk
    (unresolved YAML behind its checksum) keyed by :func:`conf_version`, so a report whose ``conf/``
    did not change composes nothing."""
    key = sha(FORMAT + conf_version() + json.dumps([config_name, *group_overrides]))[:32]
    path = None if _COMPOSE["dir"] is None else _COMPOSE["dir"] / f"{config_name}-{key}.yaml"
    cfg = None
    if path is not None and path.exists():
        try:
            cfg = OmegaConf.create(_unseal(path.read_text()))
        except (OSError, ValueError) as exc:
            warn(f"cache file {path} {error_line(exc)}; recomputed")
    if cfg is None:
        cfg = compose(list(group_overrides), config_name=config_name)
        try:
            if path is not None:
                write_atomic(path, _sealed(OmegaConf.to_yaml(cfg)))
        except OSError:  # a read-only checkout still reports, only slower
            pass
    OmegaConf.set_struct(cfg, True)  # as Hydra leaves it, so unknown keys are rejected alike
    return cfg


def compose_run(overrides: Iterable[str], config_name: str = "config", shared: bool = False) -> DictConfig:
    """The config ``python -m pipeline.run <overrides>`` sees, or with ``config_name`` the one
    ``conf/<config_name>.yaml`` composes to under them (see module docstring). ``shared``: the caller
    only reads it, so overrides that only choose groups return the process's kept composition."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_overrides(list(overrides))
    if any(o.key_or_group.split(".")[0] == "hydra" for o in parsed):
        # hydra.searchpath: a user's folder can bring groups conf/ does not have, and conf_version does
        # not cover it (no memo): Hydra composes it all
        return compose([o.input_line for o in parsed], config_name=config_name)
    groups = tuple(o.input_line for o in parsed if o.key_or_group.split("/")[0] in GROUPS)
    values = [o for o in parsed if o.key_or_group.split("/")[0] not in GROUPS]
    if shared and not values:  # read only (resolved_config): the group composition itself, no copy
        return _group_config(groups, config_name)
    cfg = copy.deepcopy(_group_config(groups, config_name))
    for o in values:
        _apply(cfg, o)
    return cfg


def _apply(cfg: DictConfig, o) -> None:
    """One value override, with the semantics of Hydra's command line (hydra-core 1.3,
    ``ConfigLoaderImpl._apply_overrides_to_config``, re-stated here on public API):
    ``key=v`` must exist (struct mode), ``+key=v`` must not (unless a dict/list merge),
    ``++key=v`` either way, ``~key[=v]`` deletes."""
    from hydra.errors import ConfigCompositionException
    from omegaconf.errors import ConfigAttributeError, ConfigKeyError, OmegaConfBaseException

    key, value = o.key_or_group, o.value()
    try:
        if o.is_delete():
            current = OmegaConf.select(cfg, key, throw_on_missing=False)
            if current is None:
                raise ConfigCompositionException(f"Could not delete from config. '{key}' does not exist.")
            if value is not None and value != current:
                raise ConfigCompositionException(
                    f"Could not delete from config. The value of '{key}' is {current} and not {value}.")
            parent, _, leaf = key.rpartition(".")
            with open_dict(cfg):
                node = OmegaConf.select(cfg, parent) if parent else cfg
                del node[leaf]
        elif o.is_add():
            if OmegaConf.select(cfg, key, throw_on_missing=False) is None or isinstance(value, (dict, list)):
                OmegaConf.update(cfg, key, value, merge=True, force_add=True)
            else:
                raise ConfigCompositionException(
                    f"Could not append to config. An item is already at '{key}'.")
        elif o.is_force_add():
            OmegaConf.update(cfg, key, value, merge=True, force_add=True)
        else:
            try:
                OmegaConf.update(cfg, key, value, merge=True)
            except (ConfigAttributeError, ConfigKeyError) as ex:
                raise ConfigCompositionException(
                    f"Could not override '{key}'.\nTo append to your config use +{o.input_line}") from ex
    except OmegaConfBaseException as ex:
        raise ConfigCompositionException(f"Error merging override {o.input_line}") from ex


class _PlainConfigs:
    """Resolved configs by overrides, kept on disk (behind a checksum) per :func:`conf_version`
    and :func:`code_version` (the resolvers are code): a no-change report composes nothing."""

    def __init__(self):
        self.table: dict[str, dict] | None = None
        self.dirty = False

    @property
    def path(self) -> Path | None:
        if _COMPOSE["dir"] is None:
            return None
        return _COMPOSE["dir"] / f"resolved-{sha(conf_version() + code_version())[:32]}.json"

    def get(self, overrides: tuple[str, ...], config_name: str = "config") -> dict:
        if self.table is None:
            self.table = {}
            path = self.path
            if path is not None and path.exists():
                try:
                    self.table = json.loads(_unseal(path.read_text()))
                except (OSError, ValueError) as exc:
                    warn(f"cache file {path} {error_line(exc)}; recomputed")
        key = json.dumps(list(overrides) if config_name == "config" else {config_name: list(overrides)})
        if key not in self.table:
            self.table[key] = to_plain(compose_run(overrides, config_name, shared=True))
            self.dirty = True
        return copy.deepcopy(self.table[key])

    def flush(self) -> None:
        if self.dirty and self.table is not None and self.path is not None:
            try:
                write_atomic(self.path, _sealed(json.dumps(self.table, sort_keys=True)))
            except OSError:
                pass
            self.dirty = False


_PLAIN = _PlainConfigs()


def resolved_config(overrides: Iterable[str], config_name: str = "config") -> dict:
    """``to_plain(compose_run(overrides, config_name))``, memoized on disk."""
    return _PLAIN.get(tuple(overrides), config_name)



def flush_configs() -> None:
    """Write the resolved configs composed since the last flush to disk."""
    _PLAIN.flush()


def yaml_of(plain: dict) -> str:
    """``OmegaConf.to_yaml(OmegaConf.create(plain))`` for a resolved config of plain containers, the
    same text without building the DictConfig first (a third of the CPU time; the report writes one
    per run): the container ``to_yaml`` dumps is ``plain`` itself, through OmegaConf's own dumper's
    representers on libyaml's emitter where PyYAML has it (a quarter of the pure-Python emitter's CPU;
    the text the same, tests/test_report.py)."""
    import yaml

    dumper = _dumper()
    if dumper is None:  # another omegaconf: its public path
        return OmegaConf.to_yaml(OmegaConf.create(plain))
    return yaml.dump(plain, default_flow_style=False, allow_unicode=True, sort_keys=False, Dumper=dumper)


@functools.cache
def _dumper():
    """OmegaConf's YAML dumper (the pinned omegaconf's, constraints.txt), on PyYAML's ``CDumper`` where
    PyYAML was built with libyaml; None where omegaconf has no such dumper."""
    import yaml

    try:
        from omegaconf._utils import get_omega_conf_dumper
    except ImportError:
        return None
    ours = get_omega_conf_dumper()
    if not getattr(yaml, "__with_libyaml__", False):
        return ours

    class OmegaConfCDumper(yaml.CDumper):
        pass

    for kind, represent in ours.yaml_representers.items():
        OmegaConfCDumper.add_representer(kind, represent)
    return OmegaConfCDumper
