"""avp_sumo: the ego-based automated valet parking of Canale, Cerrito and Borodani as a SUMO plugin.

``avp_sumo.attach(connection, config)`` takes over every AVP-tagged vehicle of a
running SUMO simulation (see :mod:`avp_sumo.sumo.plugin`).
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"
__all__ = ["attach", "AvpConfig", "load_config", "__version__"]


def __getattr__(name: str) -> Any:
    # lazy: importing the package must not pull in CasADi, OSQP and SUMO
    if name == "attach":
        from avp_sumo.sumo.plugin import attach

        return attach
    if name in ("AvpConfig", "load_config"):
        from avp_sumo import config

        return getattr(config, name)
    raise AttributeError(name)
