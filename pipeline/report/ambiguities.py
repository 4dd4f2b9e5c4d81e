"""The ambiguity register: where the sources are silent or contradict themselves.

Each entry states what the sources say, the reading the pipeline uses (its config),
the alternative (its overrides), and -- where it can be run -- what changes between
them, measured from both runs when the report is built.
"""
from __future__ import annotations

import numpy as np

from pipeline.analysis import stability as an
from pipeline.plots.thesis import thesis_layout
from pipeline.report import motor as mo
from pipeline.report import two_wheel as tw
from pipeline.report.claims import (
    PARAM_SETS,
    RHO_MIN,
    SWEEPS,
    WIDE_BANDS,
    R,
    boundary,
    settling_under_bands,
    sweep_runs,
)
from pipeline.report.registry import AmbiguityItem, FigureItem, ambiguity, figure
from pipeline.report.tables import QUANSER, implied_parameters, plant_config, quanser_41_match
from pipeline.store.runs import Run

UNIT_STEP = ("signals.input.kind=step", "signals.input.amplitude=1")


def _res(ctx, run: Run):
    return ctx.result(run)


def _peaks(ctx, run) -> str:
    res = _res(ctx, run)
    if not res.ok:
        return f"error ({res.error})"
    seg = res.metrics.get("segments") or []
    return ", ".join(f"{s['peak_abs_theta_deg']:.2f}°" for s in seg) + f" ({res.outcome})"


def _compare_runs(ctx, pairs) -> str:
    """'label: chosen → alternative' for (label, run_a, run_b, fn) tuples."""
    out = []
    for label, a, b, fn in pairs:
        ra, rb = _res(ctx, a), _res(ctx, b)
        va = fn(ra) if ra.ok else f"error ({ra.error})"
        vb = fn(rb) if rb.ok else f"error ({rb.error})"
        out.append(f"{label}: {va} → {vb}")
    return "; ".join(out)


def _summary(res) -> str:
    m = res.metrics
    return (f"{res.outcome}, max |x| {m['max_excursion_x']:.3f} m, "
            f"final x {m['final_state']['x'] * 1000:.2f} mm, x settles {_s(m.get('settling_time_x'))}, "
            f"peak |θ| {m['peak_abs_theta_deg']:.2f}°")


def _s(v):
    return "never" if v is None else f"after {v:.2f} s"


# -------------------------------------------------------------------------------------------

def _printed(ctx) -> str:
    imp = implied_parameters()
    alt = {n: ("plant.linear_model=recomputed", "controller.linear_model=recomputed", *p) for n, p in
           PARAM_SETS.items()}
    parts = [_compare_runs(ctx, [(f"Fig. {n} (printed → recomputed, {s})", R(n), R(n, *o), _summary)
                                 for n in (6, 8) for s, o in alt.items()])]
    parts.append(f"(4.1)'s entries imply m+M = {imp['m+M']:.4f} kg, m l = {imp['m l']:.4f} kg m, "
                 f"m l²+J = {imp['m l²+J']:.4f} kg m²; with m = 0.16985 kg that needs l = "
                 f"{imp['l with m = 0.16985']:.3f} m, M = {imp['M with m = 0.16985']:.3f} kg and "
                 f"J = {imp['J with m = 0.16985']:.4f} kg m² < 0 (J ≥ 0 needs m ≥ {imp['smallest m for J ≥ 0']:.3f} kg)"
                 " — no physical parameter set with the thesis's pendulum mass gives (4.1)")
    q = quanser_41_match(ctx)
    qp = plant_config(ctx, QUANSER)["params"]
    parts.append(f"What the thesis most likely did: it used Quanser's published IP02 + single-pendulum values, not "
                 f"its own Table 1 — the IP02 cart with the extra weight (M = 0.57 + 0.37 = {qp['M']:g} kg, "
                 f"Beq = {qp['Beq']:g} N s/m), the long 24-inch pendulum (m = {qp['m']:g} kg, pivot to centre of "
                 f"mass l = 13 in = {qp['l']:g} m), Bp = {qp['Bp']:g} N m s/rad, g = {qp['g']:g} m/s², with the "
                 f"pendulum's own inertia left out (J = {qp['J']:g}, a point mass) and force input. Recomputed, "
                 f"{q['n_match']} of {q['n_entries']} non-trivial entries round to the printed {q['digits']} "
                 f"significant figures (largest relative gap {q['largest_relative_gap']:.2%}, "
                 f"{q['largest_gap_entry']}); with Quanser's own inertia Mp Lp²/12 = {q['published_J']:.5g} kg m² "
                 f"only {q['n_match_published_J']} of {q['n_entries']} do. Sources: Quanser setup scripts "
                 "setup_ip01_2_configuration.m and setup_sp_configuration.m "
                 "(Quanser 2003; public copy in github.com/thjsimmons/Simscape-Quanser-Inverted-Pendulum, "
                 "inlab/scripts/) and config_sp.m (Quanser 2010; github.com/Acliad/EE476-Experiment3); the set is "
                 "conf/plant/cart_pendulum_quanser_ip02.yaml, the comparison table 'matrices_41'. The figures keep "
                 "the printed (4.1), as the thesis did")
    return ". ".join(parts)


