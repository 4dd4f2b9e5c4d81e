"""The report's computations that read no run (registry.Computation) are computed in a worker's task,
memoized, and read back by the items without computing again."""
from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import pytest

from pipeline.report import registry as reg
from pipeline.report import report as rp
from pipeline.store.memo import memo_json


def test_every_computation_of_the_report_is_registered_once_with_a_cost():
    rp.load_items()
    assert {"identification", "swing_up", "symbolic_check", "quantization", "friction", "delay_margin"} <= set(
        reg.COMPUTATIONS)
    assert all(c.cost > 0 for c in reg.COMPUTATIONS.values())
    with pytest.raises(ValueError, match="duplicate"):
        reg.computation("friction", lambda: None, 1.0)


def test_a_computation_task_fills_the_memo_the_table_then_reads(tmp_path):
    rp.load_items()
    assert rp.computation_task(str(tmp_path), "delay_margin") == "delay_margin computed"
    (memo,) = Path(tmp_path, "memo").glob("computed-*.json")
    stored = json.loads(memo.read_text())["value"]

    def refuse():
        raise AssertionError("computed again although its memo is stored")

    ctx = SimpleNamespace(memo=lambda kind, payload, compute: memo_json(tmp_path, kind, payload, refuse))
    table = next(t for t in reg.TABLES if t.id == "delay_margin").build(ctx)
    assert table.iloc[0].to_dict() == stored


def test_a_computation_that_depends_on_an_optional_package_is_keyed_on_it(monkeypatch):
    # the symbolic check stored as "not run" without sympy must not be read back once sympy is installed
    from pipeline.report import symbolic
    from pipeline.store.memo import memo_key

    rp.load_items()
    with_sympy = reg.computation_payload("symbolic_check")
    monkeypatch.setitem(reg.COMPUTATIONS, "symbolic_check",
                        reg.Computation("symbolic_check", symbolic._compute, 3.0, lambda: False))
    without = reg.computation_payload("symbolic_check")
    assert with_sympy["depends"] is True and without["depends"] is False
    assert memo_key("computed", with_sympy) != memo_key("computed", without)
