"""The equations of motion derived by machine, against the hand-typed model functions.

Pendulum equations are often copied wrong; this module derives them again with sympy from
each source's starting point and evaluates both on many random states and inputs:

- cart-pendulum: the Lagrangian (3.10)-(3.13) of Alves (2018) with a Rayleigh dissipation
  function ``Beq xdot^2/2 + Bp thetadot^2/2`` and the force ``F`` on the cart, solved for the
  accelerations, against :func:`pipeline.model.plants.cart_pendulum.affine_terms` and
  :func:`~pipeline.model.plants.cart_pendulum.state_derivative` (3.29);
- the same with ``J = Beq = Bp = 0``, built the other way: two particles (cart, bob) in
  ``sympy.physics.mechanics`` with Lagrange's method -- no hand-written energy at all;
- two-wheeled pendulum: Rocha (2019) states no Lagrangian; it starts from the torque equations
  (1)-(2). Their Lagrangian is the NXTway-GS one (Yamamoto 2008): two wheels, the body, two
  rotors turning at ``n (theta_dot - psi_dot)``, with the motors' generalized forces (3)-(4) as a
  Rayleigh function ``beta (theta_dot - psi_dot)^2 + fw theta_dot^2`` and the input's virtual work
  ``alpha (v_l + v_r) (delta theta - delta psi)``. It is compared with (27)-(28).

sympy is a test dependency (the ``test`` extra): :func:`symbolic_check` raises ImportError without it.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd

from pipeline.model.plants import cart_pendulum, two_wheel


def _euler_lagrange(lagrangian, dissipation, forces, coords, t):
    """``d/dt dL/dq' - dL/dq + dD/dq' - Q = 0`` for each coordinate, solved for the accelerations."""
    import sympy as sp

    eqs = [sp.diff(lagrangian.diff(q.diff(t)), t) - lagrangian.diff(q) + dissipation.diff(q.diff(t)) - f
           for q, f in zip(coords, forces)]
    # linear in the accelerations: M(q) q'' = b, solved by the adjugate (sympy's solve is ~20x slower)
    mass, rhs = sp.linear_eq_to_matrix(eqs, [q.diff(t, 2) for q in coords])
    return list(mass.adjugate() * rhs / mass.det())


def _plain(exprs, coords, t, names):
    """Replace ``q(t)``, ``q'(t)`` by plain symbols ``names`` (positions then velocities)."""
    import sympy as sp

    syms = sp.symbols(names, real=True)
    n = len(coords)
    subs = {q.diff(t): syms[n + i] for i, q in enumerate(coords)}
    subs.update({q: syms[i] for i, q in enumerate(coords)})
    # velocities first: q(t) inside q'(t) must not be replaced before q'(t) itself
    return [e.subs({k: v for k, v in subs.items() if k.is_Derivative}).subs(subs) for e in exprs], syms


def _rounding_scale(expr):
    """``(sum |numerator terms| / |den|) * (sum |denominator terms| / |den|)``: how large an expression's
    floating-point rounding error can be, in units of the rounding unit, from the cancellation in
    its numerator and in its denominator (terms of the expanded, combined fraction)."""
    import sympy as sp

    num, den = sp.fraction(sp.together(expr))

    def size(e):
        return sum(sp.Abs(term) for term in sp.Add.make_args(sp.expand(e)))

    return size(num) * size(den) / den ** 2


def _lambdified(acc, typed, args):
    """``f(*args) -> (accelerations, scales)``: each derived acceleration, and the larger
    :func:`_rounding_scale` of it and of the hand-typed formula ``typed`` (the model's own functions
    called with sympy symbols), so that an acceleration that cancels to near zero is compared at
    the size of what cancelled, not at its own."""
    import sympy as sp

    value = sp.lambdify(args, acc, "numpy")
    # the larger of the two scales taken on the numbers: sympy's Max compares the expressions first, which
    # costs more than the whole derivation
    derived, hand = (sp.lambdify(args, [_rounding_scale(e) for e in side], "numpy") for side in (acc, typed))

    def evaluate(*v):
        # in numpy's extended precision (x86's 80-bit long double), so the derived side's own rounding
        # stays far below the hand-typed side's, which is what is measured
        v = [np.longdouble(a) for a in v]
        scales = [np.maximum(np.asarray(d, float), np.asarray(h, float)) for d, h in zip(derived(*v), hand(*v))]
        return [np.asarray(r, float) for r in value(*v)], scales

    return evaluate


def _typed_cart(x, xd, th, thd, F, M, m, l, J, Beq, Bp, g):
    """(3.29) as the model's own functions write it, in sympy symbols."""
    import sympy as sp

    p = SimpleNamespace(M=M, m=m, l=l, J=J, Beq=Beq, Bp=Bp, g=g)
    f2, g2, f4, g4 = cart_pendulum.affine_terms(sp.sin(th), sp.cos(th), xd, thd, *cart_pendulum.derived(p))
    return list(cart_pendulum.state_derivative(xd, thd, f2, g2, f4, g4, F)[1::2])


