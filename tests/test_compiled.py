"""The compiled engine (pipeline.sim.compiled) against the scipy reference (simulate_scipy).

Tolerance: both engines control the local error to ``rtol`` (1e-7) relative + ``atol``
absolute per step; over a run the global errors of either are a modest multiple of
that (observed: <= 2 rtol on the non-stiff loops, ~30 rtol where scipy runs LSODA on
the stiff motor loop). The two trajectories may therefore differ by the sum of both
global errors: allowed ``TOL_FACTOR * rtol`` of each column's scale ``max(1, max |ref|)``,
which any modelling difference (a wrong sign, a missing term, a signal held from the
wrong piece) exceeds by orders of magnitude. Event times: the same bound on the time.
"""
from __future__ import annotations

import functools
import inspect
import os
import pickle
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pipeline.model import actuators as act
from pipeline.model.controllers import feedback_linearization as fl
from pipeline.model.plants import cart_pendulum as cp
from pipeline.model.plants import two_wheel as tw
from pipeline.setup.config import compose as hydra_compose
from pipeline.setup.config import scenario_names
from pipeline.setup.scenario import build_setup, run
from pipeline.sim import compiled
from pipeline.sim import simulate as sim

TOL_FACTOR = 100


def compose(name, overrides=()):
    return hydra_compose([f"scenario={name}", *overrides])


def _compare(setup, tol_factor=TOL_FACTOR):
    c = compiled.simulate_compiled(setup)
    q = sim.simulate_scipy(setup)
    assert c.engine == "compiled" and q.engine == "scipy"
    assert (c.outcome, c.message) == (q.outcome, q.message)
    tol = tol_factor * setup.rtol
    if q.t_event is not None:
        assert c.t_event == pytest.approx(q.t_event, abs=tol * max(1.0, q.t_event))
    a, b = c.trajectory, q.trajectory
    assert list(a.columns) == list(b.columns)
    assert a.shape == b.shape
    # the output grid exactly; an event's row at its time (within the tolerance)
    assert np.array_equal(a["t"].to_numpy()[:-1], b["t"].to_numpy()[:-1])
    for col in a.columns:
        ref = b[col].to_numpy()
        scale = max(1.0, float(np.nanmax(np.abs(ref)))) if ref.size else 1.0
        assert np.allclose(a[col].to_numpy(), ref, rtol=0, atol=tol * scale, equal_nan=True), col
    return c, q


@pytest.mark.parametrize("name", scenario_names())
def test_every_scenario_matches_scipy(name):
    setup = build_setup(compose(name)).setup
    assert compiled.supports(setup) is None
    _compare(setup)


@pytest.mark.parametrize("name, overrides, outcome", [
    ("fig09_step_reference", ["actuator=dc_motor_lqr", "sim.t_end=6"], "ok"),            # stiff motor loop
    ("fig13_noise_x_theta_square", ["actuator=dc_motor_lqr", "actuator.v_max=2.0"], "singular"),
    ("fig11_release_10deg", ["controller=io_linearization", "sim.t_end=5"], "ok"),
    ("fig11_release_10deg", ["plant.initial_state.theta=1.5"], "singular"),
    ("fig05_release_5deg", ["sim.stop_on_fall=true"], "fallen"),
    ("tw_push", ["plant.initial_state.theta_dot=12", "plant.initial_state.psi_dot=3"], "fallen"),
    ("fig11_release_10deg", ["plant.initial_state.theta=1.6"], "fallen"),   # a start past the fall angle
    ("fig09_step_reference", ["sim.t_end=1", "sim.dt_out=0.3"], "ok"),      # t_end off the grid: still a row
    ("fig11_release_10deg", ["actuator.force_limit=5", "sim.t_end=3"], "ok"),  # the force clipped
    ("fig09_step_reference", ["track.half_length=0.3", "sim.t_end=3"], "track_limit"),    # an end stop
    ("fig09_step_reference", ["track.half_length=0.3", "plant.initial_state.x=0.4"], "track_limit"),  # beyond one
])
def test_outcomes_and_events_match_scipy(name, overrides, outcome):
    c, _ = _compare(build_setup(compose(name, overrides)).setup)
    assert c.outcome == outcome


