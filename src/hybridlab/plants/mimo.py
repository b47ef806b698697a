"""A multi-input, multi-output transfer system: coupled actuators as one state-space plant.

``n`` actuators whose displacements respond to all ``n`` commands through one linear plant
(the actuators share a specimen and a coupler, so each one's motion loads the others)::

    ż = A z + B u,     y = C z + D u          (u, y in m)

stepped by the classical fourth-order Runge–Kutta scheme with the command held over the
sample (MATLAB's fixed-step ``ode4``). For a linear plant and a held command RK4 is one
linear map, computed once::

    z⁺ = Φ z + Γ u,   Φ = Σ_{j=0}^{4} (hA)ʲ/j!,   Γ = h Σ_{j=0}^{3} (hA)ʲ/(j+1)! B.

Each actuator channel ``i`` has its own displacement sensor (an LVDT) with additive white
noise ``σ_i N(0, 1)`` from its own counter-based sequence ``seed_i``
(:func:`hybridlab.plants.sensors.standard_normal`, draw ``k + 1`` for the reading at
``t_{k+1}``): two channels given the same seed read the same noise. The truth channels are
``actuator_displacement_i`` (exact), ``measured_displacement_i`` (the sensor's reading,
what a method uses) and ``command_voltage_i``, the servo-valve drive the command needs,
``V_i = u_i · volts_per_metre_i + volts_offset_i`` (V), for the realisability check.

:func:`marths_plant` builds the maRTHS benchmark's 2 × 2 plant
(``../shared/benchmarks/marths.md`` "Control plant").
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import ClassVar

import numpy as np
from numba import njit

from hybridlab.contracts import Channel, Event, Limit
from hybridlab.errors import ConfigError
from hybridlab.integrators.linear_map import linear_map
from hybridlab.parts import offsets
from hybridlab.plants.sensors import standard_normal
from hybridlab.plants.transfer_kind import transfer

TWO_PI = 2.0 * math.pi
MARTHS_PAIR = TWO_PI * (-50.0 + 63.0j)
"""The plant's complex pole ``p = 2π(−50 + 63j)`` (rad/s), with its conjugate."""
MARTHS_NOISE_POWER = 1.5e-7
"""The benchmark's noise *power* (mm²·s): ``σ = √(power/dt)`` mm (0.0124 mm at 1024 Hz)."""
MARTHS_VOLTAGE = ((7.4921, 7.3907), (0.0092, -0.0059), (1.053, 1.055))
"""``(g, c, cg)`` per actuator of ``V_i = u_i/cg_i/g_i − c_i/g_i`` (u in mm, V in V)."""
MARTHS_VOLTAGE_LIMIT = 3.8
"""The benchmark's command-voltage bound (V), checked after the run."""


def zpk_response(
    zeros: Sequence[complex], poles: Sequence[complex], gain: float, s: np.ndarray
) -> np.ndarray:
    """``k Π(s − z)/Π(s − p)`` at the complex frequencies ``s`` (rad/s)."""
    num = np.ones_like(s, dtype=np.complex128) * gain
    for z in zeros:
        num = num * (s - z)
    for p in poles:
        num = num / (s - p)
    return num


