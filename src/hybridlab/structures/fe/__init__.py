"""A small finite-element tool for planar grillage trusses (002 §2.1–2.2).

Out-of-plane bending and torsion elements with 3 DOF per node (``w``, ``θx``, ``θy``),
consistent or lumped mass, point masses on the translations, clamped supports, assembly
from nodes, elements and sections, and a ladder builder; the eigen-analysis is
:func:`hybridlab.structures.modal.eigen`.
"""

from hybridlab.structures.fe.builders import ladder
from hybridlab.structures.fe.elements import Section, element_matrices
from hybridlab.structures.fe.model import GrillageModel

__all__ = ["GrillageModel", "Section", "element_matrices", "ladder"]
