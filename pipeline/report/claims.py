"""Claims of the thesis that a simulation can test, each measured and judged by a stated rule.

Per-figure statements (sec. 3.3.1, ch. 5) and the tuning statements of ch. 5:
small k3/k4 do not hold the pendulum, k3 sets the pendulum's settling time, k4
the cart's overshoot, c1 and c3 the overshoot, c2 the settling time, and the
growing oscillation for c1 > 84. A verdict is computed from :class:`Check` s
(all pass: reproduced; some: partly; none: not reproduced); the thresholds are
in each check's ``criterion``. Nothing here is typed in from a result.
"""
from __future__ import annotations

import math

import numpy as np

from pipeline.analysis import stability as an
from pipeline.plots.tuning import c1_plot, k_boundary_plot, sweep_plot
from pipeline.report.registry import Check, ClaimItem, FigureItem, Verdict, claim, figure
from pipeline.setup.config import report_settings, thesis_figures
from pipeline.store.runs import Run, scenario_run

#: thresholds where the text has no number (conf/report/claims.yaml): each a stated choice
CHOICES = report_settings("claims")
#: "small" cart displacement and pendulum deviation
SMALL_CART_M, SMALL_ANGLE_DEG = CHOICES["small_cart_m"], CHOICES["small_angle_deg"]
#: "approximately +/-15 deg"
PEAK_15_BAND = tuple(CHOICES["peak_15_band_deg"])
#: alternatives to the choices, shown beside the verdict (conf/report/claims.yaml)
ALTERNATIVES = CHOICES["alternatives"]


def under_alternative(checks: list[Check], name: str, passed: bool, words: str) -> str:
    """'; under <words> the verdict would be <v>' when the check ``name`` judged by the alternative rule flips
    the verdict, else that it stays."""
    alt = [Check(c.name, c.value, passed if c.name == name else c.passed, c.criterion) for c in checks]
    now, then = Verdict.from_checks(checks).verdict, Verdict.from_checks(alt).verdict
    return (f"; under {words} the verdict would be '{then}'" if then != now
            else f"; under {words} it stays '{now}'")

#: thesis figure number -> its scenario (each scenario's ``scenario.figure``)
FIG = thesis_figures()
#: the tuning study's grids and rules (conf/report/tuning.yaml)
TUNING = report_settings("tuning")


def R(n: int, *extra: str, label: str = "") -> Run:
    return scenario_run(FIG[n], *extra, label=label)


def _data(ctx, run: Run):
    res = ctx.result(run)
    if not res.ok:
        raise RuntimeError(f"run failed: {res.error}")
    return res.trajectory, res.metrics


def _deg(df, col="theta"):
    return np.degrees(df[col].to_numpy())


def _fmt(v, unit="", digits=3):
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.{digits}g}{unit}"
    return f"{v}{unit}"


# ---------------------------------------------------------------------------- open loop (sec. 3.3.1)

def _open_loop(ctx, n: int, origin_band: float, origin_words: str) -> Verdict:
    df, m = _data(ctx, R(n))
    theta_final = an.angle_mod_deg(df["theta"].iloc[-1])
    th = _deg(df)
    level = 180.0 * round(th[-1] / 180.0)  # the hanging position it ended in (180, -180, 540 ...)
    x = df["x"].to_numpy()
    checks = [
        Check("pendulum falls (max |θ|, deg)", round(m["peak_abs_theta_deg"], 2),
              m["peak_abs_theta_deg"] > 90, "> 90°"),
        Check("settles hanging (final θ mod 360°, deg)", round(theta_final, 3), abs(theta_final - 180.0) < 1.0,
              "within 1° of 180°"),
        Check("oscillates about the hanging position (crossings of it)", an.crossings(th, level, 1.0),
              an.crossings(th, level, 1.0) >= 2, "≥ 2 crossings beyond ±1°"),
        Check("cart moves back and forth (direction reversals)", an.reversals(x, 1e-3),
              an.reversals(x, 1e-3) >= 2, "≥ 2 reversals larger than 1 mm"),
        Check(f"cart comes to rest {origin_words} (final |x|, m)", round(abs(x[-1]), 5), abs(x[-1]) <= origin_band,
              f"≤ {origin_band:g} m"),
    ]
    return Verdict.from_checks(checks, f"final θ = {theta_final:.2f}° (mod 360), final x = {x[-1] * 100:.2f} cm, "
                                       f"max |x| = {np.abs(x).max() * 100:.2f} cm")


def _fig4(ctx):
    v = _open_loop(ctx, 4, 0.05, "near the origin")
    df, _ = _data(ctx, R(4))
    cfg = ctx.result(R(4)).config
    beq, impulse = cfg["plant"]["params"]["Beq"], cfg["signals"]["input"]["area"]
    v.summary += (f"; momentum balance predicts the rest position impulse/Beq = {impulse / beq * 100:.2f} cm "
                  f"(the chosen 0.1 N s impulse: see the ambiguity register)")
    return v