ambiguity(AmbiguityItem(
    "A01", "cart", "Which model is (4.1)?",
    "Sec. 4.1 says (4.1) was computed 'utilizando os dados apresentados na Tabela 1'; Appendix B's code linearizes "
    "symbolically and then types the rounded matrices Az, Bz into lqr. The printed numbers match neither Table 1 nor "
    "Appendix A (tables 'matrices_41', 'implied_41'); they do match Quanser's published IP02 + 24-inch pendulum "
    "values with the inertia left out (below).",
    "Figs 6–8 integrate the printed (4.1) and design the LQR on it, as the thesis did "
    "(plant.model=linear plant.linear_model=printed controller.linear_model=printed).",
    "The Jacobian recomputed from a parameter set, for both the plant and the design "
    "(plant.linear_model=recomputed controller.linear_model=recomputed [plant=cart_pendulum_table1]).",
    _printed,
    runs=tuple(r for n in (6, 8) for p in PARAM_SETS.values()
               for r in (R(n), R(n, "plant.linear_model=recomputed", "controller.linear_model=recomputed", *p)))))


def _unit_step(ctx) -> str:
    return _compare_runs(ctx, [(f"Fig. {n} final x", R(n), R(n, *UNIT_STEP),
                                lambda r: f"{r.trajectory['x'].iloc[-1]:+.3f} m ({r.outcome})") for n in (6, 7, 8)])


ambiguity(AmbiguityItem(
    "A02", "cart", "'Degrau unitário' in Figs 6–8",
    "Sec. 5.1: 'Aplicou-se um degrau unitário ao sistema em três casos distintos', then describes a regulator "
    "returning to the origin from each initial state.",
    "The step only starts the simulation from the stated initial state (no external input).",
    "A unit force step added to u from t = 0 (signals.input.kind=step signals.input.amplitude=1).",
    _unit_step, runs=tuple(r for n in (6, 7, 8) for r in (R(n), R(n, *UNIT_STEP))),
    figures=("amb_unit_step",)))

figure(FigureItem("amb_unit_step", "ambiguity", "Fig. 6: no input (chosen) vs a unit force step on u",
                  runs={"chosen": R(6), "unit step on u": R(6, *UNIT_STEP)}, plot=thesis_layout,
                  caption="Ambiguity A02: with a unit force step the cart settles near x = −1 m instead of returning "
                          "to the origin, against the text."))

Q3 = R(6, "controller.Q=[1,1,1]", label="Q printed 3×3")


def _q(ctx) -> str:
    res = _res(ctx, Q3)
    return ("the printed 3×3 identity cannot weight the 4-state model: the pipeline rejects it "
            f"({res.error or res.outcome}); Q = I₄ is the only reading that runs")


ambiguity(AmbiguityItem(
    "A03", "cart", "Q in (4.2)",
    "(4.2) prints Q as a 3×3 identity; Appendix B's code uses Q = diag([1;1;1;1]).",
    "Q = I₄ (controller.Q=[1,1,1,1]), the code's.", "The printed 3×3 (controller.Q=[1,1,1]).",
    _q, runs=(Q3,)))


V418 = R(9, "controller.variant=4.18", label="(4.18)")


def _variant(ctx) -> str:
    res = _res(ctx, V418)
    if not res.ok:
        return f"(4.18) run failed: {res.error}"
    return (f"Fig. 9 with (4.18): {res.outcome} at t = {res.metrics['t_event']:.2f} s (the pendulum is left "
            f"uncontrolled, as the thesis notes); with (4.19): {_res(ctx, R(9)).outcome}")


