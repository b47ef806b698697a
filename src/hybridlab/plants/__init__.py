"""Transfer systems: the IFDL rig and its shaker, the ideal actuator, a scripted side; sensors;
the virtual lab assembled from them."""

from hybridlab.plants import config_types  # registers the TOML types

__all__ = ["config_types"]
