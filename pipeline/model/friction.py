"""Coulomb friction with event-based stick-slip (``plant.coulomb``, docs/hardware.md).

Two friction elements of the cart-pendulum, next to the viscous ``Beq`` and ``Bp``: the cart on its
track (a force, N) and the pendulum at its pivot (a torque, N m), each with a kinetic level (while it
slips) and a static one (the breakaway level, >= the kinetic). Each element is in one of two modes:

- **slip** (``+1``/``-1``, the direction of its velocity): the friction is the kinetic level against
  the velocity;
- **stick** (``0``): its velocity is held at exactly zero (its acceleration is zero), the friction is
  whatever holds it there, which :func:`coulomb_accelerations` solves for.

The modes switch at events the engines locate like the fall (:func:`coulomb_margins`): a slipping
element's velocity reaching zero (then it sticks if the static level can hold it, else it slips the
other way), a stuck element's required friction reaching the breakaway level (then it slips in the
direction the net force pushes). At the start and at each held piece's start the modes are made
consistent with the state and the new signals (:func:`coulomb_switch`). No smoothing (no tanh): the
discontinuity is an event, so a stuck cart stays exactly where it is.

Off (``plant.coulomb: {cart: null, pivot: null}``) no engine evaluates any of this: the thesis's
runs are unchanged bit for bit. An element that is off slips with zero friction inside these
functions (mode ``+1``, levels 0) and never sticks.

**The inelastic end stop** (``track.stop: inelastic``, pipeline.model.track) is a third mode of the cart
handled here alike: reaching ``x = +/- half_length`` is a switch (an impact: the cart's velocity zeroed,
the pendulum's rate jumping as the impulse on the cart leaves its generalized momentum
``(m l^2 + J) theta_dot - m l cos(theta) x_dot`` (3.17) unchanged), after which the cart is held there
(its acceleration zero, the stop's reaction what holds it) until the force holding it would have to
pull, which releases it (then it sticks or slips on its own friction like any cart at rest).

The parameter array ``fr`` the functions take: ``[cart kinetic, cart static, pivot kinetic, pivot
static]`` (0, 0: the element off), then the engines' own entries (:data:`FR_SIZE`): the modes, the last
friction force and torque, the number of switches logged, the inelastic stop's half-length (0: none)
and the side the cart is held at (+1, -1; 0: free).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pipeline.core.validation import ConfigError, checked, mapping

ELEMENTS = ("cart", "pivot")
#: the entries of an engine's friction array: 4 levels, the two modes, the last friction force and torque,
#: the number of switches logged, the inelastic stop's half-length, the side held at
FR_SIZE = 11
#: ``fr`` entries: the inelastic stop's half-length (0: none), the side the cart is held at (0: free)
FR_STOP, FR_HELD = 9, 10
#: the modes' codes as the engines log a switch: the element (0 cart, 1 pivot) * 3 + one of these
STICK_EVENT, SLIP_EVENT, REVERSAL_EVENT = 0, 1, 2
#: the inelastic end stop's codes: the cart reaching it (held) and leaving it
IMPACT_EVENT, RELEASE_EVENT = 6, 7


@dataclass(frozen=True)
class Coulomb:
    """``plant.coulomb`` checked: kinetic and static levels per element (0.0, 0.0: off); ``stop``: the
    half-length of an inelastic end stop (``track.stop: inelastic``; 0.0: none)."""

    cart_kinetic: float = 0.0
    cart_static: float = 0.0
    pivot_kinetic: float = 0.0
    pivot_static: float = 0.0
    stop: float = 0.0

    @property
    def levels(self) -> tuple[float, float, float, float]:
        return self.cart_kinetic, self.cart_static, self.pivot_kinetic, self.pivot_static

    def on(self, element: str) -> bool:
        return getattr(self, f"{element}_static") > 0


def engine_array(cfg: Coulomb) -> list[float]:
    """The engines' ``fr`` for ``cfg``: its levels, both elements slipping (until the start's switch says
    otherwise), no forces yet, no switch logged, the inelastic stop's half-length, the cart not held."""
    return [*cfg.levels, 1.0, 1.0, 0.0, 0.0, 0.0, cfg.stop, 0.0]


