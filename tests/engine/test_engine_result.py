"""Result ↔ HDF5: the documented layout, read back by plain h5py; vector signals."""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path

import h5py
import numpy as np
import pytest

from hybridlab import __version__
from hybridlab.contracts import Channel
from hybridlab.engine.executor import run_virtual
from hybridlab.engine.result import Event, Result, vector_groups
from hybridlab.errors import DataFileError
from hybridlab.integrators import RK4
from hybridlab.methods.rths import RTHSTest
from hybridlab.plants.scripted import ScriptedSide
from hybridlab.plants.virtual_lab import VirtualLab
from hybridlab.structures import shear_building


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


# --- vector signals, storage options, layout versions ---------------------------------------


def _vector_result(n: int = 3, b: int = 2, n_rec: int = 60, kept: int = 50) -> Result:
    """A result whose floor velocities are consecutive rows of one recording buffer, as the
    executor makes them (rows cut to the ``kept`` samples, so rows are not contiguous)."""
    rng = np.random.default_rng(2)
    rec = rng.normal(size=(n + 2, b, n_rec))
    names = ["ground_acceleration", *(f"floor_velocity_{i + 1}" for i in range(n)), "x_force"]
    units = ["m/s^2", *["m/s"] * n, "N"]
    return Result(
        dt=1e-3,
        signals={name: rec[j, :, :kept] for j, name in enumerate(names)},
        units=dict(zip(names, units, strict=True)),
        vectors={"floor_velocity": ("m/s", tuple(f"floor{i + 1}" for i in range(n)))},
    )


def _stack(result: Result, name: str) -> np.ndarray:
    n = len(result.vectors[name][1])
    return np.stack([result[f"{name}_{i + 1}"] for i in range(n)], axis=-1)


def test_vector_of_buffer_rows_is_a_view_of_the_buffer() -> None:
    result = _vector_result()
    rec = result["ground_acceleration"].base
    assert rec is not None and rec.shape == (5, 2, 60)
    v = result.vector("floor_velocity")
    assert v.shape == (2, 50, 3)
    assert np.shares_memory(v, rec)
    np.testing.assert_array_equal(v, _stack(result, "floor_velocity"))
    assert not v.flags.writeable
    # a member of the result is still a view
    m = result.member(1).vector("floor_velocity")
    assert m.shape == (1, 50, 3) and np.shares_memory(m, rec)
    np.testing.assert_array_equal(m, _stack(result, "floor_velocity")[1:])


@pytest.mark.parametrize("rows", [(3, 1, 2), (3, 2, 1), None])
def test_vector_of_other_components_is_their_stack(rows: tuple[int, ...] | None) -> None:
    """Rows out of order, reversed (evenly spaced backwards) or separate arrays: the values
    are the stack of the components whichever way they are obtained."""
    result = _vector_result()
    rec = result["ground_acceleration"].base
    for i in range(3):
        row = rec[rows[i], :, :50] if rows else np.array(rec[i + 1, :, :50])
        result.signals[f"floor_velocity_{i + 1}"] = row
    v = result.vector("floor_velocity")
    assert v.shape == (2, 50, 3)
    np.testing.assert_array_equal(v, _stack(result, "floor_velocity"))
    assert np.shares_memory(v, rec) == (rows == (3, 2, 1))


def test_unknown_vector_or_missing_component() -> None:
    result = _vector_result()
    with pytest.raises(DataFileError, match=r"no vector signal 'nope'.*floor_velocity"):
        result.vector("nope")
    del result.signals["floor_velocity_2"]
    with pytest.raises(DataFileError, match="no component signal 'floor_velocity_2'"):
        result.vector("floor_velocity")


def test_vector_groups_rule() -> None:
    channels = [
        ("ground_acceleration", "m/s^2"),
        *((f"floor_velocity_{i}", "m/s") for i in (1, 2, 3)),
        *((f"floor_displacement_{i}", "m") for i in (1, 2, 3)),
        ("gap_1", "m"),  # a single component: no vector
        ("gap_2", "m"),
        ("gap_4", "m"),  # 1, 2, 4: not consecutive
        ("mixed_1", "m"),
        ("mixed_2", "N"),  # two units
        ("alone_1", "m"),
    ]
    groups = vector_groups(channels, ["a", "b", "c"])
    assert groups == {
        "floor_velocity": ("m/s", ("a", "b", "c")),
        "floor_displacement": ("m", ("a", "b", "c")),
    }
    # DOF names of another length are not used
    assert vector_groups(channels[:4], ["x"]) == {"floor_velocity": ("m/s", ("1", "2", "3"))}


