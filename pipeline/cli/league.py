"""``pendulum-repro league [--rows LABEL ...] [--row LABEL=OVERRIDES ...] [--config-dir DIR] [--out DIR]
[overrides]``: the controller league's scorecard (:mod:`pipeline.analysis.league`) into
``outputs/analysis/league/``: ``scorecard.csv``, ``scorecard.json``, ``scorecard.png``/``.svg``.

Overrides ``league.<key>=...`` change the league's settings (``conf/league.yaml``); any other
``key=value`` applies to every row's runs (e.g. ``plant=cart_pendulum_table1``).
"""
from __future__ import annotations

import sys
from pathlib import Path

from pipeline.cli.common import refused
from pipeline.core import interrupt
from pipeline.core.arguments import ArgumentParser, path_arg
from pipeline.core.io import writable_dir, write_atomic, write_failure, write_json
from pipeline.core.validation import ConfigError

OUT = Path("outputs/analysis/league")
#: the files a scorecard writes into --out
SUFFIXES = (".csv", ".json", ".png", ".svg")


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
    ap.add_argument("overrides", nargs="*", help="league.<key>=... or overrides of every row's runs")
    a = ap.parse_args(argv)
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
        table = dict(league_rows(league))
        mine = _user_rows(a.row)
        clash = sorted(set(mine) & set(table))
        if clash:
            raise ConfigError(f"--row {clash[0]}: league.rows already has a row of that label")
        table.update(mine)
        only = (rows or list(league_rows(league))) + list(mine)
        league = {**league, "rows": {k: [*v, *runs] for k, v in table.items()}}
        writable_dir(a.out, "--out")
        earlier = [a.out / f"scorecard{ext}" for ext in SUFFIXES if (a.out / f"scorecard{ext}").exists()]
        if earlier:
            raise ConfigError(f"--out: {earlier[0]} exists; move it away or give another --out (nothing is "
                              f"overwritten)")
        card = scorecard(league, search, only)
    except Exception as exc:  # noqa: BLE001 - bad input (a ConfigError) or a bug, each said in one line
        return refused(exc)
    try:
        from pipeline.plots.league import bars
        from pipeline.plots.roa import save_figure

        write_atomic(a.out / "scorecard.csv", card.to_csv(index=False, float_format="%.6g"))
        write_json(a.out / "scorecard.json", {"rows": card.astype(object).where(card.notna(), None)
                                              .to_dict(orient="records")})
        save_figure(bars(card), a.out / "scorecard")
    except OSError as exc:
        print(f"error: --out: {write_failure(a.out, exc)}", file=sys.stderr)
        return 2
    shown = ["row", "roa_fraction", "roa_bounded_fraction", "mc_10", "mc_20", "mc_30", "rms_F", "peak_F", "settling_x",
             "peak_Va", "motor_outcome", "rms_theta_deg", "rms_x_err"]
    print(card[[c for c in shown if c in card]].to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    print(f"-> {a.out / 'scorecard.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