claim(ClaimItem(
    "C04", "cart", "sec. 3.3.1, Fig. 4",
    "o carro desloca-se para frente e para trás dentro de um pequeno deslocamento da origem, praticamente "
    "atingindo o repouso, em uma posição próxima à origem [...] o pêndulo cai de sua posição vertical invertida e "
    "oscila em torno de sua posição vertical para baixo, até atingir o equilíbrio em θ = 180°.",
    "After a small push the cart moves back and forth a little and comes practically to rest near the origin; the "
    "pendulum falls, oscillates about the hanging position and settles at 180°.",
    "Open-loop run of fig04_impulse (30 s): peak and final θ, crossings of the hanging position, direction "
    "reversals of the cart and its final position.",
    _fig4, runs=(R(4),), figure=4))

claim(ClaimItem(
    "C05", "cart", "sec. 3.3.1, Fig. 5",
    "novamente o pêndulo cai oscilando em torno de sua posição de equilíbrio, até atingir a posição vertical para "
    "baixo θ = 180° [...] o movimento do pêndulo provoca um deslocamento para frente e para trás do carro, dentro "
    "de um pequeno deslocamento da origem, praticamente atingindo o repouso, na própria origem",
    "Released from 5°, the pendulum falls, oscillates and settles at 180°; its motion pushes the cart back and forth "
    "and the cart comes practically to rest at the origin itself.",
    "Open-loop run of fig05_release_5deg (30 s): as C04, with the cart's rest position within 1 mm of the origin "
    "(no external impulse: the momentum balance (3.17) puts it at the origin).",
    lambda ctx: _open_loop(ctx, 5, 1e-3, "at the origin"), runs=(R(5),), figure=5))


# ---------------------------------------------------------------------------- LQR on (4.1) (sec. 5.1)

def _deviation_deg(th: np.ndarray) -> float:
    """Pendulum deviation: max |θ| on the side opposite its start (the whole run if it starts at 0)."""
    if abs(th[0]) < 1e-9:
        return float(np.max(np.abs(th)))
    opposite = th[np.sign(th) == -np.sign(th[0])]
    return float(np.max(np.abs(opposite))) if opposite.size else 0.0


def _lqr_case(ctx, n: int) -> Verdict:
    df, m = _data(ctx, R(n))
    x, th = df["x"].to_numpy(), _deg(df)
    xband = 0.01 * max(np.abs(x).max(), 1e-3)
    checks = []
    if n == 6:
        checks.append(Check("cart displacement is small (max |x|, m)", round(np.abs(x).max(), 4),
                            np.abs(x).max() < SMALL_CART_M, f"< {SMALL_CART_M} m"))
    checks += [
        Check("cart returns to the origin (settling time of x, s)", m["settling_time_x"],
              m["settling_time_x"] is not None, "settles in the band max(2 % of the move, 5 mm) within the horizon"),
    ]
    if n == 6:  # "rapidamente retornando à sua posição original"
        fast, alt = CHOICES["rapid_return_s"], ALTERNATIVES["rapid_return_s"]
        t_x = m["settling_time_x"]
        checks.append(Check("cart returns rapidly (settling time of x, s)", t_x, t_x is not None and t_x <= fast,
                            f"≤ {fast:g} s — a choice (the text gives no time): a third of the figure's 30 s; the "
                            f"check passes for any threshold ≥ the measured time"))
    checks += [
        Check("cart does not oscillate (crossings of its final value)", an.crossings(x, x[-1], xband),
              an.crossings(x, x[-1], xband) <= 1, "≤ 1 crossing beyond 1 % of its largest |x| (one overshoot is "
                                                  "not an oscillation)"),
    ]
    if n in (7, 8):
        dev = _deviation_deg(th)
        checks.append(Check("pendulum deviation is small (deg)", round(dev, 3), dev < SMALL_ANGLE_DEG,
                            f"< {SMALL_ANGLE_DEG}° (on the side opposite its start)"))
    thband = 0.01 * max(np.abs(th).max(), 1e-3)
    checks += [
        Check("pendulum returns to 0 (settling time of θ, s)", m["settling_time_theta"],
              m["settling_time_theta"] is not None, "within ±0.5° for good within the horizon"),
        Check("pendulum does not oscillate (crossings of 0)", an.crossings(th, 0.0, thband),
              an.crossings(th, 0.0, thband) <= 1, "≤ 1 crossing beyond 1 % of its largest |θ|"),
    ]
    summary = f"max |x| = {np.abs(x).max():.3f} m, final x = {x[-1] * 1000:.2f} mm, θ from {th.min():.2f}° to {th.max():.2f}°"
    if n == 6:
        summary += (f"; 'rapidamente' judged as x settling within {fast:g} s (a choice), measured "
                    f"{_fmt(t_x, ' s')}" + under_alternative(checks, "cart returns rapidly (settling time of x, s)",
                                                             t_x is not None and t_x <= alt, f"{alt:g} s (half the window)"))
    return Verdict.from_checks(checks, summary)


