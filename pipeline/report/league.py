"""Report items: the controller league (pipeline/analysis/league.py, conf/league.yaml, docs/league.md) --
the scorecard, its bar chart and what it says, each row computed once into the report's cache."""
from __future__ import annotations

from types import SimpleNamespace

import pandas as pd

from pipeline.analysis.league import COLUMNS, not_applicable, parts, rows, score_part
from pipeline.report import registry as reg
from pipeline.report.beyond import FORCE_BOUND_N
from pipeline.setup.config import compose, to_plain
from pipeline.store.memo import memo_ok
from pipeline.store.runs import Task

#: the league's settings, the bounded region's force the motor's stall force at the assumed supply (as the
#: report's bounded region of attraction, report.beyond)
LEAGUE = {**to_plain(compose(config_name="league"))["league"], "force_limit": FORCE_BOUND_N}
ROWS = rows(LEAGUE)
#: the settings every row is measured with (a memo's key holds them: a changed setting measures again)
SETTINGS = {k: v for k, v in LEAGUE.items() if k not in ("rows", "chattering")}
#: each row's measurements (its league.not_applicable left out)
PARTS = {r: parts(LEAGUE, r) for r in ROWS}
#: rough CPU s of a row's measurement, to start the long ones first: MPC's runs go on scipy, a QP every 20 ms
COST = {"MPC": 5.0}


def _payload(label: str, part: str) -> dict:
    return {"row": label, "overrides": ROWS[label], "part": part, "settings": SETTINGS}


def _score(ctx, label: str) -> dict:
    out: dict = {}
    for part in PARTS[label]:
        out.update(ctx.memo("league", _payload(label, part), lambda part=part: score_part(part, ROWS[label], LEAGUE)))
    return out


def league_task(cache_dir: str, label: str, part: str) -> str:
    """A prefetch task: one measurement of one row in a worker of the report's first phase."""
    from pipeline.report.report import Context

    ctx = Context(SimpleNamespace(cache_dir=cache_dir))
    ctx.memo("league", _payload(label, part), lambda: score_part(part, ROWS[label], LEAGUE))
    return f"league {label} {part}"


def _prefetch(ctx) -> list[Task]:
    return [Task(f"league {r} {p}", COST.get(r, 1.0), league_task, (r, p)) for r in ROWS for p in PARTS[r]
            if not memo_ok(ctx.runner.cache_dir, "league", _payload(r, p))]


def _card(ctx) -> pd.DataFrame:
    return pd.DataFrame([{"row": r, **_score(ctx, r),
                          "not_applicable": "; ".join(f"{k}: {v}" for k, v in not_applicable(LEAGUE, r).items())}
                         for r in ROWS]).reindex(columns=["row", *COLUMNS, *_EXTRA]).astype({c: float for c in COLUMNS})


#: the scorecard's other columns (besides COLUMNS): a row without a part has them empty
_EXTRA = ("roa_engine", *(f"mc_{int(round(100 * f))}{s}" for f in LEAGUE["monte_carlo"]["fractions"]
                          for s in ("", "_lo", "_hi")), "motor_outcome", "supply_v", "v_fail_supply",
          "hanging_upright_at_end", "effort_outcome", "noise_outcome", "not_applicable")


def _table(ctx) -> pd.DataFrame:
    card = _card(ctx)
    out = pd.DataFrame({"controller": card["row"]})
    out["ROA, cart settled (%)"] = 100 * card["roa_fraction"]
    out[f"ROA, |F| ≤ {FORCE_BOUND_N:.3g} N (%)"] = 100 * card["roa_bounded_fraction"]
    out["largest |θ0| (deg)"] = card["roa_largest_deg"]
    for f in LEAGUE["monte_carlo"]["fractions"]:
        k = f"mc_{int(round(100 * f))}"
        out[f"MC ±{100 * f:g} % success (%) [95 % CI]"] = [
            "n/a" if pd.isna(v) else f"{100 * v:.0f} [{100 * lo:.0f}, {100 * hi:.0f}]"
            for v, lo, hi in zip(card[k], card[f"{k}_lo"], card[f"{k}_hi"])]
    for col in ("rms_F", "peak_F", "settling_x", "peak_Va", "v_min_supply", "rms_theta_deg", "rms_x_err",
                "hanging_caught_s", "hanging_peak_x"):
        out[COLUMNS[col]] = card[col]
    supply = card["supply_v"].dropna()
    out[f"Fig. 9 via the motor at {supply.iloc[0]:g} V (assumed)"] = card["motor_outcome"].fillna("n/a")
    out["not measured, and why"] = card["not_applicable"].fillna("")
    if "delay_margin" in card:
        out["delay margin by simulation (s)"] = card["delay_margin"].astype(float)
    return out


