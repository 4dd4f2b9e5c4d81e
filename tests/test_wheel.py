"""The project outside its checkout: a wheel built from this tree, installed into a fresh virtual
environment with the core dependencies only (no extras), used from an empty folder
(docs/install.md). The full report from a wheel is measured by hand (docs/performance.md); here, the
pieces it needs beyond a run: the templates, the benchmark block and the joblib launcher.

Needs uv (``make install`` puts it into ``.venv``); the packages come from uv's cache where they are
there, else from the index. Skipped without uv.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from pipeline.setup.config import CHECKOUT, scenario_names

pytestmark = [pytest.mark.xdist_group("wheel"),
              pytest.mark.skipif(CHECKOUT is None, reason="needs the project's checkout to build from")]

ROOT = CHECKOUT
#: what the wheel is built from: the tree without its environment, outputs and caches
_NOT_SOURCE = shutil.ignore_patterns(".venv", ".git", "outputs", ".cache", "build", "dist", "*.egg-info",
                                     "__pycache__", ".pytest_cache", "multirun", "tests")


def _uv() -> str | None:
    local = Path(sys.prefix) / "bin" / "uv"
    return str(local) if local.is_file() else shutil.which("uv")


def _uv_run(args: list[str], **kw) -> subprocess.CompletedProcess:
    """``uv <args>`` offline (uv's cache) first, online if something is not cached."""
    done = subprocess.run([_uv(), *args, "--offline"], capture_output=True, text=True, **kw)
    if done.returncode != 0:
        done = subprocess.run([_uv(), *args], capture_output=True, text=True, **kw)
    assert done.returncode == 0, done.stderr[-2000:]
    return done


def _snapshot(top: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(top)): (p.stat().st_size, p.stat().st_mtime_ns) for p in top.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """``(python, site_packages, environment)`` of a fresh venv holding the wheel and its core dependencies."""
    if _uv() is None:
        pytest.skip("uv is not installed (make install puts it into .venv)")
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    shutil.copytree(ROOT, src, ignore=_NOT_SOURCE)
    _uv_run(["build", "--wheel", "-o", str(tmp / "dist"), str(src)])
    wheel = next((tmp / "dist").glob("pendulum_repro-*.whl"))
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    _uv_run(["pip", "install", "--python", str(python), "-c", str(ROOT / "constraints.txt"), str(wheel)])
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    # the engines' cache in the test's folder (where it goes by default is docs/engines.md's, tested there)
    env["NUMBA_CACHE_DIR"] = str(tmp / "numba-cache")
    # the interpreter's bytecode outside too (pip compiles it at install; uv, without a minute of
    # --compile-bytecode, does not): what is left in the environment is the package's own doing
    env["PYTHONPYCACHEPREFIX"] = str(tmp / "pycache")
    before = _snapshot(venv)
    yield python, site, env
    changed = sorted(k for k, v in _snapshot(venv).items() if before.get(k) != v)
    assert not changed, f"written into the environment: {changed[:10]}"


def _cli(installed, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    python, _, env = installed
    return subprocess.run([str(python.parent / "pendulum-repro"), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def _py(installed, cwd: Path, code: str) -> subprocess.CompletedProcess:
    python, _, env = installed
    return subprocess.run([str(python), "-c", code], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def test_the_package_list_covers_every_folder():
    """pyproject.toml lists the wheel's packages by hand (conf/ is mapped into the package): every
    folder of pipeline/ and conf/ must be there, or its files would be missing from the wheel."""
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    wanted = {"pipeline", "pipeline.conf", "pipeline.report_templates", "pipeline.docs"}
    wanted |= {".".join(("pipeline", *p.relative_to(ROOT / "pipeline").parts)) for p in (ROOT / "pipeline").rglob("*")
               if p.is_dir() and (p / "__init__.py").is_file()}
    wanted |= {".".join(("pipeline", "conf", *p.relative_to(ROOT / "conf").parts)) for p in (ROOT / "conf").rglob("*")
               if p.is_dir()}
    assert listed == wanted


def test_the_wheel_carries_the_configs_templates_and_docs(installed):
    _, site, _ = installed
    for top in ("conf", "report_templates", "docs"):
        here = sorted(str(p.relative_to(ROOT / top)) for p in (ROOT / top).rglob("*") if p.is_file())
        there = sorted(str(p.relative_to(site / "pipeline" / top)) for p in (site / "pipeline" / top).rglob("*")
                       if p.is_file() and "__pycache__" not in p.parts)
        assert there == here, top
    assert not (site / "conf").exists() and not (site / "docs").exists()


def test_a_run_from_an_empty_folder(installed, tmp_path):
    # the scipy engine: the compiled one's first compile (tens of seconds) is measured by hand (docs/install.md)
    done = _cli(installed, tmp_path, "run", "scenario=fig09_step_reference", "sim.engine=scipy")
    assert done.returncode == 0, done.stderr[-2000:]
    (run_dir,) = (tmp_path / "outputs" / "runs" / "fig09_step_reference").iterdir()
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["outcome"] == "ok" and metrics["engine"] == "scipy"
    # the thesis's Fig. 9: the cart reaches the 0.5 m reference
    assert abs(metrics["final_state"]["x"] - 0.5) < 1e-3
    assert "peak |theta|" in done.stdout


def test_linearize_from_an_empty_folder(installed, tmp_path):
    done = _cli(installed, tmp_path, "linearize", "scenario=fig06_lqr_linear_theta5", "controller=lqr")
    assert done.returncode == 0, done.stderr[-2000:]
    (out,) = (tmp_path / "outputs" / "linearize").iterdir()
    lin = json.loads((out / "linearization.json").read_text())
    # thesis eq. (4.2): the printed LQR gain, K = [-1, -11.44, 43.26, 7.51] (to the printed digits)
    assert [round(k, 2) for k in lin["K"][0]] == [-1.0, -11.44, 43.26, 7.51]
    assert "K = " in done.stdout and "closed-loop poles" in done.stdout


def test_the_api_and_a_users_own_config_folder(installed, tmp_path):
    mine = tmp_path / "my_configs" / "scenario"
    mine.mkdir(parents=True)
    (mine / "my_release.yaml").write_text(
        "# @package _global_\n"
        "defaults:\n  - override /controller: lqr\n"
        "scenario:\n  name: my_release\n"
        "plant:\n  initial_state: {theta: \"${deg:3}\"}\n"
        "sim:\n  t_end: 2.0\n  engine: scipy\n")
    done = _py(installed, tmp_path, (
        "import json, pipeline\n"
        "r = pipeline.run('my_release', config_dir='my_configs')\n"
        "print(json.dumps([pipeline.scenarios(), pipeline.scenarios(config_dir='my_configs'), r.metrics['outcome']]))"))
    assert done.returncode == 0, done.stderr[-2000:]
    package, with_mine, outcome = json.loads(done.stdout.strip().splitlines()[-1])
    assert package == scenario_names() and with_mine == sorted([*package, "my_release"])
    assert outcome == "ok"
    done = _cli(installed, tmp_path, "run", "--config-dir", "my_configs", "scenario=my_release")
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "outputs" / "runs" / "my_release").is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my_configs", "outputs"]


def test_what_the_report_needs_beyond_a_run(installed, tmp_path):
    """The report's templates load, the timings page its provenance links is there, and the robustness table's joblib
    launcher (a core dependency) composes."""
    done = _py(installed, tmp_path, (
        "from pipeline.report.render import TEMPLATES\n"
        "from pipeline.report.provenance import PERF_DOC\n"
        "from pipeline.setup.config import compose\n"
        "import jinja2\n"
        "env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES))\n"
        "env.filters['fmt'] = env.filters['md_cell'] = str\n"
        "env.get_template('report.html.j2'); env.get_template('report.md.j2')  # parsed: found and whole\n"
        "assert PERF_DOC.is_file(), 'no docs/performance.md to link'\n"
        "compose([], config_name='robustness')  # its defaults: hydra/launcher robustness_joblib -> joblib\n"
        "from hydra_plugins.hydra_joblib_launcher.joblib_launcher import JoblibLauncher\n"
        "print('ok')"))
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip().endswith("ok")