ambiguity(AmbiguityItem(
    "A04", "cart", "(4.18) or (4.19)",
    "(4.18) adds ν3 to the linearizing law; the text notes it cancels ν and uses the difference (4.19).",
    "(4.19) (controller.variant=\"4.19\") for Figs 9–13.", "(4.18) (controller.variant=\"4.18\").",
    _variant, runs=(R(9), V418), figures=("amb_variant",)))

figure(FigureItem("amb_variant", "ambiguity", "Fig. 9 with (4.19) (chosen) and with (4.18)",
                  runs={"(4.19)": R(9), "(4.18)": V418}, plot=thesis_layout,
                  caption="Ambiguity A04: (4.18) cancels ν and the pendulum falls."))

T1 = ("plant=cart_pendulum_table1",)


def _table1(ctx) -> str:
    parts = [_compare_runs(ctx, [(f"Fig. {n} peak |θ| per segment", R(n), R(n, *T1), lambda r, n=n: _peaks(ctx, r.run))
                                 for n in (9, 10, 11)])]
    b = {name: boundary(ctx, "controller.c1", plant=p)["boundary"] for name, p in PARAM_SETS.items()}
    parts.append(f"c1 stability boundary {b['Appendix A']:.4g} → {b['Table 1']:.4g}")
    return "; ".join(parts)


ambiguity(AmbiguityItem(
    "A05", "cart", "Parameter set: Table 1 or Appendix A (l = 0.478 m or L/2)",
    "Table 1 lists l = 0.478 m as the distance to the centre of mass; Appendix A's Setup has L = 0.478 m (rod "
    "length) and l = L/2 = 0.239 m. The thesis never says which set produced which figure.",
    "Appendix A, the code that ran (plant=cart_pendulum).", "Table 1 (plant=cart_pendulum_table1).",
    _table1, runs=tuple(r for n in (9, 10, 11) for r in (R(n), R(n, *T1))), figures=("amb_table1",)))

figure(FigureItem("amb_table1", "ambiguity", "Fig. 10 with Appendix A (chosen) and Table 1 parameters",
                  runs={"Appendix A": R(10), "Table 1": R(10, *T1)}, plot=thesis_layout,
                  caption="Ambiguity A05: with l = 0.478 m the pendulum's deflections are smaller."))


def _param(symbol, value):
    run = R(10, f"plant.params.{symbol}={value}")

    def evaluate(ctx):
        return _compare_runs(ctx, [("Fig. 10 peak |θ| per segment", R(10), run, lambda r: _peaks(ctx, r.run))])
    return run, evaluate


_M_RUN, _M_EVAL = _param("M", 0.5676)
ambiguity(AmbiguityItem(
    "A06", "cart", "Cart mass M",
    "Table 1: M = 0.5676 kg; Appendix A: M = 0.7374 − m = 0.56755 kg.", "0.56755 kg (Appendix A).",
    "0.5676 kg (plant.params.M=0.5676).", _M_EVAL, runs=(R(10), _M_RUN)))

_J_RUN, _J_EVAL = _param("J", 0.0032)
ambiguity(AmbiguityItem(
    "A07", "cart", "Pendulum inertia J",
    "Table 1: J = 0.0032 kg m²; Appendix A: J = m L²/12 = 0.003234 kg m² (about the centre of mass of a uniform rod).",
    "m L²/12 (Appendix A).", "0.0032 kg m² (plant.params.J=0.0032).", _J_EVAL, runs=(R(10), _J_RUN)))


# The noise alternatives run one period (20 s: the first +-1 m change) -- the noise runs are the
# report's slowest, and a seed's samples over 20 s are the first samples of its 40 s run.
ALT_T_END = "sim.t_end=20"
NOISE_TS = R(12, "signals.noise.x.sample_time=0.05", ALT_T_END, label="noise Ts = 0.05 s")
SEEDS = tuple(R(12, f"signals.noise.x.seed={s}", ALT_T_END, label=f"noise seed {s}") for s in (1,))


def _noise_ts(ctx) -> str:
    return _compare_runs(ctx, [("Fig. 12 peak |θ| per segment", R(12), NOISE_TS, lambda r: _peaks(ctx, r.run))])


ambiguity(AmbiguityItem(
    "A08", "cart", "Noise block sample time",
    "Sec. 5.3 gives the band-limited white noise's power (1e-6) only; Simulink's block has variance power/Ts.",
    "Ts = 0.1 s (Simulink's default) (signals.noise.<state>.sample_time=0.1).",
    "Ts = 0.05 s: twice the variance, held half as long (signals.noise.x.sample_time=0.05; run over the first "
    "20 s).",
    _noise_ts, runs=(R(12), NOISE_TS)))


