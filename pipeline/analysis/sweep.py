"""A Hydra multirun of ``pipeline.cli.run`` as one table: ``python -m pipeline.sweep <multirun dir>``.

Each job directory holds ``overrides.yaml`` and ``metrics.json`` (written by
:mod:`pipeline.cli.run`); :func:`collect` makes one row per job -- the job's
overrides as columns (``controller.c1``), then every scalar metric, nested
keys joined with ``.`` (``final_state.x``). Per-segment lists are left out.
The CLI writes ``summary.csv`` next to the jobs.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from pipeline.core.io import read_summary


def _flat(d: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flat(v, key + "."))
        elif not isinstance(v, list):
            out[key] = v
    return out


def _value(text: str):
    try:
        return yaml.safe_load(text)
    except (yaml.YAMLError, ValueError):  # ValueError: an integer beyond Python's 4300 digits
        return text


def collect(root: Path) -> pd.DataFrame:
    """One row per job under ``root`` (any depth) that wrote a ``metrics.json``.

    Hidden directories (a job's ``.partial-*`` staging directory) are skipped.
    """
    rows = []
    for path in sorted(Path(root).glob("**/metrics.json"), key=lambda p: (len(p.parts), str(p))):
        if any(part.startswith(".") for part in path.relative_to(root).parts):
            continue  # a staging directory: a run not (yet) complete
        row: dict[str, Any] = {"job": str(path.parent.relative_to(root))}
        try:
            metrics = read_summary(path, ("outcome",))
            over = path.parent / "overrides.yaml"
            items = (yaml.safe_load(over.read_text()) or []) if over.is_file() else []
            if not isinstance(items, list):
                raise ValueError("overrides.yaml is not a list of overrides")
        except (ValueError, OSError, yaml.YAMLError) as exc:  # a damaged job: say so, keep the others
            print(f"sweep: {path.parent}: left out: {str(exc).splitlines()[0]}", file=sys.stderr, flush=True)
            continue
        for item in items:
            key, _, value = str(item).partition("=")
            row[key.lstrip("+~")] = _value(value)
        for k, v in _flat(metrics).items():
            # a metric that repeats an override (controller.c1) must agree; if not, keep both
            row[k if k not in row or row[k] == v else f"metrics.{k}"] = v
        rows.append(row)
    table = pd.DataFrame(rows)
    if "job" in table and table["job"].str.isdigit().all():
        table = table.sort_values("job", key=lambda s: s.astype(int)).reset_index(drop=True)
    return table
