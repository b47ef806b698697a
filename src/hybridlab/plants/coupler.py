"""Multi-actuator interface transforms: a rigid coupler driven by straight actuators.

In OpenFresco's terms an *experimental setup* maps the trial DOFs of the numerical model
to the actuator commands (*trial → ctrl*) and the measured actuator displacements back to
the DOFs (*daq → out*). Here the trial DOFs are the planar motion of a rigid coupler,
``q = (x, y, θ)`` of its reference point (m, m, rad; any subset may be held at zero), and
actuator ``i`` is a straight link of length ``L_i`` along the unit vector ``e_i`` at rest,
pinned to the coupler at ``r_i`` (coupler frame, from the reference point). Its base is
``r_i − L_i e_i``, so its stroke (extension) is exactly

    s_i(q) = |L_i e_i + c + R(θ) r_i − r_i| − L_i,    c = (x, y),

and, for a link long against the motion (``L_i → ∞``, the benchmark's actuators), its
projection on ``e_i``: ``s_i(q) = e_iᵀ (c + R(θ) r_i − r_i)``. The tangent
``J = ∂s/∂q`` is analytic; the inverse (strokes → ``q``) is Gauss–Newton on
``min |s(q) − s_m|²`` from the rest pose, to machine precision, exact for as many
actuators as free DOFs and a least-squares fit for more.

**The two-actuator coupler** of the multi-axial benchmark (``../shared/benchmarks/marths.md``
"Coupler") is the case ``r_i = d_v (cos α_i, sin α_i)``, ``e_i = (1, 0)``, ``L_i → ∞``,
``y`` held: ``s_i = x + d_v (cos(θ + α_i) − cos α_i)``. With ``α₁ = −α₂`` the difference
of the strokes is ``2 d_v sin α₂ sin θ``, so the inverse is closed-form::

    D = (s₁ − s₂)/(2 d_v sin α₂),   θ = asin D,   x = s₁ − d_v (cos(α₁ + θ) − cos α₁)

(``exact``); the package puts ``D`` for ``θ`` inside the cosine (``package``), which is
exact in ``θ`` and off in ``x`` by ``d_v (cos(α₁ + θ) − cos(α₁ + sin θ)) = O(θ³)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from hybridlab.errors import ConfigError
from hybridlab.parts import layout, offsets, slot, starts, width

RIGID_LINK, COUPLER_EXACT, COUPLER_PACKAGE, IDENTITY = 0, 1, 2, 3
"""Kernel codes of the setups."""
DOF_NAMES = ("x", "y", "theta")
MARTHS_LEVER = 0.295394
"""``d_v`` of both benchmark actuators (m)."""
MARTHS_ANGLE = math.radians(25.4633)
"""``α₂ = −α₁`` of the benchmark (rad)."""
LINK_FIELDS = (("r_x", "m"), ("r_y", "m"), ("e_x", "1"), ("e_y", "1"), ("length", "m"))
"""One actuator's link: its pin ``r_i`` on the coupler, its direction ``e_i`` at rest and its
length ``L_i`` (``0`` for a projected, infinitely long link)."""
K = offsets(LINK_FIELDS)
"""Indices of the :data:`LINK_FIELDS` in a link's row (``p[link + K.length]``)."""
LINK_SIZE = width(LINK_FIELDS)
SETUP_FIELDS = (
    ("kind", "1"), ("actuators", "1"), ("free", "1", len(DOF_NAMES)),
    ("links", "SI", f"{LINK_SIZE} * actuators"),
)  # fmt: skip
"""The row of a setup: its kernel code, the actuators ``n_a``, a flag of each of ``x, y, θ``
(1: a trial DOF, 0: held), then the :data:`LINK_FIELDS` of each actuator."""
C = offsets(SETUP_FIELDS)
"""Indices of the :data:`SETUP_FIELDS` in a row (``p[C.actuators]``)."""
INVERSE_SCRATCH = (
    ("strokes", "m", "actuators"), ("tangent", "SI", f"{len(DOF_NAMES)} * actuators"),
    ("normal", "SI", len(DOF_NAMES) ** 2), ("right_side", "SI", len(DOF_NAMES)),
)  # fmt: skip
"""The scratch of :func:`setup_inverse`'s Gauss–Newton: the strokes of the pose, the
tangent (``n_a × 3``), the normal equations' matrix and their right-hand side."""
G = layout(INVERSE_SCRATCH, ("actuators",))
"""Where the :data:`INVERSE_SCRATCH` blocks start for ``(n_a,)``."""


