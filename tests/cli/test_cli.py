"""The ``hybridlab`` command as a user runs it: real processes, real files."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def hybridlab(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    exe = shutil.which("hybridlab", path=str(Path(sys.executable).parent))
    cmd = [exe] if exe else [sys.executable, "-m", "hybridlab.cli"]
    return subprocess.run(
        [*cmd, *args], capture_output=True, text=True, cwd=cwd or ROOT, timeout=300
    )


SINE = (EXAMPLES / "ifdl_sdof_sine.toml").read_text()


@pytest.fixture(scope="module")
def sine_result(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run") / "sine.h5"
    proc = hybridlab("run", str(EXAMPLES / "ifdl_sdof_sine.toml"), "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "wrote" in proc.stdout
    return out


def test_indices_json_has_every_table_5_4_key(sine_result: Path) -> None:
    proc = hybridlab("indices", str(sine_result), "--json")
    assert proc.returncode == 0, proc.stderr
    values = json.loads(proc.stdout)
    expected = ["E_s", "Nr_s", "E_sv", "Nr_sv", "E_f", "Nr_f"]
    expected += ["E_ev", "Nr_ev", "E_ef", "Nr_ef", "E_de"]
    # then the energy set, a default of every result with a linear numerical substructure
    expected += ["balance_error_pct", "interface_pct", "damping_pct", "input_peak"]
    assert list(values) == expected
    assert 1.0 < values["E_s"]["value"] < 1.2 and values["E_s"]["unit"] == "cm"
    assert values["balance_error_pct"]["unit"] == "%"
    assert 0.0 <= values["balance_error_pct"]["value"] < 0.01


def test_indices_table_with_reference(sine_result: Path) -> None:
    proc = hybridlab("indices", str(sine_result), "--reference", str(sine_result))
    assert proc.returncode == 0, proc.stderr
    assert "E_de" in proc.stdout and "kJ" in proc.stdout
    assert "mean error 0.00 %" in proc.stdout
    proc = hybridlab("indices", str(sine_result), "--reference", str(sine_result), "--json")
    assert json.loads(proc.stdout)["error_E_s"] == {"value": 0.0, "unit": "%"}


def test_plot_writes_labelled_pngs(sine_result: Path, tmp_path: Path) -> None:
    proc = hybridlab("plot", str(sine_result), "-o", str(tmp_path / "fig"))
    assert proc.returncode == 0, proc.stderr
    names = sorted(p.name for p in (tmp_path / "fig").glob("*.png"))
    assert names == [
        "fourier_spectra.png",
        "hysteresis.png",
        "shaker_velocity.png",
        "time_histories.png",
    ]
    for p in (tmp_path / "fig").glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _bad(tmp_path: Path, text: str) -> subprocess.CompletedProcess[str]:
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    out = tmp_path / "bad.h5"
    proc = hybridlab("run", str(cfg), "-o", str(out))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert not out.exists() and not list(tmp_path.glob("*.h5*"))
    return proc


def test_unknown_key(tmp_path: Path) -> None:
    proc = _bad(tmp_path, SINE.replace('damping_ratio = "2 %"', 'dampng_ratio = "2 %"'))
    assert "structure.dampng_ratio" in proc.stderr and "damping_ratio" in proc.stderr


def test_wrong_unit(tmp_path: Path) -> None:
    proc = _bad(tmp_path, SINE.replace('amplitude = "5 gal"', 'amplitude = "5 kg"'))
    assert "excitation.amplitude" in proc.stderr and "gal" in proc.stderr


def test_non_numeric_value(tmp_path: Path) -> None:
    proc = _bad(tmp_path, SINE.replace('mass = "248.53 t"', 'mass = "heavy"'))
    assert "structure.mass" in proc.stderr and "'heavy'" in proc.stderr


def test_missing_test_file(tmp_path: Path) -> None:
    proc = hybridlab("run", str(tmp_path / "nope.toml"), "-o", str(tmp_path / "x.h5"))
    assert proc.returncode == 2 and "no such test file" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "x.h5").exists()


def test_missing_record_file(tmp_path: Path) -> None:
    text = (EXAMPLES / "ifdl_sdof_elcentro.toml").read_text()
    text = text.replace("elcentro_1940_ns_peknold.dat", "no_such_record.dat")
    proc = _bad(tmp_path, text)
    assert "excitation.path" in proc.stderr and "existing record file" in proc.stderr
    assert "`hybridlab records`" in proc.stderr


def test_invalid_toml(tmp_path: Path) -> None:
    proc = _bad(tmp_path, SINE + "\n[run\n")
    assert "not valid TOML" in proc.stderr


def test_missing_result_file(tmp_path: Path) -> None:
    proc = hybridlab("indices", str(tmp_path / "missing.h5"))
    assert proc.returncode == 2 and "no such result file" in proc.stderr


def test_report_page_embeds_its_figures(sine_result: Path, tmp_path: Path) -> None:
    from html.parser import HTMLParser

    proc = hybridlab("report", str(sine_result), "-o", str(tmp_path / "rep"))
    assert proc.returncode == 0, proc.stderr
    page = tmp_path / "rep" / "index.html"

    class Images(HTMLParser):
        def __init__(self) -> None:
            super().__init__()
            self.sources: list[str] = []

        def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
            if tag == "img":
                self.sources.append(dict(attrs)["src"] or "")

    parser = Images()
    text = page.read_text()
    parser.feed(text)
    assert len(parser.sources) == 4
    assert all(src.startswith("data:image/png;base64,") for src in parser.sources)
    assert [p.name for p in page.parent.iterdir()] == ["index.html"]
    assert "E_de" in text and "kJ" in text and "[run]" in text


def test_a_list_of_part_types_is_refused(tmp_path: Path) -> None:
    proc = _bad(tmp_path, SINE.replace('type = "gavin"', 'type = ["gavin", "viscous"]'))
    assert "specimen.type" in proc.stderr and "one type for the whole batch" in proc.stderr


def test_constructor_errors_name_the_table(tmp_path: Path) -> None:
    proc = _bad(tmp_path, SINE.replace('mass = "248.53 t"', 'mass = "-5 t"'))
    assert "structure.mass" in proc.stderr
    proc = _bad(tmp_path, SINE.replace('duration = "10 s"', 'duration = "-1 s"'))
    assert "excitation.duration" in proc.stderr


@pytest.mark.parametrize(
    ("example", "dt"),
    [("ifdl_sdof_sine.toml", 1e-3), ("pns_loading_test.toml", None)],
)
def test_duration_option_cuts_the_run(tmp_path: Path, example: str, dt: float | None) -> None:
    """``--duration`` replaces run.duration: the run has duration/dt + 1 samples."""
    from hybridlab.engine.result import Result

    out = tmp_path / "short.h5"
    proc = hybridlab("run", str(EXAMPLES / example), "--duration", "0.25 s", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    result = Result.load(out)
    assert dt is None or result.dt == dt
    assert result.n_steps == round(0.25 / result.dt) + 1


def test_duration_option_needs_a_time(tmp_path: Path) -> None:
    out = tmp_path / "x.h5"
    proc = hybridlab(
        "run", str(EXAMPLES / "ifdl_sdof_sine.toml"), "--duration", "5", "-o", str(out)
    )
    assert proc.returncode == 2 and "run.duration" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and not out.exists()
