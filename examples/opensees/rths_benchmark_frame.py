"""The RTHS benchmark's 3-DOF frame (case 1) as an OpenSees model, the numerical
substructure of ``examples/rths_opensees_frame.toml``.

hybridlab runs this script with ``dt`` (s) and ``ground_acceleration`` (m/s², at
``t_k = k·dt``) set (docs/opensees_in_the_loop.md). The frame's condensed matrices
(``../../shared/benchmarks/rths_benchmark.md`` "Reference structure") are realised
exactly by a network of zeroLength springs: ``K_ij = −k_ij`` between floors ``i`` and
``j`` and ``k_i0 = Σ_j K_ij`` to the ground (some of these springs are negative: the
frame's condensed stiffness couples floors 1 and 3), each an ``Elastic`` material whose
damping tangent carries ``C`` the same way; lumped floor masses. The specimen's floor 1
is the experimental DOF; the ground moves the three floors by a ``UniformExcitation``.
Newmark's average acceleration integrates it, one ``analyze(1, dt)`` per tick.
"""

import numpy as np
import openseespy.opensees as ops

from hybridlab.structures.rths_benchmark import reference_frame

frame = reference_frame(1)
K, C, M = frame.stiffness, frame.damping, frame.mass
n = K.shape[0]

ops.model("basic", "-ndm", 1, "-ndf", 1)
ops.node(0, 0.0)
ops.fix(0, 1)
for i in range(n):
    ops.node(i + 1, 0.0)
    ops.mass(i + 1, M[i, i])
tag = 1
for i in range(n):
    for j in range(i, n):
        if i == j:  # to the ground
            k, c, ends = K[i].sum(), C[i].sum(), (0, i + 1)
        else:
            k, c, ends = -K[i, j], -C[i, j], (i + 1, j + 1)
        ops.uniaxialMaterial("Elastic", tag, k, c)
        ops.element("zeroLength", tag, *ends, "-mat", tag, "-dir", 1)
        tag += 1

# the series holds its last value one step beyond the record's end, where OpenSees' Path
# series would read zero at the last sample's time
ag = np.asarray(ground_acceleration)  # noqa: F821 (set by hybridlab)
ops.timeSeries("Path", 1, "-dt", dt, "-values", *ag, float(ag[-1]))  # noqa: F821
ops.pattern("UniformExcitation", 1, 1, "-accel", 1)

ops.constraints("Transformation")  # exact for a displacement-imposed DOF too
ops.numberer("Plain")
ops.system("FullGeneral")
ops.algorithm("Linear")
ops.integrator("Newmark", 0.5, 0.25)
ops.analysis("Transient")

experimental_dofs = [(1, 1)]
response_dofs = [(i + 1, 1) for i in range(n)]
