"""The kernel cache's freshness stamps follow the code and its imports, not the text."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from hybridlab._kernel_cache import digest_module

SRC = Path(__file__).resolve().parents[2] / "src" / "hybridlab"

STAMPS = """
import json, sys
from hybridlab import _kernel_cache as kc
files = sys.argv[1:]
print(json.dumps({f: kc.code_stamp(str(kc.PACKAGE / f)) for f in files}))
"""

FILES = ["devices/specimen.py", "plants/virtual_lab.py", "integrators/exact.py"]


def _stamps(root: Path, cache: Path) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(root), HYBRIDLAB_CACHE=str(cache))
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run(
        [sys.executable, "-c", STAMPS, *FILES], env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_digest_ignores_docstrings_and_comments_but_not_code(tmp_path: Path) -> None:
    module = tmp_path / "m.py"
    module.write_text('"""Doc."""\n\ndef f(x):\n    """One."""\n    return 2 * x  # c\n')
    digest, _ = digest_module(module)
    module.write_text(
        '"""Another doc,\nlonger."""\n\n# a comment\n\ndef f(x):\n    """Two."""\n'
        "    return 2 * x\n"
    )
    assert digest_module(module)[0] == digest
    module.write_text('"""Doc."""\n\ndef f(x):\n    return 3 * x\n')
    assert digest_module(module)[0] != digest


def test_digest_lists_the_package_modules_imported() -> None:
    _, imports = digest_module(SRC / "plants" / "virtual_lab.py")
    names = {Path(f).relative_to(SRC).as_posix() for f in imports}
    assert "devices/specimen.py" in names
    assert "contracts.py" in names
    assert all(not n.startswith("numpy") for n in names)


def test_an_edit_changes_the_stamps_of_the_module_and_its_importers_only(
    tmp_path: Path,
) -> None:
    root = tmp_path / "src"
    shutil.copytree(SRC, root / "hybridlab", ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    before = _stamps(root, cache)
    specimen = root / "hybridlab" / "devices" / "specimen.py"
    text = specimen.read_text()
    specimen.write_text(text.replace('"""', '"""An edited docstring line.\n', 1))
    assert _stamps(root, cache) == before
    assert "return p[0] * x\n" in text
    specimen.write_text(text.replace("return p[0] * x\n", "return x * p[0]\n", 1))
    after = _stamps(root, cache)
    assert after["devices/specimen.py"] != before["devices/specimen.py"]
    assert after["plants/virtual_lab.py"] != before["plants/virtual_lab.py"]
    assert after["integrators/exact.py"] == before["integrators/exact.py"]
    assert json.loads((cache / "kernels").glob("*/digests.json").__next__().read_text())


GENERATED = """
import json, sys
from hybridlab import _kernel_cache as kc
files = [str(kc.PACKAGE / f) for f in sys.argv[1:]]
def look():
    return [[kc.code_stamp(f), kc.generated_tag(f)] for f in files]
before = look()
kc.register_generated(files[0], "a")
first = look()
kc.register_generated(files[0], "b")
print(json.dumps([before, first, look()]))
"""


def test_a_generated_dispatch_counts_in_its_importers_stamps_and_names(tmp_path: Path) -> None:
    """The digest of a generated module, registered on the package file that exposes it,
    changes the stamp and the cache name of that file and of its importers only."""
    env = dict(os.environ, HYBRIDLAB_CACHE=str(tmp_path))
    out = subprocess.run(
        [sys.executable, "-c", GENERATED, *FILES], env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    before, first, second = json.loads(out.stdout)
    assert [tag for _, tag in before] == ["", "", ""]
    for stamps in (first, second):
        for i in (0, 1):  # devices/specimen.py and its importer plants/virtual_lab.py
            assert stamps[i][0] != before[i][0] and stamps[i][1] != ""
        assert stamps[2] == before[2]  # integrators/exact.py does not import it
    assert first[0] != second[0] and first[1][1] != second[1][1]
