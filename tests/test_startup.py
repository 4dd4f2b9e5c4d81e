"""A run imports what it needs when it needs it, and Hydra composes its config its own way."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: imported by nothing a single run does: design tools, the scipy reference integrator, plotting, pandas (the
#: trajectory is numpy columns until someone asks for its DataFrame), the batch engine and its process pool, the
#: report (numba is not among them: a run's default engine is the compiled one, sim.engine=compiled, docs/engines.md),
#: scipy.linalg (numba's import-time BLAS probe would import it: answered without, pipeline/sim/compiled.py)
NOT_IN_A_RUN = ("control", "matplotlib", "matplotlib.pyplot", "pandas", "scipy.signal", "scipy.integrate", "scipy.linalg",
                "pipeline.sim.batch", "joblib",
                "pipeline.analysis", "pipeline.plots", "pipeline.report", "jinja2")

#: CLI runs, one after the other in a fresh interpreter, Hydra's compositions counted and the modules loaded
#: listed after each; then an LQR design
COUNT = """
import json, sys
from hydra._internal.hydra import Hydra
calls = []
compose = Hydra.compose_config
def counted(self, *a, **k):
    calls.append(k.get("run_mode"))
    return compose(self, *a, **k)
Hydra.compose_config = counted
from pipeline.cli import run
for label, args in json.loads(sys.argv[1]):
    calls.clear()
    sys.argv = ["run", *args]
    code = run.main()
    print(label, "compositions", len(calls), code)
    print(label, "loaded", ",".join(sorted(m for m in MODULES if m in sys.modules)) or "none")
from pipeline.model.controllers.lqr import design_lqr
import numpy as np
K, P, poles = design_lqr(np.array([[0.0, 1.0], [2.0, 0.0]]), np.array([[0.0], [1.0]]), np.eye(2), 1.0,
                         "controller.Q")
print("design", "control" in sys.modules, bool(np.all(np.real(poles) < 0)))
"""
#: one process for every case below (an interpreter's start-up costs more than a run of Fig. 9)
pytestmark = pytest.mark.xdist_group("startup")

#: the runs of that process: a plain run, then one with the mode set on the command line (its sweep dir);
#: what the second loads is what the first did not (the first loaded none of NOT_IN_A_RUN)
RUNS = {"plain": [], "multirun": ["hydra.mode=MULTIRUN"]}


@pytest.fixture(scope="module")
def counted_runs(tmp_path_factory):
    """``(run dirs by label, process)``: the CLI runs of Fig. 9 (1 s) in RUNS, then an LQR design."""
    root = tmp_path_factory.mktemp("runs")
    outs = {label: root / label for label in RUNS}
    runs = [[label, ["scenario=fig09_step_reference", "sim.t_end=1", *extra,
                     f"hydra.{'sweep' if extra else 'run'}.dir={outs[label]}"]] for label, extra in RUNS.items()]
    script = COUNT.replace("MODULES", repr(NOT_IN_A_RUN))
    done = subprocess.run([sys.executable, "-c", script, json.dumps(runs)], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    return outs, done


def test_a_run_without_lqr_design_does_not_import_control_or_matplotlib(counted_runs):
    _, done = counted_runs
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.strip().splitlines()
    assert "plain loaded none" in lines  # the whole run, Hydra's composition and the files written included
    assert "design True True" in lines  # a design imports it on use, and works


@pytest.mark.parametrize("extra", [[], ["hydra.mode=MULTIRUN"]])
def test_a_cli_run_composes_its_config_as_hydra_does(extra, counted_runs):
    # Hydra's own two compositions (its mode probe, then the run or the multirun's root), nothing of it
    # replaced (docs/architecture.md, "Library internals"); the multirun's job is composed by Hydra's
    # sweep loader, not counted here
    label = next(k for k, v in RUNS.items() if v == extra)
    outs, done = counted_runs
    out = outs[label]
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.strip().splitlines()
    assert f"{label} compositions 2 0" in lines
    assert f"{label} loaded none" in lines  # the whole process, Hydra included
    assert (out / "run.json" if not extra else out / "0" / "run.json").is_file()


def test_the_report_and_its_items_do_not_import_scipy_stats():
    # scipy.stats takes a second to import (docs/performance.md) and the report needs none of it: Spearman's
    # rho is pipeline.analysis.stability.spearman
    script = ("import sys\nfrom pipeline.report import report\nreport.load_items()\n"
              "print(sorted(m for m in sys.modules if m == 'scipy.stats' or m.startswith('scipy.stats.')))")
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]"
