"""Where the run store lives by default (a plain path, no imports)."""
from __future__ import annotations

from pathlib import Path

#: the run cache (the report's ``--cache``)
CACHE_DIR = Path("outputs/cache")
