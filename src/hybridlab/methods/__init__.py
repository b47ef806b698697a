"""Test methods: each composes parts and registers its ``[run] method`` name."""

from hybridlab.methods import (
    ifdl,
    proof_mass_control,
    rths,
    shake_table_rths,
    shaker_characterisation,
)
from hybridlab.methods import eft, eft_identification
from hybridlab.methods import force_feedback
from hybridlab.methods import component_test

__all__ = [
    "component_test",
    "eft",
    "eft_identification",
    "force_feedback",
    "ifdl",
    "proof_mass_control",
    "rths",
    "shake_table_rths",
    "shaker_characterisation",
]