def _element(key: str, value: Any) -> tuple[float, float]:
    """One element's ``(kinetic, static)``: null (off), a number (both levels), or ``{kinetic, static}``
    (static null or absent: the kinetic level)."""
    if value is None:
        return 0.0, 0.0
    if isinstance(value, Mapping):
        spec = mapping(key, value, ("kinetic", "static"))
        if spec.get("kinetic") is None:
            raise ConfigError(f"{key}.kinetic is missing (the friction while it slips; null {key} turns it off)")
        kinetic = checked(f"{key}.kinetic", spec["kinetic"], "positive")
        static = kinetic if spec.get("static") is None else checked(f"{key}.static", spec["static"], "positive")
        if static < kinetic:
            raise ConfigError(f"{key}.static={static:g} is below {key}.kinetic={kinetic:g}: the breakaway level "
                              f"is at least the sliding one")
        return kinetic, static
    level = checked(key, value, "positive")
    return level, level


def from_config(cfg: Mapping[str, Any] | None, plant, stop: float = 0.0) -> Coulomb | None:
    """``plant.coulomb`` checked, with an inelastic end stop's half-length ``stop`` (0: none); None: no
    friction and no such stop. Only the nonlinear cart-pendulum has them."""
    spec = mapping("plant.coulomb", cfg, ELEMENTS)
    levels = [lv for e in ELEMENTS for lv in _element(f"plant.coulomb.{e}", spec.get(e))]
    if not any(levels) and not stop:
        return None
    if compiled(plant) is None:
        if not any(levels):
            raise ConfigError(f"track.stop=inelastic: plant {plant.name} has no model of it (the nonlinear "
                              f"cart_pendulum has; set track.stop=end)")
        raise ConfigError(f"plant.coulomb: plant {plant.name} has no Coulomb friction model (the nonlinear "
                          f"cart_pendulum has; set plant.coulomb.cart=null plant.coulomb.pivot=null)")
    return Coulomb(*levels, stop=stop)


@dataclass(frozen=True)
class CompiledCoulomb:
    """The friction's functions for the engines (plain module-level Python, compiled by the compiled
    engine with the plant's): :func:`coulomb_derivative`, :func:`coulomb_switch`, :func:`coulomb_margins`."""

    derivative: Any
    switch: Any
    margins: Any
    #: the plant states of the cart's position, its velocity and the pivot's velocity, which a switch sets
    states: tuple[int, int, int]


def compiled(plant) -> CompiledCoulomb | None:
    """The friction functions for ``plant``, None if it has no Coulomb model: they read the
    cart-pendulum's state ``[x, x_dot, theta, theta_dot]`` and its coefficients
    (pipeline.model.plants.cart_pendulum.derived)."""
    if getattr(plant, "name", None) != "cart_pendulum" or not hasattr(plant, "coefficients"):
        return None
    return CompiledCoulomb(coulomb_derivative, coulomb_switch, coulomb_margins, (0, 1, 3))