def _seeds(ctx) -> str:
    rows = [("seed 23341 (chosen)", R(12))] + [(r.label, r) for r in SEEDS]
    return "Fig. 12 peak |θ| per segment — " + "; ".join(f"{label}: {_peaks(ctx, r)}" for label, r in rows)


ambiguity(AmbiguityItem(
    "A09", "cart", "Noise seeds",
    "Not stated (Simulink's realization cannot be reproduced outside Simulink anyway).",
    "Seed 23341 on x (Simulink's default), 23342 on θ (an independent channel); numpy PCG64.",
    "Another seed (signals.noise.x.seed=1; run over the first 20 s).", _seeds, runs=(R(12),) + SEEDS))

IMPULSE = R(4, "signals.input.area=0.2", label="impulse 0.2 N s")


def _impulse(ctx) -> str:
    return _compare_runs(ctx, [("Fig. 4 final x / outcome", R(4), IMPULSE,
                                lambda r: f"{r.trajectory['x'].iloc[-1] * 100:.2f} cm ({r.outcome})")])


ambiguity(AmbiguityItem(
    "A10", "cart", "Size of the impulse in Fig. 4",
    "'um pequeno impulso' — neither its size nor its width is given.",
    "0.1 N s as a 10 N pulse of 10 ms (signals.input.area=0.1, width=0.01).",
    "0.2 N s (signals.input.area=0.2).", _impulse, runs=(R(4), IMPULSE)))

PERIOD = R(10, "signals.reference.period=10", label="period 10 s")


def _period(ctx) -> str:
    return _compare_runs(ctx, [("Fig. 10 peak |θ| per segment", R(10), PERIOD, lambda r: _peaks(ctx, r.run))])


ambiguity(AmbiguityItem(
    "A11", "cart", "Square-wave period (Figs 10, 12, 13)",
    "Not stated.", "20 s (10 s per level), starting at +0.5 m.", "10 s (signals.reference.period=10).",
    _period, runs=(R(10), PERIOD)))

HORIZON = R(7, "sim.t_end=60", label="horizon 60 s")


def _horizon(ctx) -> str:
    return _compare_runs(ctx, [("Fig. 7 final x", R(7), HORIZON,
                                lambda r: f"{r.trajectory['x'].iloc[-1] * 1000:.2f} mm")])


ambiguity(AmbiguityItem(
    "A12", "cart", "Simulation horizons",
    "Not stated for any figure.",
    "30 s for Figs 4–8, 20 s for Figs 9 and 11, 40 s (two periods) for Figs 10, 12, 13 — each long enough for the "
    "quantities the claims measure to settle (sim.t_end).",
    "Longer, e.g. Fig. 7 over 60 s (sim.t_end=60): only the slow LQR pole's tail changes.",
    _horizon, runs=(R(7), HORIZON)))

NONLIN = tuple(R(n, "plant.model=nonlinear", label=f"Fig. {n} nonlinear plant") for n in (6, 8))


def _nonlinear(ctx) -> str:
    return _compare_runs(ctx, [(f"Fig. {n}", R(n), r, _summary) for n, r in zip((6, 8), NONLIN)])


ambiguity(AmbiguityItem(
    "A13", "cart", "Plant of Figs 6–8",
    "Sec. 5.1: 'Com o sistema linear 4.1 implementado' — the linear model is the plant.",
    "The printed linear model integrated as the plant (plant.model=linear).",
    "The nonlinear plant (3.29) under the same K (plant.model=nonlinear).", _nonlinear,
    runs=(R(6), R(8)) + NONLIN))


def _change_peaks(ctx, run) -> list[float]:
    res = _res(ctx, run)
    return [seg["peak_abs_theta_deg"] for seg in (res.metrics.get("segments") or [])[1:]] if res.ok else []


def _peaks15(ctx) -> str:
    from pipeline.report.claims import PEAK_15_BAND

    tried = [("chosen", R(12)), ("noise Ts 0.05 s", NOISE_TS)] + [(r.label, r) for r in SEEDS]
    peaks = {label: _change_peaks(ctx, r) for label, r in tried}
    no_noise = _change_peaks(ctx, R(10))
    reach = [label for label, p in peaks.items() if p and min(p) >= PEAK_15_BAND[0]]
    shift = max(abs(a - b) for p in peaks.values() for a, b in zip(p, no_noise))
    return ("Fig. 12 peak |θ| per segment — " + "; ".join(f"{label}: {_peaks(ctx, r)}" for label, r in tried)
            + f". Readings reaching ≥ {PEAK_15_BAND[0]:g}° at every ±1 m change: {', '.join(reach) or 'none'}. "
            f"Without noise (Fig. 10) the peaks at those changes are {', '.join(f'{p:.2f}°' for p in no_noise)}; "
            f"the noise moves them by at most {shift:.2f}°, so they come from the reference changes.")


