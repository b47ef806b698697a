"""Several physical sides in one test: one in process, one behind ``lab serve`` (loopback)."""

from __future__ import annotations

import socket
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from hybridlab.config import load_test
from hybridlab.engine.executor import exit_status, run_virtual
from hybridlab.errors import ConfigError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TEST = EXAMPLES / "multi_site_two_columns.toml"
EAST = EXAMPLES / "multi_site_lab_east.toml"
IN_PROCESS_EAST = """[lab.sides.east]
type = "actuator"
specimen = { type = "linear_spring", stiffness = "8.0e5 N/m" }
"""
Server = tuple[object, int]


def two_sites(tmp_path: Path, port: int, extra: str = "") -> Path:
    """The example with the east lab at ``port``, and ``extra`` lines at the end."""
    path = tmp_path / "two_sites.toml"
    path.write_text(TEST.read_text().replace("port = 47801", f"port = {port}") + extra)
    return path


def one_process(tmp_path: Path, extra: str = "") -> Path:
    """The example with the east lab in this process too (the served lab's own table)."""
    text = TEST.read_text()
    head, rest = text.split("[lab.sides.east]")
    rest = rest[rest.index("[excitation]") :]
    path = tmp_path / "one_process.toml"
    path.write_text(head + IN_PROCESS_EAST + "\n" + rest + extra)
    return path


@pytest.mark.slow
def test_a_served_side_equals_the_same_side_in_process(
    tmp_path: Path, serve: Callable[..., Server]
) -> None:
    _, port = serve("lab", "serve", str(EAST))
    short = {"excitation": {"duration": "1.5 s"}}
    remote = run_virtual(load_test(two_sites(tmp_path, port), short).method)
    local = run_virtual(load_test(one_process(tmp_path), short).method)
    assert exit_status(remote) == exit_status(local) == 0
    assert remote.n_steps == local.n_steps == 1501
    assert np.abs(local.signals["east_specimen_force"]).max() > 100.0  # both columns work
    assert np.abs(local.signals["west_specimen_force"]).max() > 100.0
    for name in local.signals:
        x, y = remote.signals[name][0], local.signals[name][0]
        assert np.abs(x - y).max() <= 1e-12 * max(np.abs(y).max(), 1e-300), name
    # the east column's force is the served spring's, 8.0e5 N/m × the drift commanded
    drift = local.signals["floor_displacement_2"] - local.signals["floor_displacement_1"]
    force = local.signals["east_specimen_force"]
    np.testing.assert_allclose(force[0], 8.0e5 * drift[0], rtol=1e-12, atol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("tripped", ["west", "east"])
def test_a_trip_on_either_side_brings_both_to_rest(
    tmp_path: Path, serve: Callable[..., Server], tripped: str
) -> None:
    """A stroke limit on one side's actuator trips the test: both sides ramp their
    commands from what they applied last to rest over ramp_time (0.1 s = 100 ticks)."""
    _, port = serve("lab", "serve", str(EAST))
    bound = f'\n[limits.channels]\n{tripped}_actuator_displacement = "2 mm"\n'
    result = run_virtual(load_test(two_sites(tmp_path, port, bound)).method)
    assert exit_status(result) == 3
    trip = next(e for e in result.events if e.kind == "limit_trip")
    assert f"{tripped} actuator displacement" in trip.message
    k = round(trip.time / 1e-3)
    for side in ("west", "east"):
        x = result.signals[f"{side}_actuator_displacement"][0]
        held = x[k]  # the ideal actuator applies each command at once
        assert abs(held) > 1e-4
        ramp = x[k + 1 : k + 101]
        np.testing.assert_allclose(ramp, held * (1.0 - np.arange(1, 101) / 100), atol=1e-15)
    assert result.n_steps == k + 101


def test_an_in_process_side_needs_its_specimen(tmp_path: Path) -> None:
    path = one_process(tmp_path)
    path.write_text(
        path.read_text().replace(IN_PROCESS_EAST, '[lab.sides.east]\ntype = "actuator"\n')
    )
    with pytest.raises(ConfigError, match=r"lab\.sides\.east\.specimen"):
        load_test(path)


@pytest.mark.slow
def test_a_side_that_refuses_a_command_stops_the_test_and_the_other_side_rests(
    tmp_path: Path, serve: Callable[..., Server]
) -> None:
    """The served lab refuses a command beyond its 1 mm stroke: the run stops at once
    (its lab rests on its own), and the in-process side is ramped from what it applied
    last to rest over the test's ramp time (0.1 s) when the session ends."""
    lab = tmp_path / "east.toml"
    lab.write_text(
        EAST.read_text().replace('actuator_stroke = "100 mm"', 'actuator_stroke = "1 mm"')
    )
    _, port = serve("lab", "serve", str(lab))
    test = load_test(two_sites(tmp_path, port)).method
    result = run_virtual(test)
    assert exit_status(result) == 3
    kinds = [e.kind for e in result.events]
    assert "communication_loss" in kinds and "frame_refused" in kinds
    sites = test.side.sides[0]
    (rest,) = sites.rests
    assert rest["side"] == "west"
    held = result.signals["west_actuator_displacement"][0, -1]
    assert abs(held) > 1e-5
    ramp = rest["truth"][:, 0]  # the west actuator's displacement, 100 ticks at 1 ms
    np.testing.assert_allclose(ramp, held * (1.0 - np.arange(1, 101) / 100), atol=1e-15)


def test_a_lab_that_does_not_answer_is_one_line_and_no_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Nothing serves the east lab: the in-process west side was already brought to rest,
    so the run stops before its first tick with the remote lab's own message (exit 2), not
    with an error of the clean-up that followed it, and writes no result."""
    from hybridlab.cli import main

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:  # a port nobody serves
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    out = tmp_path / "two_sites.h5"
    assert main(["run", str(two_sites(tmp_path, port)), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [
        f"hybridlab: error: lab at 127.0.0.1:{port}: no answer (is `hybridlab lab serve` "
        "running there, with the same secret?)"
    ]
    assert not out.exists()
