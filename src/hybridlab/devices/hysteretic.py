"""Hysteretic springs: the Bouc–Wen model and the bilinear (elasto-plastic) spring.

Both are general kernels over a small parameter and state vector, stepped by
displacement increments (rate independent), so that any transfer system can use them.

**Bouc–Wen** (Wen 1976): ``F = a k x + (1 − a) k x_y z`` with the dimensionless
hysteretic variable ``z``::

    dz/dx = (A − |z|^n (β sgn(ẋ z) + γ)) / x_y

``p = [k (N/m), a (post-yield stiffness ratio), x_y (m), A, β, γ, n]``, state ``[z, x_prev]``.
With ``A = 1, β + γ = 1`` the skeleton saturates at ``|z| = 1``, i.e. at the yield force
``(1 − a) k x_y`` above the post-yield line; ``n`` sets the sharpness of the transition
(large ``n`` tends to the bilinear spring).

**Bilinear**: ``F`` follows ``k`` elastically and is bounded by the two lines
``a k x ± (1 − a) k x_y`` (kinematic hardening). ``p = [k, a, x_y]``, state ``[x_prev, F]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybridlab.devices.specimen_kind import specimen
from hybridlab.parts import offsets, width

BOUC_WEN_SUBSTEPS = 8
"""Midpoint substeps of ``dz/dx`` per displacement increment."""

_SPRING = (("stiffness", "N/m"), ("post_yield_ratio", "1"), ("yield_displacement", "m"))
BOUC_WEN_FIELDS = (*_SPRING, ("a", "1"), ("beta", "1"), ("gamma", "1"), ("n", "1"))
"""The Bouc–Wen row: ``k``, ``a``, ``x_y``, then ``A``, ``β``, ``γ``, ``n``; the
bilinear spring's is its first three fields."""
H = offsets(BOUC_WEN_FIELDS)
"""Indices of the :data:`BOUC_WEN_FIELDS` in a row (``p[H.yield_displacement]``)."""
BOUC_WEN_STATE = (("z", "1"), ("previous_x", "m"))
"""The Bouc–Wen state: ``z`` and the displacement it was advanced to."""
BW = offsets(BOUC_WEN_STATE)
BILINEAR_STATE = (("previous_x", "m"), ("previous_force", "N"))
"""The bilinear state: the last accepted displacement and force."""
BL = offsets(BILINEAR_STATE)


@njit(cache=True)
def bouc_wen_force(p: np.ndarray, s: np.ndarray, x: float) -> float:
    """``a k x + (1 − a) k x_y z`` (N) with the state's ``z``, at displacement ``x`` (m)."""
    k, a, xy = p[H.stiffness], p[H.post_yield_ratio], p[H.yield_displacement]
    return a * k * x + (1.0 - a) * k * xy * s[BW.z]


@njit(cache=True)
def _power(x: float, n: float) -> float:
    """``x ** n`` for ``x ≥ 0``: by repeated products where ``n`` is a whole number from 1
    to 4 (the usual Bouc–Wen exponents; a fraction of the cost of ``pow``), else ``pow``."""
    whole = int(n)
    if whole == n and 1 <= whole <= 4:
        result = x
        for _ in range(whole - 1):
            result *= x
        return result
    return x**n


@njit(cache=True)
def _bouc_wen_slope(p: np.ndarray, z: float, dx: float) -> float:
    aa, beta, gamma, n, xy = p[H.a], p[H.beta], p[H.gamma], p[H.n], p[H.yield_displacement]
    sgn = 1.0 if dx * z >= 0.0 else -1.0
    return (aa - _power(abs(z), n) * (beta * sgn + gamma)) / xy


@njit(cache=True)
def bouc_wen_commit(p: np.ndarray, s: np.ndarray, x: float) -> None:
    """Advance ``z`` from the state's ``x_prev`` to ``x`` (midpoint rule, substeps)."""
    dx = (x - s[BW.previous_x]) / BOUC_WEN_SUBSTEPS
    if dx != 0.0:
        z = s[BW.z]
        for _ in range(BOUC_WEN_SUBSTEPS):
            zm = z + 0.5 * dx * _bouc_wen_slope(p, z, dx)
            z = z + dx * _bouc_wen_slope(p, zm, dx)
        s[BW.z] = z
    s[BW.previous_x] = x


