"""``python -m pipeline.run_all``: every scenario into ``outputs/runs/<scenario>/``.

Each run goes through the same task as ``python -m pipeline.run``; one failing
scenario is reported and the others still run (exit code 1 if any failed). A
scenario's files replace the ones this command wrote there before (``run.json``
lists them; the timestamped run directories next to them are left alone).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from pipeline.cli.common import failure_line, into_run_dir
from pipeline.cli.run import task
from pipeline.core import interrupt
from pipeline.setup.config import compose, scenario_names

OUT = Path("outputs/runs")


@interrupt.command(f"the scenarios that finished are in {OUT}/, the one interrupted is left as it was")
def main(argv: list[str] | None = None) -> int:
    from pipeline.core.arguments import ArgumentParser

    ap = ArgumentParser(prog="python -m pipeline.run_all", description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", help="scenario names (default: every scenario of conf/scenario/)")
    names = ap.parse_args(argv).scenarios or scenario_names()
    unknown = sorted(set(names) - set(scenario_names()))
    if unknown:
        print(f"error: scenarios: unknown {', '.join(unknown)}; scenarios are {', '.join(scenario_names())}",
              file=sys.stderr)
        return 2
    failed = []
    for i, name in enumerate(names, 1):
        t0 = time.perf_counter()
        print(f"[{i}/{len(names)}] ", end="", flush=True)
        try:  # complete or absent, replacing this command's earlier run (docs/runs.md)
            (OUT / name).mkdir(parents=True, exist_ok=True)
            into_run_dir(task, compose([f"scenario={name}"]), OUT / name, [f"scenario={name}"], overwrite=True)
        except Exception as exc:  # noqa: BLE001 - one scenario's failure must not stop the others
            if interrupt.SIGNALLED:  # Ctrl-C, turned into another exception on its way
                raise
            failed.append(name)
            print(f"{name}: FAILED ({failure_line(exc)})")
        print(f"      {time.perf_counter() - t0:.2f} s")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
