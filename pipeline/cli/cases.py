"""The cases of a sharded analysis command on disk (``roa``, ``robustness``): found under a sweep
directory, their shards merged, summarized into ``summary.csv`` and one figure of every case. Each
command states its own files, merge and figures as an :class:`Analysis`; the walk is written once."""
from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from hydra.experimental.callback import Callback

from pipeline.cli.common import into_run_dir
from pipeline.core.io import write_atomic
from pipeline.plots.roa import save_figure


@dataclass(frozen=True)
class Analysis:
    """What a command writes for one case, and how its cases are read, merged and summarized."""

    name: str                                  # the command (its messages; ``<name>.shards``)
    table: str                                 # the file a complete case holds beside summary.json
    read: Callable[[Path], tuple]              # a case's parts, the summary last; ValueError if damaged
    merge: Callable[[list[tuple]], tuple]      # the shards' parts -> the case's parts
    write_case: Callable[..., None]            # (directory, *parts): a case's files, as the command writes them
    collect: Callable[[Path, dict], tuple]     # (root, cases) -> (summary table, what the figure takes)
    figure: Callable[..., object]              # (summary table, what collect gave) -> the figure of every case
    figure_name: str                           # its file name under the sweep directory


def cases(kind: Analysis, root: Path) -> dict[Path, tuple]:
    """Every complete case under ``root``: directory -> ``(*parts, merged)``. The shards of a case
    (``<case>/shard-<k>-of-<N>/``) are merged into one case (``kind.merge``); a damaged case, or a
    case whose shards do not merge, is reported in one line and left out."""
    root = Path(root)
    whole: dict[Path, tuple] = {}
    shards: dict[Path, list] = {}
    for path in sorted(root.glob("**/summary.json")):
        if any(part.startswith(".") for part in path.relative_to(root).parts):
            continue  # a staging directory: a run not (yet) complete
        if not (path.parent / kind.table).is_file():
            continue
        try:
            parts = kind.read(path.parent)
        except (ValueError, TypeError, IndexError) as exc:
            print(f"{kind.name}: {path.parent}: left out: {exc}", file=sys.stderr, flush=True)
            continue
        summ = parts[-1]
        if summ.get("merged_from"):
            continue  # merged from shards by write_summary: merged again from the shards below
        if "shard" in summ:
            shards.setdefault(path.parent.parent, []).append(parts)
        else:
            whole[path.parent] = (*parts, False)
    for d, ps in shards.items():
        try:
            whole[d] = (*kind.merge(ps), True)
        except (ValueError, KeyError) as exc:
            print(f"{kind.name}: {d}: shards not merged: {exc}", file=sys.stderr, flush=True)
    return dict(sorted(whole.items()))


def write_summary(kind: Analysis, root: Path) -> pd.DataFrame:
    """``summary.csv`` and the figure of every case under ``root``. A sharded case also gets its merged
    files in its own directory (above the shards), as the unsharded run would write them."""
    root = Path(root)
    found = cases(kind, root)  # read once: a damaged case is reported once
    for d, (*parts, merged) in found.items():
        if merged:
            def write(cfg, out, overrides, parts=parts):
                kind.write_case(out, *parts)
            write.__module__ = kind.write_case.__module__  # run.json names the command (collect reads it)
            into_run_dir(write, None, d, [], overwrite=True, key=f"{kind.name}.shards")
    table, figure_data = kind.collect(root, found)
    if not len(table):
        return table
    write_atomic(root / "summary.csv", table.to_csv(index=False, float_format="%.6g"))
    save_figure(kind.figure(table, figure_data), root / kind.figure_name)
    print(f"{kind.name}: summary of {len(table)} case(s) -> {root / 'summary.csv'}", flush=True)
    return table


def case_key(root: Path, d: Path, summary: dict) -> str:
    """A case's name in the summary: its directory under the sweep, or its label when it is the root."""
    return str(d.relative_to(root)) if d != Path(root) else summary["label"]


class SummaryCallback(Callback):
    """Hydra callback: after a multirun of the command, the summary of all its jobs (the command's
    module sets ``write_summary``)."""

    write_summary: Callable[[Path], pd.DataFrame]

    def on_multirun_end(self, config, **kwargs) -> None:
        self.write_summary(Path(config.hydra.sweep.dir))


def hydra_label(cfg, *groups: str) -> str:
    """``plant/actuator/controller`` (the config groups chosen), e.g. ``cart_pendulum/ideal/lqr_recomputed``.

    Outside a Hydra app (tests, the report) the names inside the config stand in.
    """
    try:
        from hydra.core.hydra_config import HydraConfig

        ch = HydraConfig.get().runtime.choices
        return "/".join(str(ch.get(g)) for g in groups)
    except ValueError:  # HydraConfig not set
        return "/".join(str((cfg.get(g) or {}).get("name")) for g in groups)