def _best(card: pd.DataFrame, col: str, largest: bool) -> tuple[str, float]:
    v = card[col].astype(float)
    i = v.idxmax() if largest else v.idxmin()
    return str(card.loc[i, "row"]), float(v[i])


def _findings(ctx) -> pd.DataFrame:
    return findings(_card(ctx))


def _least(ok: pd.DataFrame, settled: pd.DataFrame, col: str, unit: str, note: str = "", others: bool = False) -> str:
    """The least ``col`` of Fig. 9 among the rows that settle the cart at the reference (``settled``): a row
    that does not gets there with less by not doing the task, so it is named beside the winner, not as it;
    ``others``: every other row's value too (else only those lower than the winner's)."""
    pool = settled.dropna(subset=[col])
    if not len(pool):
        return "none of the rows that settle the cart at the reference within the horizon has one"
    row, least = _best(pool, col, False)
    rest = pool[pool["row"] != row] if others else pool.iloc[:0]
    unsettled = ok[ok["settling_x"].isna() & ok[col].notna()]
    if not others:
        unsettled = unsettled[unsettled[col].astype(float) < least]

    def listed(d):
        return ", ".join(f"{r} {v:.3g} {unit}" for r, v in zip(d["row"], d[col]))
    return (f"{row}: {least:.3g} {unit}{note}, of the rows that settle the cart at the reference within the horizon"
            + ("" if not len(rest) else f"; {listed(rest)}")
            + ("" if not len(unsettled) else
               f"; {'' if others else 'lower, '}without settling the cart there: {listed(unsettled)}"))


