"""Real-time-safe integrators of a nonlinear structure, compiled, with an energy balance.

For ``M ẍ + C ẋ + R(x) = p(t)``, ``p = −M ι ẍ_g − Γ f_dev``
(:mod:`hybridlab.structures.nonlinear`), one step ``t_k → t_{k+1}`` of size ``h`` evaluates
the element laws a fixed number of times and never iterates to a tolerance: the cost of a
step is known before the test, as a real-time hybrid test needs. The device force ``f_dev``
is held over the step (000 §3.4.3 Eq. (3.10)): where it changes at ``t_k`` the acceleration
steps with it, ``a(t_k⁺) = a(t_k⁻) − M⁻¹Γ Δf``, as in the linear one-step maps of
:mod:`hybridlab.integrators.base`; ``K₀`` is the initial stiffness.
The stability statements are for an SDOF whose tangent stiffness is ``δ k₀`` (``δ < 1``
softening, ``δ > 1`` hardening), undamped, ``Ω₀ = ω₀ h``; :func:`stability_limit`
computes them for any structure.

**CR** (Chen & Ricles 2008, J. Eng. Mech. 134(8)), ``α = 4 (4M + 2hC + h²K₀)⁻¹ M``::

    x_{k+1} = x_k + h v_k + h² α a_k,   v_{k+1} = v_k + h α a_k,
    a_{k+1} = M⁻¹(p_{k+1} − C v_{k+1} − R(x_{k+1})).

The two updates give ``x_{k+1} = x_k + h v_{k+1}``: the velocity is the backward
difference of the displacement, first order. The displacement is
second order for a linear system (its characteristic equation is the trapezoidal rule's)
and under a smooth load also when yielding; under the examples' records it falls at order
1.1–1.8, and the scheme is stated first order there (docs/nonlinear_substructures.md).
Unconditionally stable for linear and softening systems (``δ ≤ 1``); for hardening, stable
for ``Ω₀ ≤ 2/√(δ − 1)``.

**KR-α** (Kolay & Ricles 2014, Earthq. Eng. Struct. Dyn. 43(9)), with the
generalized-α parameters of the user's ``ρ∞ ∈ [0, 1]``
(``α_m = (2ρ∞ − 1)/(ρ∞ + 1)``, ``α_f = ρ∞/(ρ∞ + 1)``, ``γ = ½ − α_m + α_f``,
``β = ¼(1 − α_m + α_f)²``) and ``D = M + γhC + βh²K₀``:
``α₁ = D⁻¹M``, ``α₂ = (½ + γ) α₁``, ``α₃ = D⁻¹(α_m M + α_f γ h C + α_f β h² K₀)``::

    x_{k+1} = x_k + h v_k + h² α₂ a_k,   v_{k+1} = v_k + h α₁ a_k,
    M[(I − α₃) a_{k+1} + α₃ a_k] + C v_{k+1−α_f} + R(x_{k+1−α_f}) = p_{k+1−α_f},

``(·)_{k+1−α_f} = (1 − α_f)(·)_{k+1} + α_f (·)_k``; the elements are stepped along
``x_{k+1−α_f}``. Its characteristic equation for a linear system is that of the
generalized-α method (Chung & Hulbert 1993): second order for a linear system, spectral
radius ``ρ∞`` at ``Ω → ∞``; like CR, first order under the examples' records.
Unconditionally stable for linear and softening systems; for hardening, with
``ρ∞ = 1`` stable for ``Ω₀ ≤ 2/√(δ − 1)`` (CR's limit), with ``ρ∞ < 1`` weakly unstable at
every ``Ω₀`` (spectral radius ``1 + O(Ω₀⁴)``: 1 + 5e−5 at ``Ω₀ = 0.2``, δ = 2, ρ∞ = 0.8).

**Central difference**, identical to **explicit Newmark** (``γ = ½, β = 0``)::

    x_{k+1} = x_k + h v_k + ½ h² a_k,
    (M + ½hC) a_{k+1} = p_{k+1} − R(x_{k+1}) − C (v_k + ½ h a_k),
    v_{k+1} = v_k + ½ h (a_k + a_{k+1}).

Second order. Stable for ``ω h ≤ 2`` with ``ω`` the highest frequency of the *tangent*
stiffness: softening raises the limit on ``h`` (a step stable for ``K₀`` stays stable),
hardening lowers it to ``Ω₀ ≤ 2/√δ``.

**HHT-α / implicit Newmark** with a fixed number ``N`` of Newton iterations on the initial
stiffness (real-time implementations of implicit schemes work so; α ∈ [−⅓, 0],
``β = (1 − α)²/4``, ``γ = ½ − α``; α = 0 is Newmark's average acceleration)::

    M a_{k+1} + (1 + α)(C v_{k+1} + R(x_{k+1})) − α (C v_k + R(x_k)) = (1 + α) p_{k+1} − α p_k,

with Newmark's ``x_{k+1}``, ``v_{k+1}`` in ``a_{k+1}``; each iteration
``x ← x + K̂⁻¹ r(x)``, ``K̂ = M/(βh²) + (1 + α)γ C/(βh) + (1 + α) K₀``. The residual
``‖r‖₂`` (N) after the last iteration is recorded: it is zero for a linear system and
shows when ``N`` does not converge the step. Unconditionally stable for linear systems;
the initial-stiffness iteration contracts while ``|k̂_t − k̂₀| < k̂₀`` (any softening,
hardening up to ``δ < 2 + M/((1 + α) β h² k₀)``).

**Forms.** The gains above are inverses of ``M``, ``C`` and ``K₀`` combinations, dense
even where ``M``, ``C``, ``K₀`` are banded. Where the mass is lumped (diagonal) and ``C``
and ``K₀`` are banded with a bandwidth ``b`` such that ``2b + 1 ≤ n/2`` (a shear building
or a chain: ``b = 1``), and every system below is symmetric positive definite, the
*banded* form keeps, instead of each inverse, the LU factors (no pivoting: exact and
stable for a symmetric positive definite matrix) of the banded system, and solves with
them each step, ``O(n b)`` instead of ``O(n²)`` (Golub & Van Loan 2013, §4.3):

- CR: ``α a = S⁻¹ M a``, ``S = M + ½hC + ¼h²K₀``;
- central difference: ``a = (M + ½hC)⁻¹ r``;
- KR-α: ``α₁ a = D⁻¹ M a`` and, with ``N = α_m M + α_f γ h C + α_f β h² K₀`` and
  ``E = D − N`` (so ``M̂ = M D⁻¹ E``), ``a_{k+1} = M̂⁻¹ r − M̂⁻¹ M α₃ a_k =
  M⁻¹ r + E⁻¹ N (M⁻¹ r − a_k)``;
- HHT: ``Δx = K̂⁻¹ r``.

The two forms are the same map (to round-off); every other structure is stepped dense.
The element forces are per element in both: each story's law at its own drift.

**Energy balance** (relative motion), accumulated per step with ``Δx = x_{k+1} − x_k``::

    E_I = −Σ Δxᵀ M ι (ẍ_g,k + ẍ_g,k+1)/2          input
    E_K = ½ vᵀ M v                                  kinetic
    E_D = Σ Δxᵀ C (v_k + v_{k+1})/2                 damping
    E_R = Σ_e Σ (f_e,k + f_e,k+1)(u_e,k+1 − u_e,k)/2   restoring (strain + hysteretic)
    E_F = Σ Δxᵀ Γ f_dev                             interface (into the physical side)

with the balance error ``E_I − E_K − E_D − E_R − E_F``; the hysteretic energy is
``E_R − Σ_e f_e²/(2 k_e)`` (the recoverable strain energy removed).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import ClassVar

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from hybridlab.contracts import Pack
from hybridlab.devices.hysteretic import (
    bilinear_commit,
    bilinear_force,
    bouc_wen_commit,
    bouc_wen_force,
)
from hybridlab.errors import ConfigError
from hybridlab.parts import FieldSpec, layout, offsets, slot, starts
from hybridlab.structures.nonlinear import (
    BILINEAR,
    LAW_PARAMETERS,
    LINEAR,
    NonlinearStructure,
    initial_stiffness,
    law_code,
)

FloatArray = np.ndarray

CR, KR_ALPHA, CENTRAL_DIFFERENCE, HHT = range(4)
DENSE, BANDED = 0, 1
FORMS = {"dense": DENSE, "banded": BANDED}
"""Codes of the forms of the gains (module docstring)."""
SCHEMES: dict[str, int] = {
    "cr": CR,
    "kr-alpha": KR_ALPHA,
    "central-difference": CENTRAL_DIFFERENCE,
    "explicit-newmark": CENTRAL_DIFFERENCE,
    "hht": HHT,
    "newmark": HHT,
}
"""Scheme codes by configuration name (``newmark`` is HHT with α = 0)."""

ORDER = {CR: 2, KR_ALPHA: 2, CENTRAL_DIFFERENCE: 2, HHT: 2}
"""Order of accuracy of each scheme."""

FIELDS = (
    ("n", "1"), ("n_elements", "1"), ("n_devices", "1"), ("scheme", "1"), ("dt", "s"),
    ("c1", "1"), ("c2", "1"), ("c3", "1"), ("iterations", "1"), ("mass", "1"),
    ("inverse_mass", "1"), ("damping", "1"), ("mass_influence", "1"), ("connectivity", "1"),
    ("gain", "1"), ("gain3", "1"), ("effective", "1"), ("element_i", "1"), ("element_j", "1"),
    ("law", "1"), ("law_parameters", "1"), ("element_stiffness", "1"),
    ("device_acceleration", "1"), ("bands", "1"), ("form", "1"),
)  # fmt: skip
"""The header of an integrator's row (:class:`~hybridlab.contracts.Pack`): the DOFs,
elements and devices, the scheme's code, the step ``h``, its coefficients ``c1, c2, c3``
(:meth:`NonlinearIntegrator._coefficients`) and HHT's iterations, where each matrix and
vector starts, and the form's code (:data:`FORMS`)."""
P = offsets(FIELDS)
"""Indices of the :data:`FIELDS` in a row (``p[P.dt]``)."""
MATRICES = (P.mass, P.inverse_mass, P.damping, P.gain, P.gain3, P.effective)
"""The matrix fields; each has its bandwidth in ``bands`` (slot ``field − P.mass``). The
dense form stores each as (n, n), row after row; the banded form as (n, 2b + 1), row ``i``
holding columns ``i − b … i + b`` (:func:`band_storage`). In the banded form ``gain``,
``gain3`` and ``effective`` are the scheme's factors and matrices of the module docstring:
CR and central difference ``gain`` = LU(S) or LU(M + ½hC); KR-α ``gain`` = LU(D),
``gain3`` = N, ``effective`` = LU(E); HHT ``effective`` = LU(K̂)."""

