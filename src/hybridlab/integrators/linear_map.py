"""The discrete linear map ``x⁺ = A x + B u``, compiled, for every linear block of the plants
and controllers.

A block sampled once (zero-order hold, Tustin, the RK4 or exact map of a linear plant) is
stepped by ``x_{k+1} = A x_k + B u_k`` with ``A`` (n × n) and ``B`` (n × m) stored row-major
in a block's parameter vector. Each entry is summed in one order, ``(Σⱼ A_ij x_j) + Σⱼ B_ij u_j``
from ``0``, so that every block rounds the same way.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def linear_map(
    a: np.ndarray, b: np.ndarray, x: np.ndarray, u: np.ndarray, out: np.ndarray
) -> None:
    """``out = A x + B u`` for ``n = len(out)`` states and ``m = len(b) // n`` inputs.

    Parameters
    ----------
    a
        ``A`` row-major, at least ``n²`` values.
    b
        ``B`` row-major, ``n m`` values.
    x
        The state ``x_k`` (its first ``n`` values); not ``out`` itself.
    u
        The input ``u_k`` (its first ``m`` values).
    out
        ``x_{k+1}``, written.
    """
    n = out.size
    m = b.size // n
    for i in range(n):
        total = 0.0
        for j in range(n):
            total += a[i * n + j] * x[j]
        for j in range(m):
            total += b[i * m + j] * u[j]
        out[i] = total