def _jitted(module) -> list:
    """The numba dispatchers a kernel module holds: its globals and the values of its dicts of them."""
    from numba.core.dispatcher import Dispatcher

    found = []
    for v in vars(module).values():
        for d in (v.values() if isinstance(v, dict) else (v,)):
            if isinstance(d, Dispatcher):
                found.append(d)
    return found


#: the built-in controllers' compiled laws, one per distinct law (servo_lqr shares lqr's)
BUILTIN_LAWS = ("lqr", "io_linearization", "io_lyapunov", "none")


def _laws():
    return {c: law for c, (law, _, _) in _parts().items()}


@functools.cache
def _law_setup(c):
    return build_setup(compose("fig11_release_10deg", [f"controller={c}"])).setup


@functools.cache
def _parts():
    """Per built-in law, the compiled parts of Fig. 11's loop (cart-pendulum, ideal actuator) under it."""
    return {c: compiled.parts(_law_setup(c)) for c in BUILTIN_LAWS}


#: a loop per built-in plant and actuator (the cart's ideal actuator is _parts' own)
LOOPS = {"two_wheel+pwm": ("tw_balance_tilt5",), "linear": ("fig06_lqr_linear_theta5",),
         "motor": ("fig09_step_reference", "actuator=dc_motor_lqr")}


@functools.cache
def _loop_setup(name):
    scenario, *more = LOOPS[name]
    return build_setup(compose(scenario, more)).setup


def _loop_parts(name):
    return compiled.parts(_loop_setup(name))


def _kd(name):
    """The batch kernel's sizes of a case of _parts (a law's name) or LOOPS: those its runs take."""
    from pipeline.sim import compiled_batch

    return compiled_batch.pack_kinds(_loop_setup(name) if name in LOOPS else _law_setup(name))


def _rows(name):
    """The row kernel's sizes of a case of _parts (a law's name) or LOOPS."""
    return compiled.row_sizes(_loop_setup(name) if name in LOOPS else _law_setup(name))


def _fns(found):
    law, plant, actuator = found
    return law.output, law.margin, law.update, plant.derivative, actuator.apply


def test_the_cache_directory_is_keyed_on_every_file_the_machine_code_holds(tmp_path, monkeypatch):
    """numba keys a cached kernel on its own file only: the directory's key covers the model files,
    and each law's kernels (and the law's compiled functions) are named after a digest of the law's files."""
    from numba.core.dispatcher import Dispatcher

    from pipeline.sim import batch_reference, compiled_batch, kernels

    sources = set(compiled.SOURCES)
    dispatchers = [d for m in (compiled, compiled_batch, batch_reference) for d in _jitted(m)]
    assert len(dispatchers) > 15  # the engines' own helpers and the reference kernel's model functions
    for d in dispatchers:
        assert Path(inspect.getsourcefile(d.py_func)).resolve() in sources, d.py_func.__qualname__
    keys = set()
    cases = {**_parts(), **{name: _loop_parts(name) for name in LOOPS}}
    for name, found in cases.items():
        key = kernels.tree_key(*_fns(found))
        keys.add(key)
        for kernel in (*compiled.kernels_for(*found, _rows(name)), compiled_batch.kernels_for(*found, _kd(name))):
            assert kernel.py_func.__qualname__.split("__")[1].startswith(key), (name, kernel.py_func.__qualname__)
            for callee in ("LAW", "MARGIN", "UPDATE", "DERIV", "APPLY"):  # compiled under the same key
                f = kernel.py_func.__globals__[callee]
                assert key in f.py_func.__qualname__ or f.py_func.__name__.startswith("_no_"), (name, callee)
        # the key covers the files of everything the plant's and actuator's functions call
        for fn in _fns(found)[3:]:
            files = {Path(inspect.getsourcefile(f)).resolve() for f in kernels._tree(fn)}
            assert Path(inspect.getsourcefile(fn)).resolve() in files and len(files) >= 1
    assert len(keys) == len(cases)  # one kernel per law, plant and actuator, none shared
    assert Path(cp.__file__).resolve() in sources and Path(fl.__file__).resolve() in sources  # the reference's
    for fn in (batch_reference._affine, batch_reference._lyap):
        for name in fn.py_func.__code__.co_names:  # and any Python function the reference's model functions call
            used = fn.py_func.__globals__.get(name)
            if inspect.isfunction(used) or isinstance(used, Dispatcher):
                assert Path(inspect.getsourcefile(getattr(used, "py_func", used))).resolve() in sources, name
    assert compiled.CACHE_DIR.name == compiled.source_key()
    # a one-character edit of any of them is a new directory
    copies = []
    for f in compiled.SOURCES:
        copies.append(tmp_path / str(len(copies)) / f.name)
        copies[-1].parent.mkdir()
        copies[-1].write_bytes(f.read_bytes())
    key = compiled.source_key(copies)
    assert key == compiled.source_key()  # the key is the files' contents, not where they are
    for c in copies:
        text = c.read_bytes()
        c.write_bytes(text.replace(b"return", b"return ", 1))
        assert compiled.source_key(copies) != key, c.name
        c.write_bytes(text)
    # $NUMBA_CACHE_DIR is the base; a process started from this one inherits the keyed directory itself
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert compiled._cache_dir() == tmp_path / key
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(compiled.CACHE_DIR))
    assert compiled._cache_dir() == compiled.CACHE_DIR


