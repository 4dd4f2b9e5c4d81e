"""``pendulum-repro collect`` on a sweep with a damaged case: the case is left out with one line
naming its directory and file, the others are summarised; a sweep with no readable case is exit 2
with nothing written: a truncated ``roa.csv`` is found before ``summary.csv`` is rewritten (not a
``KeyError: 'theta0'`` after it), a broken ``summary.json`` is named (not a JSON error naming no file)."""
from __future__ import annotations

import shutil

import pandas as pd
import pytest

from pipeline.cli import collect as collect_cli
from pipeline.cli import roa as roa_cli
from pipeline.cli import robustness as rob_cli
from pipeline.cli.common import into_run_dir
from pipeline.setup.config import compose

ROA = ["roa.grid.theta.n=5", "roa.grid.theta_dot.n=3", "roa.line.step=${deg:15}", "sim.t_end=2",
       "roa.n_jobs=1", "roa.progress=false", "controller=io_lyapunov"]
ROB = ["robustness.n=3", "sim.t_end=2", "robustness.progress=false", "controller=io_lyapunov"]

DAMAGE = {  # file -> (new content, what the line says)
    "roa.csv": ("garbage\x00,,\n1,2\n", "roa.csv lacks column(s) theta0"),
    "summary.json": ("{bad", "summary.json is unreadable"),
    "runs.csv": ("run,outcome,success\n0,ok,True\n", "runs.csv has 1 rows, its summary.json says 3"),
}


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    """One ROA and one robustness sweep of two cases each (lqr, io_lyapunov), made once."""
    root = tmp_path_factory.mktemp("sweeps")
    for app, task, base, name in (("roa", roa_cli.task, ROA, "roa"), ("rob", rob_cli.task, ROB, "robustness")):
        for ctrl in ("lqr", "io_lyapunov"):
            over = [*base, f"controller={ctrl}"]
            out = root / app / ctrl
            out.mkdir(parents=True)
            into_run_dir(task, compose(over, config_name=name), out, over, overwrite=False)
    return root


@pytest.mark.parametrize("app, file", [("roa", "roa.csv"), ("roa", "summary.json"),
                                       ("rob", "runs.csv"), ("rob", "summary.json")])
