"""``conf/`` parsed once per process: a Hydra config source that reads the package's config folder
as Hydra's file source does, keeps each file it parsed and hands Hydra a deep copy on every load
(Hydra edits what it loads: the defaults list, the schema merge) -- what Hydra's own per-composition
cache does, kept across the compositions of a process (the report composes ~100 group sets; the
saving: docs/performance.md).

Public plugin API only (hydra-core 1.3): a :class:`~hydra.plugins.config_source.ConfigSource` of
scheme ``memofile``, and a :class:`~hydra.plugins.search_path_plugin.SearchPathPlugin` that turns the
search path's ``file://<conf/>`` entry into ``memofile://<conf/>``, in place, so the order of the
search path (Hydra's own configs first, a user's ``hydra.searchpath`` folders after) is unchanged.
Both are registered with ``Plugins.instance().register`` by :func:`register` (``compose``
calls it with conf/). A file is keyed by its path and its whole text, so an edited file is parsed again.
"""
from __future__ import annotations

import copy
import functools
import os

from hydra.core.config_search_path import ConfigSearchPath
from hydra.core.object_type import ObjectType
from hydra.plugins.config_source import ConfigLoadError, ConfigResult, ConfigSource
from hydra.plugins.search_path_plugin import SearchPathPlugin
from omegaconf import OmegaConf

SCHEME = "memofile"

#: (real path, file text) -> the config OmegaConf parsed from it, kept for the process
_PARSED: dict[tuple[str, str], object] = {}
#: the folder read through the source (:func:`register`'s: the package's conf/)
_FOLDER: dict[str, str | None] = {"path": None}


class MemoFileConfigSource(ConfigSource):
    """Hydra's ``file://`` source (hydra-core 1.3, ``FileConfigSource``), each file parsed once."""

    @staticmethod
    def scheme() -> str:
        return SCHEME

    def _full_path(self, config_path: str) -> str:
        return os.path.realpath(os.path.join(self.path, config_path))

    def load_config(self, config_path: str) -> ConfigResult:
        full_path = self._full_path(self._normalize_file_name(config_path))
        if not os.path.exists(full_path):
            raise ConfigLoadError(f"Config not found : {full_path}")
        with open(full_path, encoding="utf-8") as f:
            text = f.read()
            key = (full_path, text)
            if key not in _PARSED:
                f.seek(0)  # parsed from the file, so a YAML error names it, as Hydra's does
                _PARSED[key] = OmegaConf.load(f)
        return ConfigResult(config=copy.deepcopy(_PARSED[key]), path=f"{self.scheme()}://{self.path}",
                            provider=self.provider, header=ConfigSource._get_header_dict(text[:512]))

    def available(self) -> bool:
        return self.is_group("")

    def is_group(self, config_path: str) -> bool:
        return os.path.isdir(self._full_path(config_path))

    def is_config(self, config_path: str) -> bool:
        return os.path.isfile(self._full_path(self._normalize_file_name(config_path)))

    def list(self, config_path: str, results_filter: ObjectType | None) -> list[str]:
        files: list[str] = []
        for name in os.listdir(self._full_path(config_path)):
            self._list_add_result(files=files, file_path=os.path.join(config_path, name), file_name=name,
                                  results_filter=results_filter)
        return sorted(set(files))


class MemoConfSearchPath(SearchPathPlugin):
    """The folder :func:`register` names (``file://<folder>``) read through :class:`MemoFileConfigSource`."""

    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        folder = _FOLDER["path"]
        for element in search_path.get_path():
            # initialize_config_dir's entry is the bare folder, Hydra's file scheme implied
            if folder is not None and element.path in (folder, f"file://{folder}"):
                element.path = f"{SCHEME}://{folder}"


@functools.cache
def register(folder: str) -> None:
    """Both plugins registered with Hydra for this process, for ``folder`` (once: the package's conf/)."""
    from hydra.core.plugins import Plugins

    _FOLDER["path"] = folder
    Plugins.instance().register(MemoFileConfigSource)
    Plugins.instance().register(MemoConfSearchPath)
