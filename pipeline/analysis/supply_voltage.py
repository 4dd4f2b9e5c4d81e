"""The smallest motor supply voltage that still keeps the pendulum up, per closed-loop scenario.

For each closed-loop thesis scenario (Figs 9-13) and each motor-actuator variant
(``actuator=dc_motor_lqr``: Appendix C's code weights; ``dc_motor_lqr_text``: the text's
(4.20)), bisection on ``actuator.v_max`` (the clip on the armature voltage ``|Va|``):

- criterion: the run's outcome is ``ok`` (the pendulum never passes the fall angle nor
  the IO controller's cos(theta) guard over the scenario's horizon);
- bracket: first the run with unlimited voltage. If it fails, the published weighting
  fails on its own and the row says so (no bisection). Otherwise its peak ``|Va|`` is the
  upper end -- with ``v_max`` at that peak the clip never acts, so the run is the
  unlimited one and ``ok`` -- and 0 V (no drive) is the lower end; with ``lower`` (e.g.
  12 V, the supply the report assumes; the thesis states none) that voltage is tried first: a run that falls there
  is the lower end (one that holds, the upper end). Every end but 0 V is a run that was made;
- tolerance: bisect until the bracket is narrower than ``tol`` (default in conf/supply_voltage.yaml); the row
  gives both ends, ``v_min`` (smallest voltage found ``ok``) and ``v_fail`` (largest
  found failing). The rows are bisected together in rounds (one voltage per row and round,
  :func:`bisect`), so the runs of a round can go in parallel or through a cache (the report).

Bisection assumes that a run which holds at some voltage holds at every higher one;
nothing guarantees that for a nonlinear loop, so each row also gives the number of
runs, the peak current at ``v_min`` (the other number a motor driver must meet) and
whether the cart still settles on every reference segment there (``x_settles_at_v_min``).

``python -m pipeline.supply_voltage [--scenarios ...] [--actuators ...] [--tol V] [overrides]``
writes ``outputs/supply_voltage/min_supply_voltage.csv`` and ``.json``; extra
``key=value`` overrides apply to every run (e.g. ``actuator.reflect_inertia=true``).
"""
from __future__ import annotations

import copy
import functools
from concurrent.futures import ProcessPoolExecutor

import pandas as pd

from pipeline.core.validation import ConfigError
from pipeline.setup.config import conf_settings
from pipeline.setup.scenario import check_overrides_read, composed, run

#: the command's defaults (scenarios, actuators, tol, lower, jobs, out): conf/supply_voltage.yaml
DEFAULTS = conf_settings("supply_voltage.yaml")
#: the closed-loop thesis scenarios (Figs 9-13)
CLOSED_LOOP = tuple(DEFAULTS["scenarios"])


def overrides_for(scenario: str, actuator: str, overrides=(), v_max: float | None = None) -> list[str]:
    """The ``python -m pipeline.run`` overrides of one run of the table."""
    ov = [f"scenario={scenario}", f"actuator={actuator}", *overrides]
    if v_max is not None:
        ov.append(f"actuator.v_max={v_max!r}")
    return ov


@functools.lru_cache(maxsize=16)
def _base(scenario: str, actuator: str, overrides: tuple[str, ...]):
    """The row's config without a supply, composed once per process: a row's runs differ only in
    ``actuator.v_max``, which :func:`_run` sets on a copy, as the override would."""
    # sim=5 is one ConfigError naming it, +t_end=5 is refused, as by pipeline.run (it was ignored)
    cfg = composed(overrides_for(scenario, actuator, overrides))
    check_overrides_read(cfg, overrides)  # an override the runs would not read is refused, as by pipeline.run
    return cfg


def _run(scenario: str, actuator: str, overrides: tuple[str, ...], v_max: float | None) -> dict:
    cfg = copy.deepcopy(_base(scenario, actuator, tuple(overrides)))
    if v_max is not None and "v_max" in cfg.actuator:
        cfg.actuator.v_max = v_max
    elif v_max is not None:  # an actuator without a supply: the override's own one-line refusal
        cfg = composed(overrides_for(scenario, actuator, overrides, v_max))
    _, metrics, built = run(cfg)
    return {**metrics, "figure": built.cfg["scenario"].get("figure"),
            "actuator_info": built.setup.actuator.describe()}