def coulomb_accelerations(v, w, theta, force, p, fr, mc, mp):
    """``(x_ddot, theta_ddot, Ff, Tf)``: (3.22a/b) with the cart's friction force ``Ff`` and the
    pivot's friction torque ``Tf`` subtracted from their generalized forces,

    ``(M+m) x_dd - m l cos(th) th_dd = F - Beq x_d - m l sin(th) th_d^2 - Ff`` and
    ``-m l cos(th) x_dd + (m l^2 + J) th_dd = m g l sin(th) - Bp th_d - Tf``,

    each element slipping (``mc``/``mp`` = +1 or -1: ``Ff = mc * fr[0]``, ``Tf = mp * fr[2]``) or stuck
    (0: its acceleration is zero and its friction is the one the equations then need). ``p``: the
    cart-pendulum's coefficients ``(alpha = m l, beta = m l^2 + J, mu = m + M, d0, m g l, Beq, Bp)``;
    the determinant ``mu beta - alpha^2 cos^2 = d0 + alpha^2 sin^2`` as in (3.29)."""
    alpha, beta, mu, d0, mgl, beq, bp = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    s, c = math.sin(theta), math.cos(theta)
    qx = force - (beq * v + alpha * s * w * w)
    qt = mgl * s - bp * w
    ac = alpha * c
    if mc != 0.0 and mp != 0.0:
        ff, tf = mc * fr[0], mp * fr[2]
        d = d0 + (alpha * s) ** 2
        xdd = (beta * (qx - ff) + ac * (qt - tf)) / d
        tdd = (ac * (qx - ff) + mu * (qt - tf)) / d
    elif mp != 0.0:  # the cart stuck
        tf = mp * fr[2]
        xdd = 0.0
        tdd = (qt - tf) / beta
        ff = qx + ac * tdd
    elif mc != 0.0:  # the pivot stuck
        ff = mc * fr[0]
        tdd = 0.0
        xdd = (qx - ff) / mu
        tf = qt + ac * xdd
    else:
        xdd = tdd = 0.0
        ff, tf = qx, qt
    return xdd, tdd, ff, tf


def coulomb_derivative(x, force, p, fr, mc, mp):
    """``(x_dot, x_ddot, theta_dot, theta_ddot, Ff, Tf)`` of the state ``x`` in the modes ``mc``, ``mp``
    (:func:`coulomb_accelerations`)."""
    xdd, tdd, ff, tf = coulomb_accelerations(x[1], x[3], x[2], force, p, fr, mc, mp)
    return x[1], xdd, x[3], tdd, ff, tf


def _sign(v):
    return 1.0 if v > 0 else -1.0


def coulomb_switch(x, force, p, fr, mc, mp, which):
    """``(x, x_dot, theta_dot, mc, mp, held)``: the cart's position, the velocities, the modes and the side
    the cart is held at by an inelastic stop after a switch of element ``which`` (0 the cart, 1 the
    pivot: its velocity reached zero, or its required friction the breakaway level, or the stop's
    reaction zero; 2 the cart reaching the inelastic stop), or, with ``which = -1``, the modes made
    consistent with ``x`` and the force at a start or a piece's start. A velocity that reached zero is
    set to exactly zero; an element at zero velocity sticks when its static level holds it
    (``|required| <= static``), else slips the way the required friction points (the way the cart
    would accelerate without it)."""
    pos, v, w, held = x[0], x[1], x[3], fr[10]
    if which == 2 and held == 0.0:  # the impact: the cart stops dead, its impulse leaves p_theta unchanged
        held = _sign(pos)
        pos = held * fr[9]
        w = w - p[0] * math.cos(x[2]) / p[1] * v
        v = 0.0
        mc = 0.0
        if fr[3] > 0.0 and w != 0.0:  # no finite static torque holds the pivot against an impulse
            mp = _sign(w)
        return pos, v, w, mc, mp, held
    if held != 0.0:  # held at the stop: released when holding would take a pull
        ff = coulomb_accelerations(0.0, w, x[2], force, p, fr, 0.0, mp)[2]
        if which == 0 or held * ff < 0.0:
            held = 0.0
            mc = 0.0 if abs(ff) <= fr[1] else _sign(ff)  # then on its own friction
            if fr[1] == 0.0:
                mc = 1.0  # no friction: free (an element that is off slips with zero friction)
    elif fr[1] > 0.0:
        if mc == 0.0 and v != 0.0:  # stuck but moving (a jump of the state): it slips
            mc = _sign(v)
        elif mc == 0.0:  # stuck: it breaks away where the event says so (a root finder may stop a rounding
            ff = coulomb_accelerations(0.0, w, x[2], force, p, fr, 0.0, mp)[2]  # short of the level), else if
            if which == 0 or abs(ff) > fr[1]:  # the required friction is past the breakaway level
                mc = _sign(ff)
        elif which == 0 or v == 0.0:  # the velocity reached zero: stick, or slip the way the force pushes
            v = 0.0
            ff = coulomb_accelerations(0.0, w, x[2], force, p, fr, 0.0, mp)[2]
            mc = 0.0 if abs(ff) <= fr[1] else _sign(ff)
        else:
            mc = _sign(v)
    if fr[3] > 0.0:
        if mp == 0.0 and w != 0.0:
            mp = _sign(w)
        elif mp == 0.0:
            tf = coulomb_accelerations(v, 0.0, x[2], force, p, fr, mc, 0.0)[3]
            if which == 1 or abs(tf) > fr[3]:
                mp = _sign(tf)
        elif which == 1 or w == 0.0:
            w = 0.0
            tf = coulomb_accelerations(v, 0.0, x[2], force, p, fr, mc, 0.0)[3]
            mp = 0.0 if abs(tf) <= fr[3] else _sign(tf)
        else:
            mp = _sign(w)
    return pos, v, w, mc, mp, held