RUN_ONE = """
from pipeline.setup.config import compose
from pipeline.setup.scenario import run
print(run(compose(["scenario=fig09_step_reference", "sim.t_end=0.1", "sim.engine=compiled"]))[0].outcome)
"""


def test_a_damaged_cache_entry_is_compiled_again(tmp_path):
    """A cache file numba cannot read back is a miss, not an error in every later run."""
    run(compose("fig09_step_reference", ["sim.t_end=0.1"]))  # the single-run engine in the cache
    copy = tmp_path / compiled.CACHE_DIR.name
    # the cache is live: another xdist worker may be writing an entry, through a temporary file numba
    # renames into place (gone between copytree's listing and its copy), so those are left out
    shutil.copytree(compiled.CACHE_DIR, copy, ignore=shutil.ignore_patterns("*.lock", "*.tmp.*"))
    from pipeline.sim.kernels import tree_key

    setup = build_setup(compose("fig09_step_reference")).setup
    found, sizes = compiled.parts(setup), "_".join(map(str, compiled.row_sizes(setup)))
    # the cheapest of the engine's kernels, for that run's law, plant, actuator and sizes
    (entry,) = copy.glob(f"sim_*/compiled._row_signals__{tree_key(*_fns(found))}_{sizes}-*.nbc")
    size = entry.stat().st_size
    entry.write_bytes(entry.read_bytes()[:1000])
    done = subprocess.run([sys.executable, "-c", RUN_ONE], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)})
    assert done.returncode == 0 and done.stdout.split() == ["ok"], done.stderr[-2000:]
    assert entry.stat().st_size > size // 2  # compiled again and written back whole (not byte for byte the
    pickle.loads(entry.read_bytes())         # same: numba's object code differs from one compilation to the next)
    # a damaged index: the same, through numba's own reader
    from numba.core.caching import IndexDataCacheFile

    index = IndexDataCacheFile(str(tmp_path), "f", "stamp")
    Path(index._index_path).write_bytes(b"\x80\x04not a pickle")
    with pytest.raises(pickle.UnpicklingError):  # numba's own behaviour
        index._load_index()
    with compiled.kernel_call():
        assert index._load_index() == {}


