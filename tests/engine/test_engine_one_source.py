"""One source: with the JIT disabled the same kernels run as Python and agree."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

SCRIPT = textwrap.dedent(
    """
    import sys, tomllib
    from pathlib import Path
    import numpy as np
    from hybridlab.config import prepare
    from hybridlab.engine.executor import run_virtual
    config = tomllib.loads(Path(sys.argv[1]).read_text())
    config["excitation"]["duration"] = "0.3 s"
    config["specimen"]["f0_b"] = ["1.0 kN", "1.3 kN"]
    result = run_virtual(prepare(config, Path(sys.argv[1]).parent).method)
    np.save(sys.argv[2], np.stack([result[n] for n in sorted(result.signals)]))
    """
)


def run_with(jit: bool, tmp_path: Path) -> np.ndarray:
    env = dict(os.environ)
    env.pop("NUMBA_DISABLE_JIT", None)
    if not jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    out = tmp_path / f"jit{int(jit)}.npy"
    example = EXAMPLES / "ifdl_sdof_sine_lab.toml"
    subprocess.run(
        [sys.executable, "-c", SCRIPT, str(example), str(out)], check=True, env=env, timeout=600
    )
    return np.load(out)


@pytest.mark.slow
def test_interpreted_kernels_equal_compiled_ones(tmp_path: Path) -> None:
    compiled = run_with(True, tmp_path)
    interpreted = run_with(False, tmp_path)
    assert compiled.shape == interpreted.shape and compiled.shape[1] == 2
    scale = np.max(np.abs(compiled), axis=(1, 2), keepdims=True) + 1e-300
    assert np.max(np.abs(compiled - interpreted) / scale) < 1e-9
