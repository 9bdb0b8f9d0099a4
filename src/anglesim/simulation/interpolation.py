"""Interpolation of a drive table between its rows, compiled: one law for both engines.

Both engines tabulate their drive at every half step (the RK4 stage times) and split the
step over the ball's release, where the stages fall between rows.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def interpolate_row(table: np.ndarray, s: float, out: np.ndarray) -> None:
    """The table at fractional row ``s``, into ``out``: degree-5 Lagrange interpolation on
    the 6 rows about ``s`` (fewer on one side at the table's ends).

    The rows are half a step apart and the drive is smooth, so the interpolation error (of
    order (h/2)^6 times the sixth derivative) is far below the integration error. Compiled
    without fast-math licences (the weights' products in their written order), so that both
    engines interpolate to the same bits.
    """
    n = table.shape[0]
    base = min(max(int(math.floor(s)) - 2, 0), n - 6)
    for c in range(table.shape[1]):
        out[c] = 0.0
    for i in range(6):
        wi = 1.0
        for j in range(6):
            if j != i:
                wi *= (s - (base + j)) / (i - j)
        for c in range(table.shape[1]):
            out[c] += wi * table[base + i, c]
