"""Where (4.1) comes from: Quanser's IP02 (with weight) + LONG_24IN pendulum as a point mass.

conf/plant/cart_pendulum_quanser_ip02.yaml reproduces every printed digit of (4.1)
(MATLAB vpa(..., 3): 3 significant figures); Quanser's own inertia Ip = Mp Lp^2/12 does not.
"""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.model.plants import build_model
from pipeline.model.plants.cart_pendulum import PRINTED_A, PRINTED_B
from pipeline.setup.config import compose

QUANSER_IP = 0.230 * (25.25 * 0.0254) ** 2 / 12   # Mp Lp^2 / 12, Lp = 25.25 in (setup_sp_configuration.m): 7.8838e-3


def sig3(a):
    a = np.asarray(a, float)
    out = np.zeros_like(a)
    nz = a != 0
    out[nz] = [float(f"{v:.3g}") for v in a[nz]]
    return out


@pytest.fixture(scope="module")
def quanser():
    return build_model(compose(["plant=cart_pendulum_quanser_ip02"])["plant"])


def test_quanser_point_mass_rounds_to_every_printed_digit(quanser):
    A, B = quanser.jacobian()
    np.testing.assert_array_equal(sig3(A), PRINTED_A)
    np.testing.assert_array_equal(sig3(B), PRINTED_B)


def test_quanser_inertia_does_not_reproduce_41(quanser):
    assert QUANSER_IP == pytest.approx(7.8838e-3, rel=1e-4)
    A, B = build_model(compose(["plant=cart_pendulum_quanser_ip02", f"plant.params.J={QUANSER_IP}"])["plant"]).jacobian()
    mismatched = (sig3(A) != PRINTED_A).sum() + (sig3(B) != PRINTED_B).sum()
    assert mismatched == 8                 # every non-trivial entry of (4.1)



def test_report_table_recomputes_41_from_the_quanser_set(tmp_path):
    from pipeline.report.report import Context
    from pipeline.report.tables import QUANSER, matrices_table, quanser_41_match
    from pipeline.store.pool import Runner

    ctx = Context(Runner(tmp_path, n_jobs=1, progress=None))
    df = matrices_table(ctx)
    assert df[f"{QUANSER} rounds to printed (3 s.f.)"].all()
    assert not np.allclose(df["printed − Table 1"], 0, atol=1e-2)
    q = quanser_41_match(ctx)
    assert q["n_match"] == q["n_entries"] == 8
    assert q["n_match_published_J"] == 0
    assert q["published_J"] == pytest.approx(QUANSER_IP, rel=1e-4)
    assert q["largest_relative_gap"] < 5e-3    # within the rounding of 3 significant figures
