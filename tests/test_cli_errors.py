"""What a command says when its command line does not compose, or a signal arrives in an odd place: one line, nothing written."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hydra.errors import MissingConfigException, OverrideParseException

from pipeline.cli.common import composition_line
from tests.conftest import in_process, one_line

ROOT = Path(__file__).resolve().parent.parent

BAD = [
    # (override, words the one line must contain)
    ("scenario=nope", ("scenario/nope", "Available options in 'scenario':", "fig09_step_reference,")),
    ("controller=nope", ("controller/nope", "io_lyapunov")),
    ("+sim.method=LSODA", ("sim.method", "++sim.method=LSODA")),
    ("sim.no_such_key=1", ("sim.no_such_key",)),
    ("sim.t_end=[", ("override 'sim.t_end=['",)),
    # a group set to a number: Hydra's ValueError names no override; the line names it
    ("sim=5", ("sim=5:", "Config group override must be a string", "option names")),
    ("controller=true", ("controller=true:", "option names")),
    # the metrics section is checked while the run is built (was: an internal TypeError after the run)
    ("metrics=4", ("metrics must be a mapping",)),
    ("+metrics.foo=1", ("metrics has unknown key(s): foo",)),
    ("metrics.ref_band_rel=-1", ("metrics.ref_band_rel must be >= 0",)),
    # a key added at the root composes (Hydra's +) but nothing reads it: refused, not a run with the horizon unchanged
    ("+t_end=5", ("unknown top-level key(s): t_end", "sim")),
    ("++foo.bar=1", ("unknown top-level key(s): foo",)),
    # found by the bad-input audit (session 7): Hydra's plain ValueErrors were all "a config group: ..."
    ("sim.t_end=" + "9" * 5000, ("override sim.t_end=999", "(5010 characters)", "4300 digits")),
    ("plant.perturbation.params.x=5", ("plant.perturbation.params.x=5", "invalid literal for int()")),
    ("controller.name=[a]", ("controller.name must be one of",)),  # not an internal TypeError (unhashable)
]


@pytest.mark.parametrize("module, override", [("pipeline.cli.roa", "+line=1"), ("pipeline.cli.robustness", "+n=3")])
def test_the_analyses_refuse_a_stray_root_key_too(tmp_path, module, override):
    out = tmp_path / "new" / "run"
    proc = in_process(module, override, f"hydra.run.dir={out}")
    one_line(proc, f"unknown top-level key(s): {override[1:].split('=')[0]}", module.rsplit(".", 1)[1])
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("override, words", BAD, ids=[b[0][:40] for b in BAD])
def test_a_run_that_does_not_compose_says_so_in_one_line(tmp_path, override, words):
    out = tmp_path / "new" / "run"
    proc = in_process("pipeline.cli.run", "scenario=fig09_step_reference", override, f"hydra.run.dir={out}")
    one_line(proc, *words)
    assert "HYDRA_FULL_ERROR" not in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("mode, run_dir, words", [
    # found by the bad-input audit (session 7): each was "hydra.run.dir: internal: ..."
    ("run", "{tmp}/new/deeper/" + "x" * 300, ("hydra.run.dir: cannot create", "File name too long")),
    ("run", "'${{nope}}'", ("hydra.run.dir: does not resolve: Interpolation key 'nope' not found",)),
    ("sweep", "'${{nope}}'", ("hydra.sweep.dir: does not resolve",)),
], ids=["too-long", "run-interpolation", "sweep-interpolation"])
def test_a_run_directory_that_cannot_be_made_is_one_line(tmp_path, mode, run_dir, words):
    args = ["-m"] if mode == "sweep" else []
    proc = in_process("pipeline.cli.run", *args, "scenario=fig09_step_reference", "sim.t_end=0.1",
                      f"hydra.{mode}.dir={run_dir.format(tmp=tmp_path)}")
    one_line(proc, *words)
    assert not (tmp_path / "new").exists()  # the parents made before the name was refused go too


def test_a_sweep_with_a_job_that_does_not_compose_leaves_nothing(tmp_path):
    new, mine = tmp_path / "new" / "sweep", tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("the user's\n")
    for where in (new, mine):
        proc = in_process("pipeline.cli.run", "-m", "scenario=fig09_step_reference,nope", "sim.t_end=0.1",
                          f"hydra.sweep.dir={where}")
        one_line(proc, "scenario/nope")
    assert not (tmp_path / "new").exists()  # made by the sweep, removed with it
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]  # the user's dir, as it was


def test_the_real_process_exits_2_without_hydras_hint(tmp_path):
    done = subprocess.run([sys.executable, "-m", "pipeline.run", "scenario=nope", f"hydra.run.dir={tmp_path / 'r'}"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("error: In 'config': Could not find 'scenario/nope'")
    assert not (tmp_path / "r").exists()


def test_composition_line_keeps_the_options_and_drops_the_search_path():
    exc = MissingConfigException("In 'config': Could not find 'plant/x'\n\nAvailable options in 'plant':\n"
                                 "\tcart_pendulum\n\ttwo_wheel\nConfig search path:\n\tprovider=main, path=file:///c")
    assert composition_line(exc) == ("In 'config': Could not find 'plant/x'. Available options in 'plant': "
                                     "cart_pendulum, two_wheel")
    assert composition_line(OverrideParseException("a=[", "no viable alternative at input '['")) == (
        "override 'a=[': no viable alternative at input '['.")


# -- a signal that reaches the task as another exception ---------------------------------

SIGNAL_IN_AN_IMPORT = """
    import os, signal, sys
    import pipeline.cli.run as r
    def run_record(cfg):  # the signal lands while an extension module initialises
        try:
            os.kill(os.getpid(), signal.{sig})
        except BaseException:
            raise ImportError("initialization failed") from None
    r.run_record = run_record
    """


@pytest.mark.parametrize("sig, code, message", [("SIGINT", 130, "error: interrupted; nothing written"),
                                                 ("SIGTERM", 143, "")])
def test_a_signal_turned_into_an_import_error_is_still_the_signal(tmp_path, sig, code, message):
    from tests.test_runs import crashing

    out = tmp_path / "new" / "run"
    proc = crashing(tmp_path, SIGNAL_IN_AN_IMPORT.format(sig=sig), "scenario=fig09_step_reference",
                    f"hydra.run.dir={out}")
    assert proc.returncode == code, proc.stderr
    assert proc.stderr.strip() == message and "ImportError" not in proc.stderr
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("mode", ["-m", "hydra.mode=MULTIRUN"])
def test_a_signal_turned_into_an_import_error_in_a_multirun_job_is_the_multirun_s_interrupt(tmp_path, mode):
    # Ctrl-C landing in a lazy import of a multirun's job (seen under load in
    # test_interrupt.py's multirun case): it printed the single run's line and left the sweep behind
    from tests.test_runs import crashing

    sweep = tmp_path / "new" / "sweep"
    proc = crashing(tmp_path, SIGNAL_IN_AN_IMPORT.format(sig="SIGINT"), mode, "scenario=fig09_step_reference",
                    f"hydra.sweep.dir={sweep}")
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == ("error: interrupted; the jobs that finished are kept, "
                                                    "the one interrupted removed"), proc.stderr
    assert "ImportError" not in proc.stderr and "Traceback" not in proc.stderr
    assert not sweep.exists()  # no job finished: nothing of the sweep's is left, multirun.yaml included


def test_a_config_dir_that_is_no_folder_is_one_line(tmp_path):
    from tests.conftest import in_process

    for args in (["--config-dir", str(tmp_path / "nope")], [f"--config-dir={tmp_path / 'nope'}"]):
        done = in_process("pipeline.cli.run", *args, "scenario=fig09_step_reference", f"hydra.run.dir={tmp_path / 'r'}")
        lines = done.stderr.strip().splitlines()
        assert done.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: --config-dir"), done.stderr
        assert not (tmp_path / "r").exists()
