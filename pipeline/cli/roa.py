"""``python -m pipeline.roa [overrides]`` (``-m`` to sweep): the region of attraction of the
configured closed loop (:mod:`pipeline.analysis.roa`) into Hydra's run directory
(``outputs/analysis/roa/<plant>/<actuator>/<controller>/``): ``roa.csv``, ``roa_line.csv``,
``summary.json`` and ``heatmap.png``/``.svg``. After a multirun, :class:`SummaryCallback`
writes ``summary.csv`` and the side-by-side heatmap of every case into the sweep directory.
"""
from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd
from omegaconf import DictConfig

from pipeline.analysis.roa import merge_shards, region_of_attraction
from pipeline.cli import cases as shared
from pipeline.cli.cases import Analysis, case_key, hydra_label
from pipeline.cli.common import announce, budget_note, hydra_command, shown, write_config
from pipeline.core.io import read_case_summary, read_table, write_atomic, write_case_summary
from pipeline.plots.roa import heatmap, save_figure


def _read_case(d: Path) -> tuple[pd.DataFrame, pd.DataFrame | None, dict]:
    """A case's tables and summary; ``ValueError`` naming the file if one cannot be what the
    command wrote (unparsable, a column of the grid's starts missing, rows not ``n_starts``)."""
    summ = read_case_summary(d, ("axes", "n_starts"))
    grid = read_table(d / "roa.csv", [*(f"{a}0" for a in summ["axes"]), "outcome", "recovered"], summ["n_starts"])
    line = d / "roa_line.csv"
    return grid, read_table(line, ["outcome", "recovered"]) if line.is_file() else None, summ


def cases(root: Path) -> dict[Path, tuple[pd.DataFrame, pd.DataFrame | None, dict, bool]]:
    """Every complete case under ``root``: directory -> ``(grid, line, summary, merged)``, the shards
    of a case (``roa.shards``) merged (:func:`pipeline.analysis.roa.merge_shards`)."""
    return shared.cases(ROA, root)


def collect(root: Path, found: dict | None = None) -> tuple[pd.DataFrame, tuple[dict, dict]]:
    """Every case under ``root`` (shards merged): summary table, and the grids and summaries by case."""
    frames, summaries, rows = {}, {}, []
    for d, (grid, _, summ, _) in (cases(root) if found is None else found).items():
        key = case_key(root, d, summ)
        frames[key] = grid
        summaries[key] = summ
        rows.append({"case": key, "controller": summ["controller"].get("name"),
                     "actuator": summ["actuator"].get("name"), "plant": summ["plant"],
                     "n_starts": summ["n_starts"], "fraction_recovered": summ["fraction_recovered"],
                     "fraction_pendulum_up": summ.get("fraction_pendulum_up"),
                     "largest_recoverable_abs_angle_deg": summ["largest_recoverable_abs_angle_deg"],
                     **{f"n_{k}": v for k, v in summ["outcomes"].items()},
                     "engine": summ["engine"]})  # no seconds: summary.csv is the same for identical runs
    return pd.DataFrame(rows), (frames, summaries)


def _write_case(out: Path, grid: pd.DataFrame, line: pd.DataFrame, summary: dict) -> None:
    write_atomic(out / "roa.csv", grid.to_csv(index=False, float_format="%.8g"))
    write_atomic(out / "roa_line.csv", line.to_csv(index=False, float_format="%.8g"))
    write_case_summary(out, summary)
    save_figure(heatmap({summary["label"]: grid}, {summary["label"]: summary}), out / "heatmap")


ROA = Analysis("roa", "roa.csv", _read_case, merge_shards, _write_case, collect,
               lambda table, by_case: heatmap(*by_case), "heatmap")


def write_summary(root: Path) -> pd.DataFrame:
    """``summary.csv`` and the side-by-side ``heatmap.png``/``.svg`` of every case under ``root``; a
    sharded case also gets its merged ``roa.csv``, ``roa_line.csv``, ``summary.json`` and heatmap."""
    return shared.write_summary(ROA, root)


class SummaryCallback(shared.SummaryCallback):
    """Hydra callback: after ``python -m pipeline.roa -m``, the summary of all jobs."""

    write_summary = staticmethod(write_summary)


def task(cfg: DictConfig, out: Path, overrides: list[str]) -> dict:
    grid, line, summary = region_of_attraction(cfg, hydra_label(cfg, "plant", "actuator", "controller"))
    write_config(out, cfg, overrides)
    sh = summary.get("shard")
    if sh:  # a slice: the figures and the heatmap come from the merged shards (write_summary)
        write_atomic(out / "roa.csv", grid.to_csv(index=False, float_format="%.8g"))
        write_atomic(out / "roa_line.csv", line.to_csv(index=False, float_format="%.8g"))
        write_case_summary(out, summary)
        announce(f"roa {summary['label']} shard {sh['index']}/{sh['of']}: grid starts {sh['grid'][0]}..{sh['grid'][1] - 1}"
              f" of {sh['n_grid']}, {int(grid['recovered'].sum())} recovered; {summary['n_simulated']} runs "
              f"({summary['engine']}) in {summary['seconds']:.1f} s"
              + budget_note(summary, "roa.max_wall_s") + f" -> {shown(out)}", flush=True)
        return summary
    _write_case(out, grid, line, summary)
    ver = summary.get("verify")
    announce(f"roa {summary['label']}: {100 * summary['fraction_recovered']:.1f} % of {summary['n_starts']} starts "
          f"recovered, |angle0| <= {summary['largest_recoverable_abs_angle_deg']:.1f} deg at rest; "
          f"{summary['n_simulated']} runs ({summary['engine']}) in {summary['seconds']:.1f} s"
          + (f"; the single-run engine ({ver['engine']}) agrees on {ver['outcome_agree']}/{ver['n']}" if ver else "")
          + budget_note(summary, "roa.max_wall_s") + f" -> {shown(out)}", flush=True)
    return summary


main = hydra_command("roa", task)


if __name__ == "__main__":
    sys.exit(main())
