"""The report generator (``python -m pipeline.report``): every figure, table, claim and
ambiguity of the reproduction, rebuilt from cached runs into ``outputs/report/``.

Runs come from the run store (:mod:`pipeline.store`). Modules: :mod:`~pipeline.report.registry`
(the item types and lists extension modules append to), :mod:`~pipeline.report.figures`,
:mod:`~pipeline.report.tables`, :mod:`~pipeline.report.claims`, :mod:`~pipeline.report.ambiguities`,
:mod:`~pipeline.analysis.stability` (shared measurements), :mod:`~pipeline.report.provenance`,
:mod:`~pipeline.report.render` (Jinja2), :mod:`~pipeline.report.report` (the build).
The figure regression's tooling is on the test side (:mod:`pipeline.testing.golden`).
"""
