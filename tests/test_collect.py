"""``pendulum-repro collect``: a sweep's summary rebuilt from its job directories alone."""
from __future__ import annotations

import json
import shutil

import pandas as pd
import pytest

from pipeline.cli import collect as collect_cli
from pipeline.cli.main import main as repro
from tests.conftest import ROBUSTNESS_CASE


@pytest.mark.xdist_group("robustness_shards")
def test_collect_merges_robustness_shards_like_the_callback(tmp_path, capsys, robustness_shards):
    whole_dir, shards = robustness_shards  # the study whole and as two shards (tests/conftest.py), merged here
    whole = json.loads((whole_dir / "summary.json").read_text())
    sweep = tmp_path / "sweep"
    shutil.copytree(shards, sweep)
    assert not (sweep / "summary.csv").exists()
    assert repro(["collect", str(sweep)]) == 0
    assert "pipeline.robustness, 1 row(s)" in capsys.readouterr().out
    table = pd.read_csv(sweep / "summary.csv")
    assert list(table.case) == ["/".join(ROBUSTNESS_CASE)] and list(table.n) == [whole["n"]] == [5]
    assert table.success_rate[0] == pytest.approx(whole["success_rate"], abs=1e-6)
    assert (sweep / "robustness.png").is_file()
    merged = json.loads(sweep.joinpath(*ROBUSTNESS_CASE, "summary.json").read_text())
    assert merged["outcomes"] == whole["outcomes"] and merged["merged_from"] == 2
    # the merged case's run.json names the robustness command too: collecting again is the same
    assert collect_cli.detect(sweep) == "robustness"
    assert collect_cli.main([str(sweep)]) == 0 and len(pd.read_csv(sweep / "summary.csv")) == 1


def _fake_job(d, module, name):
    d.mkdir(parents=True)
    (d / name).write_text("{}")
    (d / "run.json").write_text(json.dumps({"complete": True, "files": [name],
                                            "command": ["python", "-m", module]}))


@pytest.mark.parametrize("make, message", [
    (lambda root: root / "missing", "is not a directory"),
    (lambda root: root, "no complete job"),
    (lambda root: (_fake_job(root / "a", "pipeline.cli.run", "metrics.json"),
                   _fake_job(root / "b", "pipeline.cli.roa", "roa.csv"), root)[-1], "more than one command (roa: 1, run: 1)"),
    (lambda root: (_fake_job(root / "a", "pipeline.cli.linearize", "linearization.json"), root)[-1],
     "written by pipeline.cli.linearize"),
])
def test_bad_sweep_dir_is_one_line_exit_2(tmp_path, capsys, make, message):
    root = make(tmp_path)
    before = sorted(tmp_path.rglob("*"))
    assert collect_cli.main([str(root)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: sweep_dir: ") and message in err and err.count("\n") == 1
    assert sorted(tmp_path.rglob("*")) == before  # nothing written


@pytest.mark.xdist_group("robustness_shards")
def test_a_sweep_whose_only_case_misses_a_shard_is_exit_2(tmp_path, capsys, robustness_shards):
    # shard 1 of 2 of the shared study (tests/conftest.py) as the task wrote it, shard 0 missing
    shard = ("shard-1-of-2",)
    shutil.copytree(robustness_shards[1].joinpath(*ROBUSTNESS_CASE, *shard), tmp_path.joinpath(*ROBUSTNESS_CASE, *shard))
    assert collect_cli.main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "shards [0] of 2 missing" in err and "no complete case of pipeline.robustness" in err
    assert not (tmp_path / "summary.csv").exists()
