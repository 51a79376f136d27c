"""Moved to :mod:`avp_sumo.testing.lots`; the tests' old import keeps working."""

from avp_sumo.testing.lots import grid_message

__all__ = ["grid_message"]
