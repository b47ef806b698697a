"""A run compiles only the part kinds it packs: the family's dispatch over those kinds,
and a copy of each compiled function on the way to it (``hybridlab.parts.specialise``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from hybridlab._kernel_cache import VARIANT, ImportClosureLocator, reachable
from hybridlab.devices.specimen import (
    KelvinVoigt,
    LinearSpring,
    specimen_commit,
    specimen_force,
)
from hybridlab.devices.specimen_kind import SPECIMENS
from hybridlab.parts import NONE, packing, specialise
from hybridlab.plants.actuator import IdealActuator
from hybridlab.plants.transfer import transfer_step
from hybridlab.plants.transfer_kind import TRANSFERS
from hybridlab.plants.virtual_lab import VirtualLab


@njit
def _through(kind: int, p: np.ndarray, x: float) -> float:
    return specimen_force(kind, p, p[:0], x, 0.0, 0.0)


@njit
def _outer(kind: int, p: np.ndarray, x: float) -> float:
    return 2.0 * _through(kind, p, x)


@njit
def _alone(x: float) -> float:
    return x + 1.0


def test_packing_records_the_kinds_a_lab_packs() -> None:
    """Assembling a lab records the specimen kind it packs, and only that one."""
    with packing() as used:
        VirtualLab(IdealActuator(1e-3), KelvinVoigt(2.0e5, 300.0)).compiled(2)
    assert used[SPECIMENS] == {"kelvin_voigt"}
    with packing() as used:
        pass
    assert used == {}


def test_a_run_dispatch_has_only_its_kinds_and_refuses_the_others() -> None:
    """The dispatch over one kind keeps the codes of all declared kinds: its own code
    reaches its kernel (f = k x), "no specimen" gives 0, a slot the kind leaves out keeps
    its default, another declared kind raises in every slot."""
    name, swaps = SPECIMENS.dispatch({"linear_spring"})
    assert name.startswith("hybridlab_specimen_dispatch_")
    force = swaps[specimen_force]
    p, s = np.array([3.0e4]), np.zeros(0)
    assert force(SPECIMENS.code("linear_spring"), p, s, 0.02, 0.0, 0.0) == 3.0e4 * 0.02
    assert force(NONE, p, s, 0.02, 0.0, 0.0) == 0.0
    with pytest.raises(ValueError, match="did not pack"):
        force(SPECIMENS.code("kelvin_voigt"), p, s, 0.02, 0.0, 0.0)
    commit = swaps[specimen_commit]  # the spring commits nothing, and does not raise
    commit(SPECIMENS.code("linear_spring"), p, s, 0.02, 0.0, 0.0, 1e-3)
    with pytest.raises(ValueError, match="did not pack"):
        commit(SPECIMENS.code("kelvin_voigt"), p, s, 0.02, 0.0, 0.0, 1e-3)
    source = SPECIMENS.source({"linear_spring"})
    assert source.count("    if kind == ") == 1  # one branch in each slot that it has
    assert SPECIMENS.dispatch(set(SPECIMENS.kinds)) == ("", {})


def test_specialise_copies_only_the_functions_on_the_way_to_the_dispatch() -> None:
    """``_outer`` → ``_through`` → ``specimen_force`` are copied onto the one-kind
    dispatch and give that kind's force; ``_alone`` calls no dispatch and stays itself; the
    copies carry the variant that keeps their cache entries apart."""
    with packing() as used:
        VirtualLab(IdealActuator(1e-3), LinearSpring(5.0e4)).compiled(1)
    got = specialise({"outer": _outer, "alone": _alone}, used)
    assert got["alone"] is _alone
    outer = got["outer"]
    assert outer is not _outer and outer.py_func.__code__ is _outer.py_func.__code__
    through = outer.py_func.__globals__["_through"]
    assert through is not _through
    dispatch = through.py_func.__globals__["specimen_force"]
    assert dispatch is not specimen_force and dispatch.__module__ != specimen_force.__module__
    assert getattr(outer.py_func, VARIANT) == getattr(through.py_func, VARIANT) != ""
    assert specimen_force not in reachable([outer])
    p = np.array([5.0e4, 70.0])
    assert outer(SPECIMENS.code("linear_spring"), p, 0.01) == 2.0 * 5.0e4 * 0.01
    with pytest.raises(ValueError, match="did not pack"):
        outer(SPECIMENS.code("kelvin_voigt"), p, 0.01)
    assert specialise({"outer": _outer}, used)["outer"] is outer  # made once per variant


def test_a_run_narrows_the_transfer_dispatch_and_the_specimen_dispatch_beneath_it() -> None:
    """The lab's exchange reaches neither full dispatch: its transfer dispatch has only the
    ideal actuator (``x = u``, ``f = k x`` of the spring through the specimen dispatch
    its kernel calls, itself narrowed to the spring) and refuses the shake table."""
    import hybridlab.plants.virtual_lab as module

    with packing() as used:
        VirtualLab(IdealActuator(1e-3), LinearSpring(5.0e4)).compiled(1)
    assert used[TRANSFERS] == {"ideal_actuator"}
    lab = specialise({"lab": module.lab_exchange}, used)["lab"]
    reached = reachable([lab])
    assert transfer_step not in reached and specimen_force not in reached
    step = lab.py_func.__globals__["transfer_step"]
    assert step is not transfer_step
    p, s, truth = np.array([1e-3]), np.zeros(1), np.zeros(3)
    spring = SPECIMENS.code("linear_spring")
    step(TRANSFERS.code("ideal_actuator"), 0, p, s, spring, np.array([5.0e4]), s[:0],
         np.array([0.02]), truth)  # fmt: skip
    assert list(truth) == [0.02, 0.02 / 1e-3, 5.0e4 * 0.02]
    with pytest.raises(ValueError, match="did not pack"):
        step(TRANSFERS.code("shake_table"), 0, p, s, spring, p, s[:0], p, truth)


def test_a_variant_has_its_own_cache_name_and_stamp() -> None:
    """The cache locator of a variant's copy differs from the original's in the file name
    and the freshness stamp, so neither overwrites or loads the other's entry."""
    import hybridlab.plants.virtual_lab as module

    original = module.lab_exchange.py_func
    with packing() as used:
        VirtualLab(IdealActuator(1e-3), LinearSpring(5.0e4)).compiled(1)
    copy = specialise({"lab": module.lab_exchange}, used)["lab"].py_func
    plain = ImportClosureLocator.from_function(original, module.__file__)
    variant = ImportClosureLocator.from_function(copy, module.__file__)
    assert plain is not None and variant is not None
    assert variant.get_disambiguator() == (
        f"{plain.get_disambiguator()}-v{getattr(copy, VARIANT)}"
    )
    assert variant.get_source_stamp() != plain.get_source_stamp()


