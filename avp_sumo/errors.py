"""Exception types of avp_sumo.

Every error that a user can cause (bad file, unknown id, invalid parameter,
unreachable bay) is raised as a subclass of :class:`AvpError` with a one-line
message naming the offending file, key or id. The CLI turns these into one
line on stderr and a non-zero exit status.
"""

from __future__ import annotations


class AvpError(Exception):
    """Base class of every user-facing error of avp_sumo."""


class ConfigError(AvpError):
    """An invalid configuration: unknown key, wrong type or out-of-range value."""


class ScenarioError(AvpError):
    """A missing or malformed scenario file, or inconsistent scenario content."""


class UnknownIdError(ScenarioError):
    """A vehicle, parkingArea, lane or space id that the scenario does not have."""


class NoFreeBayError(ScenarioError):
    """An AVP vehicle for which the infrastructure cannot assign any free bay."""


class UnreachableError(AvpError):
    """No assigned bay can be reached on the waypoint graph."""