_LQR_TEXT = {
    6: ("o carro apresenta um pequeno deslocamento com relação à origem, rapidamente retornando à sua posição "
        "original sem sofrer oscilações [...] o pêndulo tende a retornar para sua posição de equilíbrio mais "
        "próxima, nesse caso, sua própria origem, mantendo-se estável.",
        "θ0 = 5°: the cart moves a little and returns rapidly to the origin without oscillating; the pendulum "
        "returns to 0 and stays there."),
    7: ("o carro desloca-se para a posição de origem, sem sofrer oscilações [...] o pêndulo sofre um pequeno "
        "deslocamento, retornando, sem oscilações, para sua própria origem, mantendo-se estável.",
        "x0 = 0.5 m: the cart returns to the origin without oscillating; the pendulum deviates a little and returns "
        "to 0 without oscillating."),
    8: ("o carro desloca-se para a posição de origem, sem sofrer oscilações [...] o pêndulo sofre um pequeno "
        "deslocamento, retornando, sem oscilações, para sua posição de equilíbrio mais próxima",
        "θ0 = 5°, x0 = 0.5 m: as Fig. 7."),
}
for _n, (_pt, _en) in _LQR_TEXT.items():
    claim(ClaimItem(
        f"C{_n:02d}", "cart", f"sec. 5.1, Fig. {_n}", _pt, _en,
        f"Run {FIG[_n]} (the printed (4.1) model with the LQR of Appendix B, 30 s): settling of x and θ "
        "(metrics bands), crossings of the final value / of zero with a 1 % hysteresis band"
        + (f"; 'rapidamente' as x settling within {CHOICES['rapid_return_s']:g} s (a choice, "
           "conf/report/claims.yaml)." if _n == 6 else "."),
        (lambda n: lambda ctx: _lqr_case(ctx, n))(_n), runs=(R(_n),), figure=_n))


# ---------------------------------------------------------------------------- (4.19), no noise (sec. 5.2)

def verdict_fig09(ctx, extra=()):
    df, m = _data(ctx, R(9, *extra))
    x = df["x"].to_numpy()
    checks = [
        Check("cart reaches 0.5 m (settling time of x, s)", m["settling_time_x"], m["settling_time_x"] is not None,
              "settles within max(2 % of 0.5 m, 5 mm)"),
        Check("final |x − 0.5| (m)", round(abs(x[-1] - 0.5), 5), abs(x[-1] - 0.5) <= 0.005, "≤ 5 mm"),
        Check("pendulum deflects (max |θ|, deg)", round(m["peak_abs_theta_deg"], 3), m["peak_abs_theta_deg"] >= 1.0,
              "≥ 1°"),
        Check("pendulum settles (settling time of θ, s)", m["settling_time_theta"],
              m["settling_time_theta"] is not None, "within ±0.5° for good within the horizon"),
    ]
    return Verdict.from_checks(checks, f"peak |θ| {m['peak_abs_theta_deg']:.2f}°, x settles after "
                                       f"{_fmt(m['settling_time_x'], ' s')}")


claim(ClaimItem(
    "C09", "cart", "sec. 5.2, Fig. 9",
    "o carro descola-se até a posição de referência, acarretando ao pêndulo um deslocamento angular, como esperado, "
    "para compensar a movimentação do carro até que ambos estabilizassem.",
    "The cart moves to the 0.5 m reference; the pendulum deflects to compensate, and both settle.",
    "Run fig09_step_reference (20 s): settling of x and θ, final error, peak |θ|.",
    verdict_fig09, runs=(R(9),), figure=9))


def verdict_fig10(ctx, extra=()):
    df, m = _data(ctx, R(10, *extra))
    seg = m["segments"]
    peaks = [s["peak_abs_theta_deg"] for s in seg]
    settled = [s["settling_time_x"] is not None for s in seg]
    checks = [
        Check("cart tracks every level (segments settled)", f"{sum(settled)}/{len(seg)}", all(settled),
              "x settles within every reference segment"),
        Check("stays upright (outcome)", m["outcome"], m["outcome"] == "ok", "ok"),
        Check("deflection at the change to −0.5 m / at the first change", round(peaks[1] / peaks[0], 3),
              peaks[1] > peaks[0], "> 1"),
    ]
    return Verdict.from_checks(checks, f"peak |θ| {peaks[0]:.2f}° after the first change (0 → 0.5 m), "
                                       f"{peaks[1]:.2f}° after the change to −0.5 m")


claim(ClaimItem(
    "C10", "cart", "sec. 5.2, Fig. 10",
    "assim que a posição de referência se torna x = −0.5 m, o pêndulo apresenta um deslocamento angular em sentido "
    "contrário [...] Nota-se que esse deslocamento angular passa a ser maior que o primeiro, visto que a distância a "
    "ser percorrida pelo carro também é maior.",
    "With the square-wave reference the cart tracks; the deflection at the change to −0.5 m is larger than the first "
    "one, since the cart travels farther.",
    "Run fig10_square_reference (40 s, period 20 s): per-segment settling and peak |θ| (metrics 'segments').",
    verdict_fig10, runs=(R(10),), figure=10))