class RigidLinkSetup:
    """The general setup of the module docstring.

    Parameters
    ----------
    attachments
        ``r_i`` per actuator (m, coupler frame).
    directions
        ``e_i`` per actuator (normalised here).
    lengths
        ``L_i`` per actuator (m); ``math.inf`` for the projected link.
    dofs
        The trial DOFs, in order: a subset of ``"x"``, ``"y"``, ``"theta"``.
    """

    kind = RIGID_LINK

    def __init__(
        self,
        attachments: Sequence[Sequence[float]],
        directions: Sequence[Sequence[float]],
        lengths: Sequence[float],
        dofs: Sequence[str] = ("x", "theta"),
    ) -> None:
        r = np.array(attachments, dtype=float)
        e = np.array(directions, dtype=float)
        length = np.array(lengths, dtype=float)
        n = r.shape[0] if r.ndim == 2 else 0
        if n < 1 or r.shape != (n, 2) or e.shape != (n, 2) or length.shape != (n,):
            raise ConfigError(
                "setup", r.shape, "one attachment (x, y), direction and length per actuator"
            )
        norm = np.hypot(e[:, 0], e[:, 1])
        if np.any(norm == 0) or not np.all(np.isfinite(r)):
            raise ConfigError("setup.directions", e.tolist(), "non-zero direction vectors")
        if np.any(length <= 0) or np.any(np.isnan(length)):
            raise ConfigError("setup.lengths", length.tolist(), "positive lengths (or inf)")
        if list(dofs) != [d for d in DOF_NAMES if d in dofs] or not dofs:
            raise ConfigError("setup.dofs", list(dofs), "distinct DOFs of x, y, theta, in order")
        if len(dofs) > n:
            raise ConfigError("setup.dofs", list(dofs), f"at most {n} DOFs for {n} actuators")
        self.attachments, self.directions, self.lengths = r, e / norm[:, None], length
        self.dofs = tuple(dofs)
        self.n_actuators = n

    def row(self) -> np.ndarray:
        """The packed parameters of :func:`setup_forward` and :func:`setup_inverse`."""
        free = [float(d in self.dofs) for d in DOF_NAMES]
        per: list[float] = []
        for r, e, length in zip(self.attachments, self.directions, self.lengths, strict=True):
            per.extend((r[0], r[1], e[0], e[1], 0.0 if math.isinf(length) else length))
        return np.array([float(self.kind), float(self.n_actuators), *free, *per])

    def _pose(self, trial: np.ndarray) -> np.ndarray:
        q = np.zeros(3)
        for value, name in zip(trial, self.dofs, strict=True):
            q[DOF_NAMES.index(name)] = value
        return q

    def forward(self, trial: Sequence[float]) -> np.ndarray:
        """Actuator strokes (m) of the trial DOFs (m, rad): *trial → ctrl*."""
        out = np.zeros(self.n_actuators)
        setup_forward(self.row(), self._pose(np.asarray(trial, float)), out)
        return out

    def tangent(self, trial: Sequence[float]) -> np.ndarray:
        """``∂s/∂q`` (n_a × n_dofs; m/m, m/rad) at the trial DOFs."""
        jac = np.zeros((self.n_actuators, 3))
        setup_tangent(self.row(), self._pose(np.asarray(trial, float)), jac)
        return jac[:, [DOF_NAMES.index(d) for d in self.dofs]]

    def inverse(self, strokes: Sequence[float]) -> np.ndarray:
        """The trial DOFs of measured strokes: *daq → out*."""
        q = np.zeros(3)
        scratch = np.zeros(setup_scratch_size(self.n_actuators))
        setup_inverse(self.row(), np.asarray(strokes, float), q, scratch)
        return q[[DOF_NAMES.index(d) for d in self.dofs]]


