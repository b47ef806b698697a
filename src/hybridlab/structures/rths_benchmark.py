"""The reference structure of the RTHS benchmark problem (Silva et al. 2020).

A 3-story steel frame condensed to a 3-DOF shear model in relative coordinates,
``M ẍ + C ẋ + K x = −M ι ẍ_g``, ``ι = [1, 1, 1]``; four cases of floor mass and modal
damping with one stiffness matrix. Numbers from ``../shared/benchmarks/rths_benchmark.md``
"Reference structure" (SI: kg, N·s/m, N/m). The first floor is the experimental DOF.
"""

from __future__ import annotations

import numpy as np

from hybridlab.errors import ConfigError
from hybridlab.structures.linear import LinearStructure

STIFFNESS = np.array(
    [
        [26054883.8796, -23133938.8771, 5937035.4633],
        [-23133938.8771, 32560774.1864, -14419970.7772],
        [5937035.4633, -14419970.7772, 9267275.5062],
    ]
)
"""K of all four cases (N/m)."""

CASES: dict[int, tuple[float, float, list[list[float]]]] = {
    1: (
        1000.0,
        0.05,
        [
            [14084.275745299876, -7873.031460913151, 440.4514988426247],
            [-7873.031460913151, 14943.622937895665, -6348.672096305331],
            [440.4514988426247, -6348.672096305331, 7223.101316804461],
        ],
    ),
    2: (
        1100.0,
        0.04,
        [
            [11817.42262041908, -6606.215423308698, 369.6755622296918],
            [-6606.215423308698, 12538.57756973086, -5327.047373791856],
            [369.6755622296918, -5327.047373791856, 6060.319809850064],
        ],
    ),
    3: (
        1300.0,
        0.03,
        [
            [9635.014363361863, -5386.025774196529, 301.43864014406876],
            [-5386.025774196529, 10223.006811768844, -4343.084702116766],
            [301.43864014406876, -4343.084702116766, 4941.298824869293],
        ],
    ),
    4: (
        1000.0,
        0.03,
        [
            [8450.565447179924, -4723.818876547891, 264.27089930557526],
            [-4723.818876547891, 8966.173762737399, -3809.203257783199],
            [264.27089930557526, -3809.203257783199, 4333.8607900826755],
        ],
    ),
}
"""Case → (mass per floor (kg), modal damping ratio of all modes, C (N·s/m))."""


def reference_frame(case: int) -> LinearStructure:
    """The whole frame of benchmark ``case`` (1–4), its device at floor 1 (``Γ = e₁``)."""
    if case not in CASES:
        raise ConfigError("case", case, "a benchmark case 1, 2, 3 or 4")
    mass, _, damping = CASES[case]
    devices = np.array([[1.0], [0.0], [0.0]])
    return LinearStructure(
        mass=np.eye(3) * mass,
        damping=np.array(damping),
        stiffness=STIFFNESS.copy(),
        influence=np.ones(3),
        devices=devices,
        dof_names=("floor 1", "floor 2", "floor 3"),
        device_names=("specimen",),
    )