def cart_pendulum_accelerations():
    """``(xdd, thdd)`` as numpy functions of ``(x, xd, th, thd, F, M, m, l, J, Beq, Bp, g)``, from (3.10)-(3.13)."""
    import sympy as sp

    t = sp.symbols("t")
    M, m, l, J, Beq, Bp, g = sp.symbols("M m l J Beq Bp g", positive=True)
    F = sp.Symbol("F", real=True)   # not positive: sympy would then drop |F| in the rounding scale
    x, th = sp.Function("x")(t), sp.Function("theta")(t)
    xd, thd = x.diff(t), th.diff(t)
    kinetic = M * xd ** 2 / 2 + m * (xd ** 2 - 2 * xd * l * sp.cos(th) * thd + l ** 2 * thd ** 2) / 2 + J * thd ** 2 / 2  # (3.10)
    potential = m * g * l * sp.cos(th)                                                                          # (3.12)
    acc = _euler_lagrange(kinetic - potential, (Beq * xd ** 2 + Bp * thd ** 2) / 2, (F, 0), (x, th), t)         # (3.13)
    acc, (xs, th_s, xds, thds) = _plain(acc, (x, th), t, "x th xd thd")
    args = (xs, xds, th_s, thds, F, M, m, l, J, Beq, Bp, g)
    return _lambdified(acc, _typed_cart(*args), args)


def cart_on_a_particle_model():
    """``(xdd, thdd)`` of a point-mass pendulum on a cart (``J = Beq = Bp = 0``) from
    ``sympy.physics.mechanics``: the cart a particle at ``x``, the bob a particle at
    ``(x - l sin(theta), l cos(theta))`` (theta from the upright, counter-clockwise)."""
    import sympy as sp
    from sympy.physics import mechanics as me

    x, th = me.dynamicsymbols("x theta")
    xd, thd = me.dynamicsymbols("x theta", 1)
    M, m, l, g = sp.symbols("M m l g", positive=True)
    F = sp.Symbol("F", real=True)
    N = me.ReferenceFrame("N")
    origin = me.Point("O")
    origin.set_vel(N, 0)
    cart = origin.locatenew("C", x * N.x)
    cart.set_vel(N, xd * N.x)
    bob = cart.locatenew("P", -l * sp.sin(th) * N.x + l * sp.cos(th) * N.y)
    bob.set_vel(N, bob.pos_from(origin).dt(N))
    bodies = [me.Particle("cart", cart, M), me.Particle("bob", bob, m)]
    for b in bodies:
        b.potential_energy = b.mass * g * b.point.pos_from(origin).dot(N.y)
    method = me.LagrangesMethod(me.Lagrangian(N, *bodies), [x, th],
                                forcelist=[(cart, F * N.x), (bob, 0 * N.x)], frame=N)
    method.form_lagranges_equations()
    acc = list(method.rhs()[2:])
    t = me.dynamicsymbols._t
    acc, (xs, th_s, xds, thds) = _plain(acc, (x, th), t, "x th xd thd")
    args = (xs, xds, th_s, thds, F, M, m, l, g)
    return _lambdified(acc, _typed_cart(*args[:8], 0, 0, 0, g), args)


def two_wheel_accelerations():
    """``(thdd, psidd)`` as numpy functions of ``(th, psi, thd, psid, us, m, R, M, L, Jpsi, Jm, Jw,
    n, alpha, beta, fw, g)``, from the NXTway-GS Lagrangian with the generalized forces (3)-(4)."""
    import sympy as sp

    t = sp.symbols("t")
    m, R, M, L, Jpsi, Jm, Jw, n, alpha, beta, fw, g = sp.symbols("m R M L Jpsi Jm Jw n alpha beta fw g", positive=True)
    us = sp.Symbol("us", real=True)
    th, psi = sp.Function("theta")(t), sp.Function("psi")(t)
    thd, psid = th.diff(t), psi.diff(t)
    vx, vz = R * thd + L * sp.cos(psi) * psid, -L * sp.sin(psi) * psid   # the body's centre of mass
    kinetic = ((m * R ** 2 + Jw) * thd ** 2                     # two wheels: translation and spin
               + M * (vx ** 2 + vz ** 2) / 2 + Jpsi * psid ** 2 / 2
               + n ** 2 * Jm * (thd - psid) ** 2)             # two rotors at n (theta_dot - psi_dot)
    potential = M * g * L * sp.cos(psi)
    dissipation = beta * (thd - psid) ** 2 + fw * thd ** 2      # the velocity terms of (3)-(4)
    acc = _euler_lagrange(kinetic - potential, dissipation, (alpha * us, -alpha * us), (th, psi), t)
    acc, (ths, psis, thds, psids) = _plain(acc, (th, psi), t, "th psi thd psid")
    p = SimpleNamespace(m=m, R=R, M=M, L=L, Jpsi=Jpsi, Jm=Jm, Jw=Jw, n=n, Kt=1, Kb=1, Rm=1, fm=0, g=g)
    c = two_wheel.coefficients(p)   # c1..c5 as the model writes them; alpha and beta stay symbols
    b, h1, h2 = two_wheel.h_terms(sp.cos(psis), c["c1"], c["c2"], c["c3"], c["c5"])
    typed = two_wheel.state_derivative(sp.sin(psis), b, h1, h2, thds, psids, us, c["c1"], c["c2"], c["c4"], c["c5"],
                                       alpha, beta, fw)[2:]
    return _lambdified(acc, typed, (ths, psis, thds, psids, us, m, R, M, L, Jpsi, Jm, Jw, n, alpha, beta, fw, g))