def test_executor_records_floor_vectors_as_views() -> None:
    dt, n = 1e-3, 200
    side = VirtualLab(
        ScriptedSide((Channel("specimen_force", "N"),), np.full((n, 1), 5.0), (Channel("c", "m"),))
    )
    structure = shear_building([1000.0, 1000.0, 1000.0], [2e6, 2e6, 2e6], device_floors=[1])
    ag = 0.5 * np.sin(2 * np.pi * 2.0 * np.arange(n) * dt)
    result = run_virtual(RTHSTest([RK4(structure, dt)], ag, side))
    dofs = ("floor1", "floor2", "floor3")
    assert result.vectors["floor_velocity"] == ("m/s", dofs)
    assert result.vectors["floor_displacement"] == ("m", dofs)
    for name in ("floor_velocity", "floor_displacement"):
        v = result.vector(name)
        assert v.shape == (1, n, 3)
        assert np.shares_memory(v, result[f"{name}_1"])
        np.testing.assert_array_equal(v, _stack(result, name))
    assert np.any(result["floor_velocity_3"] != 0.0)  # the scalar names still work


def test_vectors_survive_save_and_load(tmp_path: Path) -> None:
    original = _vector_result(n=11)  # 11 components: floor_velocity_10 sorts before _2
    path = original.save(tmp_path / "v.h5")
    with h5py.File(path, "r") as h5:
        group = h5["vectors/floor_velocity"]
        assert len(group) == 0  # attributes only, no second copy of the data
        assert group.attrs["unit"] == "m/s"
        assert json.loads(group.attrs["dof_names"]) == [f"floor{i + 1}" for i in range(11)]
        assert json.loads(group.attrs["components"]) == [
            f"floor_velocity_{i + 1}" for i in range(11)
        ]
    loaded = Result.load(path)
    assert loaded.vectors == original.vectors
    assert list(loaded.signals) == list(original.signals)
    v = loaded.vector("floor_velocity")
    np.testing.assert_array_equal(v, original.vector("floor_velocity"))
    assert np.shares_memory(v, loaded["floor_velocity_1"])  # read into one buffer
    assert loaded["floor_velocity_2"].dtype == np.float64


def test_float32_and_float64_round_trips(tmp_path: Path) -> None:
    original = _vector_result()
    exact = Result.load(original.save(tmp_path / "f64.h5"))
    small = Result.load(original.save(tmp_path / "f32.h5", float32=True))
    with h5py.File(tmp_path / "f32.h5", "r") as h5:
        assert h5.attrs["stored_as"] == "float32"
        assert h5["signals/floor_velocity_1"].dtype == np.float32
        assert h5["time"].dtype == np.float64
    with h5py.File(tmp_path / "f64.h5", "r") as h5:
        assert h5.attrs["stored_as"] == "float64"
        assert h5["signals/floor_velocity_1"].dtype == np.float64
    for name, values in original.signals.items():
        np.testing.assert_array_equal(exact[name], values)
        assert small[name].dtype == np.float64
        np.testing.assert_array_equal(small[name], values.astype(np.float32))
        np.testing.assert_allclose(small[name], values, rtol=2**-24, atol=0)
        assert not np.array_equal(small[name], values)  # float32 did round


@pytest.mark.parametrize("compression", ["gzip", "lzf"])
def test_compressed_file_is_smaller_and_exact(tmp_path: Path, compression: str) -> None:
    t = np.arange(20_000) * 1e-3
    smooth = np.stack([np.sin(2 * np.pi * 0.5 * t), 0.5 * np.sin(2 * np.pi * 0.5 * t)])
    result = Result(
        dt=1e-3, signals={"a": smooth, "b": np.cos(smooth)}, units={"a": "m", "b": "m"}
    )
    plain = result.save(tmp_path / "plain.h5")
    packed = result.save(tmp_path / "packed.h5", compression=compression)
    assert packed.stat().st_size < 0.8 * plain.stat().st_size
    with h5py.File(packed, "r") as h5:
        assert h5["signals/a"].compression == compression
        assert h5["signals/a"].chunks[-1] > 1  # chunks run along N
    loaded = Result.load(packed)
    np.testing.assert_array_equal(loaded["a"], smooth)
    with pytest.raises(ValueError, match="compression"):
        result.save(tmp_path / "bad.h5", compression="zip")


