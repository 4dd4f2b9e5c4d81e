"""Robustness: Monte Carlo over the true plant's parameters and over noise seeds.

``python -m pipeline.robustness [overrides]`` runs the configured scenario (by
default Fig. 9, the 0.5 m cart step; the multirun adds Fig. 11, released from
10 deg) ``robustness.n`` times with the batch engine (:mod:`pipeline.sim.batch`):

- ``robustness.study=parameters``: run ``i`` simulates the plant with
  ``plant.perturbation = {fraction: robustness.fraction, seed: robustness.seed + i}``
  -- each of ``plant.perturbation.params`` (M, m, l, J, Beq, Bp) scaled by its own
  factor uniform in ``[1 - f, 1 + f]``, +/-20 % by default -- while the controller
  keeps the nominal model. Run ``i`` alone is
  ``python -m pipeline.run ... plant.perturbation.fraction=0.2 plant.perturbation.seed=<seed + i>``.
- ``robustness.study=noise``: run ``i`` draws every noisy channel of the scenario
  (Figs. 12/13) with seed ``configured seed + i * (number of channels)``, so run 0
  is the scenario as configured and no two channels or runs share a realization.
- ``robustness.study=parameters+noise``: both at once.

One study over many jobs: ``robustness.shards=N`` with ``'robustness.shard=range(N)'``
swept. Job ``k`` draws the seeds and factors of all ``n`` runs exactly as the unsharded
study does and simulates the contiguous slice ``floor(n k/N) .. floor(n (k+1)/N) - 1``
(:func:`pipeline.analysis.roa.shard_slice`); :func:`merge_shards` joins the slices into
the table and summary of the unsharded study.

A run **succeeds** when it is recovered by the rule of :mod:`pipeline.analysis.roa` (no
event over the horizon, ends within ``upright_deg``/``upright_rate`` of
upright, and the cart ends within ``cart_settle_m`` of its reference at ``t_end``
moving slower than ``cart_settle_rate``); ``pendulum_up`` (summary
``pendulum_up_rate``) is the pendulum-only rule. Per run, from the trajectory sampled every ``sim.dt_out``: peak
``|angle|``; the angle's settling time into ``metrics.angle_band_deg`` (from 0,
as in ``metrics.json``); the reference state's settling time after the last
reference change (the band of :mod:`pipeline.sim.metrics`), all with
:func:`pipeline.sim.metrics.settling_time`.

Writes into the run directory (``outputs/analysis/robustness/<study>/<scenario>/<plant>/<actuator>/<controller>/``)
``runs.csv``, ``summary.json`` and ``distributions.png``/``.svg``; after a
multirun, :class:`SummaryCallback` writes ``summary.csv`` and the comparison
figure ``robustness.png``/``.svg`` into the sweep directory.
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from pipeline.analysis.roa import apply_rule, cart_reference, rule_settings, shard_slice
from pipeline.core.validation import ConfigError, checked, choice, flag, integer, mapping, n_jobs, setting, wall_budget
from pipeline.model.plants import perturbation_factors, perturbation_keys, perturbed_params
from pipeline.setup.scenario import build_setup, check_batch_work, check_runs, limits
from pipeline.sim.batch import Runs, batch_refusal, simulate_batch
from pipeline.sim.metrics import settings as metric_settings
from pipeline.sim.metrics import settling_time

QUANTILES = (0.05, 0.5, 0.95)
STUDIES = ("parameters", "noise", "parameters+noise")


#: the keys of ``robustness`` (conf/robustness.yaml sets each): another one is a typo, refused
KEYS = ("n", "study", "fraction", "seed", "upright_deg", "upright_rate", "cart_settle_m", "cart_settle_rate", "dt",
        "n_jobs", "shards", "shard", "progress", "max_wall_s")
#: numpy's seeds are int64: run i's seed is robustness.seed + i
MAX_SEED = 2**63 - 1


def settings(cfg: Mapping[str, Any]) -> dict:
    r = mapping("robustness", cfg.get("robustness"), KEYS)

    def get(key):
        return setting(r, key, "robustness")

    n = checked("robustness.n", get("n"), "positive")
    if n != int(n):
        raise ConfigError(f"robustness.n must be an integer, got {get('n')!r}")
    opt = {
        "n": int(n), "study": choice("robustness.study", get("study"), STUDIES),
        "fraction": checked("robustness.fraction", get("fraction"), "nonnegative"),
        "seed": integer("robustness.seed", get("seed")),
        "dt": None if get("dt") is None else checked("robustness.dt", get("dt"), "positive"),
        "n_jobs": n_jobs("robustness.n_jobs", get("n_jobs")),
        **rule_settings(get, "robustness"),
        "progress": flag("robustness.progress", get("progress")),
        "max_wall_s": wall_budget("robustness.max_wall_s", get("max_wall_s")),
    }
    opt["limits"] = limits(cfg.get("sim") or {})
    check_runs(opt["n"], "robustness.n", opt["limits"]["runs"], "a study of")
    if opt["seed"] + opt["n"] > MAX_SEED:
        raise ConfigError(f"robustness.seed={opt['seed']:.3g} + robustness.n={opt['n']} must not exceed 2**63 - 1 "
                          f"(the seeds seed + i are int64)")
    shards = integer("robustness.shards", get("shards"), 1)
    shard = integer("robustness.shard", get("shard"), 0)
    if shard >= shards:
        raise ConfigError(f"robustness.shard must be in [0, robustness.shards) = [0, {shards}), got {shard}")
    if shards > opt["n"]:
        raise ConfigError(f"robustness.shards={shards} is more than robustness.n={opt['n']} runs: a shard "
                          f"would be empty")
    opt.update(shards=shards, shard=shard)
    if opt["fraction"] >= 1:
        raise ConfigError(f"robustness.fraction must be < 1, got {opt['fraction']:g}")
    opt["parameters"], opt["noise"] = (k in opt["study"].split("+") for k in ("parameters", "noise"))
    return opt


def monte_carlo_runs(built, opt: dict) -> tuple[Runs, pd.DataFrame]:
    """The ``Runs`` of the study and a table of what each run drew (seeds, factors)."""
    c, s, model = built.cfg, built.setup, built.model
    n = opt["n"]
    drawn: dict[str, Any] = {"run": np.arange(n)}
    params = make_plant = None
    if opt["parameters"]:
        if (c["plant"].get("model", "nonlinear")) != "nonlinear":
            raise ConfigError("robustness.study=parameters needs plant.model=nonlinear")
        keys = perturbation_keys(c["plant"])
        seeds = opt["seed"] + np.arange(n)
        params = [perturbed_params(model.params, opt["fraction"], int(k), keys) for k in seeds]
        drawn["perturbation_seed"] = seeds
        # the factors as drawn, not perturbed / nominal: a nominal 0 (two-wheel Jw) divided by zero
        factors = np.array([perturbation_factors(opt["fraction"], int(k), len(keys)) for k in seeds])
        for i, k in enumerate(keys):
            drawn[f"{k}_factor"] = factors[:, i]
        make_plant = lambda p: s.actuator.plant_for(type(model)(p))  # noqa: E731
    noise_seeds = {}
    if opt["noise"]:
        if not s.noise:
            raise ConfigError("robustness.study=noise: the scenario has no signals.noise channel")
        for k, n_obj in s.noise.items():
            if n_obj.seed + n * len(s.noise) > MAX_SEED:
                raise ConfigError(f"signals.noise.{k}.seed={n_obj.seed}: with robustness.n={n} the noise seeds "
                                  f"seed + i * {len(s.noise)} exceed 2**63 - 1 (int64)")
            noise_seeds[k] = n_obj.seed + np.arange(n) * len(s.noise)
            drawn[f"noise_seed_{k}"] = noise_seeds[k]
    return Runs(np.tile(s.x0, (n, 1)), params=params, make_plant=make_plant, noise_seeds=noise_seeds), \
        pd.DataFrame(drawn)


def run_metrics(setup, result, metrics_cfg: Mapping[str, Any]) -> pd.DataFrame:
    """Peak angle and settling times of every run of a recorded batch (see module docstring)."""
    cfg = metric_settings(metrics_cfg)
    plant = setup.plant
    t = result.t_rec
    ia = plant.index(plant.angle_state)
    ref = plant.reference_state
    # the last change of the reference: settling of the reference state is measured from there
    changes = [b for b in setup.reference.breakpoints(setup.t_end) if 0 < b < setup.t_end]
    t_last = max(changes) if changes else 0.0
    target = cart_reference(setup)  # the level held at the end, not a change at t_end itself
    band_a = math.radians(cfg["angle_band_deg"])
    rows = []
    for i in range(result.n_runs):
        a = result.rec[:, ia, i]
        keep = np.isfinite(a)
        row = {"peak_abs_angle_deg": float(np.degrees(np.max(np.abs(a[keep])))) if keep.any() else math.nan}
        st = settling_time(t[keep], a[keep], 0.0, band_a) if result.outcome[i] == "ok" else None
        row["settling_time_angle"] = math.nan if st is None else st
        if ref:
            seg = keep & (t >= t_last - 1e-12)
            xr = result.rec[seg, plant.index(ref), i]
            band = max(cfg["ref_band_rel"] * abs(target - xr[0]), cfg["ref_band_abs"]) if xr.size else 0.0
            st = settling_time(t[seg], xr, target, band) if result.outcome[i] == "ok" and xr.size else None
            row[f"settling_time_{ref}"] = math.nan if st is None else st - t_last
        rows.append(row)
    return pd.DataFrame(rows)


def study(cfg, label: str | None = None, perturb=None) -> tuple[pd.DataFrame, dict]:
    """``(one row per Monte Carlo run, summary)`` for the configured scenario and controller;
    ``perturb`` (None but in the figure regression, pipeline/testing/golden.py): a rounding-level
    change, ``perturb.built(setup, "robustness")`` applied to the built objects before any run."""
    started = time.monotonic()  # robustness.max_wall_s counts from here
    built = build_setup(cfg)
    c, s = built.cfg, built.setup
    if perturb is not None:
        perturb.built(s, "robustness")
    opt = settings(c)
    check_batch_work(s.t_end, opt["dt"], "robustness.dt", opt["limits"])
    if s.plant.angle_state is None:
        raise ConfigError(f"robustness needs a plant with an angle state; {s.plant.name} has none")
    runs, drawn = monte_carlo_runs(built, opt)
    shard = None
    if opt["shards"] > 1:  # this job's contiguous slice; the draws are those of the whole study
        sl = shard_slice(opt["n"], opt["shard"], opt["shards"])
        shard = {"index": opt["shard"], "of": opt["shards"], "runs": [sl.start, sl.stop], "n": opt["n"]}
        runs, drawn = runs.subset(np.arange(sl.start, sl.stop)), drawn.iloc[sl].reset_index(drop=True)
    reason = batch_refusal(s, runs)
    if reason is not None:
        raise ConfigError(f"robustness needs a closed loop that a batch engine runs (sim.batch_engine="
                          f"{s.batch_engine}): {reason}")
    t0 = time.perf_counter()
    try:
        res = simulate_batch(s, runs, opt["dt"], record=True, n_jobs=opt["n_jobs"],
                             progress=f"robustness {label}" if opt["progress"] else False,
                             deadline=None if opt["max_wall_s"] is None else started + opt["max_wall_s"])
    except ValueError as exc:  # a step that does not fit the signals' breakpoints or dt_out
        raise ConfigError(f"robustness.dt: {exc}") from None
    seconds = time.perf_counter() - t0
    # the peak from the samples every sim.dt_out (as metrics.json), not the engine's step grid
    frame = res.frame().drop(columns=[f"{k}0" for k in s.plant.state_names] + ["peak_abs_angle_deg"])
    table = pd.concat([drawn, frame, run_metrics(s, res, c.get("metrics"))], axis=1)
    apply_rule(table, s, opt, column="success")
    summary: dict[str, Any] = {
        "label": label or c["controller"]["name"], "scenario": c["scenario"]["name"],
        "controller": s.controller.describe(), "actuator": s.actuator.describe(), "plant": s.plant.name,
        "study": opt["study"], "n": opt["n"], "fraction": opt["fraction"] if opt["parameters"] else None,
        "perturbed_params": [k[:-7] for k in drawn.columns if k.endswith("_factor")],
        "seed": opt["seed"] if opt["parameters"] else None,
        "success_rate": None, "pendulum_up_rate": None, "outcomes": None,
        "rule": {"upright_deg": opt["upright_deg"], "upright_rate": opt["upright_rate"],
                 "cart_settle_m": opt["cart_settle_m"] if s.plant.cart_state else None,
                 "cart_settle_rate": opt["cart_settle_rate"] if s.plant.cart_state else None,
                 "cart_ref": cart_reference(s)},
        "dt": res.dt, "seconds": seconds, "t_end": s.t_end,
    }
    if res.unfinished:  # runs the command's budget ended first (solver_failed, as past sim.max_wall_s)
        summary["budget"] = {"max_wall_s": opt["max_wall_s"], "unfinished": int(res.unfinished)}
    if shard is None:
        return table, summarize(summary, table)
    # a part: the rates and quantiles come from the merged shards (merge_shards)
    return table, {**summary, "n": int(len(table)), "shard": shard}


def summarize(summary: dict, table: pd.DataFrame) -> dict:
    """The figures of a whole study (a table with ``success``) into ``summary``: rates, outcome
    counts, and quantiles over the successful runs."""
    ok = table[table["success"]]
    # the reference state's settling column (settling_time_x), if the plant has one
    refs = [c for c in table if c.startswith("settling_time_") and c != "settling_time_angle"]
    summary.update({
        "n": int(len(table)), "success_rate": float(table["success"].mean()),
        "pendulum_up_rate": float(table["pendulum_up"].mean()),
        "outcomes": {k: int(v) for k, v in table["outcome"].value_counts().items()},
    })
    for col in ["peak_abs_angle_deg", "settling_time_angle", *refs]:
        v = ok[col].dropna()
        summary[col] = {"n": int(v.size), "mean": float(v.mean()) if v.size else None,
                        **{f"q{int(100 * q):02d}": (float(v.quantile(q)) if v.size else None) for q in QUANTILES},
                        "max": float(v.max()) if v.size else None}
    return summary


def merge_shards(parts: list[tuple[pd.DataFrame, dict]]) -> tuple[pd.DataFrame, dict]:
    """One case's shards ``(runs table, summary)`` -> the table and summary of the unsharded study.

    Raises ``ValueError`` naming what is missing if the parts are not every shard of one study.
    """
    parts = sorted(parts, key=lambda p: p[1]["shard"]["index"])
    first = parts[0][1]
    n_shards, n = first["shard"]["of"], first["shard"]["n"]
    have = [p[1]["shard"]["index"] for p in parts]
    if have != list(range(n_shards)):
        raise ValueError(f"shards {sorted(set(range(n_shards)) - set(have))} of {n_shards} missing (have {have})")
    if any((p[1]["shard"]["of"], p[1]["shard"]["n"]) != (n_shards, n) for p in parts):
        raise ValueError("the shards come from different studies (robustness.n or robustness.shards differ)")
    table = pd.concat([p[0] for p in parts], ignore_index=True)
    if table["run"].tolist() != list(range(n)):
        raise ValueError(f"the shards hold runs {table['run'].min()}..{table['run'].max()} "
                         f"({len(table)} rows), not 0..{n - 1}")
    summary = {k: v for k, v in first.items() if k != "shard"}
    summary["seconds"] = float(sum(p[1]["seconds"] for p in parts))  # summed over the jobs
    summary["merged_from"] = n_shards
    spent = [p[1]["budget"] for p in parts if p[1].get("budget")]
    if spent:
        summary["budget"] = {**spent[0], "unfinished": int(sum(b["unfinished"] for b in spent))}
    return table, summarize(summary, table)


# -- figures and tables (functions of saved data) -------------------------------------------
