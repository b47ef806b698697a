"""The linear drive of a force-feedback VIV rig and its plant model (004 §System identification).

The rig of 004 (the MIT "Virtual Cable Testing Apparatus") moves a test cylinder
vertically with a linear drive whose motor takes velocity commands. Its parts, each a
block of 004 Fig. 2:

- **motor and drive with a PD position servo** (004 Eq. 8): the board integrates the
  velocity command into a desired position ``y_d``, a PD servo on the encoder position
  error ``e = y_d − y`` gives the motor voltage, the drive is a first-order lag and the
  gear turns the motor torque into a force on the table::

      F_m / e = k_v k_e r (K_p + K_d s) / (1 + T_m s)

  (the printed Eq. 8 is garbled; this is its reading with a torque gain ``k_v`` (N·m/V),
  an encoder gain ``k_e`` (count/m), a gear ratio ``r`` (rad/m), servo gains
  ``K_p`` (V/count), ``K_d`` (V·s/count) and the drive's time constant ``T_m`` (s));
- **computation and drive delay** ``τ`` as a 2nd-order Padé approximation after the
  controller's output (004 Eq. 9)::

      P(s) = (τ² s²/12 − τ s/2 + 1) / (τ² s²/12 + τ s/2 + 1)

- **the rig** (004 Eq. 10–17): table and bracket ``M_0`` on a support spring ``K_s``, the
  supporting beam as a cantilever with tip mass ``M_b1`` (two struts, hence ``2 M_b1``,
  ``2 K_b1``, ``2 B_b1``) and the test cylinder as a simply supported beam of vibrating
  mass ``M_c1`` on the strut ends. With ``a_i``, ``b_i`` of Eq. 13–17 the motion obeys::

      [ a1  −b1   0 ] [y  ]   [F_m]
      [−b1   a2  −b2] [y_b] = [ 0 ]
      [ 0   −b2   a3] [y_c]   [ 0 ]

  whose solution for ``y`` is Eq. 10. The mass of ``a2`` (Eq. 14) is ``2 M_b1`` *plus the
  cylinder's non-vibrating mass* ``M_c − M_c1``; a rigid rig is one mass
  ``M_0 + 2 M_b1 + M_c``;
- **the cylinder's inertial force** in the load cells (004 Eq. 18–19)::

      F_i = −[M_c1 ÿ_c + (M_c − M_c1) ÿ_b],   F_k = F_w + F_i

  where ``F_w`` is the fluid force and ``F_k`` what the load cells read (rigid rig:
  ``F_i = −M_c ÿ``);
- **the force filter**: a 3rd-order Butterworth low pass at ``ω_f`` (004 Eq. 20)::

      F_f / F_k = 1 / (f_0 s³ + f_1 s² + f_2 s + f_3)
      f_0 = ω_f⁻³,  f_1 = 2 ω_f⁻²,  f_2 = 2 ω_f⁻¹,  f_3 = 1.

The plant of 004 Eq. 21 is the map from the velocity command ``v_c`` to the filtered
feedback force ``F_f``; the fluid force is an external input (004 below Eq. 22) that does
not move the servo-stiff drive but enters the load cells. :class:`LinearDrivePlant`
holds the whole chain as one continuous state-space model with inputs ``[v_c, F_w]``;
:meth:`LinearDrivePlant.discrete` samples it for a loop at ``T``: a zero-order hold on
the velocity command (its lag ``T/2`` is taken out of the Padé delay, which models
``τ − T/2``) and a hold of the fluid force at its mid-sample value, which carries no lag
(the fluid force is a continuous physical signal). :class:`LinearDriveRig` is that
discrete model as the compiled transfer system of a virtual lab; the specimen (a fluid
model) is stepped at the end of every sample.

The reference values (:data:`REFERENCE_DRIVE`, :data:`REFERENCE_RIG`) are illustrative:
004 gives none. They are chosen so that the drive adds no lag of its own below
4000 rad/s (004: "the motor and board model give no significant contributions to the
dynamics below 4000 rad/s").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import scipy.linalg as sla
import scipy.signal as sig
from numba import njit

from hybridlab.contracts import Channel, Event, Limit, Pack, named_limits
from hybridlab.devices.specimen import specimen_commit, specimen_force
from hybridlab.errors import ConfigError
from hybridlab.integrators.linear_map import linear_map
from hybridlab.parts import offsets
from hybridlab.plants.transfer_kind import transfer

OUTPUTS = (
    ("cylinder_displacement", "m"), ("cylinder_velocity", "m/s"),
    ("cylinder_acceleration", "m/s^2"), ("feedback_force", "N"), ("inertial_force", "N"),
)  # fmt: skip
"""Outputs of :meth:`LinearDrivePlant.state_space`, in order: the rows of its ``C``."""
OUT = offsets(OUTPUTS)
"""Indices of the :data:`OUTPUTS` in the output (``c[OUT.feedback_force]``)."""


def pade_delay(tau: float) -> tuple[np.ndarray, np.ndarray]:
    """2nd-order Padé approximation of ``e^{−sτ}``, 004 Eq. (9).

    Parameters
    ----------
    tau
        Delay τ (s), ``≥ 0``.

    Returns
    -------
    num, den
        Polynomial coefficients in ``s`` (highest power first).
    """
    if not tau >= 0.0:
        raise ConfigError("delay", tau, "a delay of 0 s or more")
    return np.array([tau**2 / 12, -tau / 2, 1.0]), np.array([tau**2 / 12, tau / 2, 1.0])


def butterworth_coefficients(omega_f: float) -> np.ndarray:
    """``[f_0, f_1, f_2, f_3]`` of the 3rd-order Butterworth force filter, 004 Eq. (20).

    ``F_f/F_k = 1/(f_0 s³ + f_1 s² + f_2 s + f_3)`` with unit static gain (``f_3 = 1``):
    ``f_0 = ω_f⁻³``, ``f_1 = 2ω_f⁻²``, ``f_2 = 2ω_f⁻¹`` for the cut-off ``ω_f`` (rad/s).
    """
    if not omega_f > 0.0:
        raise ConfigError("filter_frequency", omega_f, "a positive cut-off frequency")
    return np.array([omega_f**-3, 2.0 * omega_f**-2, 2.0 / omega_f, 1.0])


@dataclass(frozen=True)
class LinearDrive:
    """Motor, drive and PD position servo of the linear drive, 004 Eq. (8) (SI).

    Parameters
    ----------
    torque_gain
        ``k_v``: motor torque per servo voltage (N·m/V).
    encoder_gain
        ``k_e``: encoder counts per metre of table travel (count/m).
    gear_ratio
        ``r``: motor angle per metre of travel (rad/m); the table force is ``r`` times the
        motor torque.
    kp, kd
        PD servo gains ``K_p`` (V/count) and ``K_d`` (V·s/count).
    time_constant
        ``T_m``: time constant of the drive (s).
    """

    torque_gain: float
    encoder_gain: float
    gear_ratio: float
    kp: float
    kd: float
    time_constant: float

    @property
    def gain(self) -> float:
        """``k_v k_e r``: table force per servo gain unit (N·count/(V·m))."""
        return self.torque_gain * self.encoder_gain * self.gear_ratio

    def motor_force_per_error(self, s: np.ndarray) -> np.ndarray:
        """004 Eq. (8): ``F_m/e = k_v k_e r (K_p + K_d s)/(1 + T_m s)`` (N/m)."""
        return self.gain * (self.kp + self.kd * s) / (1.0 + self.time_constant * s)


@dataclass(frozen=True)
class Rig:
    """The three-mass rig of 004 Eq. (10)–(17) (SI).

    Parameters
    ----------
    table_mass, support_stiffness, slide_damping
        ``M_0`` (kg, linear-drive table and bracket), ``K_s`` (N/m, the support spring that
        carries gravity, 004: ``F_s + G = K_s y``) and ``B_0`` (N·s/m, the slide).
    beam_mass, beam_stiffness, beam_damping
        One strut of the supporting beam as a cantilever: tip mass ``M_b1`` (kg),
        stiffness ``K_b1`` (N/m), damping ``B_b1`` (N·s/m); there are two.
    cylinder_mass
        ``M_c``: the cylinder's rigid-body mass (kg), the mass its load cells weigh.
    cylinder_vibrating_mass, cylinder_stiffness, cylinder_damping
        The cylinder as a simply supported beam: ``M_c1`` (kg), ``K_c1`` (N/m), ``B_c1``
        (N·s/m).
    rigid
        ``True``: one rigid body ``M_0 + 2M_b1 + M_c`` (the flexural parameters unused).
    modal_damping
        When given, the flexible rig's damping matrix gives every mode of the free rig
        this damping ratio (the element dampers are then unused).
    """

    table_mass: float
    support_stiffness: float
    slide_damping: float
    beam_mass: float
    beam_stiffness: float
    beam_damping: float
    cylinder_mass: float
    cylinder_vibrating_mass: float
    cylinder_stiffness: float
    cylinder_damping: float
    rigid: bool = True
    modal_damping: float | None = None

    def __post_init__(self) -> None:
        if not self.table_mass > 0.0:
            raise ConfigError("table_mass", self.table_mass, "a positive mass")
        if not self.cylinder_mass >= 0.0:
            raise ConfigError("cylinder_mass", self.cylinder_mass, "a mass of 0 kg or more")
        if not self.rigid:
            for name in (
                "beam_mass",
                "cylinder_vibrating_mass",
                "beam_stiffness",
                "cylinder_stiffness",
            ):
                if not getattr(self, name) > 0.0:
                    raise ConfigError(name, getattr(self, name), "a positive value (flexible rig)")
            if not self.cylinder_vibrating_mass <= self.cylinder_mass:
                raise ConfigError(
                    "cylinder_vibrating_mass",
                    self.cylinder_vibrating_mass,
                    f"at most the cylinder mass {self.cylinder_mass} kg",
                )

    @property
    def n_dof(self) -> int:
        """1 (rigid) or 3 (``y``, ``y_b``, ``y_c``)."""
        return 1 if self.rigid else 3

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``M, B, K`` of the rig in ``[y, y_b, y_c]`` (004 Eq. 13–17); rigid: 1×1."""
        if self.rigid:
            total = self.table_mass + 2.0 * self.beam_mass + self.cylinder_mass
            return (
                np.array([[total]]),
                np.array([[self.slide_damping]]),
                np.array([[self.support_stiffness]]),
            )
        m = np.diag(
            [
                self.table_mass,
                2.0 * self.beam_mass + self.cylinder_mass - self.cylinder_vibrating_mass,
                self.cylinder_vibrating_mass,
            ]
        )

        def chain(ground: float, beam: float, cyl: float) -> np.ndarray:
            return np.array(
                [
                    [ground + 2 * beam, -2 * beam, 0.0],
                    [-2 * beam, 2 * beam + cyl, -cyl],
                    [0.0, -cyl, cyl],
                ]
            )

        k = chain(self.support_stiffness, self.beam_stiffness, self.cylinder_stiffness)
        if self.modal_damping is None:
            b = chain(self.slide_damping, self.beam_damping, self.cylinder_damping)
        else:
            w2, phi = sla.eigh(k, m)
            phi = phi / np.sqrt(np.einsum("ij,ik,kj->j", phi, m, phi))
            omega = np.sqrt(np.maximum(w2, 0.0))
            b = m @ phi @ np.diag(2.0 * self.modal_damping * omega) @ phi.T @ m
        return m, b, k

    def modes(self) -> tuple[np.ndarray, np.ndarray]:
        """Natural frequencies (rad/s) and damping ratios of the rig with the drive free."""
        m, b, k = self.matrices()
        n = m.shape[0]
        a = np.block(
            [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(m, k), -np.linalg.solve(m, b)]]
        )
        lam = np.linalg.eigvals(a)
        lam = lam[np.imag(lam) >= 0.0]
        order = np.argsort(np.abs(lam))
        lam = lam[order]
        return np.abs(lam), -np.real(lam) / np.abs(lam)

    def inertial_weights(self) -> np.ndarray:
        """``w`` with ``F_i = −w · q̈`` (004 Eq. 18): rigid ``[M_c]``, else
        ``[0, M_c − M_c1, M_c1]``."""
        if self.rigid:
            return np.array([self.cylinder_mass])
        return np.array(
            [0.0, self.cylinder_mass - self.cylinder_vibrating_mass, self.cylinder_vibrating_mass]
        )

    def position_per_motor_force(self, s: np.ndarray) -> np.ndarray:
        """004 Eq. (10): ``y/F_m = (a2 a3 − b2²)/(a1 a2 a3 − a1 b2² − a3 b1²)`` (m/N).

        With the element dampers of Eq. (13)–(17); a rigid rig: ``1/(M s² + B_0 s + K_s)``.
        """
        s = np.asarray(s, dtype=complex)
        m, b, k = self.matrices()
        if self.rigid:
            return 1.0 / (m[0, 0] * s**2 + b[0, 0] * s + k[0, 0])
        a1, a2, a3, b1, b2 = self._ab(s)
        return (a2 * a3 - b2**2) / (a1 * a2 * a3 - a1 * b2**2 - a3 * b1**2)

    def inertial_force_per_position(self, s: np.ndarray) -> np.ndarray:
        """004 Eq. (19): ``F_i/y = −s²[(M_c − M_c1) b1 a3 + M_c1 b1 b2]/(a2 a3 − b2²)`` (N/m)."""
        s = np.asarray(s, dtype=complex)
        if self.rigid:
            return -self.cylinder_mass * s**2
        _, a2, a3, b1, b2 = self._ab(s)
        mc, mc1 = self.cylinder_mass, self.cylinder_vibrating_mass
        return -(s**2) * ((mc - mc1) * b1 * a3 + mc1 * b1 * b2) / (a2 * a3 - b2**2)

    def _ab(self, s: np.ndarray) -> tuple[np.ndarray, ...]:
        """``a1, a2, a3, b1, b2`` of 004 Eq. (13)–(17) from the rig's matrices."""
        m, b, k = self.matrices()

        def entry(i: int, j: int) -> np.ndarray:
            return m[i, j] * s**2 + b[i, j] * s + k[i, j]

        return entry(0, 0), entry(1, 1), entry(2, 2), -entry(0, 1), -entry(1, 2)


