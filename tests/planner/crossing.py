"""Test helper: the plus-shaped crossing, where two robots' one-cell corridors meet in the centre
cell and one of them has to let the other pass first."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from planner.site import RobotSpec

#: Metres per cell: 0.35 m footprints fit its one-cell corridors (a 0.5 m corridor they would not).
RESOLUTION = 0.75


def crossing() -> tuple[npt.NDArray[np.bool_], list[RobotSpec]]:
    """The 5 x 5 plus (row 2 and column 2 free) and its robots: ``a`` west to east along the row,
    ``b`` north to south down the column."""
    free = np.zeros((5, 5), dtype=bool)
    free[2, :] = True
    free[:, 2] = True
    robots = [
        RobotSpec("a", (2, 0), goal=(2, 4), radius_m=0.35),
        RobotSpec("b", (0, 2), goal=(4, 2), radius_m=0.35),
    ]
    return free, robots
