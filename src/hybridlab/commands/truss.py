"""``hybridlab modes`` and ``hybridlab stability-map``: the FE truss's natural frequencies
and mode shapes, and the closed-loop stability over a grid of feedback gains (002)."""

from __future__ import annotations

import argparse
import json
import os
import tomllib
from pathlib import Path
from typing import Any

from hybridlab.errors import ConfigError, DataFileError, HybridlabError


def register(sub: Any) -> None:
    """Add ``hybridlab modes`` and ``hybridlab stability-map``."""
    p = sub.add_parser(
        "modes",
        help="natural frequencies (Hz) and mode shapes of an FE truss",
        description="Natural frequencies of the [structure] type = 'fe' of FILE.toml: the "
        "full model of all free DOFs, or with --reduced its Guyan reduction onto the free "
        "translations (002 §2.3). -o writes the frequencies and mass-normalised mode "
        "shapes to HDF5.",
    )
    p.add_argument("file", help="test file (TOML) with a [structure] type = 'fe'")
    p.add_argument("--reduced", action="store_true", help="Guyan-reduced to the translations")
    p.add_argument("--count", type=int, default=14, help="number of lowest modes shown")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("-o", "--output", help="HDF5 file for the frequencies and mode shapes")
    p.set_defaults(func=cmd_modes)
    s = sub.add_parser(
        "stability-map",
        help="closed-loop stability over a grid of the two feedback gains",
        description="Largest real part of the closed-loop eigenvalues of the truss with its "
        "proof-mass actuator and two velocity sensors ([actuator], [feedback]) at every "
        "gain pair of [stability_map] (002 Table 6's grid by default), one batched "
        "eigenvalue computation.",
    )
    s.add_argument("file", help="test file (TOML) of a proof_mass_control test")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("-o", "--output", help="PNG figure of the map")
    s.set_defaults(func=cmd_stability_map)


def _read(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise DataFileError(f"{path}: no such test file")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise DataFileError(f"{path}: not valid TOML ({err})") from None


def _output(text: str | None, suffix: str) -> Path | None:
    if text is None:
        return None
    out = Path(text)
    if out.suffix.lower() not in suffix.split("|"):
        raise HybridlabError(f"-o {text}: expected a file name ending in {suffix}")
    if out.is_dir() or not out.parent.resolve().is_dir():
        raise HybridlabError(f"-o {text}: expected a file in an existing folder")
    return out


def cmd_modes(args: argparse.Namespace) -> int:
    import numpy as np

    from hybridlab.registry import Context
    from hybridlab.structures.fe.tables import GRILLAGE_FIELDS, read_grillage
    from hybridlab.structures.modal import eigen
    from hybridlab.structures.reduction import guyan

    path = Path(args.file)
    out = _output(args.output, ".h5|.hdf5")
    if args.count < 1:
        raise HybridlabError(f"--count {args.count}: expected at least 1")
    ctx = Context(_read(path), path.parent)
    raw = ctx.table("structure")
    if raw.get("type") != "fe":
        raise ConfigError("structure.type", raw.get("type"), "'fe' (a truss of the FE tool)")
    values = ctx.read({k: v for k, v in raw.items() if k != "type"}, "structure", GRILLAGE_FIELDS)
    model = read_grillage(values, ctx)
    k, m = model.matrices()
    names = model.dof_names
    if args.reduced:
        kept = model.translation_dofs
        reduced = guyan(k, m, kept)
        k, m, names = reduced.stiffness, reduced.mass, tuple(names[i] for i in kept)
    frequencies, modes = eigen(m, k)
    frequencies, modes = frequencies[: args.count], modes[:, : args.count]
    label = "Guyan-reduced to the translations" if args.reduced else "full"
    if out is not None:
        import h5py

        tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
        with h5py.File(tmp, "w") as h5:
            h5["frequencies"] = frequencies
            h5["frequencies"].attrs["unit"] = "Hz"
            h5["modes"] = modes
            h5["modes"].attrs["unit"] = "kg^-1/2 (mass-normalised; rotations in rad)"
            h5["dof_names"] = np.array(names, dtype="S")
            h5.attrs["model"] = label
            h5.attrs["source_file"] = path.name
        tmp.replace(out)
    if args.json:
        print(
            json.dumps(
                {
                    "model": label,
                    "n_dof": len(names),
                    "total_mass_kg": model.total_mass,
                    "frequencies_hz": [float(f) for f in frequencies],
                }
            )
        )
        return 0
    print(f"{path.name}: {len(names)}-DOF {label} model, {model.total_mass:.4g} kg")
    for i, f in enumerate(frequencies, 1):
        print(f"  {i:3d}  {f:10.4f} Hz")
    if out is not None:
        print(f"  wrote {out}")
    return 0


def cmd_stability_map(args: argparse.Namespace) -> int:
    from hybridlab.methods.proof_mass_control import load_truss

    out = _output(args.output, ".png")
    grid = load_truss(args.file).map()
    stable = grid.stable
    if out is not None:
        from hybridlab.report.truss import plot_stability_map

        plot_stability_map(grid.g1, grid.g2, grid.max_real, out)
    if args.json:
        print(
            json.dumps(
                {
                    "unit": "N*s/m",
                    "g1": grid.g1.tolist(),
                    "g2": grid.g2.tolist(),
                    "stable": stable.tolist(),
                    "max_real": grid.max_real.tolist(),
                    "max_real_unit": "1/s",
                }
            )
        )
        return 0
    print(f"{Path(args.file).name}: S = every closed-loop pole in the left half plane")
    print("g2 \\ g1 " + " ".join(f"{g:>5g}" for g in grid.g1) + "   (N*s/m)")
    for j, g2 in enumerate(grid.g2):
        print(f"{g2:>7g} " + " ".join(f"{'S' if s else 'U':>5}" for s in stable[j]))
    if out is not None:
        print(f"  wrote {out}")
    return 0