COUNT = """
import json, sys
import numpy as np
from hybridlab._kernel_cache import uncached
from hybridlab.plants.sensors import sensor_read
before = uncached([sensor_read])
if sys.argv[1] == "call":
    sensor_read(np.array([1.0, 0.0, 10.0, 16.0]), 0.5, 1, 0)
print(json.dumps(before))
"""


@pytest.mark.slow
def test_the_compile_count_is_the_kernels_the_cache_lacks(tmp_path: Path) -> None:
    """On an empty cache the count of ``sensor_read`` is it and the two kernels it calls
    (``standard_normal`` → ``_splitmix64``); once they are compiled, another process
    finds all three in the cache and counts none."""
    env = dict(os.environ, HYBRIDLAB_CACHE=str(tmp_path))
    env.pop("NUMBA_CACHE_DIR", None)
    counts = []
    for step in ("call", "count"):
        out = subprocess.run(
            [sys.executable, "-c", COUNT, step], env=env, capture_output=True, text=True
        )
        assert out.returncode == 0, out.stderr
        counts.append(json.loads(out.stdout))
    assert counts == [3, 0]


VARIANTS = """
import json, re, sys
import numpy as np
import hybridlab.plants.virtual_lab as module
from hybridlab.devices.specimen import KelvinVoigt, LinearSpring
from hybridlab.parts import packing, specialise
from hybridlab.plants.actuator import IdealActuator
found = {}
for name in sys.argv[1:]:
    specimen = LinearSpring(5.0e4) if name == "spring" else KelvinVoigt(5.0e4, 300.0)
    lab = module.VirtualLab(IdealActuator(1e-3), specimen)
    with packing() as used:
        p, size = lab.compiled(1)
    exchange = specialise({"lab": module.lab_exchange}, used)["lab"]
    truth = np.zeros(len(lab.truth_channels))
    exchange(0, p[0], np.zeros(size), np.array([0.02]), truth.copy(), truth)
    code = "".join(c.library.get_llvm_str() for c in exchange.overloads.values())
    symbols = sorted(set(re.findall(r'define [^@]*@"?(_ZN[^"( ]*lab_exchange[^"( ]*)', code)))
    found[name] = {"force": truth[2], "symbols": symbols}
print(json.dumps(found))
"""


@pytest.mark.slow
def test_variants_compiled_in_two_processes_keep_apart_in_a_third(tmp_path: Path) -> None:
    """The lab's exchange narrowed to a spring (f = k x = 1000 N at 20 mm) and to a
    Kelvin-Voigt specimen (f = k x + c v = 7000 N at 20 mm and 20 m/s), each compiled in its
    own process on one cache: their machine code has different names, so a third process
    that loads both from the cache runs each specimen's own force."""
    env = dict(os.environ, HYBRIDLAB_CACHE=str(tmp_path))
    env.pop("NUMBA_CACHE_DIR", None)
    runs = []
    for names in (["spring"], ["kelvin_voigt"], ["spring", "kelvin_voigt"]):
        out = subprocess.run(
            [sys.executable, "-c", VARIANTS, *names], env=env, capture_output=True, text=True
        )
        assert out.returncode == 0, out.stderr
        runs.append(json.loads(out.stdout))
    spring, kelvin_voigt = runs[0]["spring"], runs[1]["kelvin_voigt"]
    assert spring["symbols"] and kelvin_voigt["symbols"]
    assert not set(spring["symbols"]) & set(kelvin_voigt["symbols"])
    assert runs[2]["spring"]["force"] == pytest.approx(5.0e4 * 0.02, rel=1e-12)
    assert runs[2]["kelvin_voigt"]["force"] == pytest.approx(
        5.0e4 * 0.02 + 300.0 * 20.0, rel=1e-12
    )