def verdict_fig11(ctx, extra=()):
    df, m = _data(ctx, R(11, *extra))
    th, x = _deg(df), df["x"].to_numpy()
    n = an.crossings(th, 0.0, 0.01 * np.abs(th).max())
    checks = [
        Check("pendulum oscillates about 0 (crossings of 0)", n, n >= 2, "≥ 2 crossings beyond 1 % of 10°"),
        Check("pendulum settles (settling time of θ, s)", m["settling_time_theta"],
              m["settling_time_theta"] is not None, "within ±0.5° for good"),
        Check("cart displacement is small (max |x|, m)", round(np.abs(x).max(), 4), np.abs(x).max() < SMALL_CART_M,
              f"< {SMALL_CART_M} m"),
    ]
    most = ALTERNATIVES["max_crossings"]
    return Verdict.from_checks(checks, f"θ crosses 0 {n} times (rule ≥ 2, a choice)"
                               + under_alternative(checks, "pendulum oscillates about 0 (crossings of 0)",
                                                   2 <= n <= most, f"'a few oscillations' (2–{most:g} crossings)")
                               + f"; settles after {_fmt(m['settling_time_theta'], ' s')}; "
                                 f"max |x| = {np.abs(x).max() * 100:.1f} cm")


claim(ClaimItem(
    "C11", "cart", "sec. 5.2, Fig. 11",
    "enquanto o pêndulo oscila em torno de seu ponto de equilíbrio θ = 0°, o carro sofre um pequeno deslocamento "
    "para auxiliar em sua estabilização",
    "Released from 10° with reference 0, the pendulum oscillates about 0 and settles; the cart moves a little.",
    "Run fig11_release_10deg (20 s): crossings of 0, settling of θ, largest |x|.",
    verdict_fig11, runs=(R(11),), figure=11))


# ---------------------------------------------------------------------------- with noise (sec. 5.3)

def verdict_noise(ctx, n: int, extra=()) -> Verdict:
    df, m = _data(ctx, R(n, *extra))
    seg = m["segments"]
    changes = seg[1:]  # the +-1 m changes; Fig. 13's first segment is dominated by its 10 deg start
    peaks = [s["peak_abs_theta_deg"] for s in changes]
    rms_x = an.segment_residual_rms(df, "x", "x_ref", seg)
    df["theta_deg"] = _deg(df)
    df["zero"] = 0.0
    rms_th = an.segment_residual_rms(df, "theta_deg", "zero", seg)
    lo, hi = PEAK_15_BAND
    small_x, small_th = CHOICES["small_tracking_rms_m"], CHOICES["small_angle_rms_deg"]
    checks = [
        Check("stays upright (outcome)", m["outcome"], m["outcome"] == "ok", "ok"),
        Check("tracks with small oscillations (RMS x − x_ref, settled halves, m)", round(rms_x, 5), rms_x < small_x,
              f"< {small_x * 100:g} cm — a choice (the text says 'pequenas oscilações', no number)"),
        Check("small oscillations about 0 (RMS θ, settled halves, deg)", round(rms_th, 3), rms_th < small_th,
              f"< {small_th:g}° — a choice (the text says 'pequenas oscilações', no number)"),
        Check("peaks at the reference changes ≈ ±15° (deg)", ", ".join(f"{p:.2f}" for p in peaks),
              all(lo <= p <= hi for p in peaks), f"each in [{lo:g}, {hi:g}]° (±20 %)"),
    ]
    summary = (f"peaks at the ±1 m changes {min(peaks):.2f}–{max(peaks):.2f}° (thesis: ≈ 15°); RMS θ {rms_th:.3g}° "
               f"(chosen threshold {small_th:g}°), RMS x − x_ref {rms_x * 1000:.3g} mm (chosen threshold "
               f"{small_x * 1000:g} mm)")
    if n == 13:
        df12, m12 = _data(ctx, R(12, *extra))
        rms12 = an.segment_residual_rms(df12, "x", "x_ref", m12["segments"])
        checks.insert(1, Check("cart oscillation more visible than Fig. 12 (RMS ratio 13/12)",
                               round(rms_x / rms12, 3), rms_x > rms12, "> 1"))
    return Verdict.from_checks(checks, summary)


claim(ClaimItem(
    "C12", "cart", "sec. 5.3, Fig. 12",
    "o controlador rastreia a posição de referência satisfatoriamente, com pequenas oscilações em torno da mesma. "
    "[...] o pêndulo mantenha-se em sua posição invertida, com pequenas oscilações em torno da posição θ = 0° e picos "
    "durante as mudanças de posição do carro de aproximadamente ±15°.",
    "With noise (power 1e-6) on the measured cart position the controller tracks the square wave with small "
    "oscillations; the pendulum stays upright, oscillating a little about 0, with peaks of about ±15° at the changes.",
    "Run fig12_noise_x_square (40 s): outcome, RMS tracking error and RMS θ over the settled half of each segment, "
    "peak |θ| after each ±1 m change.",
    lambda ctx: verdict_noise(ctx, 12), runs=(R(12),), figure=12))

