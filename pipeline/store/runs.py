"""A configured run, a computation that fills the store with runs of its own, and what a run gives back."""
from __future__ import annotations

import shlex
from collections.abc import Callable
from dataclasses import dataclass, field

import pandas as pd


@dataclass(frozen=True)
class Run:
    """One configured run: the overrides of ``python -m pipeline.run``."""

    overrides: tuple[str, ...]
    label: str = ""

    def __post_init__(self):
        object.__setattr__(self, "overrides", tuple(self.overrides))

    @property
    def command(self) -> str:
        return "python -m pipeline.run " + " ".join(shlex.quote(o) for o in self.overrides)

    def with_overrides(self, *extra: str, label: str | None = None) -> Run:
        return Run(self.overrides + tuple(extra), self.label if label is None else label)


def scenario_run(name: str, *extra: str, label: str = "") -> Run:
    return Run((f"scenario={name}",) + tuple(extra), label or name)

@dataclass(frozen=True)
class Task:
    """A computation that fills the cache with runs of its own (e.g. a bisection, whose next run
    depends on the last): executed in the same process pool as the runs, ``fn(cache_dir, *args)``
    (a picklable module-level function returning one line for the progress). ``cost`` is its
    rough CPU seconds, used only to start long tasks first."""

    label: str
    cost: float
    fn: Callable[..., str]
    args: tuple = ()


@dataclass
class RunResult:
    run: Run
    key: str | None = None
    config_hash: str | None = None
    config: dict | None = None
    trajectory: pd.DataFrame | None = None
    metrics: dict = field(default_factory=dict)
    #: sha256 of the entry's manifest (so of its whole content): what a figure's stamp is keyed on
    digest: str | None = None
    cached: bool = False
    seconds: float = 0.0
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def outcome(self) -> str:
        return "error" if self.error else self.metrics.get("outcome", "?")