def _a14(ctx) -> str:
    return _peaks15(ctx) + " With the DC motor in the loop: " + mo.motor_in_loop(ctx)


ambiguity(AmbiguityItem(
    "A14", "cart", "Is the motor in the loop of Figs 9–13? ('Picos [...] de aproximadamente ±15°', Figs 12–13)",
    "Sec. 5.3 reports peaks of about ±15° at the reference changes; ch. 5 says the motors, modelled in Appendix H "
    "(a lost Simulink diagram), are in the simulated loop; the equations of ch. 4 ((4.19)) act on the force.",
    "The ideal actuator: the force (4.19) reaches the cart (actuator=ideal); claims C09–C13.",
    "The DC motor under Appendix C's motor LQR between (4.19) and the cart (actuator=dc_motor_lqr, code weights, "
    "unlimited voltage; claims C09m–C13m); also the noise readings of A08/A09 and the Table 1 parameters (A05).",
    _a14, runs=(R(10), R(12), NOISE_TS) + SEEDS + mo.A14_RUNS,
    figures=("motor_fig10", "motor_fig12", "motor_fig13")))


def _bands(ctx) -> str:
    out = []
    for key in ("c2", "k3"):
        grid, metric = SWEEPS[key][2], SWEEPS[key][4]   # the sweep's settling time, by its axis label
        a, b = (an.trend(grid, settling_under_bands(ctx, key, rel, th))["rho"] for rel, th in ((0.02, 0.5), WIDE_BANDS))
        same = (abs(a) >= RHO_MIN) == (abs(b) >= RHO_MIN)
        out.append(f"{key} → {metric}: Spearman ρ {a:.3f} (chosen bands) vs {b:.3f} (wider bands): the monotone-trend "
                   f"check (|ρ| ≥ {RHO_MIN}) " + ("gives the same answer" if same else "changes its answer"))
    return "; ".join(out)


ambiguity(AmbiguityItem(
    "A15", "cart", "What 'tempo de acomodação' and 'sobressalto' mean",
    "Neither is defined in the thesis.",
    "Settling: the last time outside max(2 % of the move, 5 mm) for x, ±0.5° for θ; overshoot: the largest excursion "
    "past the target in the direction of travel (metrics.*).",
    "Wider bands: 5 % for x, ±1° for θ (recomputed from the saved sweep trajectories).",
    _bands, runs=tuple(r for k in ("c2", "k3") for r in sweep_runs(k))))

ambiguity(AmbiguityItem(
    "A16", "cart", "Motor LQR weight Q (4.20)",
    "(4.20) prints Q = diag(1e-8, 1e-5, 100); Appendix C's code has diag(1e8, 1e-5, 100).",
    "The code's, diag(1e8, 1e-5, 100) (actuator=dc_motor_lqr): the one that runs.",
    "The text's, diag(1e-8, 1e-5, 100) (actuator=dc_motor_lqr_text), kept as published.",
    mo.text_weights, runs=mo.A16_RUNS, figures=("amb_motor_alternatives",)))
ambiguity(AmbiguityItem(
    "A17", "cart", "Two-wheel wheel inertia Jw",
    "Rocha (2019) leaves the wheels' inertia 2 Jw out of c1 (10); the NXTway-GS model it follows includes it.",
    "The document's form, Jw = 0 (plant=two_wheel), for the tw_* scenarios.",
    "Jw = m R²/2 = 2.4e-5 kg m² (plant=two_wheel_nxtway).",
    tw.jw_changes, runs=tw.A17_RUNS, figures=("amb_tw_jw",)))