claim(ClaimItem(
    "C13", "cart", "sec. 5.3, Fig. 13",
    "a amplitude de oscilação do carro em relação à origem é mais perceptível. Entretanto, o controlador apresenta "
    "uma resposta satisfatória ao garantir a estabilidade do sistema, acompanhar a posição de referência e garantir "
    "que o pêndulo mantenha-se em sua posição invertida, [...] picos [...] de aproximadamente ±15°",
    "With noise on the measured cart position and pendulum angle (θ0 = 10°) the cart's oscillation is more visible; "
    "the loop stays stable, tracks, keeps the pendulum upright, with peaks of about ±15° at the changes.",
    "Run fig13_noise_x_theta_square (40 s): as C12, and the RMS tracking error compared with Fig. 12's.",
    lambda ctx: verdict_noise(ctx, 13), runs=(R(12), R(13)), figure=13))


# ---------------------------------------------------------------------------- tuning (ch. 5)

BOUNDARY_GRIDS = TUNING["boundary_grids"]
PARAM_SETS = {"Appendix A": (), "Table 1": ("plant=cart_pendulum_table1",)}


def boundary(ctx, param: str, scenario: int = 11, plant: tuple[str, ...] = ()) -> dict:
    base = [f"scenario={FIG[scenario]}", *plant]
    at = nominal(ctx, param, scenario)
    payload = {"base": base, "param": param, "grid": BOUNDARY_GRIDS[param], "nominal": at,
               "config": ctx.config_hash(Run(tuple(base)))}
    # composed through ctx (the report's resolved configs; the figure regression's perturbed ones)
    return ctx.memo("boundary", payload,
                    lambda: an.stability_boundary(base, param, BOUNDARY_GRIDS[param], at,
                                                  compose=lambda ov: ctx.config(Run(tuple(ov)))))


def nominal(ctx, param: str, scenario: int = 11) -> float:
    """The value of ``param`` (``controller.k3``, ...) in thesis scenario ``scenario``'s config."""
    section, key = param.split(".")
    return float(ctx.config(R(scenario))[section][key])


def _small_gain_runs(ctx) -> tuple[Run, ...]:
    out = []
    for p in ("controller.k3", "controller.k4"):
        b = boundary(ctx, p)["boundary"]
        if b is not None:
            out += [R(11, f"{p}={0.8 * b:.4g}", "sim.t_end=60", label=f"{p} = 0.8 × boundary"),
                    R(11, f"{p}={1.25 * b:.4g}", "sim.t_end=60", label=f"{p} = 1.25 × boundary")]
    return tuple(out)


def _small_gains(ctx):
    checks, parts = [], []
    runs = iter(_small_gain_runs(ctx))
    for p in ("controller.k3", "controller.k4"):
        name = p.split(".")[1]
        b = boundary(ctx, p)
        checks.append(Check(f"{name}: a lower stability limit exists (eigenvalues, others at nominal)",
                            None if b["boundary"] is None else round(b["boundary"], 3),
                            b["boundary"] is not None and b["stable_side"] == "above",
                            f"largest Re(pole) crosses 0 below the nominal {name} = {nominal(ctx, p):g}"))
        if b["boundary"] is None:
            continue
        below, above = ctx.result(next(runs)), ctx.result(next(runs))
        checks.append(Check(f"{name} = 0.8 × limit: pendulum not held (outcome, 60 s from 10°)", below.outcome,
                            below.outcome in ("fallen", "singular"), "fallen or singular"))
        checks.append(Check(f"{name} = 1.25 × limit: pendulum held (outcome)", above.outcome,
                            above.outcome == "ok", "ok"))
        parts.append(f"{name} ≥ {b['boundary']:.3g} holds ({name} nominal {nominal(ctx, p):g})")
    return Verdict.from_checks(checks, "; ".join(parts) + " — with the other gains at their nominal values",
                               figures=("tuning_k_boundaries",))


claim(ClaimItem(
    "T1", "cart", "ch. 5 (tuning)",
    "verificou-se que, para valores pequenos de k3 e k4 o sistema não mantinha o pêndulo em sua posição invertida",
    "For small k3 and k4 the system did not hold the pendulum upright.",
    "Closed-loop eigenvalues of (4.19) linearized at the origin (pipeline.sim.linearization.closed_loop_poles), scanned "
    "over k3 (k4 = 16) and over k4 (k3 = 90) and bisected to the smallest stabilizing value; confirmed by simulating "
    "Fig. 11's 10° release for 60 s at 0.8× and 1.25× that value.",
    _small_gains, runs=_small_gain_runs))