STATE: tuple[FieldSpec, ...] = (
    ("x", "m", "dofs"), ("v", "m/s", "dofs"), ("a", "m/s^2", "dofs"),
    ("restoring_force", "N", "dofs"), ("damping_force", "N", "dofs"), ("x_k", "m", "dofs"),
    *((f"t{i}", "1", "dofs") for i in range(1, 7)),
    ("law_state", "1", "2 * elements"), ("law_trial", "1", "2 * elements"),
    ("element_force", "N", "elements"), ("element_deformation", "m", "elements"),
    ("energy_input", "J"), ("energy_damping", "J"), ("energy_restoring", "J"),
    ("energy_interface", "J"), ("residual", "N"), ("device_force", "N", "devices"),
)  # fmt: skip
"""One member's state: ``x``, ``v``, ``a``, ``R(x)``, ``C v``, ``x_k`` and six scratch
vectors (n each); each element's law state and a trial copy of it (2 each), its force and
deformation after the last step; the accumulated energies ``E_I``, ``E_D``, ``E_R``, ``E_F``
(module docstring) and HHT's residual; the device forces of the last step."""
S = layout(STATE, ("dofs", "elements", "devices"))
"""Where the :data:`STATE` fields start for ``(n, n_elements, n_devices)``."""
ENERGIES = ("input", "kinetic", "damping", "strain", "hysteretic", "interface", "balance_error")
"""The energy histories of :meth:`NonlinearIntegrator.simulate` (J), in column order."""