def test_compiled_code_is_the_model_functions():
    """One definition per equation: the engine compiles the model modules' own functions."""
    from pipeline.model.plants import base as plants_base
    from pipeline.sim import compiled_batch

    modules = {"cart_pendulum": cp, "two_wheel": tw, "actuators": act}
    expect = {"cart_pendulum": (cp.derivative, act.ideal_unlimited), "two_wheel+pwm": (tw.derivative, act.pwm_apply),
              "linear": (plants_base.linear_derivative4, act.ideal_unlimited), "motor": (cp.derivative, act.motor_apply)}
    for name, (deriv, apply) in expect.items():
        found = _loop_parts(name) if name in LOOPS else _parts()["lqr"]
        integrate, _ = compiled.kernels_for(*found, _rows(name if name in LOOPS else "lqr"))
        kernel = compiled_batch.kernels_for(*found, _kd(name if name in LOOPS else "lqr"))
        for k in (integrate, kernel):
            g = k.py_func.__globals__
            if "DERIV" not in g:  # the batch kernel: its run function holds them
                g = g["_run"].py_func.__globals__
            assert g["DERIV"].py_func.__code__ is deriv.__code__, name
            assert g["APPLY"].py_func.__code__ is apply.__code__, name
    # the plant's and actuator's functions call the equations' own functions by name
    assert {"affine_terms", "state_derivative"} <= set(cp.derivative.__code__.co_names)
    assert {"h_terms", "state_derivative"} <= set(tw.derivative.__code__.co_names)
    assert {"motor_lqr_voltage", "motor_drive"} <= set(act.motor_apply.__code__.co_names)
    assert {"pwm_voltage", "pwm_duty"} <= set(act.pwm_apply.__code__.co_names)
    assert "force_clip" in act.ideal_apply.__code__.co_names
    assert act.Ideal(5.0).compiled_actuator(1).apply is act.ideal_apply  # a limit: clipped
    # and the classes (the scipy path) call them: a changed function changes both paths
    src = {m: inspect.getsource(mod) for m, mod in modules.items()}
    assert "affine_terms(s, c, x[1], x[3]" in src["cart_pendulum"]
    assert "state_derivative(sin_cos(psi)[0], *self.h_terms(psi)" in src["two_wheel"]
    assert "motor_drive(omega, xa[1], va" in src["actuators"]
    assert "lyapunov_term(y[0] - r" in inspect.getsource(fl)
    # the controllers' laws: the engines compile the laws' own code, and the functions they call
    for name, found in _parts().items():
        integrate, _ = compiled.kernels_for(*found, _rows(name))
        assert integrate.py_func.__globals__["LAW"].py_func.__code__ is found[0].output.__code__, name
    fl_law = _laws()["io_lyapunov"].output
    assert fl_law is fl.lyapunov_law and "affine_terms" in fl_law.__code__.co_names
    made, _ = compiled.kernels_for(*_parts()["io_lyapunov"], _rows("io_lyapunov"))
    for callee in ("LAW", "DERIV"):  # the law and the plant call the same affine_terms (4.4)
        assert made.py_func.__globals__[callee].py_func.__globals__["affine_terms"].py_func.__code__ \
            is cp.affine_terms.__code__
    # make bench's reference kernel compiles the same objects
    from pipeline.sim import batch_reference

    assert batch_reference._affine.py_func is cp.affine_terms and batch_reference._lyap.py_func is fl.lyapunov_term
    # no equation typed a second time in the engines
    for engine in map(inspect.getsource, (compiled, compiled_batch, batch_reference)):
        for fragment in ("(alpha * s) ** 2", "c1 - h1 * b", "Kt * ia", "(nu - f4) / g4", "- c2 * g2"):
            assert fragment not in engine, fragment


