"""What the law (4.19) does to the loop, in closed form: the equivalent linear gain at the origin, the
linearized loop's characteristic polynomial, the c1 stability boundary by Routh–Hurwitz, and the
Lyapunov function (4.12) along a trajectory.

(4.19) subtracts ν3 where (4.10) adds it. Substituting (4.17):

    u' = 2 (ν − f4)/g4 + f2/g2 + (c1 e1 + c3 x2)/(c2 g2),

so, with the plant (3.30) ẍ = f2 + g2 u', θ̈ = f4 + g4 u' (the controller's model = the plant),

    θ̈ = 2ν − (m g l sin θ − Bp θ̇)/(m l² + J) + (m l cos θ/(m l² + J)) (c1 e1 + c3 x2)/c2,
    ẍ = 2 f2 + 2 (g2/g4)(ν − f4) + (c1 e1 + c3 x2)/c2.

The angle is not linearized (ν enters doubled, gravity and the cart's error remain), and the cart
gets +(c1 e1 + c3 x2)/c2 where (4.16) asks for −(c1 e1 + c3 x2)/c2: V̇ = −c3 x2² (4.15) does not hold.
At the origin, with a = m l² + J, b = m l, μ = m + M, d0 = μ a − b², ν = −k3 θ − k4 θ̇ and
α = c1/c2, β = c3/c2 (Beq cancels: the law removes the cart's friction as it models it):

    ẍ = α e1 + β x2 − 2 (g + a k3/b) θ + 2 (Bp − a k4)/b θ̇,
    a θ̈ − b ẍ = b g θ − Bp θ̇        (the pendulum's own linearized equation),

whose characteristic polynomial is s⁴ + a3 s³ + a2 s² + a1 s + a0 with (p = Bp/a, q = b g/a)

    a3 = 2 k4 − p − β,  a2 = q + 2 k3 − β p − α,  a1 = β q − α p,  a0 = α q.
"""
from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np


def _symbols(p: Mapping) -> dict:
    a = p["m"] * p["l"] ** 2 + p["J"]
    b = p["m"] * p["l"]
    mu = p["m"] + p["M"]
    return {"a": a, "b": b, "mu": mu, "d0": mu * a - b * b, "g": p["g"], "Beq": p["Beq"], "Bp": p["Bp"]}


def equivalent_gain(params: Mapping, gains: Mapping) -> np.ndarray:
    """``K_eq`` with (4.19)'s force ``u' ≈ −K_eq [e1, x2, θ, θ̇]`` near the origin (``gains``: k3, k4, c1, c2, c3):

    K1 = −d0 c1/(c2 a),  K2 = −(Beq + d0 c3/(c2 a)),  K3 = 2 d0 k3/b + 2 μ g − b² g/a,
    K4 = 2 d0 k4/b − 2 μ Bp/b + b Bp/a   (the module docstring's notation)."""
    s = _symbols(params)
    a, b, mu, d0, g, Bp = s["a"], s["b"], s["mu"], s["d0"], s["g"], s["Bp"]
    k3, k4, c1, c2, c3 = (float(gains[k]) for k in ("k3", "k4", "c1", "c2", "c3"))
    return np.array([-d0 * c1 / (c2 * a), -(s["Beq"] + d0 * c3 / (c2 * a)),
                     2 * d0 * k3 / b + 2 * mu * g - b * b * g / a, 2 * d0 * k4 / b - 2 * mu * Bp / b + b * Bp / a])


def characteristic_coefficients(params: Mapping, gains: Mapping) -> np.ndarray:
    """``[1, a3, a2, a1, a0]`` of (4.19)'s loop linearized at the origin (the module docstring)."""
    s = _symbols(params)
    p, q = s["Bp"] / s["a"], s["b"] * s["g"] / s["a"]
    k3, k4, c1, c2, c3 = (float(gains[k]) for k in ("k3", "k4", "c1", "c2", "c3"))
    alpha, beta = c1 / c2, c3 / c2
    return np.array([1.0, 2 * k4 - p - beta, q + 2 * k3 - beta * p - alpha, beta * q - alpha * p, alpha * q])


def poles(params: Mapping, gains: Mapping) -> np.ndarray:
    """Roots of :func:`characteristic_coefficients`."""
    return np.roots(characteristic_coefficients(params, gains))


def c1_boundary_routh_hurwitz(params: Mapping, gains: Mapping) -> dict:
    """The c1 where (4.19)'s linearized loop loses stability, in closed form.

    With α = c1/c2 the coefficients are a2 = A2 − α, a1 = A1 − α p, a0 = α q (a3 does not depend on c1),
    so Δ3(α) = a3 (A2 − α)(A1 − α p) − (A1 − α p)² − a3² q α is a quadratic in α,
    Δ3 = P α² + Q α + S with P = p (a3 − p), Q = −a3 (A2 p + A1) + 2 A1 p − a3² q, S = A1 (a3 A2 − A1).
    The loop is stable at small α > 0 (a0 > 0, Δ3(0⁺) > 0); the boundary is Δ3's smallest positive root
    (a complex pair crossing the imaginary axis), unless a2 or a1 reaches 0 first (a real pole)."""
    s = _symbols(params)
    p, q = s["Bp"] / s["a"], s["b"] * s["g"] / s["a"]
    c2 = float(gains["c2"])
    base = characteristic_coefficients(params, {**gains, "c1": 0.0})
    a3, A2, A1 = base[1], base[2], base[3]
    P = p * (a3 - p)
    Q = -a3 * (A2 * p + A1) + 2 * A1 * p - a3 * a3 * q
    S = A1 * (a3 * A2 - A1)
    if abs(P) < 1e-15 * (abs(Q) + abs(S)):
        roots = [-S / Q]
    else:
        disc = Q * Q - 4 * P * S
        # the numerically stable pair of roots of P α² + Q α + S (no cancellation in −Q ± √disc)
        r = -0.5 * (Q + math.copysign(math.sqrt(disc), Q))
        roots = [r / P, S / r]
    positive = sorted(x for x in roots if x > 0)
    limits = {"delta3 = 0 (complex pair)": positive[0] if positive else math.inf,
              "a2 = 0 (real pole)": A2, "a1 = 0 (real pole)": A1 / p if p > 0 else math.inf}
    which = min(limits, key=limits.get)
    return {"c1": c2 * limits[which], "crossing": which, "alpha_roots": [float(x) for x in roots],
            "quadratic": {"P": P, "Q": Q, "S": S}, "a3": a3, "p": p, "q": q}