class Bracket:
    """One row's bisection state: ``lo`` the largest voltage found failing (0: none yet),
    ``hi`` the smallest found holding, ``at_hi`` that run's metrics. Every end other than
    0 V is a run that was made."""

    def __init__(self, hi: float, at_hi: dict, lower: float = 0.0):
        self.lo, self.hi, self.at_hi, self.runs = 0.0, hi, at_hi, 0
        #: voltages tried before bisecting, each only while it lies inside the bracket: ``lower`` (e.g.
        #: the report's assumed 12 V)
        self.probes = [float(lower)] if lower > 0.0 else []

    @property
    def probe(self) -> float | None:
        """The next probe inside the bracket, or None (the rest is bisection)."""
        while self.probes and not self.lo < self.probes[0] < self.hi:
            self.probes.pop(0)
        return self.probes[0] if self.probes else None

    def candidate(self, tol: float) -> float | None:
        """The next voltage to try, or None when the bracket is narrower than ``tol`` (or than
        the floats between its ends)."""
        if self.probe is not None:
            return self.probe
        mid = 0.5 * (self.lo + self.hi)
        # a tol below the floats' spacing would never be met: stop where the midpoint is an end
        return None if self.hi - self.lo <= tol or not self.lo < mid < self.hi else mid

    def update(self, v: float, metrics: dict) -> None:
        self.runs += 1
        if self.probes and self.probes[0] == v:
            self.probes.pop(0)
        if metrics["outcome"] == "ok":
            self.hi, self.at_hi = v, metrics
        else:
            self.lo = v


def bisect(brackets: dict, evaluate, tol: float) -> None:
    """Narrow every bracket to ``tol`` in rounds: each round tries one voltage per unfinished
    row, all of them through ``evaluate([(key, v), ...]) -> [metrics, ...]`` at once (so a
    caller can run them in parallel, or through a cache)."""
    while True:
        todo = [(k, v) for k, b in brackets.items() if (v := b.candidate(tol)) is not None]
        if not todo:
            return
        for (k, v), m in zip(todo, evaluate(todo)):
            brackets[k].update(v, m)


def start_row(scenario: str, actuator: str, free: dict, tol: float) -> dict:
    """A table row from the unlimited run ``free`` (its metrics, with ``actuator`` info)."""
    info = free.get("actuator_info") or free.get("actuator") or {}
    if "peak_abs_Va" not in free:
        raise ConfigError(f"actuator={actuator} reports no armature voltage Va; it is not a motor actuator")
    row = {"scenario": scenario, "figure": free.get("figure"), "actuator": actuator, "variant": info.get("variant"),
           "Q": info.get("Q"), "reflect_inertia": info.get("reflect_inertia"),
           "outcome_unlimited": free["outcome"], "t_event_unlimited": free["t_event"],
           "peak_Va_unlimited": free["peak_abs_Va"], "peak_ia_unlimited": free["peak_abs_ia"],
           "peak_F_delivered_unlimited": free["peak_abs_F_delivered"],
           "peak_theta_deg_unlimited": free.get("peak_abs_theta_deg"),
           "v_min": None, "v_fail": None, "peak_ia_at_v_min": None, "x_settles_at_v_min": None,
           "theta_peak_deg_at_v_min": None,
           "tol": tol, "runs": 1}
    if free["outcome"] != "ok":
        row["note"] = (f"falls even with unlimited voltage ({free['outcome']} at t = {free['t_event']:.2f} s): "
                       f"this weighting does not hold the pendulum")
    return row


def finish_row(row: dict, b: Bracket) -> dict:
    at_hi = b.at_hi
    row.update(v_min=b.hi, v_fail=b.lo if b.lo > 0 else None, peak_ia_at_v_min=at_hi["peak_abs_ia"],
               x_settles_at_v_min=all(g["settling_time_x"] is not None for g in at_hi.get("segments", [])),
               theta_peak_deg_at_v_min=at_hi.get("peak_abs_theta_deg"), runs=row["runs"] + b.runs,
               note=bracket_note(b))
    return row


