"""Bad input to the batch commands (``pipeline.roa``, ``pipeline.robustness``): a section that is not
a mapping, a flag that is not a boolean, a worker count of 0, or work beyond ``sim.limits`` (a grid
of 10^11 starts, a step of 1 ns, 10^9 Monte Carlo samples) is one ConfigError line naming the key,
raised before anything is allocated -- these used to end in ``AttributeError`` or ``MemoryError``, or
in a process the machine had to kill. docs/bad-input.md, class 3."""
from __future__ import annotations

import pytest

from pipeline.analysis import roa, robustness
from pipeline.core.validation import ConfigError
from pipeline.setup.config import compose
from tests.conftest import in_process

#: what each case needs from its command: nothing here may reach a simulation
ROA_CASES = [
    ("roa.grid=5", "roa.grid must be a mapping"),
    ("roa.grid.theta=5", "roa.grid.theta must be a mapping"),
    ("+roa.grid.theta.nn=3", "roa.grid.theta has unknown key(s): nn"),
    ("roa.line=3", "roa.line must be a mapping"),
    ("roa.n_jobs=0", "roa.n_jobs must be an integer >= 1"),
    ("roa.progress=maybe", "roa.progress must be true or false"),
    ("roa.dt=1e-9", "roa.dt=1e-09 with sim.t_end=20 asks for 2e+10 steps per run"),
    ("roa.grid.theta.n=1e9", "roa.grid: 1000000000 x 101 = 1.01e+11 runs, more than sim.limits.runs=1e+07"),
    ("roa.line.step=1e-12", "roa.line.step: roa.line.max / step asks for 3.14e+12 runs"),
    # found by the bad-input audit (session 7): each used to end after the simulation, or run silently
    ("roa.grid.theta.max=${roa.grid.theta.min}", "roa.grid.theta: n=101 starts need min < max"),  # heatmap crash
    ("roa.grid.theta={min:-1e308,max:1e308}", "roa.grid.theta: n=101 starts need min < max (and max - min finite)"),
    ("roa.line.step=10", "roa.line.step=10 must be <= roa.line.max=1.5708"),  # IndexError in the summary
    ("+roa.verfy=5", "roa has unknown key(s): verfy"),                          # ignored
    ("roa.verify=1.5", "roa.verify must be an integer >= 0"),                   # truncated to 1
    ("roa.shards=20000", "roa.shards=20000 is more than the grid's 10201 starts"),  # empty shards
]
ROBUSTNESS_CASES = [
    ("robustness.n=1e9", "robustness.n: a study of 1e+09 runs, more than sim.limits.runs=1e+07"),
    ("robustness.dt=1e-9", "robustness.dt=1e-09 with sim.t_end=20 asks for 2e+10 steps per run"),
    ("robustness.progress=maybe", "robustness.progress must be true or false"),
    ("robustness.n_jobs=0", "robustness.n_jobs must be an integer >= 1"),
    # found by the bad-input audit (session 7)
    ("robustness.seed=1e300", "robustness.seed=1e+300 + robustness.n=200 must not exceed 2**63 - 1"),  # internal OverflowError
    ("robustness.seed=1.5", "robustness.seed must be an integer >= 0"),     # truncated to 1
    ("robustness=5", "robustness must be a mapping"),                        # internal TypeError
    ("+robustness.nn=5", "robustness has unknown key(s): nn"),              # ignored
    ("robustness.shards=300", "robustness.shards=300 is more than robustness.n=200 runs"),  # internal numba TypingError
]


def _refused(call, cfg, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        call(cfg)
    assert message in str(info.value) and "\n" not in str(info.value), str(info.value)


@pytest.mark.parametrize("override, message", ROA_CASES)
def test_roa_refuses(override, message):
    _refused(roa.region_of_attraction, compose([override], config_name="roa"), message)


@pytest.mark.parametrize("override, message", ROBUSTNESS_CASES)
def test_robustness_refuses(override, message):
    _refused(robustness.study, compose([override], config_name="robustness"), message)


def test_the_limits_are_the_configs():
    """sim.limits.runs is read from the config: raised, the same grid passes the count and meets the
    next check (the step), which comes before any start is built."""
    grid = "roa.grid.theta.n=200001"
    _refused(roa.region_of_attraction, compose([grid, "roa.dt=1e-9"], config_name="roa"),
             "roa.grid: 200001 x 101 = 2.02e+07 runs, more than sim.limits.runs=1e+07")
    _refused(roa.region_of_attraction, compose([grid, "roa.dt=1e-9", "sim.limits.runs=1e8"], config_name="roa"),
             "roa.dt=1e-09")


@pytest.mark.parametrize("module, override, key", [("pipeline.roa", "roa.grid.theta.n=1e9", "roa.grid"),
                                                   ("pipeline.robustness", "robustness.n=1e9", "robustness.n")])
def test_the_command_says_it_in_one_line_and_writes_nothing(tmp_path, module, override, key):
    out = tmp_path / "out"
    proc = in_process(module, override, f"hydra.run.dir={out}")
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and lines[0].startswith(f"error: {key}"), proc.stderr
    assert not out.exists()


def test_a_study_of_a_plant_with_a_zero_parameter_records_the_drawn_factors():
    """The two-wheel document's Jw = 0 and fw = 0: the factor column was perturbed / nominal, a
    ZeroDivisionError (internal) before any run; now the factors as drawn, and the parameter stays 0."""
    from pipeline.model.plants import perturbation_factors

    cfg = compose(["scenario=tw_balance_tilt5", "robustness.n=2", "sim.t_end=0.2", "robustness.progress=false",
                   "sim.batch_engine=numpy"], config_name="robustness")
    table, _ = robustness.study(cfg)
    columns = [c for c in table.columns if c.endswith("_factor")]
    assert "Jw_factor" in columns and "fw_factor" in columns
    for seed in (0, 1):  # robustness.seed=0: run i draws with seed i
        drawn = perturbation_factors(0.2, seed, len(columns))
        assert list(table.loc[seed, columns]) == list(drawn)
        assert all(0.8 <= f <= 1.2 for f in drawn)


def test_noise_seeds_beyond_int64_are_refused():
    """A noise study's seeds are seed + i * channels: a seed of 1e30 ended in numpy's OverflowError."""
    _refused(robustness.study, compose(["scenario=fig12_noise_x_square", "robustness.study=noise",
                                        "signals.noise.x.seed=1e30"], config_name="robustness"),
             "signals.noise.x.seed=1000000000000000019884624838656: with robustness.n=200 the noise seeds")
