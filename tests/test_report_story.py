"""The report's story (issue 23): the consistency table, the (4.19) tables, the c1 boundaries, the first
screen's prose, and no supply voltage or pendulum law credited to the thesis.

One small build with the tables that carry these numbers; the expected numbers are the thesis's (84) and an
independent review's (42.1, K_eq, the +-15 deg peaks needing the motor), never the code's own output.
"""
from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest

from pipeline.report import registry as reg
from pipeline.report import report as rp

THESIS = Path("/work/shared/seeds/cart_pendulum_thesis.txt")
#: issue 23's independent numbers: the motor loop's c1 boundary (0.5 %), K_eq of (4.19) at the origin
REVIEW_MOTOR_C1, REVIEW_K_EQ = 42.1, (-6.10, -14.55, 48.21, 6.14)

pytestmark = pytest.mark.xdist_group("story")


@pytest.fixture(scope="module")
def story_build(tmp_path_factory):
    rp.load_items()
    tables = {t.id: t for t in reg.TABLES}
    claims = {c.id: c for c in reg.CLAIMS}
    mp = pytest.MonkeyPatch()
    mp.setattr(reg, "FIGURES", [])
    mp.setattr(reg, "CLAIMS", [claims[c] for c in ("C12", "C13", "C12m", "C13m")])
    mp.setattr(reg, "TABLES", [tables[t] for t in ("consistency", "law_419", "c1_boundary", "matrices_41")])
    mp.setattr(reg, "AMBIGUITIES", [])
    out = tmp_path_factory.mktemp("story") / "report"
    try:
        summary = rp.build(out, out.parent / "cache", n_jobs=1, progress=lambda s: None)
    finally:
        mp.undo()
    return summary, out


def _table(summary, out, tid) -> pd.DataFrame:
    return pd.read_csv(out / summary["tables"][tid]["csv"])


def test_the_build_has_no_failures(story_build):
    summary, _ = story_build
    assert summary["failures"] == []


def test_consistency_table_cells(story_build):
    summary, out = story_build
    df = _table(summary, out, "consistency").set_index("claim")
    configs = ["ideal force (default)", "DC motor, code Q", "DC motor, text Q (4.20)",
               "DC motor, code Q, reflected inertia"]
    assert list(df.columns[1:]) == configs
    cell = re.compile(r"^(reproduced|partly|not reproduced) — \S")
    assert all(cell.match(v) for c in configs for v in df[c])          # a verdict and its number, every cell
    t7 = df.loc["T7"]
    assert t7[configs[0]].startswith("reproduced") and "84.01" in t7[configs[0]]
    motor_c1 = float(re.search(r"c1 boundary ([\d.]+)", t7[configs[1]]).group(1))
    assert t7[configs[1]].startswith("not reproduced") and abs(motor_c1 - REVIEW_MOTOR_C1) <= 0.005 * REVIEW_MOTOR_C1
    peaks = df[df["what the thesis says"].str.contains("±15°")]
    assert list(peaks.index) == ["C12", "C13"]
    assert all(v.startswith("not reproduced") for v in peaks[configs[0]])
    assert all(v.startswith("reproduced") for v in peaks[configs[1]])
    note = summary["tables"]["consistency"]["note"]
    assert "no configuration reproduces both" in note


def test_c1_boundaries_side_by_side(story_build):
    summary, out = story_build
    df = _table(summary, out, "c1_boundary")
    ideal = df[(df["actuator"] == "ideal force") & (df["parameter set"] == "Appendix A")].iloc[0]
    assert round(ideal["c1 boundary"]) == 84 and round(ideal["c1 boundary, Routh–Hurwitz closed form"]) == 84
    # the bisection's own tolerance (1e-4 relative, midpoint of the bracket)
    assert abs(ideal["c1 boundary"] - ideal["c1 boundary, Routh–Hurwitz closed form"]) <= 0.5e-4 * ideal["c1 boundary"]
    motor = df[df["actuator"] == "DC motor (code Q)"].iloc[0]
    assert abs(motor["c1 boundary"] - REVIEW_MOTOR_C1) <= 0.005 * REVIEW_MOTOR_C1


def test_law_419_table_has_k_eq_beside_the_lqr_gain(story_build):
    summary, out = story_build
    df = _table(summary, out, "law_419")
    assert len(df) == 2 and df["law"].iloc[1].startswith("LQR")
    assert all(abs(a - b) <= 0.005 for a, b in zip(df.iloc[0, 1:5].astype(float), REVIEW_K_EQ))


def test_prose_comes_first_and_tells_the_findings(story_build):
    summary, out = story_build
    story = " ".join(summary["story"])
    assert "±15° peaks" in story and "only with the DC motor" in story
    limits = re.search(r"c1 stability limit from ([\d.]+) to ([\d.]+)", story)
    assert round(float(limits.group(1))) == 84                                     # the thesis's number
    assert abs(float(limits.group(2)) - REVIEW_MOTOR_C1) <= 0.005 * REVIEW_MOTOR_C1
    html = (out / "index.html").read_text()
    assert html.find('class="story"') < html.find("<table")
    md = (out / "report.md").read_text()
    assert md.find(summary["story"][0]) < md.find("| result |")