def findings(card: pd.DataFrame) -> pd.DataFrame:
    """What the scorecard ``card`` (one row per controller, :data:`COLUMNS`) says, each sentence computed from it."""
    ok = card[~(card["roa_fraction"] <= 0.05)]   # a row whose cart never settles wins no effort or noise column
    roa, roa_v = _best(card, "roa_fraction", True)
    quiet, quiet_v = _best(ok, "rms_theta_deg", False)
    settled = ok[ok["settling_x"].notna()]
    fast = _best(settled, "settling_x", False) if len(settled) else None
    worst30 = float(ok["mc_30"].min())
    lines = [
        ("largest region of attraction", f"{roa}: {100 * roa_v:.1f} % of the grid recovered with the cart settled"),
        ("lowest peak force on Fig. 9", _least(ok, settled, "peak_F", "N")),
        ("quietest pendulum under the thesis's noise", f"{quiet}: RMS θ {quiet_v:.3g} deg"),
        ("fastest cart on Fig. 9", "none settles within the horizon" if fast is None
         else f"{fast[0]}: {fast[1]:.3g} s; rows with no number do not settle within the horizon"),
        ("parameter error ±30 %", f"lowest success of the rows that settle the cart: {100 * worst30:.0f} % "
         f"({', '.join(ok.loc[ok['mc_30'] == worst30, 'row'])})"),
        ("not measured here", "; ".join(f"{r}: {', '.join(not_applicable(LEAGUE, r))}" for r in card["row"] if not_applicable(LEAGUE, r))
         + " (the table's last column says why)"),
    ]
    if ok["v_min_supply"].notna().any():
        lines.append(("least supply with the motor on Fig. 9", _least(
            ok, settled, "v_min_supply", "V", f" (bisected to {LEAGUE['supply']['tol']:g} V)", others=True)))
    hung = card.dropna(subset=["hanging_caught_s"])
    for _, r in hung.iterrows():
        lines.append((f"{r['row']} from hanging", (
            f"caught at {r['hanging_caught_s']:.3g} s and held, the cart within ±{r['hanging_peak_x']:.3g} m, "
            f"|F| ≤ {r['hanging_peak_F']:.3g} N")))
    if "delay_margin" in card and card["delay_margin"].notna().any():
        late, late_v = _best(card[card["delay_margin"].notna()], "delay_margin", True)
        lines.append(("largest input delay survived", f"{late}: {1e3 * late_v:.0f} ms on "
                      f"{LEAGUE['delay']['scenario']} (the ROA's rule; bisected to "
                      f"{1e3 * LEAGUE['delay']['resolution']:g} ms)"))
    holds = ok.loc[ok["motor_outcome"] == "ok", "row"].tolist()
    ends = [f"{r} ends {o}" for r, o in zip(ok["row"], ok["motor_outcome"]) if isinstance(o, str) and o != "ok"]
    lines.append((f"Fig. 9 through the motor at the assumed {card['supply_v'].iloc[0]:g} V",
                  "; ".join([(", ".join(holds) if holds else "none of the rows that settle the cart")
                             + (" hold" if len(holds) > 1 else " holds"), *([", ".join(ends)] if ends else [])])))
    if len(settled):
        pick = settled.loc[settled["roa_fraction"].idxmax()]
        lines.append(("for the rig, on these columns", (
            f"{pick['row']}: of the rows that settle the cart at the 0.5 m reference within the horizon, the largest "
            f"region ({100 * pick['roa_fraction']:.1f} %), at a peak force of {pick['peak_F']:.3g} N. It is handed the "
            f"true velocities, which the rig does not measure; of the rows here only LQR + Kalman does without them")))
    never = card.loc[card["roa_fraction"] <= 0.05, "row"].tolist()
    if never:
        lines.append(("rows whose cart never settles", ", ".join(never) + " (the law leaves the cart free)"))
    return pd.DataFrame(lines, columns=["question", "answer"])


def _bars_data(ctx) -> dict:
    return {"card": _card(ctx).where(lambda d: d.notna(), None).to_dict(orient="list")}


def _plot(trajectories, item, extra):
    from pipeline.plots.league import bars

    return bars(pd.DataFrame(extra["card"]).astype({c: float for c in COLUMNS}))


_NOTE = ("Each row is a controller config (conf/league.yaml: league.rows) measured the same way: the region of "
         "attraction by conf/roa.yaml's rule on the grid of league.roa, also with the force clipped at the motor's "
         f"stall force at the assumed supply ({FORCE_BOUND_N:.3g} N); Monte Carlo success by "
         "conf/robustness.yaml's rule on Fig. 9 with every plant parameter perturbed by up to the stated fraction "
         f"(n = {LEAGUE['monte_carlo']['n']} per fraction; percentile bootstrap interval); force and cart settling on "
         "Fig. 9; RMS θ and x under Fig. 13's noise (power 1e-6 on the measured x and θ) held at the origin. The "
         "full-state rows are handed the true velocities (noise only on x and θ); LQR + Kalman estimates them "
         "from x and θ alone. The least supply with the motor is bisected on Fig. 9 (to "
         f"{LEAGUE['supply']['tol']:g} V). MPC and swing-up + catch have the columns that apply to them (the last "
         "column says which do not, and why); the swing-up's own task, from hanging, has columns of its own, and "
         "its Fig. 9 and noise columns measure its catch (the LQR of Q = I4). `pendulum-repro league` computes "
         "the same table, a row of your own added with --row "
         "(docs/league.md).")

reg.table(reg.TableItem("league_scorecard", "beyond", "The controller league: one scorecard", _table,
                        note=_NOTE, prefetch=_prefetch, digits=3))
reg.table(reg.TableItem("league_findings", "beyond", "The controller league: what the scorecard says", _findings,
                        note="Each answer is computed from the scorecard above when the report is built."))
reg.figure(reg.FigureItem("league_scorecard_bars", "beyond", "The controller league, column by column", {}, _plot,
                          data=_bars_data, caption=_NOTE, cost=4.0))  # a panel per column