class TwoActuatorCoupler(RigidLinkSetup):
    """The benchmark's coupler (module docstring), DOFs ``(x, θ)``.

    Parameters
    ----------
    lever
        ``d_v`` (m), both actuators.
    angles
        ``(α₁, α₂)`` (rad), ``α₁ = −α₂``.
    inverse
        ``"exact"`` or ``"package"`` (``D`` inside the cosine).
    """

    def __init__(
        self,
        lever: float = MARTHS_LEVER,
        angles: tuple[float, float] = (-MARTHS_ANGLE, MARTHS_ANGLE),
        inverse: str = "exact",
    ) -> None:
        if inverse not in ("exact", "package"):
            raise ConfigError("setup.inverse", inverse, "'exact' or 'package'")
        a1, a2 = angles
        if not (lever > 0 and abs(a1 + a2) <= 1e-15 and 0 < abs(a2) < math.pi / 2):
            raise ConfigError("setup", (lever, angles), "d_v > 0 and α₁ = −α₂ with 0 < |α₂| < 90°")
        r = [[lever * math.cos(a), lever * math.sin(a)] for a in (a1, a2)]
        super().__init__(r, [[1.0, 0.0], [1.0, 0.0]], [math.inf, math.inf], ("x", "theta"))
        self.kind = COUPLER_EXACT if inverse == "exact" else COUPLER_PACKAGE
        self.lever, self.angles, self.variant = lever, (a1, a2), inverse


class IdentitySetup:
    """One actuator per trial DOF, its stroke the DOF itself (the identity transform).

    Parameters
    ----------
    n
        Number of trial DOFs and actuators.
    """

    kind = IDENTITY

    def __init__(self, n: int) -> None:
        if n < 1:
            raise ConfigError("setup.actuators", n, "one actuator or more")
        self.n_actuators = n
        self.dofs = tuple(f"dof_{i + 1}" for i in range(n))

    def row(self) -> np.ndarray:
        """``[kind, n, 0, 0, 0]``: no geometry."""
        return np.array([float(IDENTITY), float(self.n_actuators), 0.0, 0.0, 0.0])

    def forward(self, trial: Sequence[float]) -> np.ndarray:
        """The strokes: the trial DOFs."""
        return np.array(trial, dtype=float)

    def inverse(self, strokes: Sequence[float]) -> np.ndarray:
        """The trial DOFs: the strokes."""
        return np.array(strokes, dtype=float)


def setup_scratch_size(n_actuators: int) -> int:
    """Length of the scratch of :func:`setup_inverse` (:data:`INVERSE_SCRATCH`)."""
    return starts(INVERSE_SCRATCH, actuators=n_actuators).end


@njit(cache=True)
def setup_forward(p: np.ndarray, q: np.ndarray, out: np.ndarray) -> None:
    """Strokes ``s_i(q)`` (module docstring) of the pose ``q = (x, y, θ)``."""
    n = int(p[C.actuators])
    c, s = math.cos(q[2]), math.sin(q[2])
    for i in range(n):
        link = C.links + LINK_SIZE * i
        rx, ry, ex, ey = p[link + K.r_x], p[link + K.r_y], p[link + K.e_x], p[link + K.e_y]
        length = p[link + K.length]
        dx = q[0] + c * rx - s * ry - rx
        dy = q[1] + s * rx + c * ry - ry
        if length == 0.0:
            out[i] = ex * dx + ey * dy
        else:
            out[i] = math.hypot(length * ex + dx, length * ey + dy) - length


@njit(cache=True)
def setup_tangent(p: np.ndarray, q: np.ndarray, jac: np.ndarray) -> None:
    """``∂s_i/∂(x, y, θ)`` into ``jac`` (n_a × 3)."""
    n = int(p[C.actuators])
    c, s = math.cos(q[2]), math.sin(q[2])
    for i in range(n):
        link = C.links + LINK_SIZE * i
        rx, ry, ex, ey = p[link + K.r_x], p[link + K.r_y], p[link + K.e_x], p[link + K.e_y]
        length = p[link + K.length]
        dx = q[0] + c * rx - s * ry - rx
        dy = q[1] + s * rx + c * ry - ry
        tx, ty = -s * rx - c * ry, c * rx - s * ry  # ∂(R r)/∂θ
        if length == 0.0:
            ux, uy = ex, ey
        else:
            vx, vy = length * ex + dx, length * ey + dy
            norm = math.hypot(vx, vy)
            ux, uy = vx / norm, vy / norm
        jac[i, 0] = ux
        jac[i, 1] = uy
        jac[i, 2] = ux * tx + uy * ty


