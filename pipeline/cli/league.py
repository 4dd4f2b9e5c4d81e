"""``pendulum-repro league [--rows LABEL ...] [--row LABEL=OVERRIDES ...] [--config-dir DIR] [--out DIR]
[overrides]``: the controller league's scorecard (:mod:`pipeline.analysis.league`) into
``outputs/analysis/league/``: ``scorecard.csv``, ``scorecard.json``, ``scorecard.png``/``.svg``.

Overrides ``league.<key>=...`` change the league's settings (``conf/league.yaml``); any other
``key=value`` applies to every row's runs (e.g. ``plant=cart_pendulum_table1``).

``-m`` (multirun): the other overrides are a Hydra sweep (``controller=lqr,lqg plant=a,b``, its
grammar and its basic sweeper's jobs), one row per job, labelled by the job's swept values; each job's
row goes into ``<out>/jobs/<n>/row.json`` as it is measured, then the scorecard of every job is
written. ``--collect DIR``: that scorecard again from the job files under ``DIR`` (a sweep cut short,
or jobs measured elsewhere).
"""
from __future__ import annotations

import sys
from pathlib import Path

from pipeline.cli.common import refused, sweep_jobs
from pipeline.core import interrupt
from pipeline.core.arguments import ArgumentParser, path_arg
from pipeline.core.io import writable_dir, write_atomic, write_failure, write_json
from pipeline.core.validation import ConfigError

OUT = Path("outputs/analysis/league")
#: the files a scorecard writes into --out
SUFFIXES = (".csv", ".json", ".png", ".svg")