ambiguity(AmbiguityItem(
    "A18", "cart", "How the motor drives the cart: reflected rotor inertia",
    "The thesis gives the motor (3.31)–(3.36) and its LQR but not the coupling (Appendix H is lost). With the rigid "
    "drive ω = (Keng/r) ẋ the rotor's Jm and Bm appear on the cart as Jm n² and Bm n² (n = Keng/r) — unless the "
    "thesis's M and Beq, a weighed mass and an equivalent damping, already contain them.",
    "Not added (actuator.reflect_inertia=false): M and Beq as published; the controller keeps its nominal model. "
    "Stated plainly: this is the reading under which the thesis's results appear, not the physically consistent "
    "one — weighing the cart cannot capture an inertia reflected through the gearbox, so a real cart with this "
    "motor has it; with it the pendulum falls in every motor scenario (below).",
    "Added (actuator.reflect_inertia=true): M + Jm n², Beq + Bm n² on the plant, (4.19) unchanged.",
    mo.reflect_inertia, runs=mo.A18_RUNS, figures=("amb_motor_alternatives",)))
ambiguity(AmbiguityItem(
    "A19", "cart", "Motor supply voltage",
    "The thesis states no supply voltage (no 'tensão de alimentação', no volt value for the motor anywhere) and "
    "no voltage limit in its equations (3.31)–(3.36) or its motor LQR (4.20)–(4.21); ch. 6 only suggests 'a "
    "construção de um protótipo para testes em ambiente real'.",
    "Unlimited |Va| (actuator.v_max=null): the equations carry no limit.",
    f"A supply the project assumes, ±{mo.SUPPLY_V:g} V (actuator.v_max={mo.SUPPLY_V!r}; conf/report/supply.yaml "
    "assumed_supply_v: a common rating for small brushed gearmotors like Appendix A's — not the thesis's). The "
    "finding that needs no assumption is the least supply each scenario needs: table 'min_supply_voltage'.",
    mo.supply_12v, runs=mo.A19_RUNS, figures=("amb_motor_alternatives", "motor_voltage")))


def _noise_readings(ctx) -> str:
    """A20: the linear loop's RMS under each reading, beside the simulated (chosen) one."""
    from pipeline.analysis import io_lyapunov as io
    from pipeline.analysis.stability import segment_residual_rms

    parts = []
    for n, channels in ((12, (0,)), (13, (0, 2))):
        cfg = ctx.config(R(n))
        noise = cfg["signals"]["noise"]["x"]
        est = io.noise_readings(cfg["plant"]["params"], cfg["controller"], float(noise["power"]),
                                float(noise["sample_time"]), channels)
        res = _res(ctx, R(n))
        df = res.trajectory.copy()
        df["theta_deg"], df["zero"] = np.degrees(df["theta"]), 0.0
        sim_th = segment_residual_rms(df, "theta_deg", "zero", res.metrics["segments"])
        sim_x = segment_residual_rms(df, "x", "x_ref", res.metrics["segments"])
        words = ", ".join(f"{k} {np.degrees(v[2]):.3g}° / {1000 * v[0]:.3g} mm" for k, v in est.items())
        parts.append(f"Fig. {n}: RMS θ / RMS x − x_ref about the settled state, linear loop — {words}; simulated "
                     f"(measurement, the chosen reading; settled halves) {sim_th:.3g}° / {1000 * sim_x:.3g} mm")
        ratios = (est["measurement"][2] / est["force on the cart"][2], est["noisy velocities"][2] / est["measurement"][2])
    return ("; ".join(parts) + f". So (Fig. 13): as a force on the cart the same power moves θ {ratios[0]:.2g}× less than "
            f"on the measurement, and differenced velocities {ratios[1]:.2g}× more; no reading comes near the ±15° "
            "peaks, which the reference changes set (A14: the noise moves them by hundredths of a degree).")


ambiguity(AmbiguityItem(
    "A20", "cart", "Where the noise of Figs 12–13 enters",
    "Sec. 5.3: 'implementou-se um bloco de ruído branco limitado em frequência constante ao sistema do pêndulo, "
    "com uma potência de 10^{-6}'; then 'aplicou-se o ruído apenas na posição do carro' (Fig. 12) and 'nas "
    "posições do carro e do pêndulo' (Fig. 13). Whether it enters the measurement or the plant, and how the "
    "controller gets the velocities (exact, differenced, an observer), is not said.",
    "Measurement noise: added to the x (and θ) the controller measures, never to the true state; the controller "
    "gets the exact velocities (signals.noise.<state>).",
    "Process noise (the same power as a force on the cart), or noisy velocities (the measured positions differenced "
    "over one noise sample). The simulator feeds noise only to the measurement, so these are estimated on the "
    "linearized loop (pipeline.analysis.io_lyapunov.noise_readings: exact stationary covariance of the held noise), "
    "next to the simulated chosen reading.",
    _noise_readings, runs=(R(12), R(13))))
