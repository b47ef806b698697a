"""The numerical substructure as a compiled part: structure + integrator + experimental DOFs.

Every integrator of this package advances ``z = [x, ẋ]`` by a fixed linear map (see
:mod:`hybridlab.integrators.base`). Here that map is packed per batch member, so that the
structure itself may differ from member to member, and stepped by a numba kernel on the
work vector ``w = [z, ẍ_g(t_k), ẍ_g(t_{k+1}), f_dev]`` (length ``W = 2n + 2 + n_dev``).
The map is stored in the cheapest form that is exact for the structure:

``"modal"`` — classically damped structures (``ΦᵀCΦ`` diagonal in the mass-normalised
undamped modes ``Φ``, e.g. Rayleigh or modal damping). With ``x = Φ q`` the equations
decouple, and so does every scheme's map (a rational function of ``M⁻¹K`` and ``M⁻¹C``):
``T⁻¹ S T`` with ``T = diag(Φ, Φ)``, ``T⁻¹ = diag(ΦᵀM, ΦᵀM)``, is one 2×2 block per mode,

.. math::

    \\begin{bmatrix} q_i \\\\ \\dot q_i \\end{bmatrix}^+ = F_i
    \\begin{bmatrix} q_i \\\\ \\dot q_i \\end{bmatrix} + \\hat g_{0,i}\\, ẍ_g(t_k)
    + \\hat g_{1,i}\\, ẍ_g(t_{k+1}) + \\hat Ψ_i f_{dev},

with ``ĝ = T⁻¹g``, ``Ψ̂ = T⁻¹Ψ``: ``O(n · n_dev)`` per step instead of ``O(n²)``. The form
is chosen only when the transformed map is block-diagonal to ``MODAL_TOLERANCE`` of each
block's diagonal (checked on the map itself, so it is exact to round-off).

``"dense"`` — every other structure: ``z⁺ = Sᵀ w``, ``S = [Φᵀ; g0; g1; Ψᵀ]``, packed row by
row: one BLAS matrix–vector product a step.

(A chain's banded ``M, C, K`` do not give a banded map: the exact, Newmark, Chen–Ricles and
RK4 maps all contain an inverse or an exponential of the banded matrices, which is full.)

Only what the methods read is computed: the response at each device,
``d_j = Γ_jᵀ x``, ``ḋ_j = Γ_jᵀ ẋ`` and ``d̈_j = Γ_jᵀ ẍ`` with
``ẍ = −M⁻¹K x − M⁻¹C ẋ − ι ẍ_g(t_{k+1}) − M⁻¹Γ f_dev`` (one row over ``w`` per device), and
the displacements and velocities of the DOFs a method records (in the modal form
``x = Φ q``), and every DOF's acceleration only for a substructure packed with
``accelerations=True``. Each measured force goes back into its own column of ``Γ`` (one
slot per device). The dense step and the read-outs of the DOFs are BLAS matrix–vector
products (``np.dot`` into slices of the state or output, nothing allocated; compiled loops
for products of at most ``SMALL_PRODUCT`` entries, where a BLAS call costs more); the per-mode
loops and the device rows are compiled with reassociation allowed (``fastmath``
``reassoc``/``contract``: sums may be reordered into SIMD lanes, a round-off change only;
NaN and infinity keep their IEEE meaning for the executor's guards).

**Energy balance** (relative motion; Uang & Bertero 1990, Earthq. Eng. Struct. Dyn.
19(1)), in J, with the quadrature of the nonlinear integrators
(:mod:`hybridlab.integrators.nonlinear`): from ``M ẍ + C ẋ + K x = −M ι ẍ_g − Γ f_dev``
times ``dx``, each step accumulates, with ``Δx = x_{k+1} − x_k``::

    E_I = −Σ Δxᵀ M ι (ẍ_g,k + ẍ_g,k+1)/2     input
    E_D = Σ Δxᵀ C (ẋ_k + ẋ_{k+1})/2           damping
    E_F = Σ Δxᵀ Γ f_dev                        interface (into the devices)

and the state gives ``E_K = ½ ẋᵀ M ẋ`` (kinetic) and ``E_S = ½ xᵀ K x`` (strain; the
trapezoid of a linear force is exact, so this is the nonlinear path's ``E_R``); the
balance error is ``E_I − E_K − E_D − E_S − E_F``. The sums run in the coordinates the map
steps (``x``, or ``q`` with ``ΦᵀMΦ = I``, ``ΦᵀCΦ`` and ``ΦᵀKΦ = Ω²`` diagonal), over the
bands of ``M``, ``C`` and ``K`` (:func:`band_rows`): ``O(n)`` a step for a modal or a
shear-building map. A substructure packed with ``energy=False`` (the reference) skips
them.

A structure without feedback (the reference of RTHS) is stepped ahead in blocks of
``AHEAD`` ticks, its DOF displacements for the block recovered by one matrix–matrix product
(:func:`ahead_advance`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from hybridlab.contracts import Pack
from hybridlab.errors import ConfigError
from hybridlab.integrators.base import FloatArray, StructureIntegrator
from hybridlab.integrators.nonlinear import ENERGIES as NONLINEAR_ENERGIES
from hybridlab.integrators.nonlinear import bandwidth
from hybridlab.parts import offsets
from hybridlab.structures.modal import eigen

FORMS = ("auto", "modal", "dense")
MODAL_TOLERANCE = 1e-11
"""Largest off-diagonal entry of a transformed map block, relative to its diagonal, that
still counts as decoupled (round-off of the transformation is ~1e-14)."""

PARAMETER_FIELDS = (
    ("n", "1"), ("n_devices", "1"), ("modal", "1"), ("step", "1"), ("device_rows", "1"),
    ("device_acceleration", "1"), ("modes", "1"), ("acceleration", "1"), ("energy", "1"),
    ("mass_influence", "1"), ("energy_mass", "1"), ("energy_damping", "1"),
    ("energy_stiffness", "1"), ("mass_band", "1"), ("damping_band", "1"),
    ("stiffness_band", "1"),
)  # fmt: skip
"""The header of a substructure's row (:class:`~hybridlab.contracts.Pack`): the DOFs and
devices, the form (1 modal, 0 dense), where the step map, the device rows and
accelerations, the modes and the DOF accelerations start, the energy flag (1: accumulate),
where ``M ι`` and the band rows of ``M``, ``C``, ``K`` start, and their bandwidths."""
P = offsets(PARAMETER_FIELDS)
"""Indices of the :data:`PARAMETER_FIELDS` in a row (``p[P.n_devices]``)."""

ENERGIES = tuple(name for name in NONLINEAR_ENERGIES if name != "hysteretic")
"""The energies a linear substructure records (J), in the order of
:func:`substructure_energies`: those of the nonlinear integrators but the hysteretic one,
which a linear structure does not have."""
ACCUMULATED = (("input", "J"), ("damping", "J"), ("interface", "J"))
"""``E_I``, ``E_D``, ``E_F`` (J), accumulated step by step at the end of the state (module
docstring)."""
E = offsets(ACCUMULATED)
"""Indices of the :data:`ACCUMULATED` energies from their start (``s[e + E.damping]``)."""
N_ACCUMULATED = len(ACCUMULATED)

FAST = {"reassoc", "contract"}
"""numba ``fastmath`` flags of the dot products: reordering of sums and fused multiply–add."""


def modal_map(integrator: StructureIntegrator) -> dict[str, FloatArray] | None:
    """The integrator's map in modal coordinates, or ``None`` when it does not decouple.

    Parameters
    ----------
    integrator
        Any integrator of this package (its :attr:`~StructureIntegrator.maps`).

    Returns
    -------
    dict or None
        ``modes`` (n, n) mass-normalised mode shapes ``Φ`` (``x = Φ q``); ``blocks``
        (4, n) the per-mode 2×2 maps ``F_i`` as rows ``F11, F12, F21, F22``; ``g0``, ``g1``
        (2, n) the ground gains of ``q`` and ``q̇``; ``psi`` (n_dev, 2, n) the device-force
        gains; ``device_rows`` (n_dev, n) ``ΓᵀΦ``; ``acceleration`` (W, n) the relative
        acceleration ``ẍ = wᵀ A`` over the modal work vector ``w = [q, q̇, ag0, ag1, f_dev]``.
        ``None`` when an off-diagonal entry of a transformed block exceeds
        ``MODAL_TOLERANCE`` of that block's largest diagonal entry (non-classical damping).
    """
    structure = integrator.structure
    n = structure.n_dof
    _, modes = eigen(structure)
    left = modes.T @ structure.mass  # Φᵀ M = Φ⁻¹
    phi, g0, g1, psi = integrator.maps
    blocks = np.empty((4, n))
    for r, (a, b) in enumerate(((0, 0), (0, 1), (1, 0), (1, 1))):
        block = left @ phi[a * n : (a + 1) * n, b * n : (b + 1) * n] @ modes
        diagonal = np.diag(block).copy()
        scale = float(np.max(np.abs(diagonal)))
        np.fill_diagonal(block, 0.0)
        if float(np.max(np.abs(block))) > MODAL_TOLERANCE * max(scale, np.finfo(float).tiny):
            return None
        blocks[r] = diagonal

    def modal(vector: FloatArray) -> FloatArray:  # T⁻¹ v for v = [v_x, v_v]
        return np.stack([left @ vector[:n], left @ vector[n:]])

    gamma = structure.devices
    acceleration = integrator._acc_t.copy()  # ẍ = wᵀ A over the modal w: x = Φ q, ẋ = Φ q̇
    acceleration[:n] = modes.T @ acceleration[:n]
    acceleration[n : 2 * n] = modes.T @ acceleration[n : 2 * n]
    return {
        "modes": modes,
        "blocks": blocks,
        "g0": modal(g0),
        "g1": modal(g1),
        "psi": np.stack([modal(psi[:, j]) for j in range(psi.shape[1])]).reshape(-1, 2, n),
        "device_rows": gamma.T @ modes,
        "acceleration": acceleration,
    }


class NumericalSubstructure:
    """Per-member integrator maps of a linear structure, packed for the compiled kernels.

    Parameters
    ----------
    integrators
        One integrator per batch member, or one for all (same ``n``, devices and ``dt``).
    batch
        Batch size ``B``.
    form
        ``"auto"`` (modal when every member's map decouples, else dense), ``"modal"`` or
        ``"dense"`` (module docstring).
    accelerations
        Also pack the map of every DOF's acceleration (``n × W`` more values a member), for
        :func:`dof_accelerations`; the device accelerations are always packed.
    energy
        Accumulate the energy balance each step (module docstring) for
        :func:`substructure_energies`; off for a structure whose energies nobody reads.

    Attributes
    ----------
    form : str
        The form chosen, ``"modal"`` or ``"dense"``.
    """

    def __init__(
        self,
        integrators: Sequence[StructureIntegrator],
        batch: int,
        form: str = "auto",
        accelerations: bool = False,
        energy: bool = True,
    ) -> None:
        if len(integrators) not in (1, batch):
            raise ConfigError("structure", len(integrators), f"1 or {batch} structures")
        if form not in FORMS:
            raise ConfigError("form", form, "'auto', 'modal' or 'dense'")
        first = integrators[0]
        n, n_dev = first.structure.n_dof, first.structure.n_devices
        for integ in integrators:
            if (integ.structure.n_dof, integ.structure.n_devices) != (n, n_dev):
                raise ConfigError(
                    "structure", integ.structure.n_dof, f"{n} DOFs and {n_dev} devices in all"
                )
        self.integrators = list(integrators)
        self.structure = first.structure
        self.dt = first.dt
        self.n = n
        self.n_devices = n_dev
        self.width = 2 * n + 2 + n_dev
        maps = [] if form == "dense" else [modal_map(i) for i in integrators]
        if form == "modal" and any(m is None for m in maps):
            raise ConfigError(
                "structure.damping",
                "non-classical damping",
                "classical damping (ΦᵀCΦ diagonal) for the modal form, or form = 'dense'",
            )
        self.form = "modal" if maps and all(m is not None for m in maps) else "dense"
        pack = Pack(tuple(name for name, _ in PARAMETER_FIELDS), batch)
        pack.add("n", n)
        pack.add("n_devices", n_dev)
        pack.add("modal", float(self.form == "modal"))
        if self.form == "modal":
            acc = self._pack_modal(pack, maps)
        else:
            acc = self._pack_dense(pack)
        devices = np.stack([i.structure.devices for i in integrators])
        pack.add(
            "device_acceleration", np.einsum("bwn,bnd->bdw", acc, devices), (n_dev, self.width)
        )
        if accelerations:  # one row over w per DOF
            pack.add("acceleration", acc.transpose(0, 2, 1), (n, self.width))
        self.energy = energy
        if energy:
            self._pack_energy(pack, maps)
        self.parameters = pack.array()

    def _pack_energy(self, pack: Pack, maps: list[dict[str, FloatArray] | None]) -> None:
        """Pack ``M ι`` and the bands of ``M``, ``C``, ``K`` in the stepped coordinates."""
        pack.add("energy", 1.0)
        names = ("mass", "damping", "stiffness")
        members = []  # per member: M ι, M, C, K
        for b, integ in enumerate(self.integrators):
            s = integ.structure
            mi, matrices = s.mass @ s.influence, [getattr(s, name) for name in names]
            modal = maps[b] if self.form == "modal" else None
            if modal is not None:  # ΦᵀMΦ = I; ΦᵀCΦ, ΦᵀKΦ diagonal (to MODAL_TOLERANCE)
                f = modal["modes"]
                mi, matrices = f.T @ mi, [np.diag(np.diag(f.T @ m @ f)) for m in matrices]
            members.append((mi, *matrices))
        pack.add("mass_influence", np.stack([m[0] for m in members]), (self.n,))
        for r, name in enumerate(names, start=1):
            band = max(bandwidth(m[r]) for m in members)
            rows = np.stack([band_rows(m[r], band) for m in members])
            pack.add(f"{name}_band", band)
            pack.add(f"energy_{name}", rows, rows.shape[1:])

    def _pack_dense(self, pack: Pack) -> FloatArray:
        """Pack ``Sᵀ`` (2n, W) and ``Γᵀ``; return the acceleration maps (B, W, n)."""
        n, n_dev, width = self.n, self.n_devices, self.width
        integrators = self.integrators
        pack.add("step", np.stack([i._step_t.T for i in integrators]), (2 * n, width))
        gamma = np.stack([i.structure.devices.T for i in integrators])
        pack.add("device_rows", gamma, (n_dev, n))
        return np.stack([i._acc_t for i in integrators])

    def _pack_modal(self, pack: Pack, maps: list[dict[str, FloatArray] | None]) -> FloatArray:
        """Pack the per-mode maps, ``ΓᵀΦ`` and ``Φ``; return the acceleration maps."""
        n, n_dev = self.n, self.n_devices
        modal = [m for m in maps if m is not None]
        # rows F11, F12, F21, F22, g0_q, g1_q, g0_v, g1_v, then Ψ_q, Ψ_v of each device
        step = np.stack(
            [
                np.concatenate(
                    [m["blocks"], m["g0"][:1], m["g1"][:1], m["g0"][1:], m["g1"][1:]]
                    + [m["psi"][j] for j in range(n_dev)]
                )
                for m in modal
            ]
        )
        pack.add("step", step, (8 + 2 * n_dev, n))
        pack.add("device_rows", np.stack([m["device_rows"] for m in modal]), (n_dev, n))
        pack.add("modes", np.stack([m["modes"] for m in modal]), (n, n))
        return np.stack([m["acceleration"] for m in modal])

    @property
    def state_size(self) -> int:
        """Length of one member's state: work vector, next-state scratch and the
        accumulated energies."""
        return state_size(self.n, self.n_devices)


def band_rows(matrix: FloatArray, band: int) -> FloatArray:
    """The band of a square ``matrix`` as ``(n, w)`` rows, ``w = min(2 band + 1, n)``.

    Row ``i`` holds ``matrix[i, j0 : j0 + w]`` with ``j0 = min(max(i − band, 0), n − w)``
    (:func:`_band_start`): every non-zero entry of the row when ``band`` is at least the
    matrix's :func:`~hybridlab.integrators.nonlinear.bandwidth`; a full matrix is its own
    rows.
    """
    n = matrix.shape[0]
    width = min(2 * band + 1, n)
    rows = np.empty((n, width))
    for i in range(n):
        j0 = _band_start(i, band, n)
        rows[i] = matrix[i, j0 : j0 + width]
    return rows


@njit(cache=True)
def _band_start(i: int, band: int, n: int) -> int:
    """First column of row ``i`` stored by :func:`band_rows`."""
    return min(max(i - band, 0), n - min(2 * band + 1, n))


@njit(cache=True)
def state_size(n: int, n_devices: int) -> int:
    """State of one member of ``n`` DOFs and ``n_devices`` devices: the work vector
    (``2n + 2 + n_dev``), the next-state scratch (``2n``) and the accumulated energies."""
    return 4 * n + 2 + n_devices + N_ACCUMULATED


def as_excitation(ground_acceleration: np.ndarray, batch: int) -> np.ndarray:
    """The ground acceleration ``(1, N)`` (shared) or ``(B, N)`` (one per member), m/s²."""
    ag = np.atleast_2d(np.asarray(ground_acceleration, dtype=float))
    if ag.ndim != 2 or ag.shape[0] not in (1, batch):
        raise ConfigError("excitation", ag.shape, f"1 or {batch} ground motions")
    return np.ascontiguousarray(ag)


@njit(cache=True)
def substructure_reset(p: np.ndarray, s: np.ndarray, ag: float) -> None:
    """Structure at rest, ground acceleration ``ag`` (m/s²) at ``t_0``, no device force."""
    s[:] = 0.0
    s[2 * int(p[P.n]) + 1] = ag


SMALL_PRODUCT = 256
"""Matrix–vector products up to this many entries are compiled loops: below it a BLAS
call costs more than the product."""


@njit(cache=True, fastmath=FAST)
def _matvec(
    p: np.ndarray, start: int, rows: int, cols: int, x: np.ndarray, out: np.ndarray
) -> None:
    """``out = A x`` for the row-major ``A = p[start : start + rows·cols]`` (rows × cols)."""
    if rows * cols > SMALL_PRODUCT:
        np.dot(p[start : start + rows * cols].reshape((rows, cols)), x, out)
        return
    for j in range(rows):
        total = 0.0
        row = start + j * cols
        for i in range(cols):
            total += p[row + i] * x[i]
        out[j] = total


@njit(cache=True, fastmath=FAST)
def _modal_step(p: np.ndarray, s: np.ndarray, n: int, n_dev: int) -> None:
    """Each mode's 2×2 map and its ground and device-force gains, in place."""
    m = int(p[P.step])
    ag0, ag1 = s[2 * n], s[2 * n + 1]
    for i in range(n):
        q, qd = s[i], s[n + i]
        s[i] = p[m + i] * q + p[m + n + i] * qd + p[m + 4 * n + i] * ag0 + p[m + 5 * n + i] * ag1
        s[n + i] = (
            p[m + 2 * n + i] * q
            + p[m + 3 * n + i] * qd
            + p[m + 6 * n + i] * ag0
            + p[m + 7 * n + i] * ag1
        )
    for j in range(n_dev):
        f = s[2 * n + 2 + j]
        rq = m + (8 + 2 * j) * n
        for i in range(n):
            s[i] += p[rq + i] * f
            s[n + i] += p[rq + n + i] * f


@njit(cache=True)
def substructure_advance(
    p: np.ndarray, s: np.ndarray, ag0: float, ag1: float, f_dev: np.ndarray
) -> None:
    """One step ``t_k → t_{k+1}`` with the device forces ``f_dev`` (N) held over it.

    ``z⁺ = Sᵀ [z; ag0; ag1; f_dev]`` in the structure's form (module docstring); ``ag0``,
    ``ag1`` are the ground accelerations (m/s²) at both ends. The energies of the step are
    accumulated from ``z`` and ``z⁺`` (the scratch holds the one the form overwrites).
    """
    n = int(p[P.n])
    n_dev = int(p[P.n_devices])
    width = 2 * n + 2 + n_dev
    energy = p[P.energy] > 0.0
    s[2 * n] = ag0
    s[2 * n + 1] = ag1
    for j in range(n_dev):
        s[2 * n + 2 + j] = f_dev[j]
    if p[P.modal] > 0.0:
        if energy:  # z kept in the scratch, stepped in place
            s[width : width + 2 * n] = s[: 2 * n]
        _modal_step(p, s, n, n_dev)
        if energy:
            _energy_step(p, s, width, 0, ag0, ag1)
    else:  # z⁺ = Sᵀ w (one matrix–vector product) into the scratch, then over z
        _matvec(p, int(p[P.step]), 2 * n, width, s[:width], s[width : width + 2 * n])
        if energy:
            _energy_step(p, s, 0, width, ag0, ag1)
        s[: 2 * n] = s[width : width + 2 * n]


@njit(cache=True, fastmath=FAST)
def _band_product(
    p: np.ndarray, rows: int, band: int, n: int, s: np.ndarray, left: int, right: int
) -> float:
    """``s[left:left+n]ᵀ A s[right:right+n]`` for the band rows of ``A`` at ``p[rows:]``
    (:func:`band_rows`)."""
    total = 0.0
    if band == 0:  # diagonal: the modal form, a lumped mass
        for i in range(n):
            total += s[left + i] * p[rows + i] * s[right + i]
        return total
    width = min(2 * band + 1, n)
    for i in range(n):
        j0 = _band_start(i, band, n)
        row = rows + i * width
        inner = 0.0
        for c in range(width):
            inner += p[row + c] * s[right + j0 + c]
        total += s[left + i] * inner
    return total


@njit(cache=True, fastmath=FAST)
def _energy_step(p: np.ndarray, s: np.ndarray, old: int, new: int, ag0: float, ag1: float) -> None:
    """Add the step's input, damping and interface energy (J, module docstring) from the
    state before (``s[old:]``) and after it (``s[new:]``), the device forces held over it
    in the work vector."""
    n, n_dev = int(p[P.n]), int(p[P.n_devices])
    width = 2 * n + 2 + n_dev
    e = width + 2 * n
    mi = int(p[P.mass_influence])
    ag = 0.5 * (ag0 + ag1)
    work_input = 0.0
    for i in range(n):  # Δxᵀ M ι
        work_input += (s[new + i] - s[old + i]) * p[mi + i]
    s[e + E.input] -= work_input * ag
    rows, band = int(p[P.energy_damping]), int(p[P.damping_band])
    damping = 0.0
    c_width = min(2 * band + 1, n)
    for i in range(n):  # Δxᵀ C (ẋ_k + ẋ_{k+1}) over the band of C
        if band == 0:  # diagonal: the modal form
            inner = p[rows + i] * (s[old + n + i] + s[new + n + i])
        else:
            j0 = _band_start(i, band, n)
            row = rows + i * c_width
            inner = 0.0
            for c in range(c_width):
                j = n + j0 + c
                inner += p[row + c] * (s[old + j] + s[new + j])
        damping += (s[new + i] - s[old + i]) * inner
    s[e + E.damping] += 0.5 * damping
    device = int(p[P.device_rows])
    interface = 0.0
    for j in range(n_dev):
        shift = 0.0
        for i in range(n):
            shift += p[device + j * n + i] * (s[new + i] - s[old + i])
        interface += shift * s[2 * n + 2 + j]
    s[e + E.interface] += interface


@njit(cache=True)
def substructure_energies(p: np.ndarray, s: np.ndarray, out: np.ndarray) -> None:
    """The energies of :data:`ENERGIES` (J) at the current state into ``out[:6]``: input,
    kinetic ``½ ẋᵀ M ẋ``, damping, strain ``½ xᵀ K x``, interface and the balance error
    ``E_I − E_K − E_D − E_S − E_F`` (module docstring); zero for ``energy=False``."""
    n, n_dev = int(p[P.n]), int(p[P.n_devices])
    if p[P.energy] == 0.0:
        out[:6] = 0.0
        return
    e = state_size(n, n_dev) - N_ACCUMULATED
    kinetic = 0.5 * _band_product(p, int(p[P.energy_mass]), int(p[P.mass_band]), n, s, n, n)
    strain = 0.5 * _band_product(
        p, int(p[P.energy_stiffness]), int(p[P.stiffness_band]), n, s, 0, 0
    )
    out[0] = s[e + E.input]
    out[1] = kinetic
    out[2] = s[e + E.damping]
    out[3] = strain
    out[4] = s[e + E.interface]
    out[5] = out[0] - kinetic - out[2] - strain - out[4]


@njit(cache=True, fastmath=FAST)
def _row_dot(p: np.ndarray, row: int, s: np.ndarray, start: int, length: int) -> float:
    total = 0.0
    for i in range(length):
        total += p[row + i] * s[start + i]
    return total


@njit(cache=True)
def _modes_times(p: np.ndarray, s: np.ndarray, start: int, out: np.ndarray) -> None:
    """``out = Φ[:len(out)] s[start : start + n]`` (the first DOFs' rows of ``x = Φ q``)."""
    n = int(p[P.n])
    _matvec(p, int(p[P.modes]), out.size, n, s[start : start + n], out)


@njit(cache=True)
def device_response(p: np.ndarray, s: np.ndarray, device: int) -> tuple[float, float, float]:
    """Deformation, its rate and its acceleration of device ``device``: ``Γᵀ x``, ``Γᵀ ẋ``,
    ``Γᵀ ẍ`` (m, m/s, m/s², relative to the ground; ``ẍ`` at ``t_{k+1}`` with the ground
    acceleration and device force of the last step, or of :func:`substructure_reset`)."""
    n = int(p[P.n])
    width = 2 * n + 2 + int(p[P.n_devices])
    row = int(p[P.device_rows]) + device * n
    x = _row_dot(p, row, s, 0, n)
    v = _row_dot(p, row, s, n, n)
    a = _row_dot(p, int(p[P.device_acceleration]) + device * width, s, 0, width)
    return x, v, a


@njit(cache=True)
def dof_displacements(p: np.ndarray, s: np.ndarray, out: np.ndarray) -> None:
    """Displacements of the first ``len(out)`` DOFs relative to the ground (m), into ``out``
    (in the modal form ``x = Φ q``, mode by mode)."""
    if p[P.modal] > 0.0:
        _modes_times(p, s, 0, out)
    else:
        out[:] = s[: out.size]


@njit(cache=True)
def dof_velocities(p: np.ndarray, s: np.ndarray, out: np.ndarray) -> None:
    """Velocities of the first ``len(out)`` DOFs relative to the ground (m/s), into ``out``."""
    n = int(p[P.n])
    if p[P.modal] > 0.0:
        _modes_times(p, s, n, out)
    else:
        out[:] = s[n : n + out.size]


@njit(cache=True)
def dof_accelerations(p: np.ndarray, s: np.ndarray, out: np.ndarray) -> None:
    """Accelerations of the first ``len(out)`` DOFs relative to the ground (m/s²) at
    ``t_{k+1}`` (as :func:`device_response`), into ``out``; only for a substructure packed
    with ``accelerations=True``."""
    width = 2 * int(p[P.n]) + 2 + int(p[P.n_devices])
    _matvec(p, int(p[P.acceleration]), out.size, width, s[:width], out)


def simulate(
    integrator: StructureIntegrator,
    ground: np.ndarray,
    f_dev: np.ndarray | None = None,
    x0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Run whole records with a prescribed device force (no feedback) on the compiled
    kernels of the dense form: ``z_{k+1} = Φ z_k + g₀ ẍ_g(t_k) + g₁ ẍ_g(t_{k+1}) + Ψ f_k``
    (:mod:`hybridlab.integrators.base`), ``f_k`` held over step ``k``.

    Parameters
    ----------
    integrator
        The structure and its one-step map.
    ground
        Ground acceleration at the samples ``t_k = k dt``, (N + 1,) or (B, N + 1) (m/s²).
    f_dev
        Device forces held over step k, (N, n_dev) or (B, N, n_dev) (N); default zero.
    x0, v0
        Initial displacements (m) and velocities (m/s) relative to the ground,
        broadcastable to (B, n); default zero.

    Returns
    -------
    displacement, velocity, acceleration
        (B, N + 1, n) histories (m, m/s, m/s²) at the samples, relative to the ground; the
        acceleration ``ẍ = M⁻¹(−K x − C ẋ − Γ f) − ι ẍ_g`` at ``t_0`` uses the force of step 0
        and at ``t_{k+1}`` that of step k.
    """
    ag = np.ascontiguousarray(np.atleast_2d(np.asarray(ground, dtype=np.float64)))
    if ag.ndim != 2 or ag.shape[1] < 2:
        raise ConfigError("ground", f"shape {ag.shape}", "(N + 1,) or (B, N + 1) with N ≥ 1")
    batch, samples = ag.shape
    n, n_dev = integrator.structure.n_dof, integrator.structure.n_devices
    shape = (batch, samples - 1, n_dev)
    forces = np.zeros(shape) if f_dev is None else np.asarray(f_dev, dtype=np.float64)
    try:
        forces = np.ascontiguousarray(np.broadcast_to(forces, shape))
        start = np.zeros((batch, 2 * n))
        start[:, :n] = np.broadcast_to(np.asarray(0.0 if x0 is None else x0, float), (batch, n))
        start[:, n:] = np.broadcast_to(np.asarray(0.0 if v0 is None else v0, float), (batch, n))
    except ValueError:
        raise ConfigError(
            "f_dev, x0, v0", "their shapes", f"forces ({samples - 1}, {n_dev}), states ({n},)"
        ) from None
    sub = NumericalSubstructure([integrator], batch, "dense", accelerations=True, energy=False)
    out = np.empty((3, batch, samples, n))
    _simulate(sub.parameters, np.zeros((batch, sub.state_size)), ag, forces, start, out)
    return out[0], out[1], out[2]


@njit(cache=True)
def _simulate(
    p: np.ndarray, s: np.ndarray, ag: np.ndarray, forces: np.ndarray, start: np.ndarray,
    out: np.ndarray,
) -> None:  # fmt: skip
    """The records of :func:`simulate`: per member, the dense state ``w = [z, ẍ_g, f]`` set
    from ``start`` and the first samples, then stepped; ``out = [x, ẋ, ẍ]`` per sample."""
    n = int(p[0, P.n])
    n_dev = int(p[0, P.n_devices])
    for b in range(ag.shape[0]):
        substructure_reset(p[b], s[b], ag[b, 0])
        s[b, : 2 * n] = start[b]
        for j in range(n_dev):
            s[b, 2 * n + 2 + j] = forces[b, 0, j]
        for k in range(ag.shape[1]):
            if k > 0:
                substructure_advance(p[b], s[b], ag[b, k - 1], ag[b, k], forces[b, k - 1])
            dof_displacements(p[b], s[b], out[0, b, k])
            dof_velocities(p[b], s[b], out[1, b, k])
            dof_accelerations(p[b], s[b], out[2, b, k])


# --- a structure free of device forces, stepped ahead (the reference of RTHS) ---------------

AHEAD = 64
"""Most ticks a structure without feedback is stepped ahead of the test (one block)."""
AHEAD_PRODUCT = 2**18
"""Largest block product ``n · n · block`` (multiply–adds): OpenBLAS keeps a product of
this size on one thread (``SMP_THRESHOLD_MIN × GEMM_MULTITHREAD_THRESHOLD``); threads
started for it each block cost more than they save, and far more on a loaded machine."""


@njit(cache=True)
def ahead_block(n: int) -> int:
    """Ticks of one block for ``n`` DOFs: ``AHEAD``, fewer where the product would exceed
    ``AHEAD_PRODUCT``, at least 1."""
    return max(1, min(AHEAD, AHEAD_PRODUCT // (n * n)))


def ahead_state_size(sub: NumericalSubstructure) -> int:
    """State of :func:`ahead_advance`: the substructure's, the block's read and fill
    counts, the block's modal (or physical) displacements and its DOF displacements."""
    return sub.state_size + 2 + 2 * sub.n * ahead_block(sub.n)


@njit(cache=True)
def ahead_reset(p: np.ndarray, s: np.ndarray, ag: float) -> None:
    """At rest at ``t_0`` (its displacements zero); nothing stepped ahead yet."""
    substructure_reset(p, s, ag)


@njit(cache=True)
def ahead_advance(p: np.ndarray, s: np.ndarray, ag: np.ndarray, k: int, f: np.ndarray) -> None:
    """Move on to tick ``k`` (the step ``t_{k−1} → t_k``) of a structure whose device
    forces are ``f`` throughout (zero for a reference).

    When the block is used up, the structure is stepped over ticks
    ``k … k + ahead_block(n) − 1``
    (or to the end of ``ag``) at once, and the DOF displacements of all of them are
    recovered by one matrix–matrix product ``X = Φ Q`` (modal form; the dense form stores
    ``x`` itself): the same values as tick-by-tick stepping, for a fraction of the cost of
    as many matrix–vector products.
    """
    n = int(p[P.n])
    base = state_size(n, int(p[P.n_devices]))  # after the substructure's own state
    s[base] += 1.0
    if s[base] < s[base + 1]:
        return
    block = ahead_block(n)
    q = s[base + 2 : base + 2 + n * block].reshape((n, block))
    x = s[base + 2 + n * block : base + 2 + 2 * n * block].reshape((n, block))
    filled = 0
    for c in range(block):
        kk = k + c
        if kk >= ag.size:
            break
        substructure_advance(p, s, ag[kk - 1], ag[kk], f)
        q[:, c] = s[:n]
        filled += 1
    if p[P.modal] > 0.0:
        modes = int(p[P.modes])
        np.dot(p[modes : modes + n * n].reshape((n, n)), q, x)
    else:
        x[:, :filled] = q[:, :filled]
    s[base], s[base + 1] = 0.0, float(filled)


@njit(cache=True)
def ahead_displacements(p: np.ndarray, s: np.ndarray, out: np.ndarray) -> None:
    """Displacements (m) of the first ``len(out)`` DOFs at the tick last moved on to."""
    n = int(p[P.n])
    base = state_size(n, int(p[P.n_devices]))
    if s[base + 1] == 0.0:  # nothing stepped yet: at rest
        out[:] = 0.0
        return
    block = ahead_block(n)
    x = s[base + 2 + n * block : base + 2 + 2 * n * block].reshape((n, block))
    out[:] = x[: out.size, int(s[base])]