def sweep_rows(overrides: list[str]) -> dict[str, list[str]]:
    """One row per job of Hydra's basic sweeper over ``overrides`` (``key=a,b``, ``choice(..)``,
    ``range(..)``): label (the job's swept ``key=value``s) -> the job's overrides."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        parsed = OverridesParser.create().parse_overrides(list(overrides))
        swept = {o.get_key_element() for o in parsed if o.is_sweep_override()}
        jobs = sweep_jobs(list(overrides))
    except Exception as exc:  # noqa: BLE001 - Hydra's grammar errors (OverrideParseException, HydraException)
        raise ConfigError(f"-m: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
    if not swept:
        raise ConfigError("-m: no sweep among the overrides (e.g. controller=lqr,lqg)")
    return {" ".join(o for o in job if o.split("=", 1)[0] in swept): job for job in jobs}


def collect_jobs(root: Path):
    """The scorecard of the job rows under ``root`` (``jobs/<n>/row.json``, in job order)."""
    import json

    import pandas as pd

    files = sorted((root / "jobs").glob("*/row.json"), key=lambda f: (len(f.parent.name), f.parent.name))
    if not files:
        raise ConfigError(f"--collect {root}: no job rows (jobs/<n>/row.json) under it")
    rows = []
    for f in files:
        try:
            rows.append(json.loads(f.read_text()))
        except (OSError, ValueError) as exc:
            raise ConfigError(f"--collect: {f} is not a job row ({type(exc).__name__})") from None
        if not isinstance(rows[-1], dict) or "row" not in rows[-1]:
            raise ConfigError(f"--collect: {f} is not a job row (no 'row')")
    return pd.DataFrame(rows).fillna(value=float("nan"))


def _user_rows(specs: list[str]) -> dict[str, list[str]]:
    """``--row LABEL=key=value[,key=value ...]`` -> label: overrides."""
    out = {}
    for spec in specs:
        label, sep, rest = spec.partition("=")
        overrides = [o for o in rest.split(",") if o]
        if not (sep and label.strip() and overrides and all("=" in o for o in overrides)):
            raise ConfigError(f"--row {spec!r}: LABEL=key=value[,key=value ...], e.g. "
                              f"--row 'mine=controller=pole_placement'")
        out[label.strip()] = overrides
    return out


@interrupt.command("nothing written")
def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(prog="python -m pipeline.cli.league",
                        description="The controller league: one scorecard of every row of conf/league.yaml "
                                    "(league.rows) and of any --row, each column measured the same way "
                                    "(docs/league.md); a table (CSV, JSON) and a bar chart into --out.")
    ap.add_argument("--rows", nargs="+", default=None, metavar="LABEL",
                    help="only these rows of league.rows (default: all)")
    ap.add_argument("--row", action="append", default=[], metavar="LABEL=OVERRIDES",
                    help="a row of your own: its label and its runs' overrides, comma-separated, "
                         "e.g. 'mine=controller=pole_placement' (repeatable)")
    ap.add_argument("--config-dir", type=path_arg, default=None, metavar="DIR",
                    help="a config folder of your own (its controller/*.yaml): docs/extending.md")
    ap.add_argument("--out", type=path_arg, default=OUT, metavar="DIR",
                    help="folder of scorecard.csv, .json, .png, .svg (default %(default)s)")
    ap.add_argument("-m", "--multirun", action="store_true",
                    help="the overrides are a Hydra sweep (controller=lqr,lqg): one row per job")
    ap.add_argument("--collect", type=path_arg, default=None, metavar="DIR",
                    help="the scorecard of the job rows a -m sweep wrote into DIR (DIR/jobs/<n>/row.json)")
    ap.add_argument("overrides", nargs="*", help="league.<key>=... or overrides of every row's runs")
    a = ap.parse_args(argv)
    if a.collect is not None:
        return _collect(a.collect)
    rows = [n for n in (a.rows or []) if "=" not in n]
    a.overrides = [n for n in (a.rows or []) if "=" in n] + a.overrides
    try:
        from pipeline.analysis.league import rows as league_rows
        from pipeline.analysis.league import scorecard
        from pipeline.setup.config import compose, searchpath_override

        search = [searchpath_override(a.config_dir)] if a.config_dir is not None else []
        settings = [o for o in a.overrides if o.lstrip("+~").startswith("league.")]
        runs = [o for o in a.overrides if o not in settings]
        league = compose(settings, config_name="league").league
        if a.multirun:
            if a.rows or a.row:
                raise ConfigError("-m: the rows are the sweep's jobs; --rows and --row do not combine with it")
            return _multirun(league, sweep_rows(runs), search, a.out)
        table = dict(league_rows(league))
        mine = _user_rows(a.row)
        clash = sorted(set(mine) & set(table))
        if clash:
            raise ConfigError(f"--row {clash[0]}: league.rows already has a row of that label")
        table.update(mine)
        only = (rows or list(league_rows(league))) + list(mine)
        league = {**league, "rows": {k: [*v, *runs] for k, v in table.items()}}
        _refuse_earlier(a.out)
        card = scorecard(league, search, only)
    except Exception as exc:  # noqa: BLE001 - bad input (a ConfigError) or a bug, each said in one line
        return refused(exc)
    return _write(card, a.out)


def _refuse_earlier(out: Path, jobs: bool = False) -> None:
    writable_dir(out, "--out")
    earlier = [out / f"scorecard{ext}" for ext in SUFFIXES if (out / f"scorecard{ext}").exists()]
    if jobs and (out / "jobs").exists():
        earlier.append(out / "jobs")
    if earlier:
        raise ConfigError(f"--out: {earlier[0]} exists; move it away or give another --out (nothing is "
                          f"overwritten)")


def _multirun(league, jobs: dict[str, list[str]], search: list[str], out: Path) -> int:
    """Every job of the sweep a row: measured, written to ``jobs/<n>/row.json``, then the scorecard."""
    from pipeline.analysis.league import parts, score_row

    league = {**league, "rows": jobs}
    try:
        _refuse_earlier(out, jobs=True)
        for label in jobs:
            parts(league, label)
    except Exception as exc:  # noqa: BLE001 - as main's
        return refused(exc)
    for n, (label, overrides) in enumerate(jobs.items()):
        try:
            row = {"row": label, "overrides": " ".join(overrides), **score_row(overrides, league, search, label)}
        except Exception as exc:  # noqa: BLE001 - bad input of this job: the jobs before it are kept
            return refused(exc)
        try:
            write_json(out / "jobs" / str(n) / "row.json", row)
        except OSError as exc:
            print(f"error: --out: {write_failure(out, exc)}", file=sys.stderr)
            return 2
        print(f"job {n}: {label}", file=sys.stderr, flush=True)
    return _collect(out)


def _collect(root: Path) -> int:
    try:
        card = collect_jobs(root)
        _refuse_earlier(root)
    except Exception as exc:  # noqa: BLE001 - as main's
        return refused(exc)
    return _write(card, root)


def _write(card, out: Path) -> int:
    try:
        from pipeline.plots.league import bars
        from pipeline.plots.roa import save_figure

        write_atomic(out / "scorecard.csv", card.to_csv(index=False, float_format="%.6g"))
        write_json(out / "scorecard.json", {"rows": card.astype(object).where(card.notna(), None)
                                            .to_dict(orient="records")})
        save_figure(bars(card), out / "scorecard")
    except OSError as exc:
        print(f"error: --out: {write_failure(out, exc)}", file=sys.stderr)
        return 2
    shown = ["row", "roa_fraction", "roa_bounded_fraction", "mc_10", "mc_20", "mc_30", "rms_F", "peak_F", "settling_x",
             "peak_Va", "motor_outcome", "v_min_supply", "rms_theta_deg", "rms_x_err", "delay_margin",
             "hanging_caught_s"]
    print(card[[c for c in shown if c in card]].to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    print(f"-> {out / 'scorecard.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
