"""What a stored run or memo is keyed on: the sha256 of its resolved config plus the code, the pins
and the Python version it depends on (docs/cache.md).

A run's key is :func:`config_hash` of its resolved config (which holds every ``conf/`` default it
uses) plus :func:`code_version` (the simulation code, the pinned dependencies, the Python version and
the entry format), so a run is simulated again only when something it depends on changed. A memo is
keyed on its kind, its full payload and :func:`science_version` (every module of ``pipeline/`` that
computes, ``conf/``, the pins, Python).
"""
from __future__ import annotations

import functools
import hashlib
import json
import platform
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import pandas as pd

from pipeline.setup.config import CONF_DIR

ROOT = Path(__file__).resolve().parents[2]
#: the layout of entries and memos (part of every key: a new layout never reads an old one)
FORMAT = "2"
#: the interpreter (part of every key: results are not assumed equal across Python versions)
PYTHON = f"{sys.implementation.name}-{platform.python_version()}"


def sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


@functools.cache
def conf_version() -> str:
    """sha256 over every file of ``conf/`` and Hydra's version: what a composition depends on."""
    import hydra

    h = hashlib.sha256(hydra.__version__.encode())
    for p in sorted(CONF_DIR.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(CONF_DIR)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def _hash_sources(h, files: Iterable[Path]) -> None:
    for p in files:
        if p.exists():
            h.update(str(p.relative_to(ROOT)).encode() + b"\0" + p.read_bytes() + b"\0")


def _modules(exclude: Callable[[tuple[str, ...]], bool]) -> list[Path]:
    pkg = ROOT / "pipeline"
    return sorted(p for p in pkg.rglob("*.py") if not exclude(p.relative_to(pkg).parts))


#: the layers a run's result depends on (pipeline/core, model, sim, setup): the code of its entry
RUN_LAYERS = ("core", "model", "sim", "setup")
#: modules that only draw or lay out results and compute nothing a memo stores: editing them
#: leaves the memos valid (a figure still re-draws: its stamp holds :func:`report_version`)
PRESENTATION = frozenset({("report", "figures.py"), ("report", "render.py"), ("report", "numbers.py"),
                          ("report", "effort.py"), ("report", "animations.py")})
#: packages that store no memo: the drawing, and the figure regression's tooling (pipeline/testing)
NO_MEMO_PACKAGES = ("plots", "testing")


def _presentation(parts: tuple[str, ...]) -> bool:
    return tuple(parts) in PRESENTATION or parts[0] in NO_MEMO_PACKAGES


@functools.cache
def code_version() -> str:
    """sha256 over the simulation code (the layers of :data:`RUN_LAYERS`), ``constraints.txt``
    (the pinned stack), the Python version and the entry :data:`FORMAT`: what a run's entry
    depends on besides its resolved config. Analyses, plots and the report only read runs, so
    editing them re-computes or re-renders without re-simulating."""
    h = hashlib.sha256(f"{FORMAT}\0{PYTHON}\0".encode())
    _hash_sources(h, _modules(lambda parts: parts[0] not in RUN_LAYERS) + [ROOT / "constraints.txt"])
    return h.hexdigest()


@functools.cache
def science_version() -> str:
    """What a memo depends on besides its payload: every module of ``pipeline/`` that computes
    (``pipeline/report/`` included -- its bisections and analyses -- all but :data:`PRESENTATION`),
    ``constraints.txt``, the Python version, and :func:`conf_version` (every file of ``conf/``:
    e.g. ``Beq`` in ``conf/plant/cart_pendulum.yaml`` changes every region of attraction)."""
    h = hashlib.sha256(f"{FORMAT}\0{PYTHON}\0{conf_version()}\0".encode())
    _hash_sources(h, _modules(_presentation) + [ROOT / "constraints.txt"])
    return h.hexdigest()


@functools.cache
def report_version() -> str:
    """:func:`code_version` plus the report package and the plots (what a rendered figure depends on
    besides its data)."""
    h = hashlib.sha256(code_version().encode())
    for p in sorted([*(ROOT / "pipeline" / "report").rglob("*.py"), *(ROOT / "pipeline" / "plots").rglob("*.py")]):
        h.update(str(p.relative_to(ROOT)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def data_hash(obj: Any) -> str:
    """sha256 of JSON-able data that may hold DataFrames (hashed by content)."""
    def default(o):
        if isinstance(o, pd.DataFrame):
            return "df:" + str(int(pd.util.hash_pandas_object(o, index=True).sum())) + ":" + ",".join(o.columns)
        return str(o)
    return sha(json.dumps(obj, sort_keys=True, default=default))


def config_hash(plain: dict) -> str:
    """sha256 of a resolved config (canonical JSON)."""
    return sha(json.dumps(plain, sort_keys=True, default=str))

