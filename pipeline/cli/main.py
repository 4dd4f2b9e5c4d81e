"""``pendulum-repro <command> [arguments]``: every command of the project under one name.

Each subcommand takes exactly the arguments of its ``python -m pipeline.<module>`` form
(Hydra overrides for the Hydra apps, flags for the others) and answers ``--help``.
"""
from __future__ import annotations

import importlib
import os
import sys

#: subcommand -> (module whose ``main`` runs it, one line of help, main takes argv)
COMMANDS = {
    "run": ("pipeline.cli.run", "simulate one configured scenario (Hydra overrides)", False),
    "linearize": ("pipeline.cli.linearize", "linear model, gains and poles of a configured loop", False),
    "run-all": ("pipeline.cli.run_all", "every scenario into outputs/runs/", True),
    "report": ("pipeline.report.__main__", "rebuild every figure, table and verdict into outputs/report/", True),
    "roa": ("pipeline.cli.roa", "region of attraction of a closed loop (Hydra overrides, -m to sweep)", False),
    "robustness": ("pipeline.cli.robustness", "Monte Carlo robustness of a closed loop (Hydra overrides)", False),
    "supply-voltage": ("pipeline.cli.supply_voltage", "smallest motor supply voltage per scenario", True),
    # one command for a sweep's summary.csv, whichever app wrote it (python -m pipeline.sweep: its old
    # name for a run sweep, kept for scripts)
    "collect": ("pipeline.cli.collect", "a finished sweep's summary.csv (run, roa or robustness)", True),
    "bench": ("pipeline.cli.bench", "benchmarks into outputs/bench/bench.json", True),
    "identify": ("pipeline.cli.identify", "fit the plant's friction to a measured free response", True),
    "league": ("pipeline.cli.league", "the controller league's scorecard (conf/league.yaml, --row of your own)", True),
}


def usage() -> str:
    width = max(map(len, COMMANDS))
    lines = ["usage: pendulum-repro <command> [arguments]   (pendulum-repro <command> --help)", "", "commands:"]
    lines += [f"  {name:{width}s}  {help_}" for name, (_, help_, _) in COMMANDS.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    try:
        return _dispatch(sys.argv[1:] if argv is None else list(argv))
    except BrokenPipeError:
        # the reader went away (`pendulum-repro run --help | head`): stop quietly, as a Unix tool does,
        # and keep Python from reporting the pipe again when it flushes stdout at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


def _dispatch(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(usage())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"error: unknown command {name!r}\n{usage()}", file=sys.stderr)
        return 2
    module, _, takes_argv = COMMANDS[name]
    entry = importlib.import_module(module).main
    if takes_argv:
        from pipeline.core.arguments import INVOKED_AS

        INVOKED_AS.append(f"pendulum-repro {name}")  # its usage line names this command
        try:
            return entry(rest) or 0
        finally:
            INVOKED_AS.pop()
    # a Hydra app reads sys.argv itself
    sys.argv = [f"pendulum-repro {name}", *rest]
    return entry() or 0


if __name__ == "__main__":
    sys.exit(main())
