"""Test methods: each composes parts and registers its ``[run] method`` name."""

from hybridlab.methods import ifdl, rths, shaker_characterisation

__all__ = ["ifdl", "rths", "shaker_characterisation"]
