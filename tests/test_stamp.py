"""The report's build stamp (pipeline/report/stamp.py, docs/cache.md): an unchanged ``python -m
pipeline.report`` builds nothing; any changed input or output file, or a damaged stamp, rebuilds."""
from __future__ import annotations

import json
import shutil
import sys

import pytest

from pipeline.report import __main__ as entry
from pipeline.report import report as rp
from pipeline.report import stamp


@pytest.fixture
def fake_build(tmp_path, monkeypatch):
    """``build`` replaced by one that writes two files and counts its calls; ``failures`` settable."""
    calls, result = [], {"failures": []}

    def build(out, cache_dir, n_jobs):
        calls.append(out)
        (out / "figures").mkdir(parents=True, exist_ok=True)
        (out / "index.html").write_text(f"<p>build {len(calls)}</p>")
        (out / "figures" / "a.png").write_bytes(b"\x89PNG" + bytes(len(calls)))
        return dict(result)

    monkeypatch.setattr(rp, "build", build)
    monkeypatch.chdir(tmp_path)
    return calls, result


def _main(tmp_path, *extra):
    return entry.main(["--out", str(tmp_path / "report"), "--cache", str(tmp_path / "cache"), *extra])


def test_an_unchanged_report_is_not_rebuilt_and_force_rebuilds(tmp_path, fake_build, capsys):
    calls, _ = fake_build
    assert _main(tmp_path) == 0 and len(calls) == 1
    doc = json.loads((tmp_path / "report" / stamp.STAMP).read_text())
    assert set(doc["files"]) == {"index.html", "figures/a.png"}  # the stamp itself is not listed
    assert _main(tmp_path) == 0 and len(calls) == 1
    assert "up to date" in capsys.readouterr().out
    assert _main(tmp_path, "--force") == 0 and len(calls) == 2


@pytest.mark.parametrize("change", ["output_altered", "output_removed", "output_added"])
def test_a_changed_output_or_input_rebuilds(tmp_path, fake_build, change):
    calls, _ = fake_build
    _main(tmp_path)
    out = tmp_path / "report"
    if change == "output_altered":
        (out / "index.html").write_text("<p>edited by hand</p>")
    elif change == "output_removed":
        (out / "figures" / "a.png").unlink()
    else:
        (out / "figures" / "b.png").write_bytes(b"")
    _main(tmp_path)
    assert len(calls) == 2
    _main(tmp_path)
    assert len(calls) == 2  # stamped again


def test_a_damaged_stamp_is_one_warning_and_a_rebuild(tmp_path, fake_build, capsys):
    calls, _ = fake_build
    _main(tmp_path)
    path = tmp_path / "report" / stamp.STAMP
    doc = json.loads(path.read_text())
    doc["key"] = "0" * 64  # a consistent-looking but altered key: the seal catches it
    path.write_text(json.dumps(doc))
    capsys.readouterr()
    _main(tmp_path)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("warning: build stamp") and "checksum" in err[0]
    assert len(calls) == 2
    path.write_text(path.read_text()[:30])  # truncated
    _main(tmp_path)
    assert len(calls) == 3 and "unreadable" in capsys.readouterr().err


def test_a_build_with_failures_is_not_stamped(tmp_path, fake_build):
    calls, result = fake_build
    result["failures"] = ["figure x: boom"]
    assert _main(tmp_path) == 1
    assert not (tmp_path / "report" / stamp.STAMP).exists()
    assert _main(tmp_path) == 1 and len(calls) == 2


def test_the_key_covers_conf_code_and_templates_but_not_bytecode(tmp_path, monkeypatch):
    for d in stamp.INPUT_DIRS:
        shutil.copytree(stamp.ROOT / d, tmp_path / d, ignore=shutil.ignore_patterns("__pycache__"))
    for f in stamp.INPUT_FILES:
        (tmp_path / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(stamp.ROOT / f, tmp_path / f)
    monkeypatch.setattr(stamp, "ROOT", tmp_path)
    monkeypatch.chdir(tmp_path)
    key = stamp.input_key()
    (tmp_path / "pipeline" / "sim" / "__pycache__").mkdir(exist_ok=True)
    (tmp_path / "pipeline" / "sim" / "__pycache__" / "x.cpython.pyc").write_bytes(b"compiled")
    assert stamp.input_key() == key
    for edit in ("conf/plant/cart_pendulum.yaml", "pipeline/report/claims.py", "report_templates/report.md.j2",
                 "constraints.txt", "pyproject.toml"):
        path = tmp_path / edit
        text = path.read_text()
        path.write_text(text + "\n")
        assert stamp.input_key() != key, edit
        path.write_text(text)
        assert stamp.input_key() == key, edit
    # what the report does not read: `make bench`'s numbers (docs/performance.md is linked, not quoted)
    (tmp_path / "docs").mkdir(exist_ok=True)
    (tmp_path / "docs" / "performance.md").write_text("measured again\n")
    (tmp_path / "outputs" / "bench").mkdir(parents=True)
    (tmp_path / "outputs" / "bench" / "bench.json").write_text("{}")
    assert stamp.input_key() == key


def test_the_warm_check_imports_no_numpy_pandas_or_hydra():
    import subprocess

    code = ("import sys; from pipeline.report import __main__, stamp; stamp.input_key(); "
            "print(sorted(m for m in ('numpy', 'pandas', 'hydra', 'omegaconf', 'matplotlib') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], cwd=stamp.ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]"
