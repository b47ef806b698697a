"""Magnetorheological (MR) damper models.

- :class:`GavinMRDamper` — the hyperbolic-tangent algebraic model of 000 §4.3.2
  Eq. (4.1) with the current-dependent yield level Eq. (4.3), its inverse Eq. (4.4) and
  the identified parameter sets Eq. (4.5) and Eq. (4.6).
- :class:`BinghamMRDamper` — the Bingham plastic model of 001 §2.1.1 Eq. (1).
- :class:`FrequencyDependentMRDamper` — 001 §2.1.2 Eq. (2)–(3): the Coulomb part follows
  the current through a first-order lag.

All forces are the damper's resisting force in N, positive in the direction of positive
stroke velocity (the force the loading device has to apply). Strokes are in m, stroke
velocities in m/s, currents in A; every signal carries the batch axis ``(B,)`` and every
parameter may be a float or a ``(B,)`` array.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hybridlab.devices.current_driver import (
    FirstOrderCurrentDriver,
    Param,
    as_parameter,
    check_batch,
    check_dt,
)
from hybridlab.devices.mr_specimens import (
    GAVIN_FIELDS,
    bingham_forces,
    gavin_forces,
    gavin_specimen_force,
)
from hybridlab.devices.samples import each_sample
from hybridlab.devices.specimen_kind import specimen
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.units import unit_factor

_KN = unit_factor("kN", "force")  # N per kN
_CM = unit_factor("cm", "length")  # m per cm
_KINE = unit_factor("kine", "velocity")  # m/s per kine
_KN_PER_CM = unit_factor("kN/cm", "stiffness")  # N/m per kN/cm
_KN_PER_KINE = unit_factor("kN/kine", "damping")  # N*s/m per kN/kine
_KN_S_PER_M = unit_factor("kN*s/m", "damping")  # N*s/m per kN*s/m


@specimen(
    "gavin",
    GAVIN_FIELDS,
    force=gavin_specimen_force,
)
class GavinMRDamper:
    """Hyperbolic-tangent algebraic MR damper model (Gavin et al.).

    000 §4.3.2 Eq. (4.1) with the yield level of Eq. (4.3):

    .. math::

        f(x, \\dot x, I) = (\\alpha I + \\beta)
        \\tanh\\left(\\frac{x}{d_0} + \\frac{\\dot x}{v_0}\\right) + k_0 x + c_0 \\dot x

    The model is memoryless: :meth:`force` is all there is (it runs the specimen's
    compiled kernel, :func:`~hybridlab.devices.mr_specimens.gavin_driven_force`, sample
    by sample), :meth:`reset` does nothing but check the batch size. The current is used
    as given (no clipping); keep it in ``[0, i_max]`` upstream (see :meth:`inverse_current`).

    Parameters
    ----------
    f0_a
        Slope :math:`\\alpha` of the yield level (N/A).
    f0_b
        Yield level at zero current :math:`\\beta` (N).
    d0
        Pre-yield stroke scale (m), > 0.
    v0
        Pre-yield velocity scale (m/s), > 0.
    k0
        Post-yield stiffness (N/m).
    c0
        Plastic viscosity (N·s/m).
    """

    def __init__(
        self,
        f0_a: ArrayLike,
        f0_b: ArrayLike,
        d0: ArrayLike,
        v0: ArrayLike,
        k0: ArrayLike,
        c0: ArrayLike,
    ) -> None:
        self.f0_a: Param = as_parameter(f0_a, "f0_a")
        self.f0_b: Param = as_parameter(f0_b, "f0_b")
        self.d0: Param = as_parameter(d0, "d0", positive=True)
        self.v0: Param = as_parameter(v0, "v0", positive=True)
        self.k0: Param = as_parameter(k0, "k0")
        self.c0: Param = as_parameter(c0, "c0")

    @classmethod
    def from_seed_units(
        cls,
        f0_a_kN_per_A: ArrayLike,
        f0_b_kN: ArrayLike,
        d0_cm: ArrayLike,
        v0_kine: ArrayLike,
        k0_kN_per_cm: ArrayLike,
        c0_kN_per_kine: ArrayLike,
    ) -> GavinMRDamper:
        """Build the model from parameters in the units of 000 Eq. (4.5)/(4.6).

        000 writes the model with the stroke in cm, the velocity in kine (cm/s) and the
        force in kN. The conversion to SI happens here: f0_a ×1e3 (kN/A → N/A), f0_b ×1e3
        (kN → N), d0 ×1e-2 (cm → m), v0 ×1e-2 (kine → m/s), k0 ×1e5 (kN/cm → N/m),
        c0 ×1e5 (kN/kine → N·s/m). The ratios x/d0 and v/v0 are unit-free, so the
        force in N equals 1e3 times the seed formula evaluated in cm, kine, kN.
        """
        return cls(
            f0_a=np.asarray(f0_a_kN_per_A, dtype=np.float64) * _KN,
            f0_b=np.asarray(f0_b_kN, dtype=np.float64) * _KN,
            d0=np.asarray(d0_cm, dtype=np.float64) * _CM,
            v0=np.asarray(v0_kine, dtype=np.float64) * _KINE,
            k0=np.asarray(k0_kN_per_cm, dtype=np.float64) * _KN_PER_CM,
            c0=np.asarray(c0_kN_per_kine, dtype=np.float64) * _KN_PER_KINE,
        )

    @classmethod
    def eq_4_5(cls) -> GavinMRDamper:
        """Parameters identified with the hydraulic actuator, 000 §4.3.2 Eq. (4.5).

        :math:`f_0 = 14.88 I + 0.7334` kN, :math:`d_0 = 0.9862` cm,
        :math:`v_0 = 0.7959` kine, :math:`k_0 = 0`, :math:`c_0 = 0.2648` kN/kine
        (converted to SI by :meth:`from_seed_units`).
        """
        return cls.from_seed_units(14.88, 0.7334, 0.9862, 0.7959, 0.0, 0.2648)

    @classmethod
    def eq_4_6(cls) -> GavinMRDamper:
        """Parameters identified with the inertia-force-driven loading system, 000 Eq. (4.6).

        At 0 A: :math:`f_0 = 1.1250` kN, :math:`d_0 = 0.2324` cm, :math:`v_0 = 1.3151`
        kine, :math:`k_0 = 0.0030` kN/cm, :math:`c_0 = 0.8738` kN/kine.

        Eq. (4.6) was identified at 0 A only and has no current term. So that the command
        current still acts, the slope :math:`\\alpha = 14.88` kN/A of Eq. (4.5) is used
        with :math:`\\beta = 1.1250` kN; at 0 A the model is exactly Eq. (4.6).
        """
        return cls.from_seed_units(14.88, 1.1250, 0.2324, 1.3151, 0.0030, 0.8738)

    def reset(self, batch: int) -> None:
        """Nothing to reset (memoryless); checks that (B,) parameters have length ``batch``."""
        check_batch(self._params(), batch, type(self).__name__)

    def _params(self) -> dict[str, Param]:
        return {
            "f0_a": self.f0_a,
            "f0_b": self.f0_b,
            "d0": self.d0,
            "v0": self.v0,
            "k0": self.k0,
            "c0": self.c0,
        }

    def yield_force(self, current: ArrayLike) -> NDArray[np.float64]:
        """Yield level :math:`f_0(I) = \\alpha I + \\beta` (N), 000 Eq. (4.3); ``current`` in A."""
        return np.asarray(self.f0_a * np.asarray(current, dtype=np.float64) + self.f0_b)

    def force(self, x: ArrayLike, v: ArrayLike, current: ArrayLike) -> NDArray[np.float64]:
        """Damper force, 000 Eq. (4.1) with (4.3).

        Parameters
        ----------
        x
            Stroke (m), ``(B,)``.
        v
            Stroke velocity (m/s), ``(B,)``.
        current
            Coil current (A), ``(B,)`` or a scalar.

        Returns
        -------
        numpy.ndarray
            Force (N), ``(B,)`` (the broadcast shape of the inputs and the parameters).
        """
        return each_sample(gavin_forces, list(self._params().values()), x, v, current)

    def inverse_current(
        self,
        force_desired: ArrayLike,
        x: ArrayLike,
        v: ArrayLike,
        i_max: ArrayLike,
        *,
        tanh_tol: float = 1e-6,
    ) -> NDArray[np.float64]:
        """Command current that makes the damper give ``force_desired``, 000 Eq. (4.4).

        .. math::

            I_c = \\frac{F_c - k_0 x - c_0 \\dot x}
            {\\alpha \\tanh\\left(\\frac{x}{d_0} + \\frac{\\dot x}{v_0}\\right)}
            - \\frac{\\beta}{\\alpha}, \\qquad \\text{clipped to } [0, i_{max}].

        A semi-active damper can only add force of the sign of
        :math:`\\tanh(\\cdot)` on top of its passive part :math:`k_0 x + c_0 \\dot x`.
        Where :math:`|\\tanh(\\cdot)| \\le` ``tanh_tol`` or the demanded controllable force
        :math:`F_c - k_0 x - c_0 \\dot x` is zero or of the opposite sign, the current is 0
        (clipped-optimal-like behaviour); where even the zero-current yield level
        :math:`\\beta` exceeds the demand, Eq. (4.4) is negative and is clipped to 0; where
        the demand exceeds the yield level at ``i_max``, the result is ``i_max``.

        Parameters
        ----------
        force_desired
            Desired force :math:`F_c` (N), ``(B,)``.
        x, v
            Stroke (m) and stroke velocity (m/s), ``(B,)``.
        i_max
            Largest allowed current (A), >= 0; float or ``(B,)``.
        tanh_tol
            Threshold below which :math:`|\\tanh(\\cdot)|` counts as zero.

        Returns
        -------
        numpy.ndarray
            Command current (A), ``(B,)``, in ``[0, i_max]``.

        Raises
        ------
        HybridlabError
            When :math:`\\alpha \\le 0` (the current has no or a reversed effect).
        """
        alpha = np.asarray(self.f0_a)
        if not np.all(alpha > 0.0):
            raise HybridlabError(
                f"{type(self).__name__}.inverse_current: f0_a must be > 0 (N/A) to invert "
                f"Eq. (4.4), got {self.f0_a!r}"
            )
        i_hi = np.asarray(as_parameter(i_max, "i_max", nonnegative=True))
        x = np.asarray(x, dtype=np.float64)
        v = np.asarray(v, dtype=np.float64)
        th = np.tanh(x / self.d0 + v / self.v0)
        demand = np.asarray(force_desired, dtype=np.float64) - self.k0 * x - self.c0 * v
        ok = (np.abs(th) > tanh_tol) & (demand * th > 0.0)
        denom = np.where(ok, alpha * th, 1.0)
        current = np.where(ok, demand / denom - self.f0_b / alpha, 0.0)
        return np.asarray(np.clip(current, 0.0, i_hi))

    def energy_dissipated(
        self, x: ArrayLike, v: ArrayLike, current: ArrayLike, dt: float
    ) -> NDArray[np.float64]:
        """Energy absorbed by the damper, :math:`E = \\int f\\,\\dot x\\,dt` (J), trapezoid rule.

        The quantity of 000 Table 4.3 ("energy absorbance").

        Parameters
        ----------
        x, v, current
            Stroke (m), stroke velocity (m/s) and current (A) histories sampled every
            ``dt``, time on the **last** axis: ``(T,)`` or ``(B, T)``; they broadcast
            against each other (e.g. ``x`` ``(T,)`` with ``current`` ``(B, 1)``).
        dt
            Sample time (s).

        Returns
        -------
        numpy.ndarray
            Energy (J), ``(B,)`` (``B = 1`` when neither the histories nor the
            parameters carry a batch axis).
        """
        step = check_dt(dt)
        xs, vs, cs = np.broadcast_arrays(
            np.asarray(x, dtype=np.float64),
            np.asarray(v, dtype=np.float64),
            np.asarray(current, dtype=np.float64),
        )
        if xs.ndim == 0 or xs.ndim > 2:
            raise HybridlabError(
                f"{type(self).__name__}.energy_dissipated: histories must be (T,) or (B, T),"
                f" got shape {xs.shape}"
            )
        # time first, batch last, so that (B,) parameters broadcast
        xt, vt, ct = (np.moveaxis(a, -1, 0).reshape(a.shape[-1], -1) for a in (xs, vs, cs))
        power = self.force(xt, vt, ct) * vt
        return np.asarray(np.trapezoid(power, dx=step, axis=0), dtype=np.float64)


def _sign(v: NDArray[np.float64], v_smooth: float) -> NDArray[np.float64]:
    """``sign(v)`` or, when ``v_smooth > 0``, ``tanh(v / v_smooth)``."""
    if v_smooth > 0.0:
        return np.tanh(v / v_smooth)
    return np.sign(v)


def _smooth(v_smooth: object) -> float:
    expected = "a non-negative velocity in m/s (0 = exact sign)"
    if isinstance(v_smooth, bool) or not isinstance(v_smooth, int | float | np.floating):
        raise ConfigError("v_smooth", v_smooth, expected)
    value = float(v_smooth)
    if not (math.isfinite(value) and value >= 0.0):
        raise ConfigError("v_smooth", v_smooth, expected)
    return value


class BinghamMRDamper:
    """Bingham plastic MR damper model, 001 §2.1.1 Eq. (1).

    .. math:: F = (c_2 I^2 + c_1 I + c_0)\\,\\operatorname{sign}(v) + c\\,v

    001 identifies :math:`c_2 = -0.226` kN/A², :math:`c_1 = 2.867` kN/A,
    :math:`c_0 = -0.203` kN, :math:`c = 2.11` kN·s/m (:meth:`seed_001`). Note that the
    printed polynomial is negative below about 0.0715 A (at 0 A the "friction" force
    acts along the motion); it is kept as printed.

    Parameters
    ----------
    c2
        Quadratic coefficient (N/A²).
    c1
        Linear coefficient (N/A).
    c0
        Constant term (N).
    c_visc
        Viscous coefficient (N·s/m).
    v_smooth
        When > 0, ``sign(v)`` is replaced by ``tanh(v / v_smooth)`` (m/s), which helps
        implicit integrators; 0 (default) is the exact sign.
    """

    def __init__(
        self,
        c2: ArrayLike,
        c1: ArrayLike,
        c0: ArrayLike,
        c_visc: ArrayLike,
        *,
        v_smooth: float = 0.0,
    ) -> None:
        self.c2: Param = as_parameter(c2, "c2")
        self.c1: Param = as_parameter(c1, "c1")
        self.c0: Param = as_parameter(c0, "c0")
        self.c_visc: Param = as_parameter(c_visc, "c_visc")
        self.v_smooth = _smooth(v_smooth)

    @classmethod
    def from_seed_units(
        cls,
        c2_kN_per_A2: ArrayLike,
        c1_kN_per_A: ArrayLike,
        c0_kN: ArrayLike,
        c_visc_kN_s_per_m: ArrayLike,
        *,
        v_smooth: float = 0.0,
    ) -> BinghamMRDamper:
        """Build from coefficients in kN/A², kN/A, kN and kN·s/m (001 Eq. (1)); ×1e3 to SI."""
        return cls(
            np.asarray(c2_kN_per_A2, dtype=np.float64) * _KN,
            np.asarray(c1_kN_per_A, dtype=np.float64) * _KN,
            np.asarray(c0_kN, dtype=np.float64) * _KN,
            np.asarray(c_visc_kN_s_per_m, dtype=np.float64) * _KN_S_PER_M,
            v_smooth=v_smooth,
        )

    @classmethod
    def seed_001(cls, *, v_smooth: float = 0.0) -> BinghamMRDamper:
        """001 Eq. (1): ``F = (-0.226 I² + 2.867 I - 0.203) sign(v) + 2.11 v`` (kN, m/s, A)."""
        return cls.from_seed_units(-0.226, 2.867, -0.203, 2.11, v_smooth=v_smooth)

    def reset(self, batch: int) -> None:
        """Nothing to reset (memoryless); checks that (B,) parameters have length ``batch``."""
        check_batch(
            {"c2": self.c2, "c1": self.c1, "c0": self.c0, "c_visc": self.c_visc},
            batch,
            type(self).__name__,
        )

    def coulomb_force(self, current: ArrayLike) -> NDArray[np.float64]:
        """Coulomb (yield) level :math:`c_2 I^2 + c_1 I + c_0` (N); ``current`` in A."""
        i = np.asarray(current, dtype=np.float64)
        return np.asarray((self.c2 * i + self.c1) * i + self.c0)

    def force(self, x: ArrayLike, v: ArrayLike, current: ArrayLike) -> NDArray[np.float64]:
        """Damper force, 001 Eq. (1).

        Parameters
        ----------
        x
            Stroke (m), ``(B,)``; not used by the model (kept for the common interface).
        v
            Stroke velocity (m/s), ``(B,)``.
        current
            Coil current (A), ``(B,)`` or a scalar.

        Returns
        -------
        numpy.ndarray
            Force (N), ``(B,)``.
        """
        row = (self.c2, self.c1, self.c0, self.c_visc, 0.0, self.v_smooth)  # no clamp
        return each_sample(bingham_forces, row, x, v, current)


class FrequencyDependentMRDamper:
    """MR damper whose Coulomb force lags the current, 001 §2.1.2 Eq. (2)–(3).

    .. math::

        F = \\mathcal{L}^{-1}\\left[H(s)\\,I(s)\\right]\\operatorname{sign}(v) + c\\,v,
        \\qquad H(s) = \\frac{K\\,\\omega_c}{s + \\omega_c}

    with :math:`K = 1.7` kN/A, :math:`\\omega_c = 2\\pi \\cdot 19.35` rad/s and
    :math:`c = 2.11` kN·s/m in 001 (:meth:`seed_001`).

    001 Eq. (3) as printed adds the filtered current and the viscous force without
    ``sign(v)``. The filtered term is, by the text of 001 §2.1.2, the Coulomb friction
    force of the Bingham model Eq. (1), which opposes the motion; it is therefore
    multiplied by ``sign(v)`` here (the current-to-friction-level lag times the
    direction of motion).

    The lag is discretised exactly for a current held over each sample (ZOH), see
    :class:`~hybridlab.devices.current_driver.FirstOrderCurrentDriver`; :meth:`step`
    returns the force at the present sample and then advances the lag state.

    Parameters
    ----------
    dt
        Sample time (s).
    gain
        Static gain :math:`K` from current to Coulomb force (N/A).
    corner_hz
        Corner frequency :math:`\\omega_c / 2\\pi` (Hz).
    c_visc
        Viscous coefficient :math:`c` (N·s/m).
    v_smooth
        When > 0, ``sign(v)`` is replaced by ``tanh(v / v_smooth)`` (m/s).
    """

    def __init__(
        self,
        dt: float,
        gain: ArrayLike,
        corner_hz: ArrayLike,
        c_visc: ArrayLike,
        *,
        v_smooth: float = 0.0,
    ) -> None:
        self.dt = check_dt(dt)
        self.gain: Param = as_parameter(gain, "gain")
        self.corner_hz: Param = as_parameter(corner_hz, "corner_hz", positive=True)
        self.c_visc: Param = as_parameter(c_visc, "c_visc")
        self.v_smooth = _smooth(v_smooth)
        self._lag = FirstOrderCurrentDriver(
            self.dt, 2.0 * np.pi * np.asarray(self.corner_hz, dtype=np.float64)
        )

    @classmethod
    def seed_001(cls, dt: float, *, v_smooth: float = 0.0) -> FrequencyDependentMRDamper:
        """001 Eq. (2)–(3): K = 1.7 kN/A, corner 19.35 Hz, c = 2.11 kN·s/m (in SI)."""
        return cls(dt, 1.7 * _KN, 19.35, 2.11 * _KN_S_PER_M, v_smooth=v_smooth)

    def reset(self, batch: int) -> None:
        """Zero the lag state (no current, no Coulomb force) for ``batch`` runs."""
        check_batch(
            {"gain": self.gain, "corner_hz": self.corner_hz, "c_visc": self.c_visc},
            batch,
            type(self).__name__,
        )
        self._lag.reset(batch)

    def step(self, x: ArrayLike, v: ArrayLike, current: ArrayLike) -> NDArray[np.float64]:
        """Force at the present sample, then advance the lag by one ``dt``.

        Parameters
        ----------
        x
            Stroke (m), ``(B,)``; not used by the model (kept for the common interface).
        v
            Stroke velocity (m/s), ``(B,)``.
        current
            Command current (A), ``(B,)`` or a scalar, held over the coming sample.

        Returns
        -------
        numpy.ndarray
            Force (N), ``(B,)``.
        """
        v = np.asarray(v, dtype=np.float64)
        effective = self._lag.step(current)
        return np.asarray(self.gain * effective * _sign(v, self.v_smooth) + self.c_visc * v)

    def frequency_response(self, f_hz: ArrayLike, *, discrete: bool = False) -> NDArray:
        """Complex gain of the current-to-Coulomb-force lag :math:`H(j\\omega)` (N/A).

        ``discrete=True`` gives the ZOH model used by :meth:`step`. ``f_hz`` in Hz,
        broadcast against the parameters.
        """
        return self.gain * self._lag.frequency_response(f_hz, discrete=discrete)
