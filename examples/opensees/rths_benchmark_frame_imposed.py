"""The RTHS benchmark's 3-DOF frame (case 1) with its experimental DOF displacement-imposed,
the numerical substructure of ``examples/rths_opensees_frame_imposed.toml``.

The frame is ``rths_benchmark_frame.py``'s, built by running that script with the names
hybridlab set (``dt``, ``ground_acceleration``); only the coupling of floor 1 differs: the
triple ``(1, 1, "displacement")`` makes hybridlab impose its displacement (an ``sp``
constraint, imposed exactly by that script's ``constraints('Transformation')``) and read
its reaction, integrating floor 1's own mass itself (docs/opensees_in_the_loop.md,
"Displacement-imposed DOFs").
"""

import runpy
from pathlib import Path

frame = runpy.run_path(
    str(Path(__file__).with_name("rths_benchmark_frame.py")),
    init_globals={"dt": dt, "ground_acceleration": ground_acceleration},  # noqa: F821
)
experimental_dofs = [(1, 1, "displacement")]
response_dofs = frame["response_dofs"]