def lyapunov_v(e1, x2, c1: float, c2: float):
    """(4.12): ``V = c1 e1²/2 + c2 e2²/2`` with ``e2 = x2`` (x2d = 0)."""
    e1, x2 = np.asarray(e1, float), np.asarray(x2, float)
    return 0.5 * c1 * e1 ** 2 + 0.5 * c2 * x2 ** 2


def lyapunov_rise(t, v) -> dict:
    """How much ``V(t)`` rises along a trajectory, where (4.15) would have it never rise:
    ``{"rise": the largest V(t1) − V(t0) over t1 > t0, "t0", "t1", "share_rising": the share of
    the time V increases}``."""
    t, v = np.asarray(t, float), np.asarray(v, float)
    low = np.minimum.accumulate(v)
    k = int(np.argmax(v - low))
    i = int(np.argmin(v[: k + 1]))
    dt, dv = np.diff(t), np.diff(v)
    return {"rise": float(v[k] - v[i]), "t0": float(t[i]), "t1": float(t[k]), "V_t0": float(v[i]),
            "V_t1": float(v[k]), "share_rising": float(np.sum(dt[dv > 0]) / max(t[-1] - t[0], 1e-300))}


def loop_matrices(params: Mapping, gains: Mapping) -> tuple[np.ndarray, np.ndarray]:
    """``(A_cl, B)``: (4.19)'s loop linearized at the origin, state ``[e1, x2, θ, θ̇]`` (the module docstring's
    ẍ and a θ̈ − b ẍ = b g θ − Bp θ̇), and the plant's force input column ``B = [0, a/d0, 0, b/d0]`` (3.30)."""
    s = _symbols(params)
    a, b, g, Bp, d0 = s["a"], s["b"], s["g"], s["Bp"], s["d0"]
    k3, k4, c1, c2, c3 = (float(gains[k]) for k in ("k3", "k4", "c1", "c2", "c3"))
    cart = np.array([c1 / c2, c3 / c2, -2 * (g + a * k3 / b), 2 * (Bp - a * k4) / b])
    angle = (b / a) * cart + np.array([0.0, 0.0, b * g / a, -Bp / a])
    A = np.array([[0.0, 1.0, 0.0, 0.0], cart, [0.0, 0.0, 0.0, 1.0], angle])
    return A, np.array([0.0, a / d0, 0.0, b / d0])


def held_noise_rms(A, G, power: float, sample_time: float) -> np.ndarray:
    """Stationary RMS of each state of ``ẋ = A x + G n`` with ``n`` held over ``sample_time`` at variance
    ``power / sample_time`` (Simulink's band-limited white noise), at the sample instants: exact for the linear
    loop, by the discrete Lyapunov equation of its zero-order-hold discretization."""
    from scipy.linalg import expm, solve_discrete_lyapunov

    n = A.shape[0]
    G = np.atleast_2d(np.asarray(G, float).reshape(n, -1))
    big = np.zeros((n + G.shape[1],) * 2)
    big[:n, :n], big[:n, n:] = A * sample_time, G * sample_time
    E = expm(big)
    phi, gamma = E[:n, :n], E[:n, n:]
    X = solve_discrete_lyapunov(phi, gamma @ (np.eye(G.shape[1]) * power / sample_time) @ gamma.T)
    return np.sqrt(np.clip(np.diag(X), 0.0, None))


def noise_readings(params: Mapping, gains: Mapping, power: float, sample_time: float,
                   channels: tuple[int, ...]) -> dict:
    """RMS of ``[x − x_ref, ẋ, θ, θ̇]`` about the settled state, linear loop, under each reading of the thesis's
    'ruído branco limitado em frequência [...] ao sistema' (``channels``: the measured states that carry it,
    0 = x, 2 = θ):

    - ``measurement``: on the measured x (and θ); the controller's force gets −K_eq[i] n (the project's reading);
    - ``force on the cart``: the same noise added to the force the cart gets (process noise);
    - ``noisy velocities``: also the velocities the controller uses are the measured positions differenced
      over one sample, (n_k − n_{k−1})/Ts, variance 2 power/Ts³ (their correlation left out: an approximation).
    """
    A, B = loop_matrices(params, gains)
    K = equivalent_gain(params, gains)
    meas = np.column_stack([-B * K[i] for i in channels])
    out = {"measurement": held_noise_rms(A, meas, power, sample_time),
           "force on the cart": held_noise_rms(A, np.column_stack([B] * len(channels)), power, sample_time)}
    vel = np.column_stack([-B * K[i + 1] for i in channels])
    out["noisy velocities"] = np.sqrt(out["measurement"] ** 2 + held_noise_rms(A, vel, 2 * power / sample_time ** 2,
                                                                               sample_time) ** 2)
    return {k: v.tolist() for k, v in out.items()}