# Sweeps: (param, scenario, grid, metric, label, extra overrides), from conf/report/tuning.yaml
SWEEP_T_END = f"sim.t_end={TUNING['sweep_t_end']:g}"
SWEEPS = {k: (v["param"], v["figure"], v["grid"], v["metric"], v["ylabel"], (SWEEP_T_END,) if v["long"] else ())
          for k, v in TUNING["sweeps"].items()}
#: an effect counts when the metric spans at least this much over the holding points (conf/report/tuning.yaml:
#: metres for the overshoot, a fraction of the value at the nominal gain for a settling time)
EFFECT_RULE = {m: (span, f"max − min ≥ {span * 1000:g} mm" if m == "overshoot_x"
                   else f"max − min ≥ {span * 100:g} % of the value at the nominal gain")
               for m, span in TUNING["effect_min_span"].items()}
#: a trend is named only when |Spearman ρ| reaches this
RHO_MIN = TUNING["trend_rho_min"]


def sweep_runs(key: str) -> list[Run]:
    param, fig, grid, _, _, extra = SWEEPS[key]
    return [R(fig, f"{param}={v}", *extra, label=f"sweep {key}") for v in grid]


#: an overshoot below this counts as none (conf/report/tuning.yaml: the integrator's residue, not an overshoot)
OVERSHOOT_FLOOR_M = TUNING["overshoot_floor_m"]
#: the sweeps' second quantity, reported beside the thesis's metric (not judged): peak |θ|
SIDE_METRIC = ("peak_abs_theta_deg", "peak |θ|", "°")


def counted(metric: str, v: float | None) -> float | None:
    """A sweep's metric as the rule counts it: an overshoot below :data:`OVERSHOOT_FLOOR_M` is 0."""
    if v is not None and metric.startswith("overshoot") and abs(v) < OVERSHOOT_FLOOR_M:
        return 0.0
    return v


def sweep_data(ctx, key: str) -> dict:
    """The sweep's runs: the metric as measured (``raw``) and as counted (``values``: overshoots below
    the floor are 0), outcomes, and peak |θ| of each run."""
    param, fig, grid, metric, ylabel, _ = SWEEPS[key]
    raw, outcomes, side = [], [], []
    for run in sweep_runs(key):
        res = ctx.result(run)
        outcomes.append(res.outcome)
        held = res.ok and res.outcome == "ok"
        raw.append(res.metrics.get(metric) if held else None)
        side.append(res.metrics.get(SIDE_METRIC[0]) if held else None)
    floor = OVERSHOOT_FLOOR_M if metric.startswith("overshoot") else None
    return {"param": key, "grid": grid, "metric": metric, "raw": raw, "values": [counted(metric, v) for v in raw],
            "floor": floor, "side": side, "outcomes": outcomes,
            "ylabel": ylabel, "nominal": nominal(ctx, param, fig), "scenario": FIG[fig]}


def _trend_words(rho: float | None, key: str) -> str:
    """'rises with k4' only for a monotone trend (|ρ| ≥ RHO_MIN); else says there is none."""
    if rho is None:
        return "too few points for a trend"
    if abs(rho) < RHO_MIN:
        return f"no monotone trend with {key} (Spearman ρ = {rho:.2f})"
    return f"{'rises' if rho > 0 else 'falls'} with {key} (Spearman ρ = {rho:.2f})"


#: A15's wider settling bands (the alternative to metrics' max(2 %, 5 mm) for x and ±0.5° for θ)
WIDE_BANDS = (0.05, 1.0)


def settling_under_bands(ctx, key: str, rel: float, theta_band_deg: float) -> list[float | None]:
    """The sweep ``key``'s settling times (its metric: x or θ) recomputed from the saved runs with the bands
    ``max(rel × the move, 5 mm)`` for x, ``±theta_band_deg`` for θ; None where the run does not hold."""
    from pipeline.sim import metrics as mt

    metric, out = SWEEPS[key][3], []
    for run in sweep_runs(key):
        res = ctx.result(run)
        if not res.ok or res.outcome != "ok":
            out.append(None)
            continue
        df = res.trajectory
        if metric == "settling_time_x":
            target = float(df["x_ref"].iloc[-1])
            band = max(rel * abs(target - df["x"].iloc[0]), 0.005)
            out.append(mt.settling_time(df["t"].to_numpy(), df["x"].to_numpy(), target, band))
        else:
            out.append(mt.settling_time(df["t"].to_numpy(), df["theta"].to_numpy(), 0.0, math.radians(theta_band_deg)))
    return out


