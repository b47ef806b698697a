"""The [sweep] table: grid and Monte Carlo expansion, units, and the errors for bad keys."""

from __future__ import annotations

import itertools
import tomllib
from pathlib import Path

import numpy as np
import pytest

from hybridlab.cli import main
from hybridlab.errors import ConfigError, HybridlabError
from hybridlab.sweep.runner import load_sweep
from hybridlab.sweep.spec import parse_sweep, with_values
from hybridlab.units import parse_quantity


def _spec(text: str):
    return parse_sweep(tomllib.loads(text)["sweep"])


def test_grid_is_every_combination_first_key_slowest() -> None:
    spec = _spec(
        """
        [sweep.grid]
        "specimen.f0_b" = ["1.0 kN", "1.1 kN", "1.2 kN"]
        "lab.delay" = ["0 ms", "10 ms"]
        "specimen.parameters" = ["eq_4_5", "eq_4_6"]
        """
    )
    expected = list(
        itertools.product(["1.0 kN", "1.1 kN", "1.2 kN"], ["0 ms", "10 ms"], ["eq_4_5", "eq_4_6"])
    )
    assert spec.n_members == 12 and spec.shape == (3, 2, 2) and spec.kind == "grid"
    values = spec.values(0, 12)
    assert list(zip(*values.values(), strict=True)) == expected
    # columns in the units the file wrote them in
    columns = spec.columns(3, 7)
    assert columns["specimen.f0_b"].tolist() == [1.0, 1.1, 1.1, 1.1]
    assert columns["lab.delay"].tolist() == [10.0, 0.0, 0.0, 10.0]
    assert columns["specimen.parameters"].tolist() == [e[2] for e in expected[3:7]]
    assert [p.unit for p in spec.parameters] == ["kN", "ms", ""]


def test_monte_carlo_draws_follow_the_named_distributions() -> None:
    n = 4000
    spec = _spec(
        f"""
        [sweep.montecarlo]
        draws = {n}
        seed = 7
        "specimen.k0" = {{ normal = ["1.19e6 N/m", "5e4 N/m"] }}
        "structure.frequency" = {{ lognormal = ["1 Hz", 0.1] }}
        "specimen.c0" = {{ uniform = ["50 kN*s/m", "100 kN*s/m"] }}
        """
    )
    assert spec.n_members == n and spec.kind == "montecarlo"
    cols = spec.columns(0, n)
    k0, f, c0 = cols["specimen.k0"], cols["structure.frequency"], cols["specimen.c0"]
    # the documented generator, in the order the keys are written
    rng = np.random.default_rng(7)
    np.testing.assert_array_equal(k0, rng.normal(1.19e6, 5e4, n))
    np.testing.assert_array_equal(f, np.exp(0.1 * rng.standard_normal(n)))
    np.testing.assert_array_equal(c0, rng.uniform(50, 100, n))
    # the parameters mean what the docs say: mean and standard deviation, median and σ
    assert abs(k0.mean() - 1.19e6) < 4 * 5e4 / np.sqrt(n)
    assert abs(k0.std(ddof=1) / 5e4 - 1) < 0.05
    assert abs(np.median(f) - 1.0) < 0.01 and abs(np.log(f).std() - 0.1) < 0.005
    assert c0.min() >= 50 and c0.max() < 100
    # a draw reaches the test exactly, in the unit of the file
    text = spec.values(5, 6)["specimen.k0"][0]
    assert text.endswith(" N/m") and parse_quantity(text, "stiffness") == k0[5]


def test_grid_and_monte_carlo_share_the_draws_at_every_grid_point() -> None:
    spec = _spec(
        """
        [sweep]
        grid = { "lab.delay" = ["0 ms", "5 ms", "10 ms"] }
        montecarlo = { draws = 4, seed = 1, "specimen.f0_b" = { normal = ["1 kN", "0.1 kN"] } }
        """
    )
    assert spec.shape == (3, 4) and spec.kind == "grid+montecarlo"
    cols = spec.columns(0, 12)
    draws = cols["specimen.f0_b"].reshape(3, 4)
    assert np.all(draws == draws[0])
    assert cols["lab.delay"].tolist() == [0.0] * 4 + [5.0] * 4 + [10.0] * 4


