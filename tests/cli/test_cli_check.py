"""``hybridlab check``: the pre-test check of an in-process lab (the check across a link, on
loopback, is ``test_cli_check_links.py``)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from test_cli import EXAMPLES, ROOT

from hybridlab.cli import main

SINE_LAB = EXAMPLES / "ifdl_sdof_sine_lab.toml"

# The sensor model of the shaker lab as the seed states it (000 §2.3): the sensitivities of
# Tables 2.2–2.5 and the shaker's ±10 V over ±200 kine, through a 12-bit A/D over ±10 V
# (Table 2.8); the noise RMS is the test file's [sensors] noise.
SENSITIVITY = {  # V per SI unit
    "damper_force": 5.0 / 100e3,
    "slab_acceleration": 5e-3 / 0.01,
    "shaker_relative_velocity": 10.0 / 2.0,
}
NOISE = {"damper_force": 20.0, "slab_acceleration": 0.2e-2, "shaker_relative_velocity": 0.02e-2}
LSB = {name: 20.0 / 2**12 / s for name, s in SENSITIVITY.items()}


def hybridlab(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    exe = shutil.which("hybridlab", path=str(Path(sys.executable).parent))
    cmd = [exe] if exe else [sys.executable, "-m", "hybridlab.cli"]
    return subprocess.run(
        [*cmd, *args], capture_output=True, text=True, cwd=ROOT, timeout=600, env=env
    )


def reading_rms(sigma: float, step: float) -> float:
    """RMS of Gaussian noise read through the A/D: 4·10⁶ draws, rounded to the step."""
    z = np.random.default_rng(11).standard_normal(4_000_000)
    return float(np.sqrt(np.mean((step * np.round(sigma * z / step)) ** 2)))


@pytest.fixture(scope="module")
def sine_check(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path, dict[str, str]]:
    tmp = tmp_path_factory.mktemp("check")
    env = dict(os.environ, HYBRIDLAB_CATALOGUE=str(tmp / "catalogue.sqlite"))
    out = tmp / "sine_check.h5"
    args = ["check", str(SINE_LAB), "-o", str(out), "--rest-time", "20 s", "--json"]
    proc = hybridlab(*args, env=env)
    assert proc.returncode == 0, proc.stderr
    assert "catalogued as run" in proc.stderr  # beside the JSON object on stdout
    return json.loads(proc.stdout), out, env


@pytest.mark.slow
def test_noise_and_offsets_at_rest_match_the_sensor_model(
    sine_check: tuple[dict, Path, dict[str, str]],
) -> None:
    data = sine_check[0]
    channels = {c["name"]: c for c in data["channels"]}
    for name, sigma in NOISE.items():
        c = channels[name]
        expected = reading_rms(sigma, LSB[name])
        assert c["noise_rms"] == pytest.approx(expected, rel=0.10), name
        assert abs(c["offset"]) < 0.1 * expected, name  # the model has no offset
        assert c["stated_noise_rms"] == pytest.approx(sigma, rel=1e-12)
        assert c["resolution"] == pytest.approx(LSB[name], rel=1e-12)
    # the channels without noise read their rest exactly: 0, no noise, no drift
    for name in ("slab_displacement", "slab_velocity", "shaker_relative_displacement"):
        assert channels[name]["offset"] == channels[name]["noise_rms"] == 0.0
        assert channels[name]["drift"] == 0.0
    assert data["passed"] and data["failures"] == []
    # a virtual lab is its own model: the mismatch is the sensor noise only
    for p in data["frequencies"]:
        assert abs(p["gain_db"] - p["model_gain_db"]) < 0.1
        assert abs(p["delay"] - p["model_delay"]) < 0.2e-3


@pytest.mark.slow
def test_delay_equals_the_frf_command_on_the_same_lab(
    sine_check: tuple[dict, Path, dict[str, str]], tmp_path: Path
) -> None:
    """The check's phase delays against ``hybridlab frf`` of a shaker characterisation of
    the same lab driven by the same signal (its seed, band, RMS and length)."""
    data, _, env = sine_check
    config = tomllib.loads(SINE_LAB.read_text())
    lab, sensors, specimen = config["lab"], config["sensors"], config["specimen"]
    noise = ", ".join(f'{k} = "{v}"' for k, v in sensors["noise"].items())
    slab = ", ".join(f'{k} = "{v}"' for k, v in lab["slab"].items())
    characterisation = tmp_path / "characterisation.toml"
    characterisation.write_text(
        f"""[run]
