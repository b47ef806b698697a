"""Nonlinear MDOF structures: a mass and damping matrix and hysteretic elements.

The equation of motion, relative to the ground, is

.. math::

    M \\ddot x + C \\dot x + R(x) = −M ι \\ddot x_g − Γ f_{dev},
    \\qquad R(x) = Σ_e b_e\\, f_e(b_e^T x),

with ``b_e`` the element's connectivity vector (``+1`` at its DOF ``i``, ``−1`` at its DOF
``j``, nothing for the ground) and ``f_e(u)`` the force of its law along the deformation
``u = x_i − x_j``: linear (``k u``), bilinear with kinematic hardening, or Bouc–Wen
(:mod:`hybridlab.devices.hysteretic`, whose compiled kernels step the elements). ``Γ``
places the experimental devices, as in :class:`~hybridlab.structures.linear.LinearStructure`.

A shear building is the chain of stories ``e = s`` between floors ``s − 1`` and ``s``
(:func:`nonlinear_shear_building`). The damping is classical, built on the *initial*
stiffness ``K₀ = Σ_e k_e b_e b_eᵀ``: Rayleigh through the first two modes, or modal
(:mod:`hybridlab.structures.damping`); it stays constant while the elements yield.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hybridlab.devices.hysteretic import Bilinear, BoucWen
from hybridlab.errors import ConfigError
from hybridlab.structures.damping import modal_damping, rayleigh_damping
from hybridlab.structures.linear import LinearStructure
from hybridlab.structures.modal import eigen

FloatArray = NDArray[np.float64]

LINEAR, BILINEAR, BOUC_WEN = 0, 1, 2
"""Law codes of the compiled element loop."""

LAW_PARAMETERS = 7
"""Parameter slots per element (the longest law, Bouc–Wen's ``[k, a, x_y, A, β, γ, n]``)."""


@dataclass(frozen=True)
class Linear:
    """A linear elastic element ``f = k u`` (k in N/m)."""

    stiffness: float

    def parameters(self) -> FloatArray:
        """``[k]``."""
        return np.array([self.stiffness])


Law = Linear | Bilinear | BoucWen


def law_code(law: Law) -> int:
    """The compiled loop's code of ``law``."""
    if isinstance(law, Linear):
        return LINEAR
    if isinstance(law, Bilinear):
        return BILINEAR
    if isinstance(law, BoucWen):
        return BOUC_WEN
    raise ConfigError("law", type(law).__name__, "linear, bilinear or bouc_wen")


def initial_stiffness(law: Law) -> float:
    """``k`` of the law at the origin (N/m); Bouc–Wen's ``a k + (1 − a) k A``."""
    p = law.parameters()
    if isinstance(law, BoucWen):
        return float(p[0] * (p[1] + (1.0 - p[1]) * p[3]))
    return float(p[0])


@dataclass(frozen=True)
class NonlinearStructure:
    """An MDOF structure with hysteretic elements (module docstring); SI units.

    Parameters
    ----------
    mass, damping
        (n, n) mass (kg) and damping (N·s/m) matrices.
    elements
        ``(i, j)`` DOF pairs (0-based, ``j = −1`` for the ground), one per law.
    laws
        The element laws.
    influence
        (n,) ground influence vector ι; default ones.
    devices
        (n, n_dev) placement Γ of the experimental devices; default none.
    damping_note
        How the damping was built, for reports.
    dof_names
        One name per DOF; default ``floor_1 …``.
    integrator_options
        Options of ``run.integrator`` given with the model in its TOML table
        (``rho_infinity``, ``hht_alpha``, ``newton_iterations``).
    """

    mass: FloatArray
    damping: FloatArray
    elements: tuple[tuple[int, int], ...]
    laws: tuple[Law, ...]
    influence: FloatArray = field(default_factory=lambda: np.zeros(0))
    devices: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    damping_note: str = ""
    dof_names: tuple[str, ...] = ()
    integrator_options: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = np.shape(self.mass)[0]
        if np.shape(self.mass) != (n, n) or np.shape(self.damping) != (n, n):
            raise ConfigError("structure.mass", np.shape(self.mass), "square (n, n) matrices")
        if len(self.elements) != len(self.laws) or not self.laws:
            raise ConfigError("structure.elements", len(self.elements), "one law per element")
        for i, j in self.elements:
            if not (0 <= i < n and -1 <= j < n and i != j):
                raise ConfigError("structure.elements", (i, j), f"DOF pairs in 0..{n - 1}, -1")
        if self.influence.size == 0:
            object.__setattr__(self, "influence", np.ones(n))
        if self.devices.size == 0:
            object.__setattr__(self, "devices", np.zeros((n, 0)))
        if not self.dof_names:
            object.__setattr__(self, "dof_names", tuple(f"floor_{i + 1}" for i in range(n)))

    @property
    def n_dof(self) -> int:
        """Number of DOFs n."""
        return int(np.shape(self.mass)[0])

    @property
    def n_devices(self) -> int:
        """Number of experimental devices."""
        return int(self.devices.shape[1])

    def connectivity(self) -> FloatArray:
        """(n, n_el) matrix of the ``b_e``."""
        b = np.zeros((self.n_dof, len(self.elements)))
        for e, (i, j) in enumerate(self.elements):
            b[i, e] = 1.0
            if j >= 0:
                b[j, e] = -1.0
        return b

    @property
    def stiffness(self) -> FloatArray:
        """Initial stiffness ``K₀ = Σ_e k_e b_e b_eᵀ`` (N/m)."""
        b = self.connectivity()
        k = np.array([initial_stiffness(law) for law in self.laws])
        return (b * k) @ b.T

    def linearised(self) -> LinearStructure:
        """The linear structure with the initial stiffness (modes, stability limits)."""
        return LinearStructure(
            mass=self.mass,
            damping=self.damping,
            stiffness=self.stiffness,
            influence=self.influence,
            devices=self.devices,
        )

    def elastic(self) -> NonlinearStructure:
        """The same structure with every element linear at its initial stiffness."""
        laws = tuple(Linear(initial_stiffness(law)) for law in self.laws)
        return NonlinearStructure(
            self.mass, self.damping, self.elements, laws, self.influence, self.devices,
            self.damping_note, self.dof_names, dict(self.integrator_options),
        )  # fmt: skip


def classical_damping(
    mass: FloatArray, stiffness: FloatArray, ratio: float, kind: str = "rayleigh"
) -> tuple[FloatArray, str]:
    """``C`` on the initial stiffness: Rayleigh through modes 1 and 2, or modal (all modes)."""
    n = mass.shape[0]
    if kind == "modal" or n == 1:
        return modal_damping(mass, stiffness, [ratio] * n), f"modal, {ratio:g} in every mode"
    if kind != "rayleigh":
        raise ConfigError("structure.damping", kind, "'rayleigh' or 'modal'")
    freq, _ = eigen(mass, stiffness)
    f1, f2 = float(freq[0]), float(freq[1])
    c = rayleigh_damping(mass, stiffness, ratio, f1, f2)
    return c, f"Rayleigh, {ratio:g} at modes 1 and 2 ({f1:.4g} Hz, {f2:.4g} Hz)"


def nonlinear_mdof(
    masses: Sequence[float],
    elements: Sequence[tuple[int, int]],
    laws: Sequence[Law],
    damping_ratio: float,
    damping: str = "rayleigh",
    device_elements: Sequence[int] = (),
    integrator_options: dict | None = None,
) -> NonlinearStructure:
    """A lumped-mass MDOF structure with hysteretic elements (module docstring).

    Parameters
    ----------
    masses
        DOF masses (kg).
    elements
        ``(i, j)`` DOF pairs of the elements (0-based, ``j = −1`` the ground).
    laws
        One law per element.
    damping_ratio, damping
        The classical damping on the initial stiffness (:func:`classical_damping`).
    device_elements
        Elements (0-based) beside which an experimental device sits: its deformation is
        the element's ``x_i − x_j``.
    integrator_options
        Options of ``run.integrator`` carried with the model.
    """
    n = len(masses)
    m = np.diag(np.asarray(masses, dtype=float))
    pairs = tuple((int(i), int(j)) for i, j in elements)
    probe = NonlinearStructure(m, np.zeros((n, n)), pairs, tuple(laws))
    c, note = classical_damping(m, probe.stiffness, damping_ratio, damping)
    b = probe.connectivity()
    for e in device_elements:
        if not 0 <= e < len(pairs):
            raise ConfigError("structure.device_element", e + 1, f"1 to {len(pairs)}")
    gamma = b[:, list(device_elements)] if device_elements else np.zeros((n, 0))
    return NonlinearStructure(
        m, c, pairs, tuple(laws), devices=gamma, damping_note=note,
        integrator_options=dict(integrator_options or {}),
    )  # fmt: skip


def nonlinear_shear_building(
    masses: Sequence[float],
    laws: Sequence[Law],
    damping_ratio: float,
    damping: str = "rayleigh",
    device_stories: Sequence[int] = (),
    integrator_options: dict | None = None,
) -> NonlinearStructure:
    """A shear building whose story ``s`` (1-based) joins floors ``s − 1`` and ``s``.

    Parameters
    ----------
    masses
        Floor masses (kg), floor 1 first.
    laws
        One story law per floor (story 1 first).
    damping_ratio
        Ratio of critical damping (fraction) of the classical damping (module docstring).
    damping
        ``"rayleigh"`` (modes 1 and 2) or ``"modal"``.
    device_stories
        Stories (1-based) that carry an experimental device, whose deformation is the
        story drift ``x_s − x_{s−1}``.
    integrator_options
        Options of ``run.integrator`` carried with the model.
    """
    n = len(masses)
    if len(laws) != n:
        raise ConfigError("structure.laws", len(laws), f"{n} story laws (one a floor)")
    for story in device_stories:
        if not 1 <= story <= n:
            raise ConfigError("structure.device_story", story, f"a story from 1 to {n}")
    elements = tuple((s, s - 1) for s in range(n))
    return nonlinear_mdof(
        masses, elements, laws, damping_ratio, damping,
        [story - 1 for story in device_stories], integrator_options,
    )  # fmt: skip