def _companion(poles: Sequence[complex]) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b)`` of the controllable companion form with characteristic roots ``poles``."""
    den = np.real(np.poly(poles))
    n = len(poles)
    a = np.zeros((n, n))
    a[0, :] = -den[1:]
    a[1:, :-1] = np.eye(n - 1)
    b = np.zeros(n)
    b[0] = 1.0
    return a, b


def _numerator_row(zeros: Sequence[complex], gain: float, n: int) -> np.ndarray:
    """``c`` of the companion form for the numerator ``k Π(s − z)`` (degree < n)."""
    num = gain * np.real(np.poly(zeros)) if len(zeros) else np.array([gain])
    return np.concatenate((np.zeros(n - num.size), num))


MIMO_FIELDS = (
    ("channels", "1"),
    ("states", "1"),
    ("blocks", "1", "Φ, Γ, C, D, noise, seeds, volts per unit, offsets"),
)
"""The row of :func:`mimo_step`: ``n`` channels, ``n_z`` states, then the block
``[Φ, Γ, C, D, σ, seeds, V/m, V offset]``, each matrix row by row."""
P = offsets(MIMO_FIELDS)


@njit(cache=True)
def mimo_step(
    k: int, p: np.ndarray, s: np.ndarray, specimen: int, sp: np.ndarray, ss: np.ndarray,
    command: np.ndarray, truth: np.ndarray,
) -> None:  # fmt: skip
    """One sample of the plant (module docstring): ``z⁺ = Φ z + Γ u``, ``y = C z⁺ + D u``, the
    sensor readings ``y_i + σ_i N_i(k + 1)`` and the drive voltages of ``u``; the plant
    holds its specimen in its matrices, so ``specimen`` is not loaded."""
    n, nz = int(p[P.channels]), int(p[P.states])
    phi = P.blocks
    gam = phi + nz * nz
    cc = gam + nz * n
    dd = cc + n * nz
    sig = dd + n * n
    seeds = sig + n
    vpm = seeds + n
    voff = vpm + n
    z = s[:nz]
    zc = s[nz : 2 * nz]
    zc[:] = z
    linear_map(p[phi:gam], p[gam:cc], zc, command, z)
    for i in range(n):
        y = 0.0
        for j in range(nz):
            y += p[cc + i * nz + j] * z[j]
        for j in range(n):
            y += p[dd + i * n + j] * command[j]
        truth[i] = y
        noise = p[sig + i]
        truth[n + i] = y + (
            noise * standard_normal(int(p[seeds + i]), k + 1) if noise > 0 else 0.0
        )
        truth[2 * n + i] = command[i] * p[vpm + i] + p[voff + i]


def _state_size(plant: MimoPlant) -> int:
    """``z`` and its copy of the previous sample (at least one value)."""
    return max(2 * plant.a.shape[0], 1)


@transfer("mimo", MIMO_FIELDS, state_size=_state_size, step=mimo_step)
class MimoPlant:
    """The state-space plant of the module docstring.

    Parameters
    ----------
    a, b, c
        ``A`` (n_z × n_z, 1/s), ``B`` (n_z × n), ``C`` (n × n_z): n actuators.
    d
        ``D`` (n × n), the feedthrough; default none. ``n_z = 0`` with ``D = I`` is the
        ideal transfer system ``y_{k+1} = u_k``.
    dt
        Sample time (s).
    noise
        ``σ_i`` per channel (m), 0 for none.
    seeds
        Seed of each channel's noise sequence.
    volts_per_metre, volts_offset
        The command-voltage map per channel (V/m, V).
    title
        What the plant is.
    """

    limit_kinds: ClassVar[dict[str, str]] = {
        "actuator_stroke": "length",
        "command_voltage": "voltage",
    }
    limit_presets: ClassVar[dict[str, dict[str, float]]] = {
        "marths": {"command_voltage": MARTHS_VOLTAGE_LIMIT}
    }
    controller_default: dict | None = None

    def __init__(
        self,
        a: np.ndarray,
        b: np.ndarray,
        c: np.ndarray,
        dt: float,
        d: np.ndarray | None = None,
        noise: Sequence[float] = (),
        seeds: Sequence[int] = (),
        volts_per_metre: Sequence[float] = (),
        volts_offset: Sequence[float] = (),
        title: str = "MIMO state-space plant",
    ) -> None:
        self.a = np.array(a, dtype=float)
        nz = self.a.shape[0] if self.a.size else 0
        self.a = self.a.reshape((nz, nz))
        if nz:
            n = np.shape(b)[1]
        elif d is not None:
            n = np.shape(d)[0]
        else:
            raise ConfigError("lab.d", None, "a feedthrough D (n × n) for a plant without states")
        self.b = np.array(b, dtype=float).reshape((nz, n))
        self.c = np.array(c, dtype=float).reshape((n, nz))
        self.d = np.zeros((n, n)) if d is None else np.array(d, dtype=float)
        if self.a.shape != (nz, nz) or self.b.shape[0] != nz or self.c.shape[1] != nz:
            raise ConfigError("lab", self.a.shape, "A (n_z × n_z), B (n_z × n), C (n × n_z)")
        if self.c.shape[0] != n or self.d.shape != (n, n):
            raise ConfigError("lab", self.c.shape, f"{n} outputs, one per actuator command")
        self.n = n
        self.dt = dt
        self.noise = np.array(noise if len(noise) else [0.0] * n, dtype=float)
        self.seeds = np.array(seeds if len(seeds) else list(range(n)), dtype=float)
        self.volts_per_metre = np.array(volts_per_metre or [0.0] * n, dtype=float)
        self.volts_offset = np.array(volts_offset or [0.0] * n, dtype=float)
        for name, arr in (("noise", self.noise), ("seeds", self.seeds)):
            if arr.shape != (n,):
                raise ConfigError(f"lab.{name}", list(arr), f"{n} values, one per actuator")
        if np.any(self.noise < 0):
            raise ConfigError("lab.noise", list(self.noise), "noise levels of 0 or more")
        self.title = title
        self.command_channels = tuple(Channel(f"actuator_command_{i + 1}", "m") for i in range(n))
        self.truth_channels = (
            *(Channel(f"actuator_displacement_{i + 1}", "m") for i in range(n)),
            *(Channel(f"measured_displacement_{i + 1}", "m") for i in range(n)),
            *(Channel(f"command_voltage_{i + 1}", "V") for i in range(n)),
        )
        h = dt
        ha = h * self.a
        eye = np.eye(nz)
        powers = [eye]
        for _ in range(4):
            powers.append(powers[-1] @ ha)
        zero = np.zeros((nz, nz))
        self.phi = sum((powers[j] / math.factorial(j) for j in range(5)), zero)
        self.gamma = h * sum((powers[j] / math.factorial(j + 1) for j in range(4)), zero) @ self.b

    def frequency_response(self, s: np.ndarray) -> np.ndarray:
        """``C (sI − A)⁻¹ B`` at ``s`` (rad/s): ``(len(s), n, n)``."""
        eye = np.eye(self.a.shape[0])
        return np.array([self.c @ np.linalg.solve(si * eye - self.a, self.b) + self.d for si in s])

    def limits(self, given: dict[str, float]) -> list[Limit]:
        """Per actuator: ``actuator_stroke`` (m) on each displacement and
        ``command_voltage`` (V) on each drive voltage."""
        out = []
        for i in range(self.n):
            if given.get("actuator_stroke") is not None:
                out.append(
                    Limit(
                        f"actuator_stroke_{i + 1}",
                        f"actuator_displacement_{i + 1}",
                        given["actuator_stroke"],
                        "mm",
                        1e3,
                    )
                )
            if given.get("command_voltage") is not None:
                out.append(
                    Limit(
                        f"command_voltage_{i + 1}",
                        f"command_voltage_{i + 1}",
                        given["command_voltage"],
                        "V",
                        1.0,
                    )
                )
        return out

    def parameters(self, batch: int) -> np.ndarray:
        """``[n, n_z, Φ, Γ, C, D, σ, seeds, V/m, V offset]`` for every member."""
        row = np.concatenate(
            (
                np.array([float(self.n), float(self.a.shape[0])]),
                self.phi.ravel(),
                self.gamma.ravel(),
                self.c.ravel(),
                self.d.ravel(),
                self.noise,
                self.seeds,
                self.volts_per_metre,
                self.volts_offset,
            )
        )
        return np.broadcast_to(row, (batch, row.size)).copy()

    def events(self, state: np.ndarray, n_ticks: int) -> list[Event]:
        """The plant reports nothing."""
        return []


def marths_roots(scales: Sequence[float] = (1.0,) * 9) -> dict[str, tuple]:
    """Zeros, poles and gains of the benchmark's four transfer functions (rad/s), with the
    nine root scales of a trial ("Trials", each 1 for the nominal plant).

    ``scales`` in the definition's order, one per root: the H11/H21 zeros at 120 and
    90 Hz, the poles at 2.65 and 40 Hz, the pair ``p`` (radially, shared by all four), the
    H12 zero (3 Hz), the poles at 3.5 and 18.5 Hz, the H22 zero (5 Hz). Each gain is
    rescaled to keep the nominal low-frequency (DC) magnitude: ``k = k₀ |H₀(0)|/|H(0)/k|``.

    Returns
    -------
    dict
        ``"11"``, ``"21"``, ``"12"``, ``"22"`` → ``(zeros, poles, gain)``.
    """
    if len(scales) != 9:
        raise ConfigError("lab.root_scales", list(scales), "nine root scales")
    s = [float(v) for v in scales]
    zeros_a = [-TWO_PI * 120.0 * s[0], -TWO_PI * 90.0 * s[1]]
    poles_a = [-TWO_PI * 2.65 * s[2], -TWO_PI * 40.0 * s[3]]
    pair = [MARTHS_PAIR * s[4], np.conj(MARTHS_PAIR) * s[4]]
    zero_12 = [-TWO_PI * 3.0 * s[5]]
    poles_b = [-TWO_PI * 3.5 * s[6], -TWO_PI * 18.5 * s[7]]
    zero_22 = [-TWO_PI * 5.0 * s[8]]
    nominal = {
        "11": ([-TWO_PI * 120.0, -TWO_PI * 90.0], [-TWO_PI * 2.65, -TWO_PI * 40.0], 2165.2),
        "21": ([-TWO_PI * 120.0, -TWO_PI * 90.0], [-TWO_PI * 2.65, -TWO_PI * 40.0], 349.95),
        "12": ([-TWO_PI * 3.0], [-TWO_PI * 3.5, -TWO_PI * 18.5], 4.5394e6),
        "22": ([-TWO_PI * 5.0], [-TWO_PI * 3.5, -TWO_PI * 18.5], 1.9238e7),
    }
    drawn = {
        "11": (zeros_a, poles_a),
        "21": (zeros_a, poles_a),
        "12": (zero_12, poles_b),
        "22": (zero_22, poles_b),
    }
    out = {}
    pair0 = [MARTHS_PAIR, np.conj(MARTHS_PAIR)]
    for key, (z0, p0, k0) in nominal.items():
        z, p = drawn[key]
        dc0 = abs(zpk_response(z0, p0 + pair0, k0, np.array([0.0]))[0])
        dc = abs(zpk_response(z, p + pair, 1.0, np.array([0.0]))[0])
        out[key] = (z, p + pair, dc0 / dc)
    return out


MARTHS_SIGMAS = (0.055, 0.055, 0.06, 0.06, 0.05, 0.03, 0.03, 0.03, 0.03)
"""Relative standard deviation of each of the nine root scales of a perturbed trial."""


def marths_plant(
    dt: float,
    scales: Sequence[float] = (1.0,) * 9,
    noise: Sequence[float] = (0.0, 0.0),
    seeds: Sequence[int] = (123, 123),
) -> MimoPlant:
    """The benchmark's 2 × 2 plant (8 states, :func:`marths_roots` with ``scales``).

    Input ``j`` drives its own fourth-order companion block with the column's shared
    denominator (2.65, 40 Hz and ``p`` for actuator 1; 3.5, 18.5 Hz and ``p`` for
    actuator 2); output ``i`` reads each block through the numerator of ``H_ij``. The
    command voltage is ``V_i = 1000 u_i/(cg_i g_i) − c_i/g_i`` (u in m).
    """
    roots = marths_roots(scales)
    a = np.zeros((8, 8))
    b = np.zeros((8, 2))
    c = np.zeros((2, 8))
    for j, (top, bottom) in enumerate((("11", "21"), ("12", "22"))):
        block = slice(4 * j, 4 * j + 4)
        a[block, block], b[block, j] = _companion(roots[top][1])
        for i, key in enumerate((top, bottom)):
            zeros, _, gain = roots[key]
            c[i, block] = _numerator_row(zeros, gain, 4)
    g, off, cg = (np.array(v) for v in MARTHS_VOLTAGE)
    return MimoPlant(
        a,
        b,
        c,
        dt,
        noise=noise,
        seeds=seeds,
        volts_per_metre=list(1e3 / (cg * g)),
        volts_offset=list(-off / g),
        title="maRTHS two-actuator plant (2 × 2)",
    )
