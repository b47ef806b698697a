"""A small finite-element tool for planar grillage trusses (002 §2.1–2.2).

Out-of-plane bending and torsion elements with 3 DOF per node (``w``, ``θx``, ``θy``),
consistent or lumped mass, point masses on the translations, clamped supports, assembly
from nodes, elements and sections, eigen-analysis, and a ladder builder.
"""

from hybridlab.structures.fe.builders import ladder
from hybridlab.structures.fe.elements import Section, element_matrices
from hybridlab.structures.fe.model import GrillageModel, eigen

__all__ = ["GrillageModel", "Section", "eigen", "element_matrices", "ladder"]
