"""Cold and warm `make report` times (see pipeline/report/bench.py) -> outputs/bench/report.json."""
import sys

from pipeline.report.bench import bench_report

if __name__ == "__main__":
    r = bench_report()
    print(f"cold report: {r['report_cold_seconds']:.1f} s ({r['report_cold_cpu_seconds']:.1f} CPU s), "
          f"warm report: {r['report_warm_seconds']:.1f} s ({r['report_warm_cpu_seconds']:.1f} CPU s) "
          f"({r['runs']} runs, {r['cpus']} CPUs, load average before {r['load_average_before']})")
    sys.exit(0 if r["exit_codes"] == [0, 0] else 1)