def _sweep_verdict(ctx, key: str) -> Verdict:
    d = sweep_data(ctx, key)
    tr = an.trend(d["grid"], d["values"])
    threshold, words = EFFECT_RULE[d["metric"]]
    checks = [Check("holding sweep points with the metric defined", tr["n"], tr["n"] >= 4, "≥ 4")]
    if tr["rho"] is not None:
        spread = tr["max"] - tr["min"]
        if d["metric"].startswith("settling"):
            ref = d["values"][d["grid"].index(d["nominal"])]
            effect, need = spread, threshold * (ref or 0.0)
        else:
            effect, need = spread, threshold
        checks.append(Check(f"effect size (max − min of the {d['ylabel']})", round(effect, 4), effect >= need, words))
        floor_words = (f" (overshoots below {d['floor'] * 1000:g} mm counted as 0 — a choice, "
                       "conf/report/tuning.yaml)" if d["floor"] else "")
        checks.append(Check("monotone trend (Spearman ρ)", round(tr["rho"], 3), abs(tr["rho"]) >= RHO_MIN,
                            f"|ρ| ≥ {RHO_MIN}{floor_words}"))

    def shown(v, r):
        if v is None:
            return "—"
        if d["floor"] and r is not None and v == 0.0 and r != 0.0:
            return f"0 (< {d['floor'] * 1000:g} mm)"
        return _fmt(v)
    vals = ", ".join(f"{g:g}: {shown(v, r)}" + ("" if o == "ok" else f" ({o})")
                     for g, v, r, o in zip(d["grid"], d["values"], d["raw"], d["outcomes"]))
    summary = f"{d['ylabel']}: {_trend_words(tr['rho'], key)} on {d['scenario']}: {vals}"
    # what else the gain changes, beside the thesis's metric (reported, not judged)
    side = an.trend(d["grid"], d["side"])
    name, unit = SIDE_METRIC[1], SIDE_METRIC[2]
    pts = [(g, v) for g, v in zip(d["grid"], d["side"]) if v is not None]
    if side["rho"] is not None and abs(side["rho"]) >= RHO_MIN and d["metric"] != SIDE_METRIC[0]:
        summary += (f". {name}: {_trend_words(side['rho'], key)}, {pts[0][1]:.2g}{unit} at {key} = {pts[0][0]:g} → "
                    f"{pts[-1][1]:.2g}{unit} at {pts[-1][0]:g}")
    if d["metric"].startswith("settling") and tr["rho"] is not None:
        wide = an.trend(d["grid"], settling_under_bands(ctx, key, *WIDE_BANDS))
        summary += (f". Settling bands max(2 %, 5 mm) for x, ±0.5° for θ (a choice, A15); with {WIDE_BANDS[0]:.0%}, "
                    f"±{WIDE_BANDS[1]:g}° Spearman ρ = {_fmt(wide['rho'])}"
                    + under_alternative(checks, "monotone trend (Spearman ρ)",
                                        wide["rho"] is not None and abs(wide["rho"]) >= RHO_MIN, "those bands"))
    return Verdict.from_checks(checks, summary, figures=(f"tuning_sweep_{key}",))


_TUNING = [
    ("T2", "k3", "percebeu-se que k3 tem influência no tempo de acomodação do pêndulo",
     "k3 influences the pendulum's settling time."),
    ("T3", "k4", "[percebeu-se que] k4 [tem influência] no sobressalto para a posição do carro",
     "k4 influences the overshoot of the cart position."),
    ("T4", "c1", "constatou-se que as constantes c1 e c3 influenciavam o sobressalto do sistema",
     "c1 influences the overshoot."),
    ("T5", "c3", "constatou-se que as constantes c1 e c3 influenciavam o sobressalto do sistema",
     "c3 influences the overshoot."),
    ("T6", "c2", "enquanto c2 manipulava seu tempo de acomodação", "c2 changes the settling time."),
]
for _id, _key, _pt, _en in _TUNING:
    _param, _fig, _grid, _metric, _ylabel, _extra = SWEEPS[_key]
    claim(ClaimItem(
        _id, "cart", "ch. 5 (tuning)", _pt, _en,
        f"Sweep {_key} over {_grid} (other gains nominal) on {FIG[_fig]}"
        + (f" with {' '.join(_extra)}" if _extra else "") + f"; the {_ylabel} of the runs that hold"
        + (f" (an overshoot below {OVERSHOOT_FLOOR_M * 1000:g} mm counts as none)" if _metric.startswith("overshoot")
           else "") + f". Rule: an effect (see the check) and a monotone trend (|Spearman ρ| ≥ {RHO_MIN}); "
        "peak |θ| of the same runs is reported beside it when it is monotone.",
        (lambda k: lambda ctx: _sweep_verdict(ctx, k))(_key), runs=tuple(sweep_runs(_key))))


# c1 > 84: eigenvalues, then simulation on both sides
C1_START = "plant.initial_state.theta=${deg:1}"   # a small push, so the linear growth is visible
C1_T_END = "sim.t_end=60"
#: the thesis's c1 limit and the band the bisected crossing must fall in (conf/report/tuning.yaml)
C1_LIMIT, C1_BAND = TUNING["linear"]["thesis_c1_limit"], TUNING["linear"]["thesis_c1_band"]


def _c1_runs(ctx) -> tuple[Run, ...]:
    """Simulations on both sides of the boundary for the default set (Table 1: eigenvalues only)."""
    out = []
    for set_name, plant in list(PARAM_SETS.items())[:1]:
        b = boundary(ctx, "controller.c1", plant=plant)["boundary"]
        if b is None:
            continue
        for factor in (0.98, 1.02):
            out.append(R(11, *plant, f"controller.c1={factor * b:.4g}", C1_START, C1_T_END,
                         label=f"c1 = {factor:g} × boundary ({set_name})"))
    return tuple(out)


