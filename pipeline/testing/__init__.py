"""Test-side tooling inside the package: the figure regression's golden data and measured tolerances
(:mod:`~pipeline.testing.golden`, ``make baselines``). Only the tests, ``scripts/`` and
``python -m pipeline.testing.golden`` import it (tests/test_layers.py checks); the report does not.
"""
