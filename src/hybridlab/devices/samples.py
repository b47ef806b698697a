"""The Python face of a memoryless specimen kernel: its force at many samples at once.

A memoryless model's ``force(x, v, current)`` runs the compiled specimen kernel it declares
(:mod:`hybridlab.devices.specimen_kind`), one sample at a time, through a compiled loop of
its own module (``loop(p, x, v, current, out)``: ``out[j]`` from the parameter row ``p[j]``
and sample ``j``). This module broadcasts the arguments and the parameters to one shape
for it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

Loop = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], None]


def each_sample(
    loop: Loop,
    parameters: Sequence[ArrayLike],
    x: ArrayLike,
    v: ArrayLike,
    current: ArrayLike | None,
) -> NDArray[np.float64]:
    """Force (N) of the samples ``x`` (m), ``v`` (m/s), ``current`` (A; ``None``: 0).

    Parameters
    ----------
    loop
        The model's compiled loop over samples (module docstring).
    parameters
        The parameter row of the kernel in its declared order, each a float or ``(B,)``.
    x, v, current
        The samples; they and the parameters broadcast together (a ``(B,)`` parameter
        against the last axis).

    Returns
    -------
    numpy.ndarray
        The forces, of the broadcast shape.
    """
    arrays = np.broadcast_arrays(
        *(np.asarray(a, dtype=np.float64) for a in (x, v, 0.0 if current is None else current)),
        *(np.asarray(value, dtype=np.float64) for value in parameters),
    )
    shape = arrays[0].shape
    flat = [np.ascontiguousarray(a).ravel() for a in arrays]
    rows = np.ascontiguousarray(np.stack(flat[3:], axis=1))
    out = np.empty(flat[0].size)
    loop(rows, flat[0], flat[1], flat[2], out)
    return out.reshape(shape)