def coulomb_margins(x, ff, tf, fr, mc, mp):
    """``(cart, pivot, stop)``: positive while each element stays in its mode -- slipping, its velocity in
    the slip's direction (``mc * x_dot``); stuck, its required friction below the breakaway level
    (``static - |Ff|``); held at an inelastic stop, the stop pushing (``held * Ff``); 1.0 for an element
    that is off; the stop's, while the cart is free, its distance to it (``half_length - |x|``). A switch
    is the margin going from >= 0 to < 0 (or reaching 0 from > 0): a slip that starts at zero velocity,
    or a cart that leaves the stop, does not switch again at once."""
    held = fr[10]
    if held != 0.0:
        g_c = held * ff
    else:
        g_c = 1.0 if fr[1] == 0.0 else (mc * x[1] if mc != 0.0 else fr[1] - abs(ff))
    g_p = 1.0 if fr[3] == 0.0 else (mp * x[3] if mp != 0.0 else fr[3] - abs(tf))
    g_s = 1.0 if fr[9] == 0.0 or held != 0.0 else fr[9] - abs(x[0])
    return g_c, g_p, g_s


def crossed(g0, g1) -> bool:
    """A switch between two margins (:func:`coulomb_margins`): from >= 0 to < 0, or from > 0 to 0."""
    return g0 >= 0.0 and (g1 < 0.0 or (g1 == 0.0 and g0 > 0.0))


def event_code(element: int, mode_before: float, mode_after: float) -> int:
    """What a switch of one element was (:data:`STICK_EVENT`, :data:`SLIP_EVENT`, :data:`REVERSAL_EVENT`),
    coded ``element * 3 + kind``; -1: its mode did not change. Element 2, the inelastic stop (its mode
    the side held at): :data:`IMPACT_EVENT` or :data:`RELEASE_EVENT`."""
    if mode_after == mode_before:
        return -1
    if element == 2:
        return IMPACT_EVENT if mode_after != 0.0 else RELEASE_EVENT
    kind = STICK_EVENT if mode_after == 0.0 else (SLIP_EVENT if mode_before == 0.0 else REVERSAL_EVENT)
    return element * 3 + kind


EVENT_KINDS = ("stick", "slip", "reversal")


def summary(times, codes, cfg: Coulomb) -> dict:
    """``metrics.json``'s ``coulomb``: per element that is on, its levels, how many stick, slip (breakaway)
    and reversal events, and their times (s)."""
    out: dict = {}
    for i, e in enumerate(ELEMENTS):
        if not cfg.on(e):
            continue
        k, s = cfg.levels[2 * i], cfg.levels[2 * i + 1]
        entry: dict = {"kinetic": k, "static": s}
        for j, kind in enumerate(EVENT_KINDS):
            ts = [float(t) for t, c in zip(times, codes) if c == 3 * i + j]
            entry[f"{kind}_events"] = len(ts)
            entry[f"{kind}_times"] = ts
        out[e] = entry
    if cfg.stop:
        out["track_stop"] = {"half_length": cfg.stop}
        for kind, code in (("impact", IMPACT_EVENT), ("release", RELEASE_EVENT)):
            ts = [float(t) for t, c in zip(times, codes) if c == code]
            out["track_stop"][f"{kind}_events"] = len(ts)
            out["track_stop"][f"{kind}_times"] = ts
    return out