def test_no_supply_voltage_or_pendulum_law_is_credited_to_the_thesis(story_build):
    """The thesis states no supply voltage (quoted: no 'tensão de alimentação', no 12 V), and (4.19) does not
    give θ̈ + k4 θ̇ + k3 θ = 0; the pages must not say either."""
    if THESIS.exists():
        text = THESIS.read_text().lower()
        assert "tensão de alimentação" not in text and "12 v" not in text and "12v" not in text
    summary, out = story_build
    for page in ("index.html", "report.md"):
        s = (out / page).read_text()
        assert "thesis's 12" not in s and "thesis's ±12" not in s and "proposes a 12" not in s
        assert "(4.19) makes the pendulum obey" not in s


#: Appendix A of the thesis, typed from the source (not read from conf/): the motor (`Setup`, lines 23-30) and
#: the cart-and-pendulum mass M + m = 0.7374 kg
APPENDIX_A_MOTOR = {"Ra": 34.2387, "Kt": 0.0122, "Keng": 48.0, "wheel_diameter": 0.068}
APPENDIX_A_TOTAL_MASS = 0.7374


def test_bounded_force_is_the_motors_stall_force_at_the_assumed_supply():
    """F = (Keng / r) Kt V / Ra at V = the assumed 12 V, from Appendix A's numbers: 6.0365 N. The only
    rounding between the two paths is float arithmetic (a few ulp); a 2 % change of Ra moves it by 2 %."""
    from pipeline.report import beyond, motor

    a = APPENDIX_A_MOTOR
    expected = a["Keng"] / (a["wheel_diameter"] / 2) * a["Kt"] * motor.SUPPLY_V / a["Ra"]
    assert motor.SUPPLY_V == 12.0 and round(expected, 4) == 6.0365
    assert abs(beyond.FORCE_BOUND_N - expected) <= 1e-12 * expected
    assert abs(beyond.FORCE_BOUND_N - expected * 1.02) > 1e-12 * expected
    assert f"actuator.force_limit={beyond.FORCE_BOUND_N!r}" in beyond.ROA_LOOPS[beyond.BOUNDED_LOOP]


def test_bounded_force_region_respects_the_static_limit():
    """A pendulum at rest at θ0 can only be stopped if the cart can accelerate at g tan θ0 (at rest, θ̈ = 0 needs
    F = (M + m) g tan θ0), so with |F| ≤ F_b no start at rest beyond arctan(F_b / ((M + m) g)) ≈ 39.8° is
    recovered. The unbounded loop recovers beyond it (72° on the report's line), so the clip is what holds the
    bounded one inside. A 3 × 3 grid: the at-rest line search is what is read."""
    import math

    from pipeline.analysis.roa import region_of_attraction
    from pipeline.report import beyond
    from pipeline.setup.config import compose, to_plain

    static = math.degrees(math.atan(beyond.FORCE_BOUND_N / (APPENDIX_A_TOTAL_MASS * 9.81)))
    largest = {}
    for loop in ("io_lyapunov", beyond.BOUNDED_LOOP):
        over = [o for o in beyond.ROA_LOOPS[loop] if ".n=" not in o] + ["roa.grid.theta.n=3", "roa.grid.theta_dot.n=3"]
        _, _, s = region_of_attraction(to_plain(compose(over, config_name="roa")), label=loop)
        largest[loop] = s["largest_recoverable_abs_angle_deg"]
    assert largest["io_lyapunov"] > static + 10                        # unbounded: well beyond the static limit
    assert 0 < largest[beyond.BOUNDED_LOOP] <= static


def test_the_regions_sentence_reads_the_bounded_rows(tmp_path):
    """The prose's sentence on the bounded regions reads roa_summary's rows by the words beyond.py writes in its
    'bounded by' column (a drift between the two would drop the sentence). A table of given numbers."""
    from pipeline.report import beyond, headline

    rows = [{"loop": "cart io_lyapunov", "bounded by": beyond.UNBOUNDED, "bound": "none"},
            {"loop": f"cart {beyond.BOUNDED_LOOP}", "bounded by": beyond.BOUND_WORDS[beyond.BOUNDED_LOOP],
             "bound": beyond.BOUND_VALUES[beyond.BOUNDED_LOOP]},
            {"loop": f"cart {beyond.MOTOR_LOOP}", "bounded by": beyond.BOUND_WORDS[beyond.MOTOR_LOOP],
             "bound": beyond.BOUND_VALUES[beyond.MOTOR_LOOP]}]
    df = pd.DataFrame(rows).assign(**{"largest recovered angle at rest (± deg)": [72.0, 20.0, 4.0]})
    df.to_csv(tmp_path / "roa_summary.csv", index=False)
    said = headline.story([], {"roa_summary": {"csv": "roa_summary.csv"}}, tmp_path)
    sentence = next(s for s in said if s.startswith("Bounded as a real cart is"))
    assert "±72°" in sentence and "±20°" in sentence and "±4°" in sentence
    assert "|F| ≤ 6.04 N" in sentence and "assumed 12 V" in sentence


def test_rows_of_one_verdict_rule_share_one_footnote_and_name_their_own_claims(tmp_path):
    from pipeline.report import headline

    res = headline.Results([{"id": "C1", "verdict": "reproduced"}, {"id": "C2", "verdict": "partly"},
                            {"id": "C3", "verdict": "reproduced"}], {}, tmp_path)
    a = headline.verdict(res, {"rule": "claims", "claims": ["C1", "C2"]})
    b = headline.verdict(res, {"rule": "claims", "claims": ["C3"]})
    assert a == ("partly", headline.RULES["claims"], "C1, C2") and b == ("reproduced", headline.RULES["claims"], "C3")
