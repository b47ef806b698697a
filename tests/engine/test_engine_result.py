"""Result ↔ HDF5: the documented layout, read back by plain h5py."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from hybridlab import __version__
from hybridlab.engine.result import Event, Result
from hybridlab.errors import DataFileError


def _result() -> Result:
    rng = np.random.default_rng(1)
    return Result(
        dt=1e-3,
        signals={"slab_displacement": rng.normal(size=(2, 50)), "damper_force": np.ones((2, 50))},
        units={"slab_displacement": "m", "damper_force": "N"},
        config="[run]\ndt = 0.001\n",
        method="ifdl",
        events=[Event(0.02, "limit_trip", "slab stroke 0.11 m > 0.10 m")],
        timing={"wall_time": 0.5},
        attributes={"index_floors": {"3R": "floor_velocity_8"}},
    )


def test_layout_is_the_documented_one(tmp_path: Path) -> None:
    path = _result().save(tmp_path / "r.h5")
    with h5py.File(path, "r") as h5:
        assert h5.attrs["dt"] == 1e-3
        assert h5.attrs["n_steps"] == 50
        assert h5.attrs["batch"] == 2
        assert h5.attrs["hybridlab_version"] == __version__
        assert "dt = 0.001" in h5.attrs["config"]
        assert h5["signals/slab_displacement"].shape == (2, 50)
        assert h5["signals/slab_displacement"].attrs["units"] == "m"
        assert list(h5["events/kind"].asstr()[...]) == ["limit_trip"]
        assert h5["events/time"][0] == pytest.approx(0.02)


def test_round_trip(tmp_path: Path) -> None:
    original = _result()
    loaded = Result.load(original.save(tmp_path / "r.h5"))
    for name, values in original.signals.items():
        np.testing.assert_array_equal(loaded[name], values)
    assert loaded.units == original.units
    assert loaded.events == original.events
    assert loaded.attributes == original.attributes
    assert loaded.config == original.config
    assert not list(tmp_path.glob("*.partial"))


def test_load_errors(tmp_path: Path) -> None:
    with pytest.raises(DataFileError, match="no such result file"):
        Result.load(tmp_path / "missing.h5")
    junk = tmp_path / "junk.h5"
    junk.write_text("not hdf5")
    with pytest.raises(DataFileError, match="cannot be read as HDF5"):
        Result.load(junk)
    with h5py.File(tmp_path / "other.h5", "w") as h5:
        h5["x"] = 1
    with pytest.raises(DataFileError, match="not a hybridlab result"):
        Result.load(tmp_path / "other.h5")
    with pytest.raises(DataFileError, match="no signal"):
        _ = _result()["nope"]
