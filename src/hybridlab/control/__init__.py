"""Discrete LTI blocks and the shaker compensation of the IFDL loading system (000 §4.4)."""

from hybridlab.control import config_types as config_types  # registers the TOML types
from hybridlab.control import semi_active as semi_active  # control-law TOML types
from hybridlab.control.filters import (
    EQ_4_10_FS,
    EQ_4_10_GAIN,
    EQ_4_10_SOS,
    EQ_4_10_SOS_AS_PRINTED,
    chebyshev_bandpass,
    chebyshev_bandpass_analog,
)
from hybridlab.control.lti import (
    DiscreteStateSpace,
    SOSFilter,
    StateSpaceMatrices,
    series,
    unit_circle,
)
from hybridlab.control.pid import PID, PIDGains
from hybridlab.control.shaker_compensation import (
    CONTROLLER_UNITS_PER_SI,
    ShakerCompensator,
    resolve_prefilter,
)

__all__ = [
    "CONTROLLER_UNITS_PER_SI",
    "EQ_4_10_FS",
    "EQ_4_10_GAIN",
    "EQ_4_10_SOS",
    "EQ_4_10_SOS_AS_PRINTED",
    "PID",
    "DiscreteStateSpace",
    "PIDGains",
    "SOSFilter",
    "ShakerCompensator",
    "StateSpaceMatrices",
    "chebyshev_bandpass",
    "chebyshev_bandpass_analog",
    "resolve_prefilter",
    "series",
    "unit_circle",
]
