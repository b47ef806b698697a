"""The proof-mass actuator (PMA) of 002 §2.4 and its coupling to a structure (Eq. 3).

A proof mass ``m_prf`` rides on an electronic spring ``k_act`` and damper ``c_act`` inside
a housing of (parasitic) mass ``m_par`` fixed to the structure at DOF ``i``; the coil
pushes the structure with the generated force ``f_g`` and the proof mass with ``−f_g``.
With ``e_i`` the unit vector of DOF ``i`` the coupled open-loop model is (002 Eq. (3),
consistent form; the print is garbled)

.. math::

    M_{OL} = \\begin{bmatrix} M + m_{par} e_i e_i^T & 0 \\\\ 0 & m_{prf} \\end{bmatrix},\\quad
    K_{OL} = \\begin{bmatrix} K + k_{act} e_i e_i^T & -k_{act} e_i \\\\
             -k_{act} e_i^T & k_{act} \\end{bmatrix},\\quad
    B_{OL} = \\begin{bmatrix} e_i \\\\ -1 \\end{bmatrix},

``D_OL`` like ``K_OL`` with ``c_act``, and ``M_OL q̈ + D_OL q̇ + K_OL q = B_OL f_g`` for
``q = [q_structure, q_prf]``.

With its housing held, the actuator is the single-DOF system of 002 §3.2.2 Fig. 5 with
the natural frequency of Eq. (6), ``f_a = (1/2π) √(k_act / m_prf)`` — in Hz (the print
calls it ω_a). **Friction limit:** the bearings' Coulomb friction makes the actuator
over-damped when tuned below about 8 Hz (002 §3.2.2), so :meth:`ProofMassActuator.tuned`
refuses a tuning below :data:`LOWEST_TUNING_HZ`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hybridlab.errors import ConfigError, require_positive
from hybridlab.structures.linear import LinearStructure

FloatArray = NDArray[np.float64]

PROOF_MASS_002 = 0.225
"""m_prf of the NASA/UVA/UB actuator (kg), 002 §2.4."""

LOWEST_TUNING_HZ = 8.0
"""Below this tuning the actuator is over-damped by bearing friction (Hz), 002 §3.2.2."""


@dataclass(frozen=True)
class ProofMassActuator:
    """Proof mass, housing, electronic stiffness and damping (SI).

    Parameters
    ----------
    proof_mass
        m_prf (kg), positive.
    housing_mass
        m_par, the parasitic mass fixed to the structure (kg), ≥ 0.
    stiffness
        k_act, the electronic stiffness (N/m), ≥ 0.
    damping
        c_act, the equivalent viscous damping (N·s/m), ≥ 0.
    """

    proof_mass: float
    housing_mass: float
    stiffness: float
    damping: float

    def __post_init__(self) -> None:
        require_positive(self.proof_mass, "proof_mass", "a positive mass (kg)")
        for name in ("housing_mass", "stiffness", "damping"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(name, value, "a finite value >= 0 (SI)")

    @classmethod
    def tuned(
        cls,
        proof_mass: float,
        housing_mass: float,
        frequency: float,
        damping_ratio: float,
        lowest_tuning: float = LOWEST_TUNING_HZ,
    ) -> ProofMassActuator:
        """An actuator tuned to ``f_a`` with damping ratio ``ζ_a``.

        ``k_act = m_prf (2π f_a)²`` (002 Eq. (6) inverted), ``c_act = 2 ζ_a m_prf 2π f_a``.

        Raises
        ------
        ConfigError
            When ``f_a`` is below ``lowest_tuning`` (Hz): the friction-limited range.
        """
        require_positive(frequency, "frequency", "a positive tuning frequency (Hz)")
        if frequency < lowest_tuning:
            raise ConfigError(
                "frequency",
                f"{frequency:.4g} Hz",
                f"a tuning of at least {lowest_tuning:g} Hz (below it bearing friction makes "
                "the proof-mass actuator over-damped, 002 §3.2.2)",
            )
        omega = 2.0 * math.pi * frequency
        return cls(
            proof_mass,
            housing_mass,
            proof_mass * omega**2,
            2.0 * damping_ratio * proof_mass * omega,
        )

    @property
    def frequency(self) -> float:
        """Tuning ``f_a = (1/2π) √(k_act/m_prf)`` (Hz), 002 Eq. (6)."""
        return math.sqrt(self.stiffness / self.proof_mass) / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> float:
        """``ζ_a = c_act / (2 m_prf ω_a)`` (fraction of critical; inf at zero stiffness)."""
        omega = 2.0 * math.pi * self.frequency
        return math.inf if omega == 0.0 else self.damping / (2.0 * self.proof_mass * omega)

    def stroke_response(self, frequencies_hz: ArrayLike) -> NDArray[np.complex128]:
        """LVDT signal per coil force with the housing held, 002 Fig. 5 (m/N).

        The proof mass is pushed by ``−f_g``: ``(q_prf − q_housing)/f_g =
        −1 / (k_act − ω² m_prf + iω c_act)``.
        """
        s = 2j * np.pi * np.asarray(frequencies_hz, dtype=np.complex128)  # s = iω (rad/s)
        return -1.0 / (self.stiffness + s**2 * self.proof_mass + s * self.damping)

    def coupled(self, structure: LinearStructure, dof: int | str) -> LinearStructure:
        """The open-loop structure with the actuator at ``dof`` (002 Eq. (3), consistent).

        Parameters
        ----------
        structure
            The structure (M, D, K; its own devices are dropped).
        dof
            Index or name of the DOF the housing is fixed to (a translation).

        Returns
        -------
        LinearStructure
            ``n + 1`` DOFs (the last named ``proof_mass``) with ``M_OL``, ``D_OL``,
            ``K_OL`` and one device, the actuator: its connectivity is ``−B_OL`` so that
            the device force ``f_dev = f_g`` enters as ``B_OL f_g``. The influence of the
            proof mass equals the housing's.
        """
        i = structure.dof_index(dof)
        n = structure.n_dof
        e = np.zeros(n + 1)
        e[i] = 1.0
        b = e.copy()
        b[n] = -1.0
        m = np.zeros((n + 1, n + 1))
        m[:n, :n] = structure.mass
        m[i, i] += self.housing_mass
        m[n, n] = self.proof_mass
        k = np.zeros_like(m)
        k[:n, :n] = structure.stiffness
        c = np.zeros_like(m)
        c[:n, :n] = structure.damping
        k += self.stiffness * np.outer(b, b)
        c += self.damping * np.outer(b, b)
        influence = np.append(structure.influence, structure.influence[i])
        return LinearStructure(
            m,
            c,
            k,
            influence,
            -b,
            (*structure.dof_names, "proof_mass"),
            ("proof_mass_actuator",),
        )


def actuator_input(structure: LinearStructure) -> FloatArray:
    """``B_OL`` of a structure built by :meth:`ProofMassActuator.coupled` (``−Γ``)."""
    return -structure.devices[:, 0]
