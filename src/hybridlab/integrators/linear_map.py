"""The discrete linear map ``x⁺ = A x + B u``, compiled, for every linear block of the plants
and methods.

A block sampled once (zero-order hold, Tustin, the RK4 or exact map of a linear plant) is
stepped by ``x_{k+1} = A x_k + B u_k`` and read by ``y_k = C x_k + D u_k``, the matrices
stored row-major in the block's parameter vector. Each entry is summed in one order,
``(Σⱼ A_ij x_j) + Σⱼ B_ij u_j`` from ``0``, so that every block rounds the same way.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def linear_map(
    a: np.ndarray, b: np.ndarray, x: np.ndarray, u: np.ndarray, out: np.ndarray
) -> None:
    """``out = A x + B u`` with ``A`` (r × q) and ``B`` (r × m), ``r = len(out)``.

    Parameters
    ----------
    a
        ``A`` row-major, ``r q`` values (``q = len(a) // r`` states).
    b
        ``B`` row-major, ``r m`` values (``m = len(b) // r`` inputs).
    x
        The state ``x_k`` (its first ``q`` values); not ``out`` itself.
    u
        The input ``u_k`` (its first ``m`` values).
    out
        ``x_{k+1}`` (or the output ``y_k``), written.
    """
    rows = out.size
    if rows == 0:  # a block without states (or outputs)
        return
    q = a.size // rows
    m = b.size // rows
    for i in range(rows):
        total = 0.0
        for j in range(q):
            total += a[i * q + j] * x[j]
        for j in range(m):
            total += b[i * m + j] * u[j]
        out[i] = total