@dataclass(frozen=True)
class LinearDrivePlant:
    """The complete plant of 004 Fig. 2 as one state-space model (module docstring).

    Parameters
    ----------
    drive
        Motor, drive and PD servo (004 Eq. 8).
    rig
        The rig (004 Eq. 10–19).
    delay
        Computation and drive delay τ (s), modelled by the Padé of Eq. (9).
    filter_frequency
        Cut-off ``ω_f`` of the Butterworth force filter (rad/s, Eq. 20).
    """

    drive: LinearDrive
    rig: Rig
    delay: float
    filter_frequency: float

    def state_space(self, delay: float | None = None) -> tuple[np.ndarray, ...]:
        """Continuous ``(A, B, C, D)``: inputs ``[v_c (m/s), F_w (N)]``, outputs
        :data:`OUTPUTS` (m, m/s, m/s², N, N).

        States: the Padé delay, the desired position ``y_d``, the motor force ``F_m``, the
        rig's displacements and velocities, the force filter. ``delay`` replaces τ.
        """
        tau = self.delay if delay is None else delay
        if tau > 0.0:
            ap, bp, cp, dp = sig.tf2ss(*pade_delay(tau))
        else:
            ap, bp, cp, dp = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
        m, b, k = self.rig.matrices()
        n = m.shape[0]
        minv = np.linalg.inv(m)
        af, bf, cf, _ = sig.tf2ss([1.0], butterworth_coefficients(self.filter_frequency))
        npd, nf = ap.shape[0], af.shape[0]
        i_p, i_yd, i_fm = 0, npd, npd + 1
        i_q, i_v, i_f = npd + 2, npd + 2 + n, npd + 2 + 2 * n
        ns = i_f + nf
        a = np.zeros((ns, ns))
        bb = np.zeros((ns, 2))
        # Padé, then the board's integration of the (delayed) velocity command into y_d
        a[i_p:i_yd, i_p:i_yd] = ap
        bb[i_p:i_yd, 0] = bp[:, 0]
        a[i_yd, i_p:i_yd] = cp[0]
        bb[i_yd, 0] = dp[0, 0]
        # Eq. (8): T_m Ḟ_m = −F_m + g (K_p e + K_d ė), e = y_d − y, ẏ_d the delayed command
        d, tm = self.drive, self.drive.time_constant
        g = d.gain
        a[i_fm, i_fm] = -1.0 / tm
        a[i_fm, i_yd] = g * d.kp / tm
        a[i_fm, i_q] = -g * d.kp / tm
        a[i_fm, i_v] = -g * d.kd / tm
        a[i_fm, i_p:i_yd] = g * d.kd * cp[0] / tm
        bb[i_fm, 0] = g * d.kd * dp[0, 0] / tm
        # the rig: M q̈ + B q̇ + K q = e_0 F_m
        a[i_q:i_v, i_v:i_f] = np.eye(n)
        acc = np.zeros((n, ns))  # q̈ as a function of the state
        acc[:, i_fm] = minv[:, 0]
        acc[:, i_q:i_v] = -minv @ k
        acc[:, i_v:i_f] = -minv @ b
        a[i_v:i_f, :] = acc
        # Eq. (18)–(20): F_k = F_w + F_i through the Butterworth filter
        f_i = -self.rig.inertial_weights() @ acc
        a[i_f:, i_f:] = af
        a[i_f:, :] += np.outer(bf[:, 0], f_i)
        bb[i_f:, 1] = bf[:, 0]
        c = np.zeros((len(OUTPUTS), ns))
        c[OUT.cylinder_displacement, i_q] = 1.0
        c[OUT.cylinder_velocity, i_v] = 1.0
        c[OUT.cylinder_acceleration] = acc[0]
        c[OUT.feedback_force, i_f:] = cf[0]
        c[OUT.inertial_force] = f_i
        return a, bb, c, np.zeros((len(OUTPUTS), 2))

    def response(self, omega: np.ndarray, delay: float | None = None) -> np.ndarray:
        """Frequency response ``(len(OUTPUTS), 2, len(ω))`` of :meth:`state_space` at ``jω``."""
        a, b, c, _ = self.state_space(delay)
        s = 1j * np.asarray(omega, dtype=float)
        eye = np.eye(a.shape[0])
        return np.stack([c @ np.linalg.solve(si * eye - a, b) for si in s], axis=-1)

    def plant_transfer(self, s: np.ndarray) -> np.ndarray:
        """004 Eq. (21) from its blocks: ``F_f/v_c = (F_f/F_k)(F_i/y)(y/y_d)(y_d/v_c)`` (N·s/m).

        ``y/y_d`` closes the servo loop of Eq. (8) around Eq. (10) (the "MEI loop" of
        Eq. 22), ``y_d/v_c = P(s)/s`` with the Padé of Eq. (9).
        """
        s = np.asarray(s, dtype=complex)
        num, den = pade_delay(self.delay)
        f = butterworth_coefficients(self.filter_frequency)
        g_servo = self.drive.motor_force_per_error(s) * self.rig.position_per_motor_force(s)
        y_per_yd = g_servo / (1.0 + g_servo)
        filt = 1.0 / np.polyval(f, s)
        return (
            filt
            * self.rig.inertial_force_per_position(s)
            * y_per_yd
            * (np.polyval(num, s) / np.polyval(den, s) / s)
        )

    def discrete(self, dt: float) -> DiscretePlant:
        """The plant sampled at ``dt``: a zero-order hold on ``v_c`` with the Padé delay
        ``τ − dt/2`` and on the mid-sample fluid force (module docstring)."""
        if not dt > 0.0:
            raise ConfigError("dt", dt, "a positive sample time")
        if self.delay < dt / 2:
            raise ConfigError(
                "delay",
                self.delay,
                f"at least half a sample ({dt / 2} s): the ZOH lag is part of it",
            )
        a, b, c, _ = self.state_space(self.delay - dt / 2)
        n = a.shape[0]
        big = np.zeros((n + 2, n + 2))
        big[:n, :n] = a
        big[:n, n:] = b
        e = sla.expm(big * dt)
        return DiscretePlant(e[:n, :n], e[:n, n], e[:n, n + 1], c, dt)

    def closed_loop(self, controller: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
        """The continuous loop ``v_c = C(s) F_f`` closed: ``(A, B, C, D)`` from ``F_w``.

        ``controller`` is a continuous ``(A_c, B_c, C_c, D_c)`` from the feedback force (N)
        to the velocity command (m/s). Outputs as :data:`OUTPUTS` plus ``v_c``.
        """
        a, b, c, _ = self.state_space()
        ac, bc, cc, dc = (np.atleast_2d(np.asarray(x, dtype=float)) for x in controller)
        return _close(a, b, c, ac, bc, cc, dc)


def _close(
    a: np.ndarray, b: np.ndarray, c: np.ndarray,
    ac: np.ndarray, bc: np.ndarray, cc: np.ndarray, dc: np.ndarray,
) -> tuple[np.ndarray, ...]:  # fmt: skip
    """Plant ``(a, b, c)`` (inputs ``[v_c, F_w]``, no feedthrough) with ``v_c = C F_f``."""
    n, nc = a.shape[0], ac.shape[0]
    cf = c[OUT.feedback_force]
    acl = np.zeros((n + nc, n + nc))
    acl[:n, :n] = a + np.outer(b[:, 0], dc[0, 0] * cf)
    acl[:n, n:] = np.outer(b[:, 0], cc[0])
    acl[n:, :n] = np.outer(bc[:, 0], cf)
    acl[n:, n:] = ac
    bcl = np.concatenate((b[:, 1], np.zeros(nc)))[:, None]
    ccl = np.zeros((len(OUTPUTS) + 1, n + nc))
    ccl[: len(OUTPUTS), :n] = c
    ccl[-1, :n] = dc[0, 0] * cf
    ccl[-1, n:] = cc[0]
    return acl, bcl, ccl, np.zeros((len(OUTPUTS) + 1, 1))


@dataclass(frozen=True)
class DiscretePlant:
    """The plant sampled at ``dt`` (:meth:`LinearDrivePlant.discrete`).

    ``x_{k+1} = Φ x_k + Γ_v v_k + Γ_w F̄_k``, outputs ``C x``: the velocity command held
    over the sample, the fluid force ``F̄_k`` its value at mid-sample, held.
    """

    phi: np.ndarray
    gamma_v: np.ndarray
    gamma_w: np.ndarray
    c: np.ndarray
    dt: float

    @property
    def n_states(self) -> int:
        """Number of states."""
        return self.phi.shape[0]

    def response(self, omega: np.ndarray) -> np.ndarray:
        """``(len(OUTPUTS), 2, len(ω))`` at ``z = e^{jωT}`` from ``v_c`` (held) and from a
        force sampled at mid-sample (hence the factor ``e^{jωT/2}``)."""
        omega = np.asarray(omega, dtype=float)
        z = np.exp(1j * omega * self.dt)
        eye = np.eye(self.n_states)
        g = np.stack((self.gamma_v, self.gamma_w), axis=1)
        out = [self.c @ np.linalg.solve(zi * eye - self.phi, g) for zi in z]
        res = np.stack(out, axis=-1)
        res[:, 1] *= np.exp(0.5j * omega * self.dt)
        return res


# ------------------------------------------------------------------------- reference values

REFERENCE_DRIVE = LinearDrive(
    torque_gain=0.5,
    encoder_gain=819_200.0,
    gear_ratio=2 * np.pi / 0.01,
    kp=2.5,
    kd=8.7e-4,
    time_constant=5e-5,
)
"""Illustrative drive (004 gives no values): 8192-count encoder on a 10 mm lead screw, a
servo of about 4000 rad/s bandwidth on the rigid rig."""

REFERENCE_RIG = Rig(
    table_mass=25.0,
    support_stiffness=500.0,
    slide_damping=200.0,
    beam_mass=4.0,
    beam_stiffness=1.6e5,
    beam_damping=0.0,
    cylinder_mass=1.6425,
    cylinder_vibrating_mass=0.8,
    cylinder_stiffness=3.2e4,
    cylinder_damping=0.0,
    rigid=True,
    modal_damping=0.05,
)
"""Illustrative rig (004 gives no values). ``cylinder_mass`` is 0.15 of the simulated mass
of the reference VIV case (m* = 4, D = 0.0762 m, L = 0.6 m). The flexural values are used
when ``rigid=False``."""


# ------------------------------------------------------------------ the compiled transfer system

LINEAR_DRIVE_FIELDS = (
    ("n", "1"), ("dt", "s"), ("phi", "1"), ("gamma_v", "1"), ("gamma_w", "1"), ("c", "1"),
    ("blocks", "1", "Φ, Γ_v, Γ_w, C"),
)  # fmt: skip
"""The header of :func:`linear_drive_step`'s row (:class:`~hybridlab.contracts.Pack`): the
states ``n``, the sample, then where the blocks ``Φ``, ``Γ_v``, ``Γ_w`` and ``C`` of
:class:`DiscretePlant` start."""
P = offsets(LINEAR_DRIVE_FIELDS)

LINEAR_DRIVE_TRUTH: tuple[Channel, ...] = (
    Channel("cylinder_displacement", "m"),
    Channel("cylinder_velocity", "m/s"),
    Channel("cylinder_acceleration", "m/s^2"),
    Channel("feedback_force", "N"),
    Channel("fluid_force", "N"),
    Channel("load_cell_force", "N"),
)


@njit(cache=True)
def linear_drive_step(
    k: int, p: np.ndarray, s: np.ndarray, kind: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """One sample of :class:`LinearDriveRig` (see :class:`DiscretePlant`).

    The motion at the end of the sample follows from the held command alone (the fluid
    force does not move the servo-stiff drive, 004 below Eq. 22). The specimen sees the
    cylinder's mean acceleration over the sample, ``ā = (ẏ_{k+1} − ẏ_k)/T`` (the drive's
    acceleration peaks within each sample after every step of the held command; its mean
    carries the sample's impulse exactly). Its force is taken at both ends of the sample
    with that ``ā`` and their mean held into the force filter — a midpoint rule, without
    the half-sample lag of holding the end value. State: ``[x (n), scratch (n)]``.
    """
    n = int(p[P.n])
    dt = p[P.dt]
    phi, gv, gw, c = int(p[P.phi]), int(p[P.gamma_v]), int(p[P.gamma_w]), int(p[P.c])
    x = s[:n]
    xn = s[n : 2 * n]
    y0 = yd0 = 0.0
    c_y, c_yd = c + OUT.cylinder_displacement * n, c + OUT.cylinder_velocity * n
    c_ff, c_fi = c + OUT.feedback_force * n, c + OUT.inertial_force * n
    for j in range(n):
        y0 += p[c_y + j] * x[j]
        yd0 += p[c_yd + j] * x[j]
    # x⁺ = Γ_v v + Φ x, with Γ_v as linear_map's first block: the command's term first
    linear_map(p[gv : gv + n], p[phi : phi + n * n], command[0:1], x, xn)
    y = yd = 0.0
    for j in range(n):
        y += p[c_y + j] * xn[j]
        yd += p[c_yd + j] * xn[j]
    a_mean = (yd - yd0) / dt
    f_start = f_end = 0.0
    if kind >= 0:
        f_start = specimen_force(kind, sp, ss, y0, yd0, a_mean)
        specimen_commit(kind, sp, ss, y, yd, a_mean, dt)
        f_end = specimen_force(kind, sp, ss, y, yd, a_mean)
    f_mid = 0.5 * (f_start + f_end)
    ff = fi = 0.0
    for i in range(n):
        x[i] = xn[i] + p[gw + i] * f_mid
    for j in range(n):
        ff += p[c_ff + j] * x[j]
        fi += p[c_fi + j] * x[j]
    truth[0], truth[1], truth[2] = y, yd, a_mean
    truth[3], truth[4], truth[5] = ff, f_end, f_end + fi


def _state_size(rig: LinearDriveRig) -> int:
    """``[x (n), scratch (n)]``."""
    return 2 * rig.sampled.n_states


@transfer(
    "linear_drive",
    LINEAR_DRIVE_FIELDS,
    state_size=_state_size,
    step=linear_drive_step,
)
class LinearDriveRig:
    """The discrete plant of :class:`LinearDrivePlant` as the transfer system of a virtual lab.

    Command: the velocity command ``v_c`` (m/s), held over the sample. Truth (and, without
    sensors, measurement) at the end of the sample: the cylinder's displacement and
    velocity, its mean acceleration over the sample, the filtered feedback force ``F_f``
    (the controller's input), the fluid force ``F_w`` of the specimen and the load-cell
    force ``F_k = F_w + F_i``.

    Parameters
    ----------
    plant
        The continuous plant.
    dt
        Sample time (s) of the loop.
    """

    limit_kinds: ClassVar[dict[str, str]] = {
        "drive_stroke": "length",
        "drive_velocity": "velocity",
    }
    limit_presets: ClassVar[dict[str, dict[str, float]]] = {}
    controller_default: dict | None = None

    def __init__(self, plant: LinearDrivePlant, dt: float) -> None:
        self.plant = plant
        self.dt = dt
        self.sampled = plant.discrete(dt)
        self.command_channels = (Channel("velocity_command", "m/s"),)
        self.truth_channels = LINEAR_DRIVE_TRUTH

    @property
    def title(self) -> str:
        """What the transfer system is."""
        kind = "rigid" if self.plant.rig.rigid else "flexible"
        return f"linear drive with a {kind} rig"

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """Trip limits: ``drive_stroke`` (m) and ``drive_velocity`` (m/s)."""
        known = {
            "drive_stroke": ("cylinder_displacement", "mm", 1e3),
            "drive_velocity": ("cylinder_velocity", "mm/s", 1e3),
        }
        return named_limits(known, given)

    def parameters(self, batch: int) -> np.ndarray:
        """Packed ``[n, dt, Φ, Γ_v, Γ_w, C]`` for every member."""
        d = self.sampled
        header = LINEAR_DRIVE_FIELDS[:-1]  # every field but the blocks the header locates
        pack = Pack(tuple(spec[0] for spec in header), batch)
        pack.add("n", d.n_states)
        pack.add("dt", self.dt)
        pack.add("phi", d.phi, d.phi.shape)
        pack.add("gamma_v", d.gamma_v, d.gamma_v.shape)
        pack.add("gamma_w", d.gamma_w, d.gamma_w.shape)
        pack.add("c", d.c, d.c.shape)
        return pack.array()

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """The drive reports nothing."""
        return []
