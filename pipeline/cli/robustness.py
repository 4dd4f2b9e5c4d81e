"""``python -m pipeline.robustness [overrides]`` (``-m`` to sweep): Monte Carlo robustness of the
configured scenario and controller (:mod:`pipeline.analysis.robustness`) into Hydra's run directory
(``outputs/analysis/robustness/<study>/<scenario>/<plant>/<actuator>/<controller>/``): ``runs.csv``,
``summary.json`` and ``distributions.png``/``.svg``; after a multirun, :class:`SummaryCallback`
writes ``summary.csv`` and the comparison figure ``robustness.png``/``.svg`` into the sweep directory.
"""
from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd
from omegaconf import DictConfig

from pipeline.analysis.robustness import merge_shards, study
from pipeline.cli import cases as shared
from pipeline.cli.cases import Analysis, case_key, hydra_label
from pipeline.cli.common import announce, budget_note, hydra_command, shown, write_config
from pipeline.core.io import read_case_summary, read_table, write_atomic, write_case_summary
from pipeline.plots.roa import save_figure
from pipeline.plots.robustness import figure

SHARD_FLOAT = "%.17g"  # a shard's runs.csv round-trips exactly, so the merge equals the unsharded study


def _read_case(d: Path) -> tuple[pd.DataFrame, dict]:
    """A case's runs and summary; ``ValueError`` naming the file if one cannot be what the
    command wrote. pandas' default parser reads SHARD_FLOAT's 17 digits back to the same doubles."""
    summ = read_case_summary(d, ("n",))
    rows = summ["shard"]["runs"][1] - summ["shard"]["runs"][0] if isinstance(summ.get("shard"), dict) else summ["n"]
    return read_table(d / "runs.csv", ["run", "outcome", "success"], rows), summ


def cases(root: Path) -> dict[Path, tuple[pd.DataFrame, dict, bool]]:
    """Every complete case under ``root``: directory -> ``(runs table, summary, merged)``, the shards
    of a case (``robustness.shards``) merged (:func:`pipeline.analysis.robustness.merge_shards`)."""
    return shared.cases(ROBUSTNESS, root)


def collect(root: Path, found: dict | None = None) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """Every case under ``root`` (shards merged): one summary row per case, the run tables."""
    rows, tables = [], {}
    for d, (table, summ, _) in (cases(root) if found is None else found).items():
        key = case_key(root, d, summ)
        tables[key] = table
        row = {"case": key, "study": summ["study"], "scenario": summ["scenario"],
               "controller": summ["controller"].get("name"), "actuator": summ["actuator"].get("name"),
               "n": summ["n"], "fraction": summ["fraction"], "success_rate": summ["success_rate"],
               "pendulum_up_rate": summ.get("pendulum_up_rate")}
        for col in ("peak_abs_angle_deg", "settling_time_angle", "settling_time_x"):
            for stat in ("q05", "q50", "q95", "max"):
                if col in summ:
                    row[f"{col}_{stat}"] = summ[col][stat]
        rows.append(row)
    return pd.DataFrame(rows), tables


def _write_case(out: Path, table: pd.DataFrame, summary: dict) -> None:
    write_atomic(out / "runs.csv", table.to_csv(index=False, float_format="%.8g"))
    write_case_summary(out, summary)
    save_figure(figure({summary["label"]: table}), out / "distributions")


ROBUSTNESS = Analysis("robustness", "runs.csv", _read_case, merge_shards, _write_case, collect,
                      lambda table, tables: figure(tables, table), "robustness")


def write_summary(root: Path) -> pd.DataFrame:
    """``summary.csv`` and ``robustness.png``/``.svg`` of every case under ``root``; a sharded case also
    gets its merged ``runs.csv``, ``summary.json`` and distributions figure."""
    return shared.write_summary(ROBUSTNESS, root)


class SummaryCallback(shared.SummaryCallback):
    """Hydra callback: after ``python -m pipeline.robustness -m``, the summary of all jobs."""

    write_summary = staticmethod(write_summary)


def task(cfg: DictConfig, out: Path, overrides: list[str]) -> dict:
    table, summary = study(cfg, hydra_label(cfg, "scenario", "actuator", "controller"))
    write_config(out, cfg, overrides)
    sh = summary.get("shard")
    if sh:  # a slice: the rates, quantiles and figure come from the merged shards (write_summary)
        write_atomic(out / "runs.csv", table.to_csv(index=False, float_format=SHARD_FLOAT))
        write_case_summary(out, summary)
        announce(f"robustness {summary['study']} {summary['label']} shard {sh['index']}/{sh['of']}: runs "
              f"{sh['runs'][0]}..{sh['runs'][1] - 1} of {sh['n']}, {int(table['success'].sum())} succeed; "
              f"{summary['seconds']:.1f} s"
              + budget_note(summary, "robustness.max_wall_s") + f" -> {shown(out)}", flush=True)
        return summary
    _write_case(out, table, summary)
    p = summary["peak_abs_angle_deg"]
    announce(f"robustness {summary['study']} {summary['label']}: {100 * summary['success_rate']:.1f} % of "
          f"{summary['n']} succeed; peak |angle| median {p['q50'] if p['q50'] is not None else float('nan'):.2f} deg; "
          f"{summary['seconds']:.1f} s"
              + budget_note(summary, "robustness.max_wall_s") + f" -> {shown(out)}", flush=True)
    return summary


main = hydra_command("robustness", task)


if __name__ == "__main__":
    sys.exit(main())