def test_time_dataset_and_integer_counts(tmp_path: Path) -> None:
    result = _result()
    result.timing["ticks"] = 99.0  # e.g. record_every = 2
    path = result.save(tmp_path / "r.h5")
    with h5py.File(path, "r") as h5:
        time = h5["time"]
        assert time.dtype == np.float64 and time.attrs["units"] == "s"
        np.testing.assert_array_equal(time[...], np.arange(50) * 1e-3)
        for key, value in (("n_ticks", 99), ("n_steps", 50), ("batch", 2)):
            assert h5.attrs[key].dtype == np.int64 and h5.attrs[key] == value
    assert Result.load(path).n_ticks == 99


def test_old_layout_loads(tmp_path: Path) -> None:
    """A file of the first layout (no /time, /vectors, n_ticks, stored_as) still loads."""
    path = tmp_path / "old.h5"
    values = np.arange(12.0).reshape(2, 6)
    with h5py.File(path, "w") as h5:
        h5.attrs["dt"] = 0.01
        h5.attrs["n_steps"] = 6
        h5.attrs["batch"] = 2
        h5.attrs["hybridlab_version"] = "0.1.0"
        h5.attrs["config"] = "[run]\n"
        h5.attrs["method"] = "ifdl"
        h5.attrs["attributes"] = json.dumps({"dof_names": ["x"]})
        for name in ("floor_velocity_1", "floor_velocity_2"):
            ds = h5.create_dataset(f"signals/{name}", data=values.astype(np.float32))
            ds.attrs["units"] = "m/s"
        ev = h5.create_group("events")
        ev.create_dataset("time", data=np.zeros(0))
        ev.create_dataset("kind", data=[], dtype=h5py.string_dtype())
        ev.create_dataset("message", data=[], dtype=h5py.string_dtype())
        h5.create_group("timing").attrs["ticks"] = 6.0
    loaded = Result.load(path)
    assert loaded.dt == 0.01 and loaded.n_steps == 6 and loaded.batch == 2
    assert loaded.vectors == {} and loaded.events == [] and loaded.n_ticks == 6
    assert loaded["floor_velocity_2"].dtype == np.float64
    np.testing.assert_array_equal(loaded["floor_velocity_2"], values)
    np.testing.assert_array_equal(loaded.time, np.arange(6) * 0.01)


def test_save_converts_one_block_at_a_time(tmp_path: Path) -> None:
    """Saving as float32 from strided views needs far less than a copy of all signals."""
    rec = np.zeros((10, 4, 120_000))
    result = Result(
        dt=1e-3,
        signals={f"s{j}": rec[j, :, :100_000] for j in range(10)},
        units={f"s{j}": "m" for j in range(10)},
    )
    tracemalloc.start()
    try:
        result.save(tmp_path / "big.h5", float32=True)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    one_signal = 4 * 100_000 * 8
    assert peak < 2 * one_signal < rec.nbytes / 4


def test_malformed_vectors_are_refused(tmp_path: Path) -> None:
    path = _vector_result().save(tmp_path / "v.h5")
    with h5py.File(path, "a") as h5:
        h5["vectors/floor_velocity"].attrs["components"] = json.dumps(["a", "b", "c"])
    with pytest.raises(DataFileError, match=r"v\.h5: /vectors/floor_velocity components"):
        Result.load(path)
    with h5py.File(path, "a") as h5:
        del h5["vectors/floor_velocity"].attrs["components"]
        del h5["signals/floor_velocity_3"]
    with pytest.raises(DataFileError, match="no component signal 'floor_velocity_3'"):
        Result.load(path)
    with h5py.File(path, "a") as h5:
        h5["vectors/floor_velocity"].attrs["dof_names"] = "not json"
    with pytest.raises(DataFileError, match="lacks a JSON list attribute 'dof_names'"):
        Result.load(path)
