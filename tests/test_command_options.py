"""Bad options of the argparse commands (``pipeline.report``, ``pipeline.supply_voltage``): one line
``error: <option> ...``, exit 2, nothing built or written: an output directory under a file
(``--out``, ``--cache``) is refused before anything is built, not met as a traceback or as failed
items, and a ``--tol`` below the floats' spacing, which no bisection reaches, is refused.
docs/bad-input.md."""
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
    """``--scenarios fig09 key=value``: argparse's greedy list would take the override for a scenario
    name ('unknown scenario'); it is an override (here one Hydra cannot compose, named in the line)."""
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


# -- found by the bad-input audit (session 7) ------------------------------------------------------

@pytest.mark.parametrize("argv, words", [
    (["--jobs", "abc"], "argument --jobs: invalid int value: 'abc' (see python -m pipeline.report --help)"),
    (["--nope"], "unrecognized arguments: --nope"),
    (["--figure", "nope"], "--figure: unknown figure 'nope'"),  # on stderr, as every error
    (["--figure", ""], "--figure: unknown figure ''"),           # not read as "every figure"
])
def test_report_options_in_one_line(tmp_path, argv, words):
    """argparse printed its usage line before the error: two lines; the unknown figure went to stdout."""
    from tests.conftest import in_process

    out, cache = tmp_path / "out", tmp_path / "cache"
    proc = in_process("pipeline.report.__main__", *argv, "--out", str(out), "--cache", str(cache))
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], lines
    assert not out.exists() and not cache.exists()


@pytest.mark.parametrize("module, argv, words", [
    ("pipeline.supply_voltage", ["--tol", "abc"], "argument --tol: invalid float value"),
    ("pipeline.supply_voltage", ["--scenarios", "fig09_step_reference", "+t_end=5"],
     "unknown top-level key(s): t_end"),                                       # not ignored: no table built
    ("pipeline.supply_voltage", ["--scenarios", "fig09_step_reference", "sim=5"],
     "sim=5: Config group override must be a string"),                        # named, not "ValueError: ..."
    ("pipeline.supply_voltage", ["--scenarios", "fig09_step_reference", "actuator=ideal"],
     "actuator=ideal: each row's actuator is chosen with --actuators"),      # the option that sets it, named
    ("pipeline.supply_voltage", ["--scenarios", "fig09_step_reference", "scenario=fig10_square_reference"],
     "each row's scenario is chosen with --scenarios"),                       # every row would have run fig10
    ("pipeline.run_all", ["--nope"], "unrecognized arguments: --nope (see python -m pipeline.run_all --help)"),
    ("pipeline.sweep", [], "the following arguments are required: multirun_dir"),
    ("pipeline.sweep", ["{tmp}"], "multirun_dir: no metrics.json under"),     # exit 2 with the reason
    ("pipeline.collect", [], "the following arguments are required: sweep_dir"),
    ("pipeline.testing.golden", ["nope"], "figures: unknown nope"),            # not exit 0 with nothing checked
    ("pipeline.testing.golden", ["--write", "nope"], "figures: unknown nope"),
    ("pipeline.run", ["--cfg", "nope"], "argument --cfg/-c: invalid choice: 'nope'"),  # Hydra's own parser
])
def test_argparse_commands_in_one_line(tmp_path, module, argv, words):
    from tests.conftest import in_process

    out = tmp_path / "sv"
    argv = [a.format(tmp=tmp_path) for a in argv] + (["--out", str(out)] if module == "pipeline.supply_voltage" else [])
    before = sorted(tmp_path.rglob("*"))
    proc = in_process(module, *argv)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], lines
    assert sorted(tmp_path.rglob("*")) == before


@pytest.mark.parametrize("argv, words", [
    (["--repeat", "0"], "--repeat must be an integer >= 1"),       # no run: no best time
    (["--n-jobs", "0"], "--n-jobs must be an integer >= 1"),
    (["--verify", "abc"], "--verify must be 'all' or an integer >= 0"),  # before the benchmarks, not after
    (["--verify", "-3"], "--verify must be 'all' or an integer >= 0"),
    (["--out", "{tmp}"], "is a directory"),                             # before the benchmarks, not at the write
    (["--out", "{f}/bench.json"], "--out: cannot write to"),
])
def test_bench_refuses_its_options_before_it_runs(tmp_path, a_file, argv, words):
    """Refused before the first benchmark, not at its first use or at the end (minutes in)."""
    from pipeline.cli import bench

    code, lines = _run(bench.main, [x.format(tmp=tmp_path, f=a_file) for x in argv] + ["--no-doc"])
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], lines
