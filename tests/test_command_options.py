"""Bad options of the argparse commands (``pipeline.report``, ``pipeline.supply_voltage``): one line
``error: <option> ...``, exit 2, nothing built or written. An output directory under a file used to
end in a ``NotADirectoryError`` traceback (``--out``) or in a report of failed items (``--cache``); a
``--tol`` below the floats' spacing bisected for ever. docs/bad-input.md."""
from __future__ import annotations

import contextlib
import io

import pytest

from pipeline.analysis.supply_voltage import Bracket, bisect
from pipeline.cli import supply_voltage
from pipeline.report import __main__ as report_main


def _run(main, argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    return code, err.getvalue().strip().splitlines()


@pytest.fixture
def a_file(tmp_path):
    f = tmp_path / "a-file"
    f.write_text("not a directory\n")
    return f


@pytest.mark.parametrize("argv, option", [
    (["--out", "{f}/report"], "--out"), (["--cache", "{f}/cache"], "--cache"),
    (["--jobs", "0"], "--jobs"), (["--figure", "fig09", "--out", "{f}/x"], "--out")])
def test_report_refuses_in_one_line_and_writes_nothing(tmp_path, a_file, argv, option):
    argv = [a.format(f=a_file) for a in argv]
    out = tmp_path / "out"
    argv += [] if "--out" in argv else ["--out", str(out)]
    code, lines = _run(report_main.main, [*argv, "--force"] if "--figure" not in argv else argv)
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {option}"), lines
    assert not out.exists() and a_file.read_text() == "not a directory\n"


@pytest.mark.parametrize("argv, option", [
    (["--out", "{f}/sv"], "--out"), (["--jobs", "0"], "--jobs"), (["--lower", "nan"], "--lower"),
    (["--lower", "-5"], "--lower"), (["--tol", "0"], "--tol")])
def test_supply_voltage_refuses_in_one_line_and_writes_nothing(tmp_path, a_file, argv, option):
    out = tmp_path / "sv"
    argv = [a.format(f=a_file) for a in argv]
    argv += [] if "--out" in argv else ["--out", str(out)]
    code, lines = _run(supply_voltage.main, ["--scenarios", "fig09_step_reference", *argv])
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {option}"), lines
    assert not out.exists()


def test_overrides_after_the_scenario_list_are_overrides(tmp_path):
    """``--scenarios fig09 key=value``: argparse's greedy list took the override for a scenario name
    ('unknown scenario'); now it is an override (here one Hydra cannot compose, named in the line)."""
    code, lines = _run(supply_voltage.main, ["--scenarios", "fig09_step_reference", "sim.no_such_key=1",
                                             "--out", str(tmp_path / "sv")])
    assert code == 2 and len(lines) == 1 and "no_such_key" in lines[0] and "unknown scenario" not in lines[0], lines


def test_a_tolerance_below_the_float_spacing_ends():
    """The bracket stops where its midpoint is one of its ends: one fixed boundary, tol 1e-300."""
    boundary = 12.345678901234
    brackets = {0: Bracket(40.0, {"outcome": "ok"})}
    calls = []

    def evaluate(todo):
        calls.append(len(todo))
        assert len(calls) < 200, "the bisection does not end"  # a regression fails, not hangs
        return [{"outcome": "ok" if v >= boundary else "fallen"} for _, v in todo]

    bisect(brackets, evaluate, 1e-300)
    b = brackets[0]
    assert b.lo < boundary <= b.hi and b.hi - b.lo <= 2 * abs(boundary) * 2.0 ** -52
    assert len(calls) < 80  # about log2(40 / spacing) rounds, not for ever
