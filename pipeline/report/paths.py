"""Where the report reads and writes by default (plain paths, no imports: the warm
``python -m pipeline.report`` checks its build stamp without loading numpy or Hydra)."""
from __future__ import annotations

from pathlib import Path

from pipeline.store.paths import CACHE_DIR  # noqa: F401  (the run cache, ``--cache``: the run store's)

#: the report (``--out``)
OUT_DIR = Path("outputs/report")
