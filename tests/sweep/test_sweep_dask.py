"""A sweep on a Dask cluster (a scheduler and two workers on loopback, as subprocesses)
gives the same table as the local run."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest
from distributed import Client

from hybridlab.cli import main

DASK = Path(sys.executable).with_name("dask")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[str]:
    """``tcp://127.0.0.1:PORT`` of a scheduler with two one-thread workers."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    commands = [[DASK, "scheduler", "--port", str(port)]] + [
        [DASK, "worker", address, "--nthreads", "1", "--name", f"w{i}"] for i in range(2)
    ]
    processes = []
    try:
        for i, command in enumerate(commands):
            with open(tmp_path / f"dask{i}.log", "w") as log:  # the child keeps its own copy
                processes.append(
                    subprocess.Popen(
                        [*command, "--host", "127.0.0.1", "--no-dashboard"],
                        start_new_session=True,
                        cwd=tmp_path,
                        stdout=subprocess.DEVNULL,
                        stderr=log,
                    )
                )
        with Client(address, timeout=20) as client:
            client.wait_for_workers(2, timeout=20)
        yield address
    finally:
        for process in reversed(processes):
            _stop(process)


@pytest.mark.slow
def test_dask_cluster_gives_the_local_table(write_sweep, cluster: str, tmp_path: Path) -> None:
    f0 = ", ".join(f'"{0.25 * (i + 1)} kN"' for i in range(8))
    c0 = ", ".join(f'"{0.25 * (i + 1)} kN/kine"' for i in range(8))
    path = write_sweep(f'[sweep]\ngrid = {{ "specimen.f0_b" = [{f0}], "specimen.c0" = [{c0}] }}')
    local, remote = tmp_path / "local", tmp_path / "dask"
    # the local run first: it compiles the kernels (when the sources changed) for all
    assert main(["sweep", str(path), "-o", str(local), "--workers", "1", "-q"]) == 0
    assert main(["sweep", str(path), "-o", str(remote), "--scheduler", cluster, "-q"]) == 0
    log = (remote / "sweep.log").read_text()
    assert f"on Dask scheduler {cluster}, 2 worker threads" in log
    assert "64 members in 8 chunks of 8" in log and log.count("ran chunk") == 8
    table = pd.read_parquet(remote / "table.parquet")
    assert len(table) == 64 and (table["status"] == "completed").all()
    pd.testing.assert_frame_equal(
        table, pd.read_parquet(local / "table.parquet"), check_exact=True
    )


def test_an_unreachable_scheduler_is_one_line(
    write_sweep, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_sweep('[sweep]\ngrid = { "specimen.f0_b" = ["1 kN"] }')
    address = f"tcp://127.0.0.1:{_free_port()}"
    args = ["sweep", str(path), "-o", str(tmp_path / "o"), "--scheduler", address]
    assert main([*args, "--workers", "2"]) == 2
    assert "--workers: only for the local engine" in capsys.readouterr().err
    import dask

    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"--scheduler {address}: cannot connect" in err[0]
