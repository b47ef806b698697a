"""Exact discretisation of the structure's state space for held or ramped ground motion.

For ``ż = A z + b_g ẍ_g(t) + B_f f_dev`` with ``ẍ_g(t_k + τ) = ag0 + (ag1 − ag0) τ/h`` and
``f_dev`` constant over the step,

.. math::

    z_{k+1} = e^{Ah} z_k + Γ_1 (b_g ag0 + B_f f) + Γ_2 b_g (ag1 − ag0),\\qquad
    Γ_1 = \\int_0^h e^{As} ds,\\quad Γ_2 = \\frac{1}{h}\\int_0^h e^{A(h−τ)} τ\\, dτ,

all read from one matrix exponential of the augmented matrix
``[[A h, B h, 0], [0, 0, I], [0, 0, 0]]`` (Van Loan's method; :func:`scipy.linalg.expm`).
``"zoh"`` holds ``ag0`` over the step (``Γ_2`` term dropped): exact for piecewise-constant
ground motion, first-order against a smooth one. ``"foh"`` is the triangle hold: exact for
the piecewise-linear interpolation of the samples, second-order against a smooth motion.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from hybridlab.errors import ConfigError
from hybridlab.integrators.base import FloatArray, StructureIntegrator
from hybridlab.structures.linear import LinearStructure

GROUND_HOLDS = ("zoh", "foh")


class ExactDiscretization(StructureIntegrator):
    """Exact LTI discretisation with zero- or first-order hold of the ground motion.

    Parameters
    ----------
    structure
        The linear structure (SI).
    dt
        Time step h (s).
    ground_hold
        ``"zoh"`` (ag0 held over the step) or ``"foh"`` (linear from ag0 to ag1). The
        device force is always held.
    """

    name = "exact"

    def __init__(self, structure: LinearStructure, dt: float, ground_hold: str = "foh") -> None:
        if ground_hold not in GROUND_HOLDS:
            raise ConfigError("ground_hold", ground_hold, "'zoh' or 'foh'")
        self.ground_hold = ground_hold
        super().__init__(structure, dt)

    @property
    def label(self) -> str:
        """``exact (zoh)`` or ``exact (foh)``."""
        return f"exact ({self.ground_hold})"

    def _stable_step(self, omega: float, zeta: float) -> float:
        """``Φ = e^{Ah}``: ``|e^{λh}| ≤ 1`` for a mode with ``Re λ ≤ 0`` at any ``h``
        (``math.inf``)."""
        return math.inf

    def _discrete_maps(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        a, b_ground, b_dev = self.structure.state_matrices()
        h = self.dt
        n2 = a.shape[0]
        inputs = np.concatenate([b_ground[:, None], b_dev], axis=1)
        p = inputs.shape[1]
        augmented = np.zeros((n2 + 2 * p, n2 + 2 * p))
        augmented[:n2, :n2] = a * h
        augmented[:n2, n2 : n2 + p] = inputs * h
        augmented[n2 : n2 + p, n2 + p :] = np.eye(p)
        e = scipy.linalg.expm(augmented)
        phi = e[:n2, :n2]
        held = e[:n2, n2 : n2 + p]  # Γ_1 B
        ramp = e[:n2, n2 + p :]  # Γ_2 B
        psi = held[:, 1:].copy()
        if self.ground_hold == "zoh":
            g0 = held[:, 0].copy()
            g1 = np.zeros(n2)
        else:
            g0 = held[:, 0] - ramp[:, 0]
            g1 = ramp[:, 0].copy()
        return phi.copy(), g0, g1, psi
