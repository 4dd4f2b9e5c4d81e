"""The trajectory of one run: its sampled columns, as ``trajectory.csv`` holds them.

``t``, the plant's states, its inputs, ``<ref>_ref``, ``<state>_meas`` for noisy
measurements, the actuator's signals and the controller's states, one float per
sample each. They are kept as numpy columns: a run, its metrics and its CSV need no
pandas, whose import is a large part of a command-line run's start-up
(docs/performance.md). :meth:`Trajectory.frame` gives the DataFrame that the API, the
report and the tests read, built on first use.
"""
from __future__ import annotations

import math
from collections.abc import Iterator, Mapping

import numpy as np

#: how ``trajectory.csv`` writes a float (and ``pandas.DataFrame.to_csv(float_format=...)`` would)
CSV_FLOAT = "%.10g"


class Trajectory(Mapping):
    """Column name -> 1-D float array, every column one value per sample, ``t`` first."""

    def __init__(self, columns: Mapping[str, np.ndarray]):
        self._columns = {name: np.asarray(v, dtype=float).reshape(-1) for name, v in columns.items()}
        sizes = {v.size for v in self._columns.values()}
        if len(sizes) > 1:
            raise ValueError(f"trajectory columns of different lengths {sorted(sizes)}")
        self._frame = None

    def __getitem__(self, name: str) -> np.ndarray:
        return self._columns[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    @property
    def n_samples(self) -> int:
        return next(iter(self._columns.values())).size if self._columns else 0

    def frame(self):
        """The columns as a pandas DataFrame (one object per trajectory, as before)."""
        if self._frame is None:
            import pandas as pd  # here: a command-line run never needs it

            self._frame = pd.DataFrame(self._columns)
        return self._frame

    def csv(self) -> str:
        """``trajectory.csv``: a header of the names, a row per sample, :data:`CSV_FLOAT`
        values, an empty field for NaN -- byte for byte what
        ``frame().to_csv(index=False, float_format=CSV_FLOAT)`` writes (tested)."""
        names = list(self._columns)
        lines = [",".join(names)]
        rows = zip(*(self._columns[n].tolist() for n in names))
        lines.extend(",".join("" if math.isnan(v) else CSV_FLOAT % v for v in row) for row in rows)
        return "\n".join(lines) + "\n"
