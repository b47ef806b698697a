"""The physical side over the network: frames, the lab server and its remote side, and the
OpenFresco-compatible site server for OpenSees' ``genericClient`` element."""

from hybridlab.net import config_types as config_types  # registers the TOML types