def test_with_values_copies_the_tables_it_changes() -> None:
    config = {"lab": {"type": "ideal", "slab": {"mass": "24.853 t"}}, "run": {}}
    out = with_values(config, {"lab.slab.mass": ["1 t", "2 t"], "specimen.f0_b": "1 kN"})
    assert out["lab"]["slab"]["mass"] == ["1 t", "2 t"] and out["specimen"] == {"f0_b": "1 kN"}
    assert config == {"lab": {"type": "ideal", "slab": {"mass": "24.853 t"}}, "run": {}}


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ('zip = { "a.b" = [1] }', "sweep.zip"),
        ('grid = { "specimen.f0_b" = [] }', "sweep.grid.'specimen.f0_b'"),
        ('grid = { "specimen.f0_b" = ["1 kN", "1100 N"] }', "sweep.grid.'specimen.f0_b'"),
        ('grid = { "run.dt" = ["1 ms", "2 ms"] }', "sweep.grid"),
        ('grid = { "specimen.type" = ["gavin", "viscous"] }', "sweep.grid"),
        ('grid = { "f0_b" = ["1 kN"] }', "sweep.grid"),
        (
            'montecarlo = { draws = 3, "specimen.f0_b" = { gauss = ["1 kN", "1 N"] } }',
            "sweep.montecarlo.'specimen.f0_b'",
        ),
        (
            'montecarlo = { draws = 3, "specimen.f0_b" = { normal = ["1 kN", "-1 kN"] } }',
            "sweep.montecarlo.'specimen.f0_b'",
        ),
        (
            'montecarlo = { draws = 3, "specimen.f0_b" = { normal = ["1 kN", "10 N"] } }',
            "sweep.montecarlo.'specimen.f0_b'",
        ),
        ('montecarlo = { draws = 0, "specimen.f0_b" = { normal = ["1 kN", "1 kN"] } }', "draws"),
        ("montecarlo = { draws = 3 }", "sweep.montecarlo"),
        ('grid = { "specimen.f0_b" = ["1 kN"] }\nkeep = "damper_force"', "sweep.keep"),
    ],
)
def test_bad_sweep_tables_are_refused_naming_the_key(text: str, key: str) -> None:
    with pytest.raises(ConfigError) as err:
        _spec("[sweep]\n" + text)
    assert key in str(err.value)


@pytest.mark.parametrize(
    ("sweep", "named"),
    [
        ('grid = { "specimen.f0_c" = ["1 kN", "2 kN"] }', "sweep.grid 'specimen.f0_c'"),
        ('grid = { "specimen.f0_b" = ["1 cm", "2 cm"] }', "a force"),
        ('grid = { "excitation.duration" = ["1 s", "2 s"] }', "sweep.grid 'excitation.duration'"),
        ('grid = { "plant.beta1" = [1, 2] }', "sweep.grid 'plant.beta1'"),
        (
            'montecarlo = { draws = 5, "structure.mass" = { normal = ["248.53", "1"] } }',
            "sweep.montecarlo 'structure.mass'",
        ),
        ('grid = { "specimen.f0_b" = ["1 kN"] }\nkeep = ["force"]', "sweep.keep"),
        ('grid = { "specimen.f0_b" = ["1 kN"] }\ncriteria = "table-9"', "sweep.criteria"),
    ],
)
def test_keys_the_test_refuses_are_named(write_sweep, sweep: str, named: str) -> None:
    path = write_sweep("[sweep]\n" + sweep)
    with pytest.raises(HybridlabError) as err:
        load_sweep(path)
    assert named in str(err.value)


def test_a_file_with_batch_lists_or_without_a_sweep_is_refused(write_sweep) -> None:
    path = write_sweep(
        '[sweep]\ngrid = { "specimen.f0_b" = ["1 kN"] }',
        extra='\n[limits]\nslab_stroke = ["10 cm", "20 cm"]\n',
    )
    with pytest.raises(ConfigError, match="one value per key"):
        load_sweep(path)
    plain = path.with_name("plain.toml")
    plain.write_text(path.read_text().split("[sweep]")[0])
    with pytest.raises(ConfigError, match=r"\[sweep\]"):
        load_sweep(plain)


def test_a_grid_may_start_with_a_value_the_test_refuses(write_sweep) -> None:
    sweep = load_sweep(write_sweep('[sweep]\ngrid = { "specimen.d0" = ["-1 cm", "0.2324 cm"] }'))
    assert sweep.spec.n_members == 2


def test_cli_reports_a_bad_key_in_one_line_and_writes_nothing(
    write_sweep, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_sweep('[sweep]\ngrid = { "specimen.f0_c" = ["1 kN", "2 kN"] }')
    out = tmp_path / "out"
    assert main(["sweep", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sweep.grid 'specimen.f0_c'" in err[0]
    assert err[0].startswith("hybridlab: error: ") and not out.exists()