@njit(cache=True)
def bilinear_force(p: np.ndarray, s: np.ndarray, x: float) -> float:
    """Force (N) of the bilinear spring at ``x`` (m) from the state ``[x_prev, F_prev]``."""
    k, a, xy = p[H.stiffness], p[H.post_yield_ratio], p[H.yield_displacement]
    trial = s[BL.previous_force] + k * (x - s[BL.previous_x])
    bound = (1.0 - a) * k * xy
    return min(max(trial, a * k * x - bound), a * k * x + bound)


@njit(cache=True)
def bilinear_commit(p: np.ndarray, s: np.ndarray, x: float) -> None:
    """Accept the force at ``x`` as the new state."""
    s[BL.previous_force] = bilinear_force(p, s, x)
    s[BL.previous_x] = x


@njit(cache=True)
def bouc_wen_specimen_force(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float
) -> float:
    """:func:`bouc_wen_force` as a specimen."""
    return bouc_wen_force(p, s, x)


@njit(cache=True)
def bouc_wen_specimen_commit(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float, dt: float
) -> None:
    """:func:`bouc_wen_commit` as a specimen."""
    bouc_wen_commit(p, s, x)


@njit(cache=True)
def bilinear_specimen_force(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float
) -> float:
    """:func:`bilinear_force` as a specimen."""
    return bilinear_force(p, s, x)


@njit(cache=True)
def bilinear_specimen_commit(
    p: np.ndarray, s: np.ndarray, x: float, v: float, current: float, dt: float
) -> None:
    """:func:`bilinear_commit` as a specimen."""
    bilinear_commit(p, s, x)


@specimen(
    "bouc_wen",
    BOUC_WEN_FIELDS,
    state_size=width(BOUC_WEN_STATE),
    values=lambda model: model.values,
    force=bouc_wen_specimen_force,
    commit=bouc_wen_specimen_commit,
)
class BoucWen:
    """Bouc–Wen hysteretic spring (module docstring).

    Parameters
    ----------
    stiffness
        Initial stiffness ``k`` (N/m).
    yield_displacement
        ``x_y`` (m).
    post_yield_ratio
        ``a`` (post-yield over initial stiffness).
    a, beta, gamma, n
        Shape parameters ``A, β, γ, n`` (defaults 1, 0.5, 0.5, 2).
    """

    state_size = width(BOUC_WEN_STATE)

    def __init__(
        self,
        stiffness: float,
        yield_displacement: float,
        post_yield_ratio: float = 0.02,
        a: float = 1.0,
        beta: float = 0.5,
        gamma: float = 0.5,
        n: float = 2.0,
    ) -> None:
        self.values = [stiffness, post_yield_ratio, yield_displacement, a, beta, gamma, n]

    def parameters(self) -> np.ndarray:
        """``[k, a, x_y, A, β, γ, n]``."""
        return np.array(self.values, dtype=float)


@specimen(
    "bilinear",
    _SPRING,
    state_size=width(BILINEAR_STATE),
    values=lambda model: model.values,
    force=bilinear_specimen_force,
    commit=bilinear_specimen_commit,
)
class Bilinear:
    """Bilinear elasto-plastic spring with kinematic hardening (module docstring).

    Parameters
    ----------
    stiffness
        Elastic stiffness ``k`` (N/m).
    yield_displacement
        ``x_y`` (m).
    post_yield_ratio
        ``a``.
    """

    state_size = width(BILINEAR_STATE)

    def __init__(
        self, stiffness: float, yield_displacement: float, post_yield_ratio: float = 0.02
    ) -> None:
        self.values = [stiffness, post_yield_ratio, yield_displacement]

    def parameters(self) -> np.ndarray:
        """``[k, a, x_y]``."""
        return np.array(self.values, dtype=float)


def hysteresis_loop(model: BoucWen | Bilinear, x: np.ndarray) -> np.ndarray:
    """The force (N) along a displacement history ``x`` (m) from the virgin state."""
    p = model.parameters()
    s = np.zeros(model.state_size)
    force = bouc_wen_force if isinstance(model, BoucWen) else bilinear_force
    commit = bouc_wen_commit if isinstance(model, BoucWen) else bilinear_commit
    out = np.empty(len(x))
    for i, xi in enumerate(np.asarray(x, dtype=float)):
        commit(p, s, xi)
        out[i] = force(p, s, xi)
    return out
