"""Builders of grillage trusses: the ladder of 002 Fig. 1's kind.

The ladder numbering follows the stand-in truss of ``examples/truss_standin.toml``:
station ``k = 1 … n`` at ``x = x₀ − a (k − 1)`` carries node ``2k − 1`` at ``y = b`` and
node ``2k`` at ``y = 0``; the last station is clamped, as nodes 15 and 16 are in 002 §2.1.
"""

from __future__ import annotations

import numpy as np

from hybridlab.errors import ConfigError
from hybridlab.structures.fe.elements import Section
from hybridlab.structures.fe.model import GrillageModel


def ladder(
    stations: int,
    bay_length: float,
    width: float,
    section: Section,
    joint_mass: float = 0.0,
    diagonals: bool = True,
    clamp_last: bool = True,
    lumped: bool = False,
) -> GrillageModel:
    """A ladder of ``stations − 1`` bays: rungs, two chords and one diagonal per bay.

    Element order: the rung of station 1, then per bay ``k`` the chord ``2k−1 → 2k+1``,
    the chord ``2k → 2k+2``, the diagonal ``2k−1 → 2k+2`` and the rung of station ``k+1``
    (``8 + 7·3 = 29`` links for 8 stations).

    Parameters
    ----------
    stations
        Number of stations (node pairs), at least 2.
    bay_length
        a, distance between stations along x (m).
    width
        b, distance between the chords (m).
    section
        The one section of every element.
    joint_mass
        Point mass on every node's translation (kg).
    diagonals
        One diagonal per bay.
    clamp_last
        Clamp both nodes of the last station.
    lumped
        Lumped instead of consistent element masses.
    """
    if isinstance(stations, bool) or not isinstance(stations, int) or stations < 2:
        raise ConfigError("stations", stations, "a whole number of stations >= 2")
    x0 = bay_length * (stations - 1)
    nodes = []
    for k in range(stations):
        nodes += [(x0 - bay_length * k, width), (x0 - bay_length * k, 0.0)]
    elements = [(1, 2, "link")]
    for k in range(1, stations):
        top, bottom = 2 * k - 1, 2 * k
        elements += [(top, top + 2, "link"), (bottom, bottom + 2, "link")]
        if diagonals:
            elements.append((top, bottom + 2, "link"))
        elements.append((top + 2, bottom + 2, "link"))
    clamped = (2 * stations - 1, 2 * stations) if clamp_last else ()
    return GrillageModel(
        np.array(nodes),
        tuple(elements),
        {"link": section},
        np.full(2 * stations, float(joint_mass)),
        clamped,
        lumped,
    )
