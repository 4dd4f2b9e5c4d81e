"""A run imports what it needs when it needs it, and Hydra composes its config once."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pipeline.cli.common import composes_once
from pipeline.setup.config import CONF_DIR

ROOT = Path(__file__).resolve().parent.parent

#: imported by nothing a single run does: design tools, the scipy reference integrator, plotting, the batch engine and its
#: process pool, the report (numba is not among them: a run's default engine is the compiled one,
#: sim.engine=compiled, docs/engines.md)
NOT_IN_A_RUN = ("control", "matplotlib", "matplotlib.pyplot", "scipy.signal", "scipy.integrate", "pipeline.sim.batch", "joblib",
                "pipeline.analysis", "pipeline.plots", "pipeline.report", "jinja2")

CHECK = f"""
import sys
from pipeline.cli import run
from pipeline.setup.config import compose
from pipeline.setup.scenario import run_record
record = run_record(compose(["scenario=fig09_step_reference", "sim.t_end=1"]))
heavy = sorted(m for m in {NOT_IN_A_RUN!r} if m in sys.modules)
print(",".join(heavy) or "none")
from pipeline.model.controllers.lqr import design_lqr
import numpy as np
K, P, poles = design_lqr(np.array([[0.0, 1.0], [2.0, 0.0]]), np.array([[0.0], [1.0]]), np.eye(2), 1.0, "controller.Q")
print("control" in sys.modules, bool(np.all(np.real(poles) < 0)))
"""


def test_a_run_without_lqr_design_does_not_import_control_or_matplotlib():
    done = subprocess.run([sys.executable, "-c", CHECK], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.split()
    assert lines[0] == "none", lines[0]
    assert lines[1:] == ["True", "True"]  # a design imports it on use, and works


COUNT = """
import sys
from hydra._internal.hydra import Hydra
calls = []
compose = Hydra.compose_config
def counted(self, *a, **k):
    calls.append(k.get("run_mode"))
    return compose(self, *a, **k)
Hydra.compose_config = counted
from pipeline.cli import run
sys.argv = ["run", *sys.argv[1:]]
code = run.main()
print("compositions", len(calls), code)
print("loaded", ",".join(sorted(m for m in MODULES if m in sys.modules)) or "none")
"""


@pytest.mark.parametrize("extra, n", [([], 1), (["hydra.mode=MULTIRUN"], 2)])
def test_a_plain_cli_run_composes_its_config_once(tmp_path, extra, n):
    out = tmp_path / "run"
    args = ["scenario=fig09_step_reference", "sim.t_end=1", *extra,
            f"hydra.{'sweep' if extra else 'run'}.dir={out}"]
    done = subprocess.run([sys.executable, "-c", COUNT.replace("MODULES", repr(NOT_IN_A_RUN)), *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.strip().splitlines()
    assert f"compositions {n} 0" in lines  # Hydra's own path when the mode is set on the command line
    assert "loaded none" in lines  # the whole process, Hydra included
    assert (out / "run.json" if not extra else out / "0" / "run.json").is_file()


def test_composes_once_only_for_plain_overrides():
    assert composes_once([]) and composes_once(["scenario=fig09_step_reference", "+signals.noise.x={power:1}"])
    for argv in (["-m", "controller.c1=1,2"], ["--cfg", "job"], ["--config-dir", "x"], ["hydra.mode=MULTIRUN"],
                 ["++hydra.mode=RUN"], ["--help"]):
        assert not composes_once(argv), argv


def _sets_hydra_mode(node) -> bool:
    return isinstance(node, dict) and isinstance(node.get("hydra"), dict) and "mode" in node["hydra"]


def test_no_config_sets_hydra_mode():
    # what lets a plain run skip Hydra's mode probe (pipeline.cli.common.composes_once)
    files = sorted(CONF_DIR.rglob("*.yaml"))
    assert len(files) > 30
    for path in files:
        data = yaml.safe_load(path.read_text()) or {}
        assert not _sets_hydra_mode(data), path
