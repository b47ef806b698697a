"""Test methods: each composes parts and registers its ``[run] method`` name."""

from hybridlab.methods import (
    component_test,
    eft,
    eft_identification,
    force_feedback,
    ifdl,
    multi_axial_rths,
    proof_mass_control,
    rths,
    shake_table_rths,
    shaker_characterisation,
)

__all__ = [
    "component_test",
    "eft",
    "eft_identification",
    "force_feedback",
    "ifdl",
    "multi_axial_rths",
    "proof_mass_control",
    "rths",
    "shake_table_rths",
    "shaker_characterisation",
]
