"""The league's share of a cold report, as a dated block for docs/performance.md.

    make bench-report && python scripts/report_share.py [outputs/bench/report.json]

Reads what ``make bench-report`` wrote (a cold and a warm ``python -m pipeline.report`` in a
temporary folder, numba's cache as it is) and prints: the date, the load average before and after,
the cold report's wall and CPU seconds, and the CPU seconds of the report's first-phase tasks (each
measured in its pool worker) -- all of them, the league's (``league <row> <part>``), and the league's
costliest parts. The tasks are not all of the report's CPU (the runs, the figures, the main
process's tables are not tasks), so the share is given of both.
"""
from __future__ import annotations

import datetime
import json
import sys
from pathlib import Path


def block(bench: dict) -> str:
    tasks = bench["cold_tasks"]
    league = {k: v for k, v in tasks.items() if k.startswith("league ")}
    total, ours = (sum(v["cpu"] for v in t.values()) for t in (tasks, league))
    cpu = bench["report_cold_cpu_seconds"]
    load0, load1 = (", ".join(f"{v:.2f}" for v in bench["machine"][k]) for k in ("load_average_at_start",
                                                                              "load_average_at_end"))
    top = ", ".join(f"{k[7:]} {v['cpu']:.2f} s" for k, v in sorted(league.items(), key=lambda kv: -kv[1]["cpu"])[:5])
    return "\n".join([
        f"Measured {datetime.date.today()} by `make bench-report && python scripts/report_share.py` on "
        f"{bench['cpus']} CPUs (load average at start {load0}, at end {load1}):",
        "",
        "| what | value |", "|---|---|",
        f"| cold report (empty run cache, numba warm), wall | {bench['report_cold_seconds']:.1f} s |",
        f"| the same, CPU of all processes | {cpu:.1f} s |",
        f"| the first phase's tasks, CPU (in their workers) | {total:.1f} s |",
        f"| the league's tasks ({len(league)}), CPU | {ours:.1f} s: {100 * ours / total:.0f} % of the tasks, "
        f"{100 * ours / cpu:.0f} % of the report's CPU |",
        f"| the league's costliest parts, CPU | {top} |",
    ])


if __name__ == "__main__":
    path = Path(sys.argv[1] if len(sys.argv) > 1 else "outputs/bench/report.json")
    print(block(json.loads(path.read_text())))