def test_the_engines_name_no_model_class():
    """The engines are generic over the protocols of the controllers (CompiledLaw), plants
    (CompiledPlant) and actuators (CompiledActuator): no class of pipeline/model/ appears in them,
    they import no model module and have no kind codes."""
    import ast
    import re

    from pipeline import model
    from pipeline.sim import compiled_batch, kernels

    names = set()
    for path in Path(model.__file__).parent.rglob("*.py"):
        names |= set(re.findall(r"^class (\w+)", path.read_text(), re.M))
    assert {"LQR", "ServoLQR", "OpenLoop", "IOLyapunov", "CartPendulum", "DCMotorLQR"} <= names
    names -= {"CompiledLaw", "CompiledPlant", "CompiledActuator", "Controller", "Plant", "Actuator"}  # the protocols
    for module in (compiled, compiled_batch, kernels):
        source = inspect.getsource(module)
        words = set(re.findall(r"\w+", source))
        assert not (names & words), (module.__name__, sorted(names & words))
        imported = {n.module for n in ast.walk(ast.parse(source)) if isinstance(n, ast.ImportFrom)} | {
            a.name for n in ast.walk(ast.parse(source)) if isinstance(n, ast.Import) for a in n.names}
        assert not {m for m in imported if m and m.startswith("pipeline.model")}, module.__name__
        assert not re.search(r"\b(PLANT|ACT)_[A-Z]+\b", source), module.__name__  # no kind codes


def test_fallback_to_scipy_is_recorded():
    result, metrics, _ = run(compose("fig11_release_10deg", ["sim.method=DOP853", "sim.t_end=1"]))
    assert result.engine == metrics["engine"] == "scipy"
    assert any("sim.engine=compiled: sim.method=DOP853" in n for n in metrics["notes"])
    result, metrics, _ = run(compose("fig11_release_10deg", ["sim.t_end=1"]))
    assert metrics["engine"] == "compiled" and "notes" not in metrics
    result, metrics, _ = run(compose("fig11_release_10deg", ["sim.engine=scipy", "sim.t_end=1"]))
    assert metrics["engine"] == "scipy" and "notes" not in metrics


def test_a_method_asked_for_by_name_is_honoured():
    """auto picks LSODA for the stiff motor loop on scipy, which the compiled engine may replace by its
    Dormand-Prince; sim.method=LSODA named on the command line is run by scipy's LSODA, with a note."""
    base = ["actuator=dc_motor_lqr", "sim.t_end=0.5"]
    result, metrics, built = run(compose("fig09_step_reference", base))
    assert built.setup.method == "LSODA" and metrics["engine"] == "compiled"
    result, metrics, built = run(compose("fig09_step_reference", [*base, "sim.method=LSODA"]))
    assert metrics["engine"] == "scipy"
    assert any("sim.engine=compiled: sim.method=LSODA" in n for n in metrics["notes"])


def test_blowup_constant_is_written_once():
    """One definition (pipeline/sim/loop.py), which every engine imports."""
    from pipeline.sim import batch, compiled_batch, loop

    sim_dir = Path(loop.__file__).parent
    assert [p.name for p in sim_dir.glob("*.py") if "BLOWUP = " in p.read_text()] == ["loop.py"]
    assert compiled.BLOWUP is sim.BLOWUP is batch.BLOWUP is compiled_batch.BLOWUP is loop.BLOWUP


def test_wall_budget_ends_a_compiled_run():
    setup = build_setup(compose("fig12_noise_x_square", ["actuator=dc_motor_lqr", "sim.max_wall_s=0.001"])).setup
    res = compiled.simulate_compiled(setup)
    assert res.outcome == "solver_failed" and "sim.max_wall_s = 0.001 s spent" in res.message
    assert res.t_event < setup.t_end


def test_compiled_batch_progress_prints_by_tenths_and_changes_nothing(capsys):
    """``progress`` on the compiled batch: the runs go in ten slices with a line after each, and the
    result is the one-call result exactly (the slices are the same runs, each integrated alone)."""
    from pipeline.sim.batch import Runs, simulate_batch
    from pipeline.sim.compiled_batch import PROGRESS_CHUNKS

    s = build_setup(hydra_compose(["scenario=fig11_release_10deg", "sim.t_end=2"])).setup
    x0 = np.array([s.x0 * f for f in np.linspace(0.0, 9.0, 23)])  # up to 90 deg: some fall
    quiet = simulate_batch(s, Runs(x0), record=True, engine="compiled")
    capsys.readouterr()
    loud = simulate_batch(s, Runs(x0), record=True, engine="compiled", progress="roa test")
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == PROGRESS_CHUNKS and lines[-1].startswith(f"roa test: {len(x0)}/{len(x0)} runs done")
    assert len(set(quiet.outcome)) > 1 and list(loud.outcome) == list(quiet.outcome)
    for a, b in ((loud.z_final, quiet.z_final), (loud.t_event, quiet.t_event), (loud.rec, quiet.rec)):
        np.testing.assert_array_equal(a, b)


