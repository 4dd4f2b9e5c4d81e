"""A run's trajectory is numpy columns; its CSV and its DataFrame are what pandas gives."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.sim.trajectory import CSV_FLOAT, Trajectory
from tests.conftest import run_scenario


def _pandas_csv(traj: Trajectory) -> str:
    return traj.frame().to_csv(index=False, float_format=CSV_FLOAT)


@pytest.mark.parametrize("scenario", ["fig09_step_reference", "fig12_noise_x_square", "tw_balance_tilt5_zoh"])
def test_the_csv_is_byte_for_byte_what_pandas_writes(scenario):
    # Fig. 12 has measurement and motor columns, the ZOH two-wheel run a sampled controller
    result, _, _ = run_scenario(scenario)
    traj = result.columns
    assert traj.n_samples > 1000
    assert traj.csv() == _pandas_csv(traj)


def test_nan_inf_and_signed_zero_are_written_as_pandas_writes_them():
    traj = Trajectory({"t": [0.0, 0.5, 1.0, 1.5, 2.0], "x": [np.nan, np.inf, -np.inf, -0.0, 1 / 3]})
    assert traj.csv() == "t,x\n0,\n0.5,inf\n1,-inf\n1.5,-0\n2,0.3333333333\n"
    assert traj.csv() == _pandas_csv(traj)


def test_the_dataframe_is_built_once_and_holds_the_columns():
    result, _, _ = run_scenario("fig09_step_reference")
    df = result.trajectory
    assert result.trajectory is df  # one object, as when the result held a DataFrame
    assert list(df.columns) == list(result.columns)
    for name in result.columns:
        np.testing.assert_array_equal(df[name].to_numpy(), result.columns[name])


def test_columns_of_different_lengths_are_refused():
    with pytest.raises(ValueError, match="different lengths"):
        Trajectory({"t": [0.0, 1.0], "x": [0.0]})
