"""Where a command leaves cores idle: its process tree's CPU seconds sampled every ``--every`` s (Linux
``/proc``), summed per interval over the command and every process it started; prints the wall
seconds, the CPU seconds seen, the idle core-seconds (cores x interval - CPU) in all and in the first
and last ``--edge`` seconds, and with ``--out`` writes a CSV (time, CPU of each interval).

    python scripts/cpu_trace.py [--out trace.csv] -- python -m pipeline.report --cache /tmp/c --out /tmp/r
"""
from __future__ import annotations

import argparse
import os
import subprocess
import time


def _tree_cpu(root: int, hz: int) -> dict[int, float]:
    """CPU seconds (user + system) of ``root`` and of every process descended from it, by pid."""
    parent, cpu = {}, {}
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:  # ended meanwhile
            continue
        parent[int(name)], cpu[int(name)] = int(fields[1]), (int(fields[11]) + int(fields[12])) / hz
    family, grew = {root}, True
    while grew:
        grew = False
        for pid, pp in parent.items():
            if pp in family and pid not in family:
                family.add(pid)
                grew = True
    return {pid: cpu[pid] for pid in family if pid in cpu}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--every", type=float, default=0.25, help="sampling interval, s (default %(default)s)")
    p.add_argument("--edge", type=float, default=4.0, help="the first and last seconds summed apart (default %(default)s)")
    p.add_argument("--out", help="CSV of the samples")
    p.add_argument("command", nargs=argparse.REMAINDER)
    a = p.parse_args()
    command = a.command[1:] if a.command[:1] == ["--"] else a.command
    if not command:
        p.error("a command to trace, after --")
    hz, cores = os.sysconf("SC_CLK_TCK"), os.cpu_count() or 1
    t0 = time.perf_counter()
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL)
    seen: dict[int, float] = {}
    samples = []  # (time, CPU seconds in the interval before it)
    while proc.poll() is None:
        time.sleep(a.every)
        now = _tree_cpu(proc.pid, hz)
        samples.append((time.perf_counter() - t0, sum(c - seen.get(pid, 0.0) for pid, c in now.items())))
        seen.update(now)
    wall = time.perf_counter() - t0
    idle = {"all": 0.0, "first": 0.0, "last": 0.0}
    last = 0.0
    for t, c in samples:
        gap = max(cores * (t - last) - c, 0.0)
        idle["all"] += gap
        idle["first"] += gap if t <= a.edge else 0.0
        idle["last"] += gap if t > wall - a.edge else 0.0
        last = t
    if a.out:
        with open(a.out, "w") as f:
            f.write("t_s,cpu_s\n" + "".join(f"{t:.3f},{c:.3f}\n" for t, c in samples))
    print(f"exit {proc.returncode}; {wall:.1f} s wall on {cores} cores, {sum(c for _, c in samples):.1f} CPU s seen; idle "
          f"core-s: {idle['all']:.2f} in all, {idle['first']:.2f} in the first {a.edge:g} s, {idle['last']:.2f} "
          f"in the last {a.edge:g} s")


if __name__ == "__main__":
    main()
