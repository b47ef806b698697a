"""The table of a sweep: one row per member, one column per swept parameter and per index.

Columns, in order: ``member`` (its number), the swept parameters (in the units the test
file wrote them in), ``status`` (``completed``, ``limit_trip``,
``numerical_instability``, ``non_finite`` or ``config_error``), ``event_time`` (s) and
``event`` (the member's events), the indices of the criteria set (in its units), then
``peak_<signal>`` and ``rms_<signal>`` of every recorded signal (SI). A member that did
not run to its end (refused, tripped, non-finite) has NaN indices; the peaks and RMS of a
member that ran are those of the samples it ran.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hybridlab.errors import DataFileError
from hybridlab.sweep.store import SweepStore, atomic_write

_META_KEY = b"hybridlab"
FIXED = ("member", "status", "event_time", "event")


@dataclass
class SweepTable:
    """A sweep's table with the units of its columns and what was swept."""

    frame: Any
    """The rows (``pandas.DataFrame``)."""
    units: dict[str, str]
    parameters: list[str]
    """The swept keys, grid axes first."""
    kind: str
    """``"grid"``, ``"montecarlo"`` or ``"grid+montecarlo"``."""
    shape: list[int]
    """Points per grid axis (then draws)."""

    def label(self, column: str) -> str:
        """``column [unit]`` (or the column alone when it has no unit)."""
        unit = self.units.get(column, "")
        return f"{column} [{unit}]" if unit else column


def assemble(
    store: SweepStore,
    chunks: int,
    parameters: Sequence[str],
    units: dict[str, str],
    meta: dict[str, Any],
) -> SweepTable:
    """Join the chunk files into ``table.parquet``, ``table.csv`` (and ``histories.h5``).

    Parameters
    ----------
    store
        The sweep's folder, every chunk finished.
    chunks
        Number of chunks.
    parameters, units
        The swept keys and their units.
    meta
        What was swept (``kind``, ``shape``), kept in the table's metadata.
    """
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    frames = []
    units = dict(units)
    history_chunks = []
    for chunk in range(chunks):
        columns, histories, chunk_meta = store.read_chunk(chunk)
        units.update(chunk_meta["units"])
        frames.append(pd.DataFrame(columns))
        history_chunks.append((chunk, len(columns["member"]), bool(histories)))
    frame = pd.concat(frames, ignore_index=True)
    rest = [c for c in frame.columns if c not in (*FIXED, *parameters)]
    indices = [c for c in rest if not c.startswith(("peak_", "rms_"))]
    signals = [c for c in rest if c.startswith(("peak_", "rms_"))]
    order = ["member", *parameters, "status", "event_time", "event", *indices, *signals]
    frame = frame[order]
    units = {c: units[c] for c in order if units.get(c)}
    info = {"units": units, "parameters": list(parameters), **meta}
    table = SweepTable(frame, units, list(parameters), meta["kind"], list(meta["shape"]))
    arrow = pa.Table.from_pandas(frame, preserve_index=False)
    arrow = arrow.replace_schema_metadata(
        {**(arrow.schema.metadata or {}), _META_KEY: json.dumps(info).encode()}
    )
    folder = store.folder
    atomic_write(folder / "table.parquet", lambda f: pq.write_table(arrow, f))
    csv = frame.rename(columns={c: table.label(c) for c in frame.columns})
    atomic_write(folder / "table.csv", lambda f: f.write(csv.to_csv(index=False).encode()))
    if any(has for _, _, has in history_chunks):
        _write_histories(store, history_chunks, len(frame))
    return table


def _write_histories(store: SweepStore, chunks: list[tuple[int, int, bool]], members: int) -> None:
    """``histories.h5``: every kept signal ``(members, samples)``, one chunk at a time (NaN
    rows for the members of a chunk that could not run)."""
    import h5py

    path = store.folder / "histories.h5"
    tmp = path.with_name(".histories.h5.partial")
    try:
        with h5py.File(tmp, "w") as h5:
            row = 0
            for chunk, size, has in chunks:
                if has:
                    _, histories, meta = store.read_chunk(chunk)
                    for name, values in histories.items():
                        if f"signals/{name}" not in h5:
                            data = h5.create_dataset(
                                f"signals/{name}",
                                (members, values.shape[1]),
                                "f8",
                                fillvalue=np.nan,
                            )
                            data.attrs["units"] = meta["units"].get(name, "")
                            h5.attrs["dt"] = meta["dt"]
                            h5["time"] = np.arange(values.shape[1]) * meta["dt"]
                        h5["signals"][name][row : row + size] = values
                row += size
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def load_table(folder: str | Path) -> SweepTable:
    """The table of a finished sweep in ``folder``.

    Raises
    ------
    DataFileError
        When the folder has no readable ``table.parquet``.
    """
    import pyarrow.parquet as pq

    path = Path(folder) / "table.parquet"
    if not path.is_file():
        raise DataFileError(f"{folder}: no table.parquet (not a finished sweep folder)")
    try:
        arrow = pq.read_table(path)
        info = json.loads((arrow.schema.metadata or {})[_META_KEY])
    except (OSError, KeyError, ValueError) as err:
        raise DataFileError(f"{path}: not a sweep table ({err})") from None
    return SweepTable(
        arrow.to_pandas(), info["units"], info["parameters"], info["kind"], info["shape"]
    )