def state_size(n: int, n_elements: int, n_devices: int) -> int:
    """Length of one member's state (:data:`STATE`): the vectors, the elements' states, the
    energies and the device forces of the last step."""
    return int(starts(STATE, dofs=n, elements=n_elements, devices=n_devices).end)


class NonlinearIntegrator:
    """A real-time-safe integrator of a :class:`NonlinearStructure` (module docstring).

    Parameters
    ----------
    structure
        The nonlinear structure (SI).
    dt
        Time step h (s).
    scheme
        ``"cr"``, ``"kr-alpha"``, ``"central-difference"`` (= ``"explicit-newmark"``),
        ``"hht"`` or ``"newmark"`` (HHT with α = 0).
    rho_infinity
        KR-α's spectral radius at infinite frequency, in [0, 1] (default 1: no numerical
        damping).
    hht_alpha
        HHT's α in [−1/3, 0] (default 0).
    newton_iterations
        HHT's fixed number of Newton iterations per step, ≥ 1 (default 2).
    gain_stiffness
        The stiffness the model-based gains are built on (N/m); default the initial
        stiffness ``K₀``. A different one models a wrong estimate of ``K₀``.
    guard
        Refuse a ``dt`` beyond the scheme's stability limit for ``K₀`` (default on).
    form
        ``"auto"`` (banded where the structure allows it, else dense), ``"banded"`` or
        ``"dense"`` (module docstring).
    """

    name: ClassVar[str] = "nonlinear"

    def __init__(
        self,
        structure: NonlinearStructure,
        dt: float,
        scheme: str = "cr",
        *,
        rho_infinity: float = 1.0,
        hht_alpha: float = 0.0,
        newton_iterations: int = 2,
        gain_stiffness: ArrayLike | None = None,
        guard: bool = True,
        form: str = "auto",
    ) -> None:
        if not isinstance(structure, NonlinearStructure):
            raise ConfigError("structure", type(structure).__name__, "a NonlinearStructure")
        key = str(scheme).lower().replace("_", "-")
        if key not in SCHEMES:
            raise ConfigError(
                "run.integrator", scheme, f"one of {', '.join(SCHEMES)} for a nonlinear structure"
            )
        step = float(dt)
        if not math.isfinite(step) or step <= 0.0:
            raise ConfigError("run.dt", dt, "a positive time step in s")
        if not 0.0 <= float(rho_infinity) <= 1.0:
            raise ConfigError("rho_infinity", rho_infinity, "a spectral radius from 0 to 1")
        if not -1.0 / 3.0 <= float(hht_alpha) <= 0.0:
            raise ConfigError("hht_alpha", hht_alpha, "HHT's alpha from -1/3 to 0")
        if isinstance(newton_iterations, bool) or not isinstance(newton_iterations, int):
            raise ConfigError("newton_iterations", newton_iterations, "a whole number >= 1")
        if newton_iterations < 1:
            raise ConfigError("newton_iterations", newton_iterations, "a whole number >= 1")
        self.structure = structure
        self.dt = step
        self.scheme_name = key
        self.scheme = SCHEMES[key]
        self.rho_infinity = float(rho_infinity)
        self.hht_alpha = float(hht_alpha)
        self.newton_iterations = newton_iterations
        self.gain_stiffness = (
            structure.stiffness if gain_stiffness is None else np.asarray(gain_stiffness, float)
        )
        self.n = structure.n_dof
        self.n_elements = len(structure.laws)
        self.n_devices = structure.n_devices
        self.state_size = state_size(self.n, self.n_elements, self.n_devices)
        self.band = self._band()
        self.form = self._form(form)
        self.parameters = self._pack()
        if guard:
            self._guard()

    # ------------------------------------------------------------------ parameters

    def _coefficients(self) -> tuple[float, float, float]:
        """The scheme's ``(c1, c2, c3)``: KR-α ``(α_f, γ, 0)``, HHT ``(α, β, γ)``."""
        if self.scheme == KR_ALPHA:
            _, af, gamma, _ = self._generalized_alpha()
            return af, gamma, 0.0
        if self.scheme == HHT:
            alpha = self.hht_alpha
            return alpha, 0.25 * (1.0 - alpha) ** 2, 0.5 - alpha
        return 0.0, 0.0, 0.0

    def _generalized_alpha(self) -> tuple[float, float, float, float]:
        """KR-α's ``α_m, α_f, γ, β`` of ``ρ∞`` (module docstring)."""
        rho = self.rho_infinity
        am, af = (2.0 * rho - 1.0) / (rho + 1.0), rho / (rho + 1.0)
        return am, af, 0.5 - am + af, 0.25 * (1.0 - am + af) ** 2

    def _systems(self) -> dict[int, np.ndarray]:
        """The banded form's matrices by field: the systems it factorises and KR-α's ``N``
        (module docstring)."""
        s, h = self.structure, self.dt
        m, c, k = s.mass, s.damping, self.gain_stiffness
        if self.scheme == CR:
            return {P.gain: m + 0.5 * h * c + 0.25 * h * h * k}
        if self.scheme == CENTRAL_DIFFERENCE:
            return {P.gain: m + 0.5 * h * c}
        if self.scheme == KR_ALPHA:
            am, af, gamma, beta = self._generalized_alpha()
            d = m + gamma * h * c + beta * h * h * k
            coupling = am * m + af * gamma * h * c + af * beta * h * h * k
            return {P.gain: d, P.gain3: coupling, P.effective: d - coupling}
        alpha, beta, gamma = self._coefficients()
        khat = m / (beta * h * h) + (1.0 + alpha) * gamma / (beta * h) * c + (1.0 + alpha) * k
        return {P.effective: khat}

    def _gains(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The dense form's ``gain``, ``gain3`` and ``effective`` (module docstring)."""
        m = self.structure.mass
        systems = self._systems()
        zero = np.zeros_like(m)
        if self.scheme == CR:  # α = 4 (4S)⁻¹ M, 4S = 4M + 2hC + h²K₀
            return 4.0 * np.linalg.solve(4.0 * systems[P.gain], m), zero, zero
        if self.scheme == CENTRAL_DIFFERENCE:
            return np.linalg.inv(systems[P.gain]), zero, zero
        if self.scheme == KR_ALPHA:
            d = systems[P.gain]
            alpha1 = np.linalg.solve(d, m)
            alpha3 = np.linalg.solve(d, systems[P.gain3])
            mhat_inv = np.linalg.inv(m @ (np.eye(self.n) - alpha3))
            return alpha1, mhat_inv @ m @ alpha3, mhat_inv
        return zero, zero, np.linalg.inv(systems[P.effective])

    def _band(self) -> int:
        """The common bandwidth of ``M``, ``C`` and the gain stiffness."""
        s = self.structure
        return max(bandwidth(s.mass), bandwidth(s.damping), bandwidth(self.gain_stiffness))

    def _form(self, form: str) -> str:
        """The form: banded where the mass is diagonal and the systems are symmetric
        positive definite (forced, or with ``auto`` where ``2b + 1 ≤ n/2``), else dense."""
        key = str(form).lower()
        if key not in ("auto", *FORMS):
            raise ConfigError("form", form, "auto, banded or dense")
        if key == "dense":
            return key
        allowed = bandwidth(self.structure.mass) == 0 and all(
            positive_definite(system) for system in self._systems().values()
        )
        if key == "banded" and not allowed:
            raise ConfigError(
                "form", form,
                "a diagonal mass with symmetric positive definite systems for the banded "
                "form, or dense",
            )  # fmt: skip
        if key == "banded" or (allowed and 2 * self.band + 1 <= self.n / 2):
            return "banded"
        return "dense"

    def _pack(self) -> np.ndarray:
        s = self.structure
        n, ne, nd = self.n, self.n_elements, self.n_devices
        c1, c2, c3 = self._coefficients()
        pack = Pack(tuple(name for name, _ in FIELDS), 1)
        for name, value in (
            ("n", n), ("n_elements", ne), ("n_devices", nd), ("scheme", self.scheme),
            ("dt", self.dt), ("c1", c1), ("c2", c2), ("c3", c3),
            ("iterations", self.newton_iterations), ("form", FORMS[self.form]),
        ):  # fmt: skip
            pack.add(name, value)
        zero = np.zeros_like(s.mass)
        matrices = {P.mass: s.mass, P.inverse_mass: np.linalg.inv(s.mass), P.damping: s.damping}
        if self.form == "banded":
            matrices |= {P.gain: zero, P.gain3: zero, P.effective: zero}
            for key, system in self._systems().items():
                matrices[key] = system if key == P.gain3 else band_lu(system, self.band)
            stored = {key: band_storage(a, self.band) for key, a in matrices.items()}
        else:
            matrices |= dict(zip((P.gain, P.gain3, P.effective), self._gains(), strict=True))
            stored = matrices
        bands = np.zeros(P.effective - P.mass + 1)
        for key in MATRICES:
            bands[key - P.mass] = self.band if self.form == "banded" else bandwidth(matrices[key])
        for key in MATRICES:
            pack.add(FIELDS[key][0], stored[key], stored[key].shape)
        pack.add("mass_influence", s.mass @ s.influence, (n,))
        pack.add("connectivity", s.devices, (n, nd))
        pack.add("element_i", [float(i) for i, _ in s.elements], (ne,))
        pack.add("element_j", [float(j) for _, j in s.elements], (ne,))
        pack.add("law", [float(law_code(law)) for law in s.laws], (ne,))
        laws = np.zeros((ne, LAW_PARAMETERS))
        for e, law in enumerate(s.laws):
            values = law.parameters()
            laws[e, : values.size] = values
        pack.add("law_parameters", laws, (ne, LAW_PARAMETERS))
        pack.add("element_stiffness", [initial_stiffness(law) for law in s.laws], (ne,))
        pack.add("device_acceleration", np.linalg.solve(s.mass, s.devices), (n, nd))
        pack.add("bands", bands, (bands.size,))
        return pack.array()[0]

    # ------------------------------------------------------------------ stability

    def spectral_radius(self) -> float:
        """Spectral radius of the one-step map of ``(x, v, a)`` with every element elastic."""
        elastic = NonlinearIntegrator(
            self.structure.elastic(), self.dt, self.scheme_name,
            rho_infinity=self.rho_infinity, hht_alpha=self.hht_alpha,
            newton_iterations=self.newton_iterations, gain_stiffness=self.gain_stiffness,
            guard=False, form=self.form,
        )  # fmt: skip
        return float(np.max(np.abs(np.linalg.eigvals(one_step_map(elastic)))))

    def _guard(self) -> None:
        if self.spectral_radius() <= 1.0 + 1e-9:
            return
        limit = stability_limit(self)
        omega = float(np.sqrt(np.max(np.linalg.eigvals(
            np.linalg.solve(self.structure.mass, self.structure.stiffness)).real)))  # fmt: skip
        raise ConfigError(
            "run.dt",
            f"{self.dt:g} s",
            f"a step within the {self.scheme_name} stability limit for the initial stiffness, "
            f"dt <= {limit:.4g} s (omega_max dt <= {omega * limit:.4g}, "
            f"omega_max = {omega:.4g} rad/s)",
        )

    # ------------------------------------------------------------------ running

    def simulate(
        self, ground: ArrayLike, f_dev: ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Run a record from rest with a prescribed device force (no feedback).

        Parameters
        ----------
        ground
            (N + 1,) ground acceleration at ``t_k = k h`` (m/s²).
        f_dev
            (N, n_dev) device forces held over step k (N); default zero.

        Returns
        -------
        displacement, velocity
            (N + 1, n) histories (m, m/s).
        energy
            (N + 1, 7) energies of :data:`ENERGIES` (J).
        residual
            (N + 1,) HHT's residual after the last iteration (N); zero for the others.
        """
        ag = np.ascontiguousarray(np.asarray(ground, dtype=float))
        steps = ag.size - 1
        if f_dev is None:
            forces = np.zeros((max(steps, 0), self.n_devices))
        else:
            forces = np.ascontiguousarray(
                np.broadcast_to(np.asarray(f_dev, dtype=float), (steps, self.n_devices))
            )
        x = np.empty((steps + 1, self.n))
        v = np.empty((steps + 1, self.n))
        energy = np.empty((steps + 1, len(ENERGIES)))
        residual = np.empty(steps + 1)
        s = np.zeros(self.state_size)
        _simulate(self.parameters, s, ag, forces, x, v, energy, residual)
        return x, v, energy, residual


def bandwidth(matrix: np.ndarray) -> int:
    """The largest ``|i − j|`` of a non-zero entry of ``matrix`` (0 for a diagonal one)."""
    rows, cols = np.nonzero(matrix)
    return int(np.max(np.abs(rows - cols))) if rows.size else 0


def positive_definite(matrix: np.ndarray) -> bool:
    """Whether ``matrix`` is symmetric (to 1e-12 of its largest entry) and positive definite."""
    scale = float(np.max(np.abs(matrix)))
    if scale == 0.0 or np.max(np.abs(matrix - matrix.T)) > 1e-12 * scale:
        return False
    try:
        np.linalg.cholesky(matrix)
    except np.linalg.LinAlgError:
        return False
    return True


def band_storage(matrix: np.ndarray, band: int) -> np.ndarray:
    """(n, 2b + 1) band storage: ``out[i, b + j − i] = matrix[i, j]`` for ``|i − j| ≤ b``."""
    n = matrix.shape[0]
    out = np.zeros((n, 2 * band + 1))
    for d in range(-band, band + 1):
        rows = np.arange(max(0, -d), min(n, n - d))
        out[rows, band + d] = matrix[rows, rows + d]
    return out


def band_lu(matrix: np.ndarray, band: int) -> np.ndarray:
    """LU factors without pivoting of a matrix of bandwidth ``band``, in one (n, n) array:
    the unit lower factor's multipliers below the diagonal, the upper factor on and above
    it (Golub & Van Loan 2013, Algorithm 4.3.1); both keep the band."""
    a = np.array(matrix, dtype=float)
    n = a.shape[0]
    for k in range(n - 1):
        last = min(n, k + band + 1)
        a[k + 1 : last, k] /= a[k, k]
        a[k + 1 : last, k + 1 : last] -= np.outer(a[k + 1 : last, k], a[k, k + 1 : last])
    return a


def one_step_map(integrator: NonlinearIntegrator) -> np.ndarray:
    """(3n, 3n) one-step map of ``(x, v, a)``, probed on the compiled step (elastic laws)."""
    n = integrator.n
    p = integrator.parameters
    out = np.empty((3 * n, 3 * n))
    f = np.zeros(integrator.n_devices)
    for col in range(3 * n):
        s = np.zeros(integrator.state_size)
        s[col] = 1.0
        _settle(p, s)
        nonlinear_advance(p, s, 0.0, 0.0, f)
        out[:, col] = s[: 3 * n]
    return out


def stability_limit(integrator: NonlinearIntegrator, upper: float | None = None) -> float:
    """The largest ``dt`` (s) whose elastic one-step map has spectral radius ≤ 1 + 1e-9.

    ``math.inf`` when the scheme is stable up to ``ω_max dt = 1000``.
    """
    s = integrator.structure
    omega = float(np.sqrt(np.max(np.linalg.eigvals(np.linalg.solve(s.mass, s.stiffness)).real)))

    def stable(dt: float) -> bool:
        trial = NonlinearIntegrator(
            s, dt, integrator.scheme_name, rho_infinity=integrator.rho_infinity,
            hht_alpha=integrator.hht_alpha, newton_iterations=integrator.newton_iterations,
            gain_stiffness=integrator.gain_stiffness, guard=False, form=integrator.form,
        )  # fmt: skip
        return trial.spectral_radius() <= 1.0 + 1e-9

    hi = upper if upper is not None else 1000.0 / omega
    if stable(hi):
        return math.inf
    lo = 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def scheme_names() -> Sequence[str]:
    """The configuration names of the schemes."""
    return tuple(SCHEMES)


# ---------------------------------------------------------------------- kernels


@njit(cache=True)
def _row(p: np.ndarray, field: int, n: int, i: int, s: np.ndarray, src: int) -> float:
    """Row ``i`` of the matrix of ``field`` times ``s[src:src+n]``, over its band only
    (a lumped mass is diagonal, a shear building's Rayleigh damping tridiagonal)."""
    base = int(p[field])
    band = int(p[int(p[P.bands]) + field - P.mass])
    total = 0.0
    if int(p[P.form]) == BANDED:
        row = base + i * (2 * band + 1) + band - i
    else:
        row = base + i * n
    for j in range(max(0, i - band), min(n, i + band + 1)):
        total += p[row + j] * s[src + j]
    return total


@njit(cache=True)
def _matvec(p: np.ndarray, field: int, n: int, s: np.ndarray, src: int, dst: int) -> None:
    """``s[dst:dst+n] = P s[src:src+n]`` with the matrix of ``field`` (distinct slices)."""
    for i in range(n):
        s[dst + i] = _row(p, field, n, i, s, src)


@njit(cache=True)
def _solve(p: np.ndarray, field: int, n: int, s: np.ndarray, src: int, dst: int) -> None:
    """``s[dst:dst+n] = A⁻¹ s[src:src+n]`` with the banded LU factors of ``A`` in ``field``
    (:func:`band_lu`): forward, then back substitution; ``dst`` may be ``src``."""
    base = int(p[field])
    band = int(p[int(p[P.bands]) + field - P.mass])
    width = 2 * band + 1
    for i in range(n):
        row = base + i * width + band - i
        total = s[src + i]
        for j in range(max(0, i - band), i):
            total -= p[row + j] * s[dst + j]
        s[dst + i] = total
    for i in range(n - 1, -1, -1):
        row = base + i * width + band - i
        total = s[dst + i]
        for j in range(i + 1, min(n, i + band + 1)):
            total -= p[row + j] * s[dst + j]
        s[dst + i] = total / p[row + i]


@njit(cache=True)
def _inverse(p: np.ndarray, field: int, n: int, s: np.ndarray, src: int, dst: int) -> None:
    """``s[dst:] = A⁻¹ s[src:]``: the dense form's stored inverse, or the banded form's
    solve with the factors of ``A``."""
    if int(p[P.form]) == BANDED:
        _solve(p, field, n, s, src, dst)
    else:
        _matvec(p, field, n, s, src, dst)


@njit(cache=True)
def _element_forces(p: np.ndarray, s: np.ndarray, xo: int, out: int, commit: bool) -> float:
    """Restoring force ``R(x)`` at ``s[xo:]`` into ``s[out:]``; returns the restoring work.

    ``commit`` steps each element's law state to its deformation and returns the work
    ``(f_k + f_{k+1})(u_{k+1} − u_k)/2`` summed over the elements; otherwise the laws are
    evaluated on a copy of their states (a trial) and the work is zero.
    """
    n, ne = int(p[P.n]), int(p[P.n_elements])
    counts = (n, ne, int(p[P.n_devices]))
    ls, lt = slot(S.law_state, counts), slot(S.law_trial, counts)
    fe, ue = slot(S.element_force, counts), slot(S.element_deformation, counts)
    laws = int(p[P.law_parameters])
    for i in range(n):
        s[out + i] = 0.0
    work = 0.0
    for e in range(ne):
        i = int(p[int(p[P.element_i]) + e])
        j = int(p[int(p[P.element_j]) + e])
        u = s[xo + i] - (s[xo + j] if j >= 0 else 0.0)
        lp = p[laws + e * LAW_PARAMETERS : laws + (e + 1) * LAW_PARAMETERS]
        kind = int(p[int(p[P.law]) + e])
        st = s[ls + 2 * e : ls + 2 * e + 2]
        if kind == LINEAR:
            f = lp[0] * u
        elif kind == BILINEAR:
            if commit:
                bilinear_commit(lp, st, u)
                f = st[1]
            else:
                f = bilinear_force(lp, st, u)
        else:  # BOUC_WEN
            if commit:
                bouc_wen_commit(lp, st, u)
                f = bouc_wen_force(lp, st, u)
            else:
                tr = s[lt + 2 * e : lt + 2 * e + 2]
                tr[0] = st[0]
                tr[1] = st[1]
                bouc_wen_commit(lp, tr, u)
                f = bouc_wen_force(lp, tr, u)
        if commit:
            work += 0.5 * (s[fe + e] + f) * (u - s[ue + e])
            s[fe + e] = f
            s[ue + e] = u
        s[out + i] += f
        if j >= 0:
            s[out + j] -= f
    return work


@njit(cache=True)
def _settle(p: np.ndarray, s: np.ndarray) -> None:
    """``R`` and ``C v`` of the state's ``x`` and ``v`` (after setting them directly)."""
    n = int(p[P.n])
    counts = (n, int(p[P.n_elements]), int(p[P.n_devices]))
    _element_forces(p, s, slot(S.x, counts), slot(S.restoring_force, counts), True)
    _matvec(p, P.damping, n, s, slot(S.v, counts), slot(S.damping_force, counts))


@njit(cache=True)
def nonlinear_reset(p: np.ndarray, s: np.ndarray, ag: float) -> None:
    """At rest, virgin elements, ground acceleration ``ag`` (m/s²) at ``t_0``: ``a = −ι ag``
    from ``M a = −M ι ag``."""
    n = int(p[P.n])
    counts = (n, int(p[P.n_elements]), int(p[P.n_devices]))
    t1 = slot(S.t1, counts)
    s[:] = 0.0
    mi = int(p[P.mass_influence])
    for i in range(n):
        s[t1 + i] = -p[mi + i] * ag
    _matvec(p, P.inverse_mass, n, s, t1, slot(S.a, counts))


@njit(cache=True)
def _load(p: np.ndarray, s: np.ndarray, ag: float, f_dev: np.ndarray, dst: int) -> None:
    """``p = −M ι ag − Γ f_dev`` (N) into ``s[dst:]``."""
    n, nd = int(p[P.n]), int(p[P.n_devices])
    mi, g = int(p[P.mass_influence]), int(p[P.connectivity])
    for i in range(n):
        total = -p[mi + i] * ag
        for j in range(nd):
            total -= p[g + i * nd + j] * f_dev[j]
        s[dst + i] = total


@njit(cache=True)
def nonlinear_advance(
    p: np.ndarray, s: np.ndarray, ag0: float, ag1: float, f_dev: np.ndarray
) -> None:
    """One step ``t_k → t_{k+1}`` of the scheme (module docstring), ``f_dev`` (N) held;
    ``ag0``, ``ag1`` the ground accelerations (m/s²) at both ends. Updates the energies."""
    n, nd = int(p[P.n]), int(p[P.n_devices])
    h = p[P.dt]
    scheme = int(p[P.scheme])
    counts = (n, int(p[P.n_elements]), nd)
    x, v, a = slot(S.x, counts), slot(S.v, counts), slot(S.a, counts)
    r, cv = slot(S.restoring_force, counts), slot(S.damping_force, counts)
    x0, t1, t2 = slot(S.x_k, counts), slot(S.t1, counts), slot(S.t2, counts)
    t3, t4, t5 = slot(S.t3, counts), slot(S.t4, counts), slot(S.t5, counts)
    t6 = slot(S.t6, counts)
    fp, mg = slot(S.device_force, counts), int(p[P.device_acceleration])
    for j in range(nd):  # the held force steps at t_k: a(t_k⁺) = a(t_k⁻) − M⁻¹Γ Δf
        df = f_dev[j] - s[fp + j]
        if df != 0.0:
            for i in range(n):
                s[a + i] -= p[mg + i * nd + j] * df
        s[fp + j] = f_dev[j]
    for i in range(n):
        s[x0 + i] = s[x + i]
    work = 0.0
    banded = int(p[P.form]) == BANDED
    if scheme == CR:
        if banded:  # α a_k = S⁻¹ M a_k
            _matvec(p, P.mass, n, s, a, t1)
            _solve(p, P.gain, n, s, t1, t1)
        else:
            _matvec(p, P.gain, n, s, a, t1)
        for i in range(n):
            s[x + i] += h * s[v + i] + h * h * s[t1 + i]
            s[v + i] += h * s[t1 + i]
        work = _element_forces(p, s, x, r, True)
        _matvec(p, P.damping, n, s, v, t2)
        _load(p, s, ag1, f_dev, t3)
        for i in range(n):
            s[t3 + i] -= s[t2 + i] + s[r + i]
        _matvec(p, P.inverse_mass, n, s, t3, a)
    elif scheme == CENTRAL_DIFFERENCE:
        for i in range(n):
            s[x + i] += h * s[v + i] + 0.5 * h * h * s[a + i]
            s[t1 + i] = s[v + i] + 0.5 * h * s[a + i]  # v_k + ½ h a_k
        work = _element_forces(p, s, x, r, True)
        _matvec(p, P.damping, n, s, t1, t2)
        _load(p, s, ag1, f_dev, t3)
        for i in range(n):
            s[t3 + i] -= s[r + i] + s[t2 + i]
        _inverse(p, P.gain, n, s, t3, a)
        for i in range(n):
            s[v + i] = s[t1 + i] + 0.5 * h * s[a + i]
    elif scheme == KR_ALPHA:
        af, gamma = p[P.c1], p[P.c2]
        if banded:  # α₁ a_k = D⁻¹ M a_k
            _matvec(p, P.mass, n, s, a, t1)
            _solve(p, P.gain, n, s, t1, t1)
        else:
            _matvec(p, P.gain, n, s, a, t1)  # α₁ a_k
            _matvec(p, P.gain3, n, s, a, t6)  # M̂⁻¹ M α₃ a_k
        for i in range(n):
            s[t4 + i] = s[v + i]  # v_k
            s[x + i] += h * s[v + i] + (0.5 + gamma) * h * h * s[t1 + i]
            s[v + i] += h * s[t1 + i]
            s[t2 + i] = (1.0 - af) * s[x + i] + af * s[x0 + i]  # x_{k+1−α_f}
            s[t3 + i] = (1.0 - af) * s[v + i] + af * s[t4 + i]  # v_{k+1−α_f}
        work = _element_forces(p, s, t2, r, True)
        _matvec(p, P.damping, n, s, t3, t4)
        _load(p, s, (1.0 - af) * ag1 + af * ag0, f_dev, t5)
        for i in range(n):
            s[t5 + i] -= s[t4 + i] + s[r + i]
        if banded:  # a_{k+1} = M⁻¹ r + E⁻¹ N (M⁻¹ r − a_k)
            _matvec(p, P.inverse_mass, n, s, t5, t4)
            for i in range(n):
                s[t6 + i] = s[t4 + i] - s[a + i]
            _matvec(p, P.gain3, n, s, t6, a)
            _solve(p, P.effective, n, s, a, a)
            for i in range(n):
                s[a + i] += s[t4 + i]
        else:
            _matvec(p, P.effective, n, s, t5, a)
            for i in range(n):
                s[a + i] -= s[t6 + i]
    else:  # HHT with a fixed number of initial-stiffness Newton iterations
        alpha, beta, gamma = p[P.c1], p[P.c2], p[P.c3]
        # t1 = x̃, t2 = ṽ, t3 = the constant part q of the residual, t4 = x_{k+1}
        _load(p, s, ag1, f_dev, t5)
        _load(p, s, ag0, f_dev, t6)
        for i in range(n):
            s[t1 + i] = s[x + i] + h * s[v + i] + (0.5 - beta) * h * h * s[a + i]
            s[t2 + i] = s[v + i] + (1.0 - gamma) * h * s[a + i]
            s[t3 + i] = (1.0 + alpha) * s[t5 + i] - alpha * s[t6 + i]
            s[t3 + i] += alpha * (s[cv + i] + s[r + i])
            s[t4 + i] = s[t1 + i]
        iterations = int(p[P.iterations])
        for it in range(iterations + 1):
            last = it == iterations
            for i in range(n):
                s[a + i] = (s[t4 + i] - s[t1 + i]) / (beta * h * h)
                s[v + i] = s[t2 + i] + gamma * h * s[a + i]
            if last:
                work = _element_forces(p, s, t4, r, True)
            else:
                _element_forces(p, s, t4, t5, False)
            _matvec(p, P.mass, n, s, a, t6)
            for i in range(n):
                s[t6 + i] = s[t3 + i] - s[t6 + i] - (1.0 + alpha) * s[(r if last else t5) + i]
            _matvec(p, P.damping, n, s, v, x)  # x is free until the end: C v_{k+1}
            for i in range(n):
                s[t6 + i] -= (1.0 + alpha) * s[x + i]
            if last:
                total = 0.0
                for i in range(n):
                    total += s[t6 + i] * s[t6 + i]
                s[slot(S.residual, counts)] = math.sqrt(total)
            else:
                _inverse(p, P.effective, n, s, t6, t5)
                for i in range(n):
                    s[t4 + i] += s[t5 + i]
        for i in range(n):
            s[x + i] = s[t4 + i]
    # energies
    _matvec(p, P.damping, n, s, v, t1)
    mi, g = int(p[P.mass_influence]), int(p[P.connectivity])
    ag = 0.5 * (ag0 + ag1)
    e_input, e_damping = slot(S.energy_input, counts), slot(S.energy_damping, counts)
    e_interface = slot(S.energy_interface, counts)
    for i in range(n):
        dx = s[x + i] - s[x0 + i]
        s[e_input] -= dx * p[mi + i] * ag
        s[e_damping] += dx * 0.5 * (s[cv + i] + s[t1 + i])
        for j in range(nd):
            s[e_interface] += dx * p[g + i * nd + j] * f_dev[j]
        s[cv + i] = s[t1 + i]
    s[slot(S.energy_restoring, counts)] += work


@njit(cache=True)
def energies(p: np.ndarray, s: np.ndarray, out: np.ndarray) -> None:
    """The energies of :data:`ENERGIES` (J) of the current state into ``out[:7]``."""
    n, ne = int(p[P.n]), int(p[P.n_elements])
    counts = (n, ne, int(p[P.n_devices]))
    v = slot(S.v, counts)
    kinetic = 0.0
    for i in range(n):
        kinetic += 0.5 * s[v + i] * _row(p, P.mass, n, i, s, v)
    fe = slot(S.element_force, counts)
    strain = 0.0
    for e in range(ne):
        strain += 0.5 * s[fe + e] ** 2 / p[int(p[P.element_stiffness]) + e]
    e_input, e_damping = slot(S.energy_input, counts), slot(S.energy_damping, counts)
    e_restoring, e_interface = slot(S.energy_restoring, counts), slot(S.energy_interface, counts)
    out[0] = s[e_input]
    out[1] = kinetic
    out[2] = s[e_damping]
    out[3] = strain
    out[4] = s[e_restoring] - strain
    out[5] = s[e_interface]
    out[6] = out[0] - kinetic - out[2] - s[e_restoring] - out[5]


@njit(cache=True)
def newton_residual(p: np.ndarray, s: np.ndarray) -> float:
    """HHT's residual ``‖r‖₂`` (N) after the last iteration of the last step."""
    counts = (int(p[P.n]), int(p[P.n_elements]), int(p[P.n_devices]))
    return s[slot(S.residual, counts)]


@njit(cache=True)
def device_response(p: np.ndarray, s: np.ndarray, device: int) -> tuple[float, float, float]:
    """``Γᵀ x``, ``Γᵀ ẋ``, ``Γᵀ ẍ`` of device ``device`` (m, m/s, m/s²)."""
    n, nd, g = int(p[P.n]), int(p[P.n_devices]), int(p[P.connectivity])
    counts = (n, int(p[P.n_elements]), nd)
    x, v, a = slot(S.x, counts), slot(S.v, counts), slot(S.a, counts)
    d = 0.0
    dv = 0.0
    da = 0.0
    for i in range(n):
        w = p[g + i * nd + device]
        d += w * s[x + i]
        dv += w * s[v + i]
        da += w * s[a + i]
    return d, dv, da


@njit(cache=True)
def _simulate(p, s, ag, forces, x, v, energy, residual):
    n = int(p[P.n])
    nonlinear_reset(p, s, ag[0])
    for k in range(ag.size):
        if k > 0:
            nonlinear_advance(p, s, ag[k - 1], ag[k], forces[k - 1])
        x[k] = s[:n]
        v[k] = s[n : 2 * n]
        energies(p, s, energy[k])
        residual[k] = newton_residual(p, s)