@njit(cache=True)
def setup_inverse(p: np.ndarray, strokes: np.ndarray, q: np.ndarray, scratch: np.ndarray) -> None:
    """The pose ``q = (x, y, θ)`` of measured ``strokes`` (module docstring): closed form
    for the two-actuator coupler, Gauss–Newton from rest for the general setup."""
    kind = int(p[C.kind])
    if kind == IDENTITY:
        return
    if kind == COUPLER_EXACT or kind == COUPLER_PACKAGE:
        rx1, ry1 = p[C.links + K.r_x], p[C.links + K.r_y]
        ry2 = p[C.links + LINK_SIZE + K.r_y]
        lever = math.hypot(rx1, ry1)
        a1 = math.atan2(ry1, rx1)
        d = (strokes[0] - strokes[1]) / (2.0 * ry2)  # 2 d_v sin α₂ = 2 r_y,2
        theta = math.asin(d)
        inside = theta if kind == COUPLER_EXACT else d
        q[0] = strokes[0] - lever * (math.cos(a1 + inside) - math.cos(a1))
        q[1] = 0.0
        q[2] = theta
        return
    n = int(p[C.actuators])
    free = p[C.free : C.links]
    actuators = (n,)
    s_now = scratch[slot(G.strokes, actuators) : slot(G.tangent, actuators)]
    jac = scratch[slot(G.tangent, actuators) : slot(G.normal, actuators)].reshape((n, 3))
    a = scratch[slot(G.normal, actuators) : slot(G.right_side, actuators)].reshape((3, 3))
    b = scratch[slot(G.right_side, actuators) : slot(G.end, actuators)]
    q[0] = 0.0
    q[1] = 0.0
    q[2] = 0.0
    for _ in range(30):
        setup_forward(p, q, s_now)
        setup_tangent(p, q, jac)
        for i in range(3):
            b[i] = 0.0
            for j in range(3):
                a[i, j] = 0.0
        for k in range(n):
            r = strokes[k] - s_now[k]
            for i in range(3):
                b[i] += jac[k, i] * r
                for j in range(3):
                    a[i, j] += jac[k, i] * jac[k, j]
        dq0, dq1, dq2 = _gauss3(a, b, free)
        q[0] += dq0
        q[1] += dq1
        q[2] += dq2
        if abs(dq0) + abs(dq1) + abs(dq2) < 1e-15 * (1.0 + abs(q[0]) + abs(q[1]) + abs(q[2])):
            break


@njit(cache=True)
def _gauss3(a: np.ndarray, b: np.ndarray, free: np.ndarray) -> tuple[float, float, float]:
    """``a⁻¹ b`` on the free DOFs (held DOFs 0), Gauss elimination with partial pivoting."""
    for i in range(3):
        if free[i] == 0.0:
            for j in range(3):
                a[i, j] = 0.0
                a[j, i] = 0.0
            a[i, i] = 1.0
            b[i] = 0.0
    for col in range(3):
        piv = col
        for r in range(col + 1, 3):
            if abs(a[r, col]) > abs(a[piv, col]):
                piv = r
        if piv != col:
            for j in range(3):
                a[col, j], a[piv, j] = a[piv, j], a[col, j]
            b[col], b[piv] = b[piv], b[col]
        for r in range(col + 1, 3):
            f = a[r, col] / a[col, col]
            for j in range(col, 3):
                a[r, j] -= f * a[col, j]
            b[r] -= f * b[col]
    x2 = b[2] / a[2, 2]
    x1 = (b[1] - a[1, 2] * x2) / a[1, 1]
    x0 = (b[0] - a[0, 1] * x1 - a[0, 2] * x2) / a[0, 0]
    return x0, x1, x2
