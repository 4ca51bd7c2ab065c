"""workbench/sampling.py: periods on a step's grid."""

import math

import pytest

from workbench.sampling import whole_steps


@pytest.mark.parametrize(
    "period, step, steps",
    [
        (0.008, 0.004, 2),
        (0.003, 0.001, 3),
        (0.01, 0.002, 5),
        (0.001, 0.001, 1),
        (0.001, 0.004 / 4, 1),  # 1.0000000000000002 flow steps: on the grid
    ],
)
def test_a_whole_number_of_steps_is_counted(period, step, steps):
    assert whole_steps(period, step) == steps


@pytest.mark.parametrize(
    "period", [0.0080001, 0.002, 0.0, -0.004, math.nan, math.inf, True, "0.008", None]
)
def test_anything_else_is_none(period):
    assert whole_steps(period, 0.004) is None
