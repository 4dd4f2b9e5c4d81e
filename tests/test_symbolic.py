"""The equations of motion derived by machine (sympy) against the hand-typed model functions
(pipeline/analysis/symbolic.py, conf/report/symbolic.yaml, docs/symbolic.md)."""
from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("sympy")

from pipeline.analysis import symbolic as S  # noqa: E402
from pipeline.model.plants import build_model  # noqa: E402
from pipeline.model.plants import cart_pendulum as cp  # noqa: E402
from pipeline.setup.config import compose, report_settings  # noqa: E402

SET = report_settings("symbolic")
BOUND = SET["max_relative_error"]


def params(which):
    return build_model(compose(SET[which]["overrides"])["plant"]).params


@functools.cache
def derived(which):
    return {"cart": S.cart_pendulum_accelerations, "point": S.cart_on_a_particle_model,
            "two_wheel": S.two_wheel_accelerations}[which]()


def points(which, seed=SET["seed"]):
    return S.random_states(SET["states"], seed, SET["two_wheel" if which == "two_wheel" else "cart"]["box"])


def error(which, p_derived, p_typed, X):
    typed = S.typed_two_wheel if which == "two_wheel" else S.typed_cart
    args = (p_derived.M, p_derived.m, p_derived.l, p_derived.g) if which == "point" else S.derived_args(p_derived)
    return S.largest_error(derived(which), args, typed(p_typed, X), X)


def _point_mass(p):
    return replace(p, J=0.0, Beq=0.0, Bp=0.0)


CASES = {"cart": lambda: params("cart"), "point": lambda: _point_mass(params("cart")),
         "two_wheel": lambda: params("two_wheel")}


@pytest.mark.parametrize("which", CASES)
def test_the_typed_equations_match_the_derived_ones(which):
    p = CASES[which]()
    assert error(which, p, p, points(which)) <= BOUND


@pytest.mark.parametrize("which, key", [("cart", "l"), ("cart", "J"), ("cart", "Beq"), ("point", "m"),
                                        ("two_wheel", "L"), ("two_wheel", "Jm"), ("two_wheel", "fm")])
def test_a_two_percent_change_in_one_parameter_is_caught(which, key):
    """The bound is not loose: the typed model with one parameter 2 % off is far outside it."""
    p = CASES[which]()
    off = replace(p, **{key: getattr(p, key) * 1.02})
    assert error(which, p, off, points(which)) > 1e3 * BOUND


def test_a_sign_slip_in_the_centripetal_term_is_caught():
    """The kind of copying error public cart-pole models have had to fix: (3.29) with
    ``- m l sin(theta) theta_dot^2`` where the Lagrangian gives ``+``."""
    p = params("cart")
    x, xd, th, thd, force = X = points("cart")
    alpha, beta, mu, d0, mgl, Beq, Bp = cp.derived(p)
    s, c = np.sin(th), np.cos(th)
    d = d0 + (alpha * s) ** 2
    grav, fric = mgl * s - Bp * thd, Beq * xd - alpha * s * thd ** 2   # the slip: - instead of +
    slipped = ((alpha * c * grav - beta * fric + beta * force) / d, (mu * grav - alpha * c * fric + alpha * c * force) / d)
    assert S.largest_error(derived("cart"), S.derived_args(p), slipped, X) > 1e3 * BOUND
    fric = Beq * xd + alpha * s * thd ** 2                             # and without it, the same lines pass
    right = ((alpha * c * grav - beta * fric + beta * force) / d, (mu * grav - alpha * c * fric + alpha * c * force) / d)
    assert S.largest_error(derived("cart"), S.derived_args(p), right, X) <= BOUND


def test_the_derived_mass_matrix_is_the_documents():
    """With Jw = 0 the NXTway-GS Lagrangian's inertia matrix is (8)-(14)'s [[c1, c2 cos psi - c3], [.., c5]]:
    at rest and with no input the derived accelerations are gravity's alone, M^-1 [0, c4 sin psi]."""
    from pipeline.model.plants.two_wheel import TwoWheel

    p = replace(params("two_wheel"), Jw=0.0)
    psi = np.linspace(-1.5, 1.5, 7)
    zero = np.zeros_like(psi)
    (thdd, psidd), _ = derived("two_wheel")(zero, psi, zero, zero, zero, *S.derived_args(p))
    plant = TwoWheel(p)
    expect = np.array([np.linalg.solve(plant.mass_matrix(a), [0.0, plant.c["c4"] * np.sin(a)]) for a in psi])
    np.testing.assert_allclose(np.c_[thdd, psidd], expect, rtol=BOUND, atol=BOUND * np.abs(expect).max())


def test_the_report_table():
    from types import SimpleNamespace

    from pipeline.report.symbolic import _table

    t = _table(SimpleNamespace(memo=lambda kind, payload, compute: compute()))  # a context that computes in place
    assert list(t["states"]) == [SET["states"]] * 3
    assert t["within bound"].all()
