"""Transfer systems: the IFDL rig and its shaker, the ideal actuator, a scripted side; sensors;
the virtual lab assembled from them."""

from hybridlab.plants import (
    config_types,  # registers the TOML types
    eft_config_types,  # the EFT labs' setups
    multi_axial_config_types,  # setups and MIMO labs
)

__all__ = ["config_types", "eft_config_types", "multi_axial_config_types"]
