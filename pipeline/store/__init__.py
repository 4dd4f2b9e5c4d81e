"""The run store: the layer between the runs (pipeline/setup) and what reads many of them (the
analyses' callers, the report, ``bench``).

A run is a list of Hydra overrides (:mod:`~pipeline.store.runs`), composed as ``python -m
pipeline.run`` composes it, fast (:mod:`~pipeline.store.compose`), keyed by content
(:mod:`~pipeline.store.keys`), simulated once into a verified entry on disk
(:mod:`~pipeline.store.entries`), in a process pool kept for a whole report
(:mod:`~pipeline.store.pool`); a computation on top of runs (a bisection, a region of attraction)
is stored as a memo (:mod:`~pipeline.store.memo`). See ``docs/cache.md``.

This module imports nothing: ``pipeline.store.paths`` is read by the warm report's stamp check.
"""
