"""`make bench` writes its numbers into docs/performance.md's generated block, and only there."""
from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.cli.bench import BEGIN, END, write_performance_doc


def test_the_generated_block_is_replaced_and_the_rest_kept(tmp_path):
    doc = tmp_path / "performance.md"
    doc.write_text(f"# Performance\n\nintro\n\n{BEGIN}\nold numbers\n{END}\n\n## History\n\nkept\n")
    result = {"machine": {"cpus": 2, "python": "3.11"}, "single_run_seconds": 0.0123, "report_cold_seconds": 51.4}
    write_performance_doc(result, doc)
    text = doc.read_text()
    assert "old numbers" not in text and "intro" in text and "## History\n\nkept" in text
    assert "| 0.0123 s |" in text and "| 51.4 s |" in text
    assert text.count(BEGIN) == 1 and text.count(END) == 1
    write_performance_doc({**result, "single_run_seconds": 0.02}, doc)  # again: still one block
    assert doc.read_text().count(BEGIN) == 1 and "| 0.02 s |" in doc.read_text()


def _checkout(root, venv=True):
    """A folder that looks like another checkout: pipeline/report/ and (venv) a .venv interpreter."""
    (root / "pipeline" / "report").mkdir(parents=True)
    if venv:
        (root / ".venv" / "bin").mkdir(parents=True)
        (root / ".venv" / "bin" / "python").write_text("")
    return root


@pytest.mark.parametrize("case, message", [
    ("missing", "is not a folder"), ("not_project", "is not a checkout of the project"),
    ("no_venv", "has no .venv"), ("this", "is this checkout")])
def test_a_bad_against_is_refused_by_name_and_nothing_is_written(tmp_path, case, message, capsys):
    from pipeline.cli.bench import ROOT, main

    target = {"missing": tmp_path / "nope", "not_project": tmp_path, "this": ROOT,
              "no_venv": _checkout(tmp_path / "other", venv=False)}[case]
    out = tmp_path / "out" / "against.json"
    assert main(["--against", str(target), "--out", str(out), "--no-doc"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --against:") and message in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_the_rounds_alternate_and_the_ratios_are_this_over_the_baseline(tmp_path):
    """Scripted timings: the order swaps each round (this first in round 1), and the summary is
    median 1.5, geometric mean (1.5 * 1.2 * 2.0) ** (1/3), range 1.2-2.0 of the wall ratios."""
    from pipeline.cli.bench_against import BEGIN, END, against, write_doc

    here, base = _checkout(tmp_path / "here"), _checkout(tmp_path / "base")
    script = {(1, "here"): (30.0, 60.0), (1, "base"): (20.0, 40.0), (2, "base"): (25.0, 50.0),
              (2, "here"): (30.0, 55.0), (3, "here"): (40.0, 80.0), (3, "base"): (20.0, 40.0)}
    calls = []

    def timed(cmd, cwd):
        assert cmd[1:3] == ["-m", "pipeline.report"] and "--cache" in cmd and "--out" in cmd
        calls.append(Path(cwd).name)
        wall, cpu = script[(1 + (len(calls) - 1) // 2, Path(cwd).name)]
        return wall, cpu, 0, ["done"]

    result = against(here, base, 3, timed, progress=lambda line: None)
    assert calls == ["here", "base", "base", "here", "here", "base"]
    assert [r["wall_ratio"] for r in result["rounds"]] == pytest.approx([1.5, 1.2, 2.0])
    assert [r["cpu_ratio"] for r in result["rounds"]] == pytest.approx([1.5, 1.1, 2.0])
    assert result["wall_ratio_median"] == pytest.approx(1.5)
    assert result["wall_ratio_geomean"] == pytest.approx(3.6 ** (1 / 3))
    assert (result["wall_ratio_min"], result["wall_ratio_max"]) == pytest.approx((1.2, 2.0))
    assert result["exit_codes"] == [0]
    doc = tmp_path / "performance.md"
    doc.write_text(f"# Performance\n\n{BEGIN}\nstale numbers\n{END}\n\nkept\n")
    write_doc(result, doc, 2)
    write_doc(result, doc, 2)
    text = doc.read_text()
    assert text.count(BEGIN) == 1 and "stale numbers" not in text and text.endswith("kept\n")
    assert "| 2 | baseline | 25.0 s, 50.0 | 30.0 s, 55.0 | 1.20 | 1.10 |" in text
    assert "median 1.50, geometric mean 1.53, range 1.20-2.00" in text
