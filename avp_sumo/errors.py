"""Exception types of avp_sumo (defined on the ground floor, :mod:`avp_sumo.basetypes`).

Every error that a user can cause (bad file, unknown id, invalid parameter,
unreachable bay) is raised as a subclass of :class:`AvpError` with a one-line
message naming the offending file, key or id. The CLI turns these into one
line on stderr and a non-zero exit status.
"""

from __future__ import annotations

from avp_sumo.basetypes import (
    AvpError,
    ConfigError,
    NoFreeBayError,
    ScenarioError,
    UnknownIdError,
    UnreachableError,
)

__all__ = ["AvpError", "ConfigError", "NoFreeBayError", "ScenarioError", "UnknownIdError", "UnreachableError"]
