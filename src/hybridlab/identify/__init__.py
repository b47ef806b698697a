"""System identification for the loading system and the shaker (000 §4.2, §4.4.1).

- :func:`estimate_frf` -- Welch H1/H2 frequency-response estimate with coherence.
- :func:`logarithmic_decrement`, :func:`half_power_damping` -- damping ratio of the slab
  (000 §4.2 Table 4.1).
- :func:`fit_transfer_function` -- continuous rational fit of an FRF (Levy,
  Sanathanan-Koerner), as the shaker model 000 §4.4.1 Eq. (4.7).
- :func:`estimate_delay`, :func:`phase_delay` -- time delay of a measured signal.
"""

from hybridlab.identify.damping import half_power_damping, logarithmic_decrement
from hybridlab.identify.delay import estimate_delay, phase_delay
from hybridlab.identify.frf import FRF, estimate_frf
from hybridlab.identify.tf_fit import FittedTF, fit_transfer_function, poles_match

__all__ = [
    "FRF",
    "FittedTF",
    "estimate_delay",
    "estimate_frf",
    "fit_transfer_function",
    "half_power_damping",
    "logarithmic_decrement",
    "phase_delay",
    "poles_match",
]