def test_a_damaged_case_is_left_out_in_one_line(tmp_path, capsys, sweeps, app, file):
    sweep = tmp_path / "sweep"
    shutil.copytree(sweeps / app, sweep)
    content, said = DAMAGE[file]
    (sweep / "lqr" / file).write_text(content)
    assert collect_cli.main([str(sweep)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{sweep / 'lqr'}: left out: {said}" in err[0], err
    assert list(pd.read_csv(sweep / "summary.csv").case) == ["io_lyapunov"]


def test_no_readable_case_is_exit_2_and_nothing_written(tmp_path, capsys, sweeps):
    sweep = tmp_path / "sweep"
    shutil.copytree(sweeps / "roa", sweep)
    for ctrl in ("lqr", "io_lyapunov"):
        (sweep / ctrl / "roa.csv").write_text(DAMAGE["roa.csv"][0])
    before = sorted(p for p in sweep.rglob("*"))
    assert collect_cli.main([str(sweep)]) == 2
    assert "no complete case of pipeline.roa" in capsys.readouterr().err
    assert sorted(p for p in sweep.rglob("*")) == before


@pytest.mark.parametrize("file, content, said", [
    ("metrics.json", "{bad", "metrics.json is unreadable"),
    # found by the bad-input audit (session 7): a RecursionError traceback
    ("metrics.json", '{"outcome": "ok", "x": ' + '{"a": ' * 5000 + "1" + "}" * 5001, "metrics.json is unreadable"),
    ("metrics.json", "[1, 2]", "metrics.json is not a JSON object"),
    ("overrides.yaml", "a: [", "while parsing"),
    ("overrides.yaml", "a: 1", "overrides.yaml is not a list"),
])
def test_a_damaged_run_job_is_left_out_in_one_line(tmp_path, capsys, file, content, said):
    """A plain run sweep (jobs as ``pipeline.run -m`` writes them: run.json, metrics.json, overrides.yaml)."""
    sweep = tmp_path / "sweep"
    for job, c1 in (("0", 10), ("1", 12)):
        d = sweep / job
        d.mkdir(parents=True)
        (d / "metrics.json").write_text('{"outcome": "ok", "t_final": 2.0}')
        (d / "overrides.yaml").write_text(f"- controller.c1={c1}\n")
        (d / "run.json").write_text('{"complete": true, "files": ["metrics.json", "overrides.yaml"], '
                                    '"command": ["python", "-m", "pipeline.cli.run"]}')
    (sweep / "0" / file).write_text(content)
    assert collect_cli.main([str(sweep)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{sweep / '0'}: left out: " in err[0] and said in err[0], err
    table = pd.read_csv(sweep / "summary.csv")
    assert list(table.job) == [1] and list(table["controller.c1"]) == [12]


# -- found by the bad-input audit (session 7) ------------------------------------------------------

def _run_sweep(root, run_json: str, overrides: str = "- controller.c1=12\n"):
    for job in ("0", "1"):
        d = root / job
        d.mkdir(parents=True)
        (d / "metrics.json").write_text('{"outcome": "ok", "t_final": 2.0}')
        (d / "overrides.yaml").write_text(overrides)
        (d / "run.json").write_text(run_json)


def test_a_run_json_not_written_by_a_command_falls_back_on_the_files(tmp_path, capsys):
    """``"command": 5`` (a run.json written by hand) is no TypeError traceback: the job's files decide."""
    _run_sweep(tmp_path / "sweep", '{"command": 5}')
    assert collect_cli.main([str(tmp_path / "sweep")]) == 0
    assert "pipeline.run, 2 row(s)" in capsys.readouterr().out


def test_an_override_value_beyond_the_int_digit_limit_is_kept_as_text(tmp_path, capsys):
    """An overrides.yaml value of 5000 digits: YAML's int() raised ValueError, the whole collect ended
    ('error: Exceeds the limit ...', naming nothing; pipeline.sweep: a traceback)."""
    from pipeline.cli import sweep as sweep_cli

    _run_sweep(tmp_path / "sweep", '{"command": ["python", "-m", "pipeline.cli.run"]}', f"- a={'9' * 5000}\n")
    for main in (collect_cli.main, sweep_cli.main):
        assert main([str(tmp_path / "sweep")]) == 0
        table = pd.read_csv(tmp_path / "sweep" / "summary.csv", dtype={"a": str})
        assert list(table["a"]) == ["9" * 5000] * 2


def test_run_json_names_the_command_that_wrote_it(tmp_path):
    """It named pipeline.cli.common (the wrapper that checks root keys) since that check came in:
    collect found the app only from the files, and a job with a damaged metrics.json counted as
    another command's ('holds jobs of more than one command')."""
    import json

    from tests.conftest import in_process

    out = tmp_path / "run"
    assert in_process("pipeline.run", "scenario=fig09_step_reference", "sim.t_end=0.1",
                      f"hydra.run.dir={out}").returncode == 0
    assert json.loads((out / "run.json").read_text())["command"][:3] == ["python", "-m", "pipeline.cli.run"]


def test_a_summary_that_cannot_be_written_is_one_line(tmp_path, capsys):
    """summary.csv a directory: write_atomic's IsADirectoryError is one line, not a traceback (collect and sweep)."""
    from pipeline.cli import sweep as sweep_cli

    _run_sweep(tmp_path / "sweep", '{"command": ["python", "-m", "pipeline.cli.run"]}')
    (tmp_path / "sweep" / "summary.csv").mkdir()
    for main, key in ((collect_cli.main, "sweep_dir"), (sweep_cli.main, "multirun_dir")):
        assert main([str(tmp_path / "sweep")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"error: {key}: cannot write summary.csv in "), err
        assert "Is a directory" in err[0] and not any(p.name.endswith(".tmp") for p in (tmp_path / "sweep").iterdir())
