"""Checks every input file shares, whatever it describes."""

from .numbers import first_non_finite

__all__ = ["first_non_finite"]
