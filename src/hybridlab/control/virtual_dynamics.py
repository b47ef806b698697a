"""The loop-shaping controller of force-feedback "virtual dynamics", 004 §Controller design.

The measured force drives a simulated mass–spring–damper and the drive moves the cylinder
accordingly. With the controller ``C`` from the filtered feedback force ``F_f`` to the
velocity command ``v_c``, and the plant of :mod:`hybridlab.plants.linear_drive`, the
closed loop from the fluid force ``F_w`` to the position is (004 Eq. 22, rigid rig,
``P_d = y/v_c``, ``H`` the force filter)::

    y/F_w = P_d C H / (1 + P_d C H M_c s²)

Setting it equal to the desired system ``S = 1/(M s² + B s + K)`` (004 Eq. 23–25) with an
ideal drive ``P_d = 1/s`` gives Eq. (27), ``C = s H⁻¹/((M − M_c) s² + B s + K)``: the force
filter inverted, the simulated mass reduced by the cylinder's own mass (the inertia
correction) and a zero at ``s = 0`` that cancels the drive's integrator. Two second-order
roll-offs ``r_i(s) = s²/ω_i² + 2ζ_i s/ω_i + 1`` (Eq. 28) make it proper (Eq. 29)::

    C(s) = (f_0 s⁴ + f_1 s³ + f_2 s² + f_3 s) / ((M s² + B s + K) r_1(s) r_2(s) − M_c s²)

and the lead of Eq. (32) multiplies it by ``(s + W)/W``, which for ``W = 1/τ`` takes the
delay's phase out at low frequency. Eq. (32) as printed claims numerator and denominator of
the same order; they are not — the lead raises the numerator to degree 5 against 6
(relative degree 1), which is still proper.

**Discretisation.** The controller is mapped by Tustin's rule pole by pole and zero by
zero (``z = (1 + sT/2)/(1 − sT/2)``), which sends the zero at ``s = 0`` to ``z = 1``
exactly; it is then run as a difference ``v_k = u_k − u_{k−1}`` after the rest
``u = C(z) z/(z − 1) F`` in state space, so that the cancellation of the drive's
integrator (a pole at exactly ``z = 1`` of the sampled plant) is exact in the loop too.
:func:`discrete_closed_loop` builds the sampled loop from the very matrices the compiled
step uses.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.optimize as opt
import scipy.signal as sig
from numba import njit

from hybridlab.contracts import Pack
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.integrators.linear_map import linear_map
from hybridlab.plants.linear_drive import (
    OUT,
    OUTPUTS,
    DiscretePlant,
    LinearDrivePlant,
    butterworth_coefficients,
)

WATER_DENSITY = 1000.0
"""ρ of water (kg/m³)."""


@dataclass(frozen=True)
class DesiredSystem:
    """The simulated mass–spring–damper ``y/F_w = 1/(M s² + B s + K)`` (SI).

    Parameters
    ----------
    mass, damping, stiffness
        ``M`` (kg), ``B`` (N·s/m), ``K`` (N/m).
    """

    mass: float
    damping: float
    stiffness: float

    @classmethod
    def from_viv(
        cls, mass_ratio: float, damping_ratio: float, natural_frequency: float,
        volume: float, density: float = WATER_DENSITY,
    ) -> DesiredSystem:  # fmt: skip
        """004 Eq. (23): ``y/F_w = (1/(ρ∀m*))/(s² + 2ζω_n s + ω_n²)``.

        Parameters
        ----------
        mass_ratio
            ``m*`` (–), the simulated mass over the displaced water mass ``ρ∀``.
        damping_ratio
            ``ζ`` (–), the commanded damping ratio.
        natural_frequency
            ``ω_n`` (rad/s) in air (without added mass).
        volume
            Displaced volume ``∀`` (m³).
        density
            Fluid density ``ρ`` (kg/m³).
        """
        for name, value in (
            ("mass_ratio", mass_ratio),
            ("natural_frequency", natural_frequency),
            ("volume", volume),
            ("density", density),
        ):
            if not value > 0.0:
                raise ConfigError(name, value, "a positive value")
        m = mass_ratio * density * volume
        return cls(m, 2.0 * damping_ratio * natural_frequency * m, natural_frequency**2 * m)

    @property
    def natural_frequency(self) -> float:
        """``ω_n = √(K/M)`` (rad/s)."""
        return float(np.sqrt(self.stiffness / self.mass))

    @property
    def damping_ratio(self) -> float:
        """``ζ = B/(2Mω_n)`` (–)."""
        return self.damping / (2.0 * self.mass * self.natural_frequency)

    def response(self, omega: np.ndarray) -> np.ndarray:
        """``y/F_w`` at ``jω`` (m/N)."""
        s = 1j * np.asarray(omega, dtype=float)
        return 1.0 / (self.mass * s**2 + self.damping * s + self.stiffness)

    def with_damping_ratio(self, damping_ratio: float) -> DesiredSystem:
        """The same mass and stiffness with another damping ratio."""
        return DesiredSystem(
            self.mass, 2.0 * damping_ratio * self.natural_frequency * self.mass, self.stiffness
        )


@dataclass(frozen=True)
class RollOff:
    """A roll-off ``r(s) = s²/ω_r² + 2ζ_r s/ω_r + 1`` of 004 Eq. (28).

    Parameters
    ----------
    frequency
        ``ω_r`` (rad/s). 004 prints "100 and 200 Hz"; read as rad/s the damping error would
        be 2.6 times larger than its Fig. 7, so the reference set takes 2π·100 and
        2π·200 rad/s.
    damping
        ``ζ_r`` (–).
    """

    frequency: float
    damping: float

    def polynomial(self) -> np.ndarray:
        """Coefficients in ``s``, highest power first."""
        w = self.frequency
        return np.array([1.0 / w**2, 2.0 * self.damping / w, 1.0])

    @property
    def lag(self) -> float:
        """Low-frequency time lag of ``1/r(s)``: ``2ζ_r/ω_r`` (s)."""
        return 2.0 * self.damping / self.frequency


REFERENCE_ROLL_OFFS = (RollOff(2 * np.pi * 100, 0.5), RollOff(2 * np.pi * 200, 0.3))
"""004 §Controller design: roll-offs at 2π·100 and 2π·200 rad/s, damping 0.5 and 0.3."""


@dataclass(frozen=True)
class LoopShapingDesign:
    """The continuous controller of 004 Eq. (29), or Eq. (32) with ``lead``.

    Parameters
    ----------
    desired
        The simulated system ``M, B, K``.
    filter_frequency
        ``ω_f`` (rad/s) of the force filter the controller inverts (Eq. 20).
    inertia_mass
        ``M_c`` (kg) of the inertia correction: the cylinder mass as the controller knows it.
    roll_offs
        The roll-offs ``r_i`` of Eq. (28).
    lead
        ``W`` (rad/s) of Eq. (32), or ``None`` for Eq. (29).
    """

    desired: DesiredSystem
    filter_frequency: float
    inertia_mass: float
    roll_offs: tuple[RollOff, ...] = REFERENCE_ROLL_OFFS
    lead: float | None = None

    def __post_init__(self) -> None:
        if not self.inertia_mass >= 0.0:
            raise ConfigError("inertia_mass", self.inertia_mass, "a mass of 0 kg or more")
        if self.lead is not None and not self.lead > 0.0:
            raise ConfigError("lead", self.lead, "a positive lead frequency W (rad/s)")
        for r in self.roll_offs:
            if not (r.frequency > 0.0 and r.damping > 0.0):
                raise ConfigError("roll_off", r, "a positive frequency and damping")

    def polynomials(self) -> tuple[np.ndarray, np.ndarray]:
        """Numerator and denominator of ``C(s)`` (m/s per N), highest power first."""
        d = self.desired
        num = np.polymul(butterworth_coefficients(self.filter_frequency), [1.0, 0.0])
        if self.lead is not None:
            num = np.polymul(num, [1.0 / self.lead, 1.0])
        den = np.array([d.mass, d.damping, d.stiffness])
        for r in self.roll_offs:
            den = np.polymul(den, r.polynomial())
        den = np.polysub(den, [self.inertia_mass, 0.0, 0.0])
        return num, den

    def zpk(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Zeros (with the one at ``s = 0`` exact), poles and gain of ``C(s)``."""
        num, den = self.polynomials()
        zeros = np.roots(butterworth_coefficients(self.filter_frequency)).astype(complex)
        if self.lead is not None:
            zeros = np.append(zeros, -self.lead)
        zeros = np.append(zeros, 0.0)
        return zeros, np.roots(den).astype(complex), float(num[0] / den[0])

    def state_space(self) -> tuple[np.ndarray, ...]:
        """Continuous ``(A, B, C, D)`` of ``C(s)``."""
        return sig.tf2ss(*self.polynomials())

    def response(self, omega: np.ndarray) -> np.ndarray:
        """``C(jω)`` (m/s per N)."""
        num, den = self.polynomials()
        s = 1j * np.asarray(omega, dtype=float)
        return np.polyval(num, s) / np.polyval(den, s)


