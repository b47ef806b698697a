"""Linear structures: matrices, modes, damping and builders (SI units throughout)."""

from hybridlab.structures import config_types as config_types  # registers the TOML types
from hybridlab.structures.builders import (
    couple,
    sdof,
    shear_building,
    shear_building_from_frequencies,
    shear_stiffness_matrix,
    story_stiffnesses_from_frequencies,
)
from hybridlab.structures.damping import modal_damping, rayleigh_coefficients, rayleigh_damping
from hybridlab.structures.linear import LinearStructure, StateMatrices
from hybridlab.structures.modal import damping_ratios, eigen

__all__ = [
    "LinearStructure",
    "StateMatrices",
    "couple",
    "damping_ratios",
    "eigen",
    "modal_damping",
    "rayleigh_coefficients",
    "rayleigh_damping",
    "sdof",
    "shear_building",
    "shear_building_from_frequencies",
    "shear_stiffness_matrix",
    "story_stiffnesses_from_frequencies",
]