def relative_error(a, b, scale) -> np.ndarray:
    """``|a - b| / max(|a|, |b|, scale)`` elementwise (0 where all are 0); ``scale`` from :func:`_lambdified`."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = np.maximum(np.maximum(np.abs(a), np.abs(b)), np.asarray(scale, float))
    return np.divide(np.abs(a - b), scale, out=np.zeros_like(scale), where=scale > 0)


def random_states(n: int, seed: int, bounds) -> np.ndarray:
    """``n`` points uniform in the box ``bounds`` (a sequence of ``(low, high)``), shape ``(len(bounds), n)``."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array(bounds, float).T
    return lo[:, None] + (hi - lo)[:, None] * rng.random((len(bounds), n))


def typed_cart(p: cart_pendulum.CartPendulumParams, X):
    """``(xdd, thdd)`` of (3.29) from the model's own functions at the points ``X = (x, xd, th, thd, F)``."""
    x, xd, th, thd, force = X
    f2, g2, f4, g4 = cart_pendulum.affine_terms(np.sin(th), np.cos(th), xd, thd, *cart_pendulum.derived(p))
    return cart_pendulum.state_derivative(xd, thd, f2, g2, f4, g4, force)[1::2]


def typed_two_wheel(p: two_wheel.TwoWheelParams, X):
    """``(thdd, psidd)`` of (27)-(28) from the model's own functions at ``X = (th, psi, thd, psid, v_l + v_r)``."""
    th, psi, thd, psid, us = X
    return two_wheel.TwoWheel(p).dynamics(0.0, np.array([th, psi, thd, psid]), np.array([us / 2, us / 2]))[2:]


def derived_args(p) -> tuple:
    """The parameters the derived functions take after the state and input, for either plant."""
    if isinstance(p, two_wheel.TwoWheelParams):
        co = two_wheel.coefficients(p)
        return (p.m, p.R, p.M, p.L, p.Jpsi, p.Jm, p.Jw, p.n, co["alpha"], co["beta"], p.fw, p.g)
    return (p.M, p.m, p.l, p.J, p.Beq, p.Bp, p.g)


def largest_error(derived, args: tuple, typed, X) -> float:
    """The largest :func:`relative_error` over the points ``X`` and both accelerations."""
    values, scales = derived(*X, *args)
    return float(max(relative_error(a, b, sc).max() for a, sc, b in zip(values, scales, typed)))


def symbolic_check(cart: cart_pendulum.CartPendulumParams, wheel: two_wheel.TwoWheelParams,
                   n: int, seed: int, bounds: dict) -> pd.DataFrame:
    """One row per comparison: equation, source, states tried, largest relative error of the accelerations.

    ``bounds`` holds the sampling box per model (``cart``: x, xd, th, thd, F; ``two_wheel``:
    th, psi, thd, psid, v_l + v_r), e.g. ``conf/report/symbolic.yaml``.
    """
    from dataclasses import replace

    Xc = random_states(n, seed, bounds["cart"])
    Xw = random_states(n, seed + 1, bounds["two_wheel"])
    point = replace(cart, J=0.0, Beq=0.0, Bp=0.0)
    rows = [("cart-pendulum", "(3.29) vs the Lagrangian (3.10)-(3.13) + Rayleigh (Beq, Bp)",
             largest_error(cart_pendulum_accelerations(), derived_args(cart), typed_cart(cart, Xc), Xc)),
            ("cart-pendulum, J = Beq = Bp = 0", "(3.29) vs sympy.physics.mechanics, two particles",
             largest_error(cart_on_a_particle_model(), (point.M, point.m, point.l, point.g), typed_cart(point, Xc), Xc)),
            ("two-wheeled pendulum", "(27)-(28) vs the NXTway-GS Lagrangian with (3)-(4)",
             largest_error(two_wheel_accelerations(), derived_args(wheel), typed_two_wheel(wheel, Xw), Xw))]
    return pd.DataFrame([{"equation": eq, "comparison": what, "states": n, "largest relative error": err}
                         for eq, what, err in rows])