@dataclass(frozen=True)
class VirtualDynamicsController:
    """The loop-shaping controller discretised by Tustin's rule at ``dt`` (module docstring).

    ``v_k = u_k − u_{k−1}``, ``u = C_rest(z) F_f`` with ``C_rest = C(z) z/(z − 1)`` in state
    space; ``C(z)`` has its zero at ``z = 1`` exactly.

    Parameters
    ----------
    design
        The continuous design.
    dt
        Sample time (s).
    """

    design: LoopShapingDesign
    dt: float

    def __post_init__(self) -> None:
        if not self.dt > 0.0:
            raise ConfigError("dt", self.dt, "a positive sample time")

    def zpk(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Tustin zeros, poles and gain of ``C(z)``; one zero is exactly ``1``."""
        z, p, k = self.design.zpk()
        zd, pd, kd = sig.bilinear_zpk(z, p, k, 1.0 / self.dt)
        return zd, pd, float(np.real(kd))

    def rest_state_space(self) -> tuple[np.ndarray, ...]:
        """``(A, B, C, D)`` of ``C_rest(z) = C(z) z/(z − 1)``."""
        zd, pd, kd = self.zpk()
        at_one = np.flatnonzero(zd == 1.0)
        if at_one.size != 1:
            raise HybridlabError("the controller's zero at s = 0 did not map to z = 1")
        zeros = np.append(np.delete(zd, at_one[0]), 0.0)
        a, b, c, d = sig.zpk2ss(zeros, pd, kd)
        return (np.real(a), np.real(b), np.real(c), np.real(d))

    def response(self, omega: np.ndarray) -> np.ndarray:
        """``C(e^{jωT})`` from the matrices the compiled step uses."""
        a, b, c, d = self.rest_state_space()
        z = np.exp(1j * np.asarray(omega, dtype=float) * self.dt)
        eye = np.eye(a.shape[0])
        rest = np.array([(c @ np.linalg.solve(zi * eye - a, b))[0, 0] + d[0, 0] for zi in z])
        return rest * (1.0 - 1.0 / z)

    @property
    def state_size(self) -> int:
        """State of :func:`virtual_dynamics_step`: the rest's ``x`` (``n``), ``u_{k−1}``,
        the force held over the tick and the next ``x`` (``n``)."""
        return 2 * self.rest_state_space()[0].shape[0] + 2

    def parameters(self, batch: int) -> np.ndarray:
        """Packed ``[n, A, B, C, D]`` of the rest for :func:`virtual_dynamics_step`."""
        a, b, c, d = self.rest_state_space()
        n = a.shape[0]
        pack = Pack(("n", "a", "b", "c", "d"), batch)
        pack.add("n", n)
        pack.add("a", a, (n, n))
        pack.add("b", b[:, 0], (n,))
        pack.add("c", c[0], (n,))
        pack.add("d", d[0, 0])
        return pack.array()


@njit(cache=True)
def virtual_dynamics_step(p: np.ndarray, s: np.ndarray, force: float) -> float:
    """One tick of :class:`VirtualDynamicsController`: the velocity command (m/s) for the
    feedback force ``force`` (N). State ``[x (n), u_{k−1}, force, x⁺ (n)]``."""
    n = int(p[0])
    a, b, c = int(p[1]), int(p[2]), int(p[3])
    u = p[4] * force
    for j in range(n):
        u += p[c + j] * s[j]
    s[n + 1] = force
    ahead = s[n + 2 : 2 * n + 2]
    # x⁺ = B f + A x, with B as linear_map's first block: the force's term first
    linear_map(p[b : b + n], p[a : a + n * n], s[n + 1 : n + 2], s[:n], ahead)
    s[:n] = ahead
    v = u - s[n]
    s[n] = u
    return v


# --------------------------------------------------------------------------- the closed loop


@dataclass(frozen=True)
class DiscreteLoop:
    """The sampled force-feedback loop ``x_{k+1} = A x_k + B F̄_k``, outputs ``C x_k``.

    State ``[plant (n), controller rest (n_c), u_{k−1}]``; input the force at mid-sample
    (fluid or software force); outputs :data:`~hybridlab.plants.linear_drive.OUTPUTS` and
    the velocity command.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    dt: float

    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A`` (``z``)."""
        return np.linalg.eigvals(self.a)

    def response(self, omega: np.ndarray, output: int = OUT.cylinder_displacement) -> np.ndarray:
        """Output ``output`` per mid-sample force at ``z = e^{jωT}``."""
        omega = np.asarray(omega, dtype=float)
        eye = np.eye(self.a.shape[0])
        z = np.exp(1j * omega * self.dt)
        h = np.array(
            [(self.c[output] @ np.linalg.solve(zi * eye - self.a, self.b))[0] for zi in z]
        )
        return h * np.exp(0.5j * omega * self.dt)


def discrete_closed_loop(
    plant: DiscretePlant, controller: VirtualDynamicsController
) -> DiscreteLoop:
    """The loop of the compiled method: ``v_k = u_k − u_{k−1}``, ``u = C_rest F_f(t_k)``."""
    ac, bc, cc, dc = controller.rest_state_space()
    n, nc = plant.n_states, ac.shape[0]
    cf = plant.c[OUT.feedback_force]
    gv, gw = plant.gamma_v, plant.gamma_w
    a = np.zeros((n + nc + 1, n + nc + 1))
    a[:n, :n] = plant.phi + dc[0, 0] * np.outer(gv, cf)
    a[:n, n : n + nc] = np.outer(gv, cc[0])
    a[:n, -1] = -gv
    a[n : n + nc, :n] = np.outer(bc[:, 0], cf)
    a[n : n + nc, n : n + nc] = ac
    a[-1, :n] = dc[0, 0] * cf
    a[-1, n : n + nc] = cc[0]
    b = np.zeros((n + nc + 1, 1))
    b[:n, 0] = gw
    c = np.zeros((len(OUTPUTS) + 1, n + nc + 1))
    c[: len(OUTPUTS), :n] = plant.c
    c[-1] = a[-1] - np.eye(n + nc + 1)[-1]  # v_k = u_k − u_{k−1}
    return DiscreteLoop(a, b, c, plant.dt)


def continuous_response(
    plant: LinearDrivePlant, design: LoopShapingDesign, omega: np.ndarray
) -> np.ndarray:
    """``y/F_w`` of the continuous loop (004 Eq. 22) at ``jω`` (m/N)."""
    a, b, c, _ = plant.closed_loop(design.state_space())
    eye = np.eye(a.shape[0])
    s = 1j * np.asarray(omega, dtype=float)
    return np.array(
        [(c[OUT.cylinder_displacement] @ np.linalg.solve(si * eye - a, b))[0] for si in s]
    )


def achieved_natural_frequency(
    response: Callable[[np.ndarray], np.ndarray], omega_n: float, span: float = 0.3
) -> float:
    """The frequency where ``Re(F/y) = 0`` (rad/s): the achieved natural frequency.

    Parameters
    ----------
    response
        ``response(ω) -> y/F`` (a callable over an array of frequencies).
    omega_n
        The desired natural frequency; the root is sought within ``(1 ± span) ω_n``.
    """

    def re_inverse(w: float) -> float:
        return float(np.real(1.0 / response(np.array([w]))[0]))

    return float(opt.brentq(re_inverse, omega_n * (1 - span), omega_n * (1 + span), xtol=1e-12))


def achieved_damping(
    response: np.ndarray, omega: np.ndarray, desired: DesiredSystem
) -> np.ndarray:
    """The damping ratio the loop achieves at each ``ω``: 004 Eq. (7), energy form.

    With ``y = y_0 sin ωt`` and ``F = F_0 sin(ωt + φ)`` the energy the force puts in per
    cycle, ``π F_0 y_0 sin φ``, is dissipated by a damper ``B_s = F_0 sin φ/(ω y_0)``, so
    ``ζ_s = F_0 sin φ/(2 y_0 ω ω_n M) = Im(F/y)/(2 ω ω_n M)``.
    """
    omega = np.asarray(omega, dtype=float)
    return np.imag(1.0 / response) / (2.0 * omega * desired.natural_frequency * desired.mass)


def modified_frequency(omega: np.ndarray, omega_n: float) -> np.ndarray:
    """``ω_mod = ω_n (1 − (ω/ω_n)²)`` (rad/s), 004 Eq. (31)."""
    return omega_n * (1.0 - (np.asarray(omega, dtype=float) / omega_n) ** 2)


def damping_error_line(
    plant: LinearDrivePlant,
    design: LoopShapingDesign,
    dt: float,
    span: tuple[float, float] = (0.4, 1.6),
    points: int = 25,
) -> tuple[float, float]:
    """Slope ``a`` (s) and intercept ``b`` (–) of ``ζ_s − ζ_c ≈ a ω_mod + b`` (004 Eq. 31).

    ``ζ_s`` is the damping the sampled loop achieves (:func:`achieved_damping`) at
    ``points`` frequencies over ``span`` times ``ω_n`` (2–8 rad/s for ``ω_n = 5 rad/s``),
    as 004's frequency-response tests measure it.
    """
    wn = design.desired.natural_frequency
    omega = np.linspace(span[0] * wn, span[1] * wn, points)
    loop = discrete_closed_loop(plant.discrete(dt), VirtualDynamicsController(design, dt))
    zeta = achieved_damping(loop.response(omega), omega, design.desired)
    a, b = np.polyfit(modified_frequency(omega, wn), zeta - design.desired.damping_ratio, 1)
    return float(a), float(b)


# ------------------------------------------------------------------ the loop's timing at run time


@dataclass(frozen=True)
class LoopTiming:
    """Whether a real-time run kept the timing the controller was discretised for.

    Attributes
    ----------
    dt
        The sample time of the design (s).
    late_ticks
        Ticks that started more than ``tolerance · dt`` after their deadline.
    overruns
        Ticks whose computation took longer than ``dt``.
    worst_lateness
        The largest lateness (s).
    """

    dt: float
    ticks: int
    late_ticks: int
    overruns: int
    worst_lateness: float

    @property
    def ok(self) -> bool:
        """No late tick and no overrun."""
        return self.late_ticks == 0 and self.overruns == 0

    @property
    def message(self) -> str:
        """One line for the user."""
        if self.ok:
            return f"loop timing kept: {self.ticks} ticks at {self.dt * 1e3:g} ms"
        return (
            f"loop timing broken: {self.late_ticks} of {self.ticks} ticks late, "
            f"{self.overruns} overruns, worst lateness {self.worst_lateness * 1e6:.0f} µs at "
            f"{self.dt * 1e3:g} ms — the controller's Tustin map assumes a fixed sample time"
        )


def check_loop_timing(
    lateness: np.ndarray, compute: np.ndarray, dt: float, tolerance: float = 0.25
) -> LoopTiming:
    """Check a real-time run's per-tick lateness and compute time (s) against ``dt``.

    The controller's Tustin map and the drive's Padé delay are built for a fixed sample
    time (004 §Controller design: "care was taken to assure correct timing of the control
    loop"): a tick that starts late shifts the command by a fraction of a sample, which the
    loop sees as extra lag, hence extra damping (004 Eq. 31).
    """
    lateness = np.asarray(lateness, dtype=float)
    compute = np.asarray(compute, dtype=float)
    if not dt > 0.0:
        raise ConfigError("dt", dt, "a positive sample time")
    if not 0.0 < tolerance < 1.0:
        raise ConfigError("tolerance", tolerance, "a fraction of a sample in (0, 1)")
    return LoopTiming(
        dt=dt,
        ticks=int(lateness.size),
        late_ticks=int(np.count_nonzero(lateness > tolerance * dt)),
        overruns=int(np.count_nonzero(compute > dt)),
        worst_lateness=float(lateness.max()) if lateness.size else 0.0,
    )