method = "shaker_characterisation"
dt = "1 ms"
[command]
type = "white_noise"
quantity = "voltage"
rms = "{data["amplitude"]!r} V"
f_low = "0.5 Hz"
f_high = "20 Hz"
duration = "8 s"
seed = 0
[specimen]
type = "{specimen["type"]}"
parameters = "{specimen["parameters"]}"
[lab]
type = "ifdl"
slab = {{ {slab} }}
shaker_mass = "{lab["shaker_mass"]}"
motor_force = "{lab["motor_force"]}"
[sensors]
bits = {sensors["bits"]}
full_scale = "{sensors["full_scale"]}"
noise = {{ {noise} }}
seed = {sensors["seed"]}
"""
    )
    out = tmp_path / "characterisation.h5"
    assert hybridlab("run", "-q", str(characterisation), "-o", str(out), env=env).returncode == 0
    points = [p for p in data["frequencies"] if p["coherence"] >= 0.8]  # the judged ones
    assert len(points) >= 4
    freqs = ",".join(repr(p["frequency"]) for p in points)
    args = ["frf", str(out), "--input", "shaker_command_voltage"]
    args += ["--output", "measured_shaker_relative_velocity", "--nperseg", "2000"]
    proc = hybridlab(*args, "--frequencies", freqs, "--json", env=env)
    assert proc.returncode == 0, proc.stderr
    f = np.array([p["frequency"] for p in points])
    # Eq. (4.7) inverts the sign (H(0) < 0): the phase is 180° − 360° f τ
    tau = (180.0 - np.array(json.loads(proc.stdout)["phase_deg"])) / (360.0 * f)
    delays = np.array([p["delay"] for p in points])
    # the check's delay is the mean phase delay over its judged frequencies
    assert data["delay"] == pytest.approx(delays.mean(), rel=1e-12)
    assert abs(data["delay"] - tau.mean()) < 0.2e-3
    # each frequency apart, within what two records of the sensor noise differ by
    assert np.all(np.abs(delays - tau) < 0.5e-3)
    assert np.ptp(delays) > 10e-3  # the shaker's phase delay is not one constant


@pytest.mark.slow
def test_a_check_is_catalogued_with_its_numbers(
    sine_check: tuple[dict, Path, dict[str, str]],
) -> None:
    data, out, env = sine_check
    listed = json.loads(hybridlab("runs", "list", "--json", env=env).stdout)
    entry = next(e for e in listed if e["result_path"] == str(out.resolve()))
    assert entry["kind"] == "check" and entry["side_type"] == "ifdl"
    stored = {r["name"]: r for r in entry["indices"]}
    assert stored["failed_items"]["value"] == 0
    assert (
        stored["delay"]["value"] == pytest.approx(data["delay"]) and stored["delay"]["unit"] == "s"
    )
    assert stored["noise_damper_force"]["unit"] == "N"
    page = out.with_suffix("") / "index.html"
    text = page.read_text()
    assert "PASSED" in text and "data:image/png;base64," in text and "damper_force" in text


SERVO = """[run]
method = "rths"
dt = "1 ms"
integrator = "exact_foh"
[structure]
type = "sdof"
mass = "1000 kg"
frequency = "2 Hz"
damping_ratio = "2 %"
[specimen]
type = "kelvin_voigt"
stiffness = "1.19e6 N/m"
damping_ratio = "0.97 %"
mass = "29.13 kg"
[lab]
LAB
[compensator]
type = "extrapolation"
delay = "24 ms"
order = 2
[excitation]
type = "sine"
amplitude = "5 gal"
frequency = "1 Hz"
duration = "5 s"
[limits]
preset = "benchmark"
channels = { actuator_displacement = "20 mm" }
"""
NOMINAL = 'type = "servo_hydraulic"\nmoving_mass = "29.13 kg"'
# the benchmark's loop gain a₁β₀ lowered 1.3 times: its dominant time constant
# β₂a₂/(a₁β₀) (the slow real pole, -48 rad/s) is 30 % longer
SLOW = NOMINAL + f"\na1_beta0 = {2.1283e13 / 1.3!r}"


def check(*args: str, capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """``hybridlab check ARGS`` in this process (its compiled parts loaded once): status,
    stdout, stderr."""
    status = main(["check", *args])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.mark.slow
def test_sensor_out_of_range_and_capacity_are_failed_items(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # the load cell's noise (2.18 N RMS) reads beyond 10 % of a 10 N limit at rest
    path = tmp_path / "tight.toml"
    path.write_text(
        SERVO.replace("LAB", NOMINAL).replace(
            'actuator_displacement = "20 mm"', 'specimen_force = "10 N"'
        )
    )
    out = tmp_path / "tight.h5"
    status, _, err = check(
        str(path), "-o", str(out), "--identification-time", "2 s", capsys=capsys
    )
    assert status == 1, err
    assert "hybridlab: check failed: sensor out of range: specimen_force reads" in err
    # an extrapolation set for 5 ms against the actuator's 20-odd ms of phase delay
    late = tmp_path / "late.toml"
    late.write_text(SERVO.replace("LAB", NOMINAL).replace('delay = "24 ms"', 'delay = "5 ms"'))
    status, out_text, err = check(
        str(late), "-o", str(tmp_path / "late.h5"), "--json", capsys=capsys
    )
    assert status == 1, err
    data = json.loads(out_text)
    assert data["compensated_delay"] == pytest.approx([4e-3, 6e-3])  # ± 20 %
    (failure,) = data["failures"]
    assert failure.startswith("delay ") and "beyond what the compensator handles" in failure
    assert data["delay"] > 0.015
    # the demo at 30 gal: its shaker stroke demand exceeds the Table 5.1 limit (000 §3.6)
    demo = tmp_path / "demo_30gal.toml"
    text = (EXAMPLES / "ifdl_sdof_demo.toml").read_text()
    demo.write_text(text.replace('peak = "12 gal"', 'peak = "30 gal"'))
    status, _, err = check(str(demo), "-o", str(tmp_path / "demo.h5"), capsys=capsys)
    assert status == 1, err
    assert re.search(r"check failed: shaker stroke limit 50 cm is closer than", err)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--band", "20,5"], "band: got (20.0, 5.0), expected LOW,HIGH"),
        (["--amplitude", "3 V"], "--amplitude 3 V: the model uses"),
        (["--response", "nope"], "--response: got 'nope', expected the channels are"),
    ],
)
def test_bad_settings_are_one_line(
    tmp_path: Path, args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "x.h5"
    status, _, err = check(
        str(SINE_LAB), "-o", str(out), "--rest-time", "0.2 s", *args, capsys=capsys
    )
    assert status == 2, err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
