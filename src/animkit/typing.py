"""Array type aliases for annotations, as animkit's modules use them.

``FloatArray`` is a float64 array, ``IntArray`` an int64 array and ``BoolArray`` a boolean
array, of any shape (the docstrings give the shapes and units).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["BoolArray", "FloatArray", "IntArray"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