#: random starts of the ROA grid in the test below, besides its two edge rows
ROA_SAMPLE = 100


# both cases on one xdist worker: the first compiles the parallel batch kernel (the longest
# compilation of the engine on a fresh clone), the second loads it instead of compiling it again
@pytest.mark.xdist_group("compiled_batch")
@pytest.mark.parametrize("controller", ["io_lyapunov", "lqr", "io_linearization"])
def test_batch_engines_agree_on_roa_starts(controller):
    """A sample of the ROA grid's starts (conf/roa/grid/cart_theta): the compiled batch gives the
    numpy batch's outcomes run by run (the same RK4, step and event rules) and their final states to
    rounding; a few starts also through the single-run engines.

    The sample has every outcome the whole grid has (docs/testing.md): ``ok`` and the law's way of
    failing, ``singular`` for (4.7)/(4.19) (|cos theta| under the guard: the rows theta0 = +-90 deg,
    taken every 10th rate, where a random sample may have none: 262 of io_linearization's 10,201
    starts), ``fallen`` for the LQR; the random starts alone straddle the other two laws' boundary."""
    from dataclasses import replace

    from pipeline.analysis.roa import grid_axes, grid_starts
    from pipeline.sim.batch import Runs, simulate_batch, simulate_each

    cfg = hydra_compose([f"controller={controller}"], config_name="roa")
    s = build_setup(cfg).setup
    axes = grid_axes(cfg.roa.grid, s.plant)
    starts = grid_starts(axes, s.plant, s.x0)
    assert list(axes) == ["theta", "theta_dot"] and np.degrees(axes["theta"][[0, -1]]).tolist() == [-90, 90]
    n_rate = len(axes["theta_dot"])  # theta the slowest axis: its first and last rows
    edges = np.r_[0:n_rate:10, len(starts) - n_rate:len(starts):10]
    idx = np.union1d(np.random.default_rng(1).choice(len(starts), ROA_SAMPLE, replace=False), edges)
    runs = Runs(starts[idx])
    c = simulate_batch(s, runs)  # the default (sim.batch_engine)
    q = simulate_batch(s, runs, engine="numpy")
    assert (c.engine, q.engine) == ("compiled", "numpy")
    assert list(c.outcome) == list(q.outcome)
    assert set(c.outcome) == {"ok", "fallen" if controller == "lqr" else "singular"}
    if controller != "io_linearization":  # its only failures are at the guard: the random starts straddle too
        assert set(c.outcome[np.isin(idx, edges, invert=True)]) == set(c.outcome)
    assert np.allclose(c.z_final, q.z_final, rtol=1e-9, atol=1e-9, equal_nan=True)
    assert np.allclose(c.t_event, q.t_event, rtol=1e-9, atol=1e-12, equal_nan=True)
    few = Runs(starts[idx[::12]])
    each = simulate_each(replace(s, dt_out=1.0), few)
    assert list(each["outcome"]) == list(c.outcome[::12])


