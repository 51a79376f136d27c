"""Moved to :mod:`avp_sumo.testing.world` (the SUMO-free test seam); this path keeps working."""

from avp_sumo.testing.world import *  # noqa: F403
from avp_sumo.testing.world import __all__  # noqa: F401
