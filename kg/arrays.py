"""The numpy array aliases every package uses (one definition each)."""

from __future__ import annotations

__all__ = ["BoolArray", "BoolGrid", "FloatArray", "Int32Array", "IntArray", "UInt8Array"]

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
Int32Array = npt.NDArray[np.int32]
UInt8Array = npt.NDArray[np.uint8]
BoolArray = npt.NDArray[np.bool_]
BoolGrid = npt.NDArray[np.bool_]
"""A ``(rows, cols)`` boolean grid (blocked or passable cells)."""