@functools.cache  # two tests take the noise, params and io_edge cases: composed and built once
def _kind_case(name):
    """``(setup, runs, dt)`` of one plant x actuator x controller case the compiled batch kernel has."""
    from pipeline.model.plants import perturbation, perturbed_params
    from pipeline.sim.batch import Runs

    if name.startswith("tw"):  # two-wheel, PWM driver, servo LQR (continuous / 4 ms ZOH: held commands)
        s = build_setup(compose(name, ["sim.t_end=3", "sim.dt_out=0.02"])).setup
        x0 = np.zeros((6, 4))
        x0[:, 1] = np.radians([5.0, -20.0, 40.0, -60.0, 80.0, -89.0])
        x0[:, 3] = [0.0, 1.0, -1.0, 0.5, 0.0, 0.0]
        return s, Runs(x0), 0.004
    if name == "motor":  # the DC motor's two states; a step its electrical pole allows
        s = build_setup(compose("fig09_step_reference", ["actuator=dc_motor_lqr", "sim.t_end=0.5"])).setup
        return s, Runs(np.tile(s.x0, (3, 1)) + np.array([[0, 0, 0.1, 0], [0, 0, -0.3, 1], [0, 0, 1.2, 2]])), 1e-4
    if name == "noise":  # measurement noise, one realization per run
        s = build_setup(compose("fig13_noise_x_theta_square", ["sim.t_end=4"])).setup
        return s, Runs(np.tile(s.x0, (3, 1)), noise_seeds={"x": [23341, 5, 6], "theta": [23342, 7, 8]}), 0.005
    if name == "linear":  # the printed linear model (4.1) under its LQR
        s = build_setup(compose("fig06_lqr_linear_theta5", ["sim.t_end=3"])).setup
        return s, Runs(np.tile(s.x0, (3, 1)) * np.array([[1.0], [3.0], [-6.0]])), 0.005
    if name == "params":  # the true plant perturbed per run, the controller nominal
        built = build_setup(compose("fig11_release_10deg", ["sim.t_end=5"]))
        pert = perturbation({"name": "cart_pendulum", "perturbation": {"fraction": 0.2, "seed": 0}})
        params = [perturbed_params(built.model.params, pert[0], seed, pert[2]) for seed in range(4)]
        return built.setup, Runs(np.tile(built.setup.x0, (4, 1)), params=params, make_plant=type(built.model)), 0.005
    # io_linearization: starts at the singularity, either side of it and past the fall angle
    s = build_setup(compose("fig11_release_10deg", ["controller=io_linearization", "sim.t_end=2"])).setup
    x0 = np.zeros((6, 4))
    x0[:, 2] = np.radians([89.9, -89.9, 30.0, 60.0, -45.0, 95.0])
    x0[:, 3] = [0.0, 0.0, 1.0, -2.0, 3.0, 0.0]
    return s, Runs(x0), 0.005


@pytest.mark.parametrize("name", ["tw_balance_tilt5", "tw_balance_tilt5_zoh", "motor", "noise", "params", "io_edge",
                                  "linear"])
def test_batch_engines_agree_on_every_kind(name):
    """Every plant, actuator and controller kind of the compiled batch kernel (and per-run noise
    and plant parameters): the numpy batch's outcomes run by run, states and event times to rounding."""
    from pipeline.sim.batch import simulate_batch

    s, runs, dt = _kind_case(name)
    c = simulate_batch(s, runs, dt, record=True, engine="compiled")
    if name == "motor":  # the numpy batch has no motor (its clipped voltage is scalar code): the single runs
        from pipeline.sim.batch import simulate_each

        each = simulate_each(s, runs)
        assert c.engine == "compiled" and list(c.outcome) == list(each["outcome"])
        states = [f"{k}_final" for k in s.plant.state_names]
        # RK4 at 0.1 ms against Dormand-Prince at rtol 1e-7: integration accuracy, not rounding
        assert np.allclose(c.z_final[:, :4], each[states].to_numpy(), rtol=1e-5, atol=1e-7)
        return
    q = simulate_batch(s, runs, dt, record=True, engine="numpy")
    assert (c.engine, q.engine) == ("compiled", "numpy")
    assert list(c.outcome) == list(q.outcome)
    assert np.allclose(c.z_final, q.z_final, rtol=1e-9, atol=1e-9, equal_nan=True)
    assert np.allclose(c.t_event, q.t_event, rtol=1e-9, atol=1e-12, equal_nan=True)
    assert np.allclose(c.rec, q.rec, rtol=1e-9, atol=1e-9, equal_nan=True)
    assert c.run_steps == q.run_steps