def bracket_note(b: Bracket) -> str:
    """The row's note: the ends of its bracket that were runs. 0 V is the bracket's lower end without
    a run, so it is never said to fall (``--tol 1e308`` tries no voltage below the unlimited run's)."""
    if b.lo > 0:
        return f"holds at {b.hi:.2f} V, falls at {b.lo:.2f} V"
    if b.runs == 0:
        return (f"holds at {b.hi:.2f} V (the unlimited run's peak |Va|); no lower voltage tried: the bracket "
                f"[0, {b.hi:.2f}] V is within the tolerance")
    return f"holds at {b.hi:.2f} V; no voltage tried fell (0 V, the bracket's lower end, is not run)"


def min_supply_voltage(scenario: str, actuator: str, overrides, tol: float, lower: float = 0.0) -> dict:
    """One table row: the unlimited run, then bisection on ``actuator.v_max`` (see module doc)."""
    return _table([(scenario, actuator)], tuple(overrides), tol, lower, None)[0]


def _row_run(args) -> dict:
    return _run(*args)


def table_rows(tasks, evaluate, tol: float, lower: float = 0.0, narrow=None) -> list[dict]:
    """The table's rows for ``tasks`` (``[(scenario, actuator), ...]``), every run through
    ``evaluate([(scenario, actuator, v_max or None), ...]) -> [metrics, ...]`` (so a caller
    can run a round in parallel, or through a cache). The rows are bisected together, one
    voltage per row and round; a row's voltages depend only on its own runs. Rows whose
    scenario is not in ``narrow`` (None: every row) get only the first probe at ``lower``."""
    frees = evaluate([(s, a, None) for s, a in tasks])
    rows = [start_row(s, a, free, tol) for (s, a), free in zip(tasks, frees)]
    narrowed = [narrow is None or s in narrow for s, _ in tasks]
    brackets = {i: Bracket(float(free["peak_abs_Va"]), free, lower)
                for i, free in enumerate(frees) if free["outcome"] == "ok"}
    chosen = {i: b for i, b in brackets.items() if narrowed[i]}
    bisect(chosen, lambda todo: evaluate([(*tasks[i], v) for i, v in todo]), tol)
    for i, b in brackets.items():
        if i not in chosen and b.probe is not None:
            b.update(b.probe, evaluate([(*tasks[i], b.probe)])[0])
        finish_row(rows[i], b)
        rows[i]["narrowed"] = i in chosen
    return rows


def _table(tasks, overrides, tol, lower, pool) -> list[dict]:
    mapper = pool.map if pool is not None else map
    rows = table_rows(tasks, lambda todo: list(mapper(_row_run, [(s, a, overrides, v) for s, a, v in todo])),
                      tol, lower)
    for row in rows:
        row.pop("narrowed", None)  # every row is
    return rows


def check_no_group_choice(overrides) -> None:
    """``actuator=<name>`` or ``scenario=<name>`` among the overrides would replace every row's own
    choice (:func:`overrides_for` puts the row's first), and the error or table would name the row's."""
    for o in overrides:
        group = o.split("=", 1)[0].lstrip("+~")
        if group in ("actuator", "scenario"):
            raise ConfigError(f"{o}: each row's {group} is chosen with --{group}s (the table's {group}s), "
                              f"not by an override")


def min_supply_voltage_table(scenarios, actuators, overrides, tol: float, jobs: int, lower: float) -> pd.DataFrame:
    """The table (one row per scenario and actuator variant) as a DataFrame. The rows are
    bisected together, one voltage per row and round, the round's runs in ``jobs`` processes."""
    check_no_group_choice(overrides)
    tasks = [(s, a) for a in actuators for s in scenarios]
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            rows = _table(tasks, tuple(overrides), tol, lower, pool)
    else:
        rows = _table(tasks, tuple(overrides), tol, lower, None)
    return pd.DataFrame(rows)