def _c1(ctx):
    checks, parts = [], []
    runs = {r.label: r for r in _c1_runs(ctx)}
    for set_name, plant in PARAM_SETS.items():
        b = boundary(ctx, "controller.c1", plant=plant)
        c1b = b["boundary"]
        parts.append(f"{set_name}: boundary c1 = {_fmt(c1b, '', 4)}")
        if set_name == "Appendix A":
            checks.append(Check("c1 boundary, Appendix A (eigenvalues)", None if c1b is None else round(c1b, 3),
                                c1b is not None and abs(c1b - C1_LIMIT) <= C1_BAND and b["stable_side"] == "below",
                                f"a complex pair crosses into Re > 0 within {C1_LIMIT:g} ± {C1_BAND:g}, stable below"))
        if c1b is None or f"c1 = 0.98 × boundary ({set_name})" not in runs:
            continue
        below = ctx.result(runs[f"c1 = 0.98 × boundary ({set_name})"])
        above = ctx.result(runs[f"c1 = 1.02 × boundary ({set_name})"])
        rb, ra = an.envelope_ratio(below.trajectory), an.envelope_ratio(above.trajectory)
        amp = an.window_peak(above.trajectory, "theta", 40, 60)
        # how the growth ends: a fall, still growing, or a limit cycle (last 10 s within 5 % of the 10 s before)
        late = an.window_peak(above.trajectory, "theta", 50, 60) / an.window_peak(above.trajectory, "theta", 40, 50)
        ending = (f"falls ({above.outcome})" if above.outcome != "ok" else
                  "saturates in a limit cycle" if late < 1.05 else "is still growing at 60 s")
        parts.append(f"envelope ratio (peak |θ| 40–60 s / 5–25 s) {rb:.3g} at c1 = {0.98 * c1b:.4g}, "
                     f"{ra:.3g} at {1.02 * c1b:.4g}, where the oscillation {ending} (peak |θ| "
                     f"{math.degrees(amp):.1f}°, last-10-s / previous-10-s peak ratio {late:.3f})")
        if set_name == "Appendix A":
            checks.append(Check("just below: oscillation decays (envelope ratio)", round(rb, 4), rb < 1, "< 1"))
            checks.append(Check("just above: oscillation grows (envelope ratio)", round(ra, 4), ra > 1, "> 1"))
    return Verdict.from_checks(checks, "; ".join(parts), figures=("tuning_c1_boundary",))


claim(ClaimItem(
    "T7", "cart", "ch. 5 (tuning)",
    "Notou-se também que, para c1 > 84, o sistema começa a oscilar de forma crescente.",
    "For c1 > 84 the system starts to oscillate with growing amplitude.",
    "Closed-loop eigenvalues of (4.19) at the origin scanned over c1 and bisected to where the largest real part "
    "crosses 0 (both parameter sets); then Fig. 11's loop (Appendix A) started from θ0 = 1° simulated for 60 s at "
    "0.98× and 1.02× the boundary: the oscillation's envelope must decay below and grow above.",
    _c1, runs=_c1_runs))


# ---------------------------------------------------------------------------- tuning figures


for _key in SWEEPS:
    figure(FigureItem(
        f"tuning_sweep_{_key}", "tuning", f"Sweep of {_key} on {FIG[SWEEPS[_key][1]]}: {SWEEPS[_key][4]}",
        runs={}, plot=sweep_plot, data=(lambda k: lambda ctx: sweep_data(ctx, k))(_key),
        caption=f"Claim {[c[0] for c in _TUNING if c[1] == _key][0]}: the {SWEEPS[_key][4]} against {_key} (others "
                "nominal); dotted lines mark gains at which the run falls or does not settle within the horizon."))


def _k_boundary_data(ctx):
    return {p: boundary(ctx, p) for p in ("controller.k3", "controller.k4")}


figure(FigureItem("tuning_k_boundaries", "tuning", "Small k3, k4: closed-loop stability limits", runs={},
                  plot=k_boundary_plot, data=_k_boundary_data,
                  caption="Claim T1: largest real part of the closed loop's poles (linearized at the origin) "
                          "against k3 and k4; the dashed line is the bisected limit."))


def _c1_data(ctx):
    runs = {r.label: r for r in _c1_runs(ctx)}
    return {"scan": boundary(ctx, "controller.c1"),
            "runs": {label: ctx.result(r).trajectory for label, r in runs.items() if "Appendix A" in label}}


figure(FigureItem("tuning_c1_boundary", "tuning", "c1 > 84: the growing oscillation", runs={},
                  plot=c1_plot, data=_c1_data,
                  caption="Claim T7: left, the largest real part of the closed loop's poles against c1; right, the "
                          "pendulum angle just below and just above the boundary, from θ0 = 1°."))
