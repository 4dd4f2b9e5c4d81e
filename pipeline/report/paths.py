"""Where the report reads and writes by default (plain paths, no imports: the warm
``python -m pipeline.report`` checks its build stamp without loading numpy or Hydra)."""
from __future__ import annotations

from pathlib import Path

#: the report (``--out``)
OUT_DIR = Path("outputs/report")
#: the run cache (``--cache``)
CACHE_DIR = Path("outputs/cache")