def test_the_shared_terms_kernel_is_the_plain_kernel(monkeypatch):
    """For io_edge's (4.7) on its own model, the kernel that hands the law the plant's own numbers
    (the model terms shared with the plant, computed once) gives what the kernel that evaluates
    both gives, bit for bit: it is the same function compiled again, not a second copy of the step."""
    from pipeline.sim import compiled_batch
    from pipeline.sim.batch import simulate_batch

    s, runs, dt = _kind_case("io_edge")
    found = compiled.parts(s)
    kd = compiled_batch.pack_kinds(s)
    shared, plain = (compiled_batch.kernels_for(*found, kd, flag) for flag in (True, False))
    assert shared is not plain and shared.py_func.__code__ is plain.py_func.__code__ is compiled_batch._batch.__code__
    run_shared, run_plain = (k.py_func.__globals__["_run"] for k in (shared, plain))
    assert run_shared.py_func.__code__ is run_plain.py_func.__code__ is compiled_batch._run.__code__
    assert (run_shared.py_func.__globals__["SHARED"], run_plain.py_func.__globals__["SHARED"]) == (True, False)
    c = simulate_batch(s, runs, dt, record=True, engine="compiled")  # takes the shared kernel
    original = compiled_batch.kernels_for
    monkeypatch.setattr(compiled_batch, "kernels_for", lambda *args: original(*args[:4], False))
    g = simulate_batch(s, runs, dt, record=True, engine="compiled")
    assert list(c.outcome) == list(g.outcome)
    for a, b in ((c.z_final, g.z_final), (c.t_event, g.t_event), (c.peak_abs_angle, g.peak_abs_angle), (c.rec, g.rec)):
        assert np.array_equal(a, b, equal_nan=True)


def test_reference_kernel_integrates_the_same_runs():
    """make bench's yardstick (pipeline.sim.batch_reference) does the batch engine's work on ROA
    starts: the same run-steps, and no event exactly where the engine has none."""
    from pipeline.analysis.roa import grid_axes, grid_starts
    from pipeline.sim.batch import Runs, simulate_batch
    from pipeline.sim.batch_reference import reference_batch

    cfg = hydra_compose(["controller=io_lyapunov"], config_name="roa")
    s = build_setup(cfg).setup
    starts = grid_starts(grid_axes(cfg.roa.grid, s.plant), s.plant, s.x0)
    idx = np.sort(np.random.default_rng(2).choice(len(starts), 200, replace=False))
    c = simulate_batch(s, Runs(starts[idx]), engine="compiled")
    ref = reference_batch(s, starts[idx], c.dt, 2)
    assert set(c.outcome) > {"ok"}
    assert ref["run_steps"] == c.run_steps
    assert list(ref["code"] == 0) == list(c.outcome == "ok")


def test_a_kernels_first_compilation_is_announced_once(tmp_path, monkeypatch, capsys):
    """Before a kernel compiles (no machine code in this process, no index of it in the cache) one
    line on stderr says what and that it happens once; a cached kernel, or a second call, says nothing."""
    from types import SimpleNamespace

    kernel = SimpleNamespace(py_func=compiled._integrate, signatures=[])  # the template each law's kernel copies
    monkeypatch.setattr(compiled, "CACHE_DIR", tmp_path)
    monkeypatch.setattr(compiled, "_LOOKED_UP", set())
    compiled.announce_compile(kernel, "the simulation engine")
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("compiling the simulation engine") and "once" in err[0]
    compiled.announce_compile(kernel, "the simulation engine")     # looked up already in this process
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(compiled, "_LOOKED_UP", set())
    (tmp_path / "sim_x").mkdir()
    (tmp_path / "sim_x" / "compiled._integrate-402.py311.nbi").write_bytes(b"")  # numba's index of it
    compiled.announce_compile(kernel, "the simulation engine")
    assert capsys.readouterr().err == ""
    compiled.announce_compile(SimpleNamespace(py_func=compiled._row_signals, signatures=["(f8,)"]), "x")
    assert capsys.readouterr().err == ""  # compiled in this process already
