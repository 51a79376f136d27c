"""Global Planner configuration (paper section III)."""

from __future__ import annotations

from dataclasses import dataclass

from avp_sumo.configtools import check_range


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of graph building, route cost (eq. 1) and path sampling.

    ``k1`` weighs arc length (per m), ``k2`` the left-turn indicator S of eq. (1);
    with k1 = 1 the unit of k2 is "metres of detour a left turn is worth".
    """

    k1: float = 1.0
    k2: float = 15.0
    heading_tol_deg: float = 10.0  # two nodes have "the same orientation" within this
    lane_tol: float = 0.8  # m; lateral tolerance of "on the same lane line"
    max_turn_span: float = 40.0  # m; largest entry→exit distance of a junction arc
    path_spacing: float = 0.25  # m between path samples
    connection_max_length: float = 60.0  # m; longest connection manoeuvre considered

    def __post_init__(self) -> None:
        check_range(self, "k1", 0.0, 1e6)
        check_range(self, "k2", 0.0, 1e6)
        check_range(self, "heading_tol_deg", 0.1, 45.0)
        check_range(self, "lane_tol", 0.01, 5.0)
        check_range(self, "max_turn_span", 1.0, 500.0)
        check_range(self, "path_spacing", 0.01, 0.5)
        check_range(self, "connection_max_length", 1.0, 1000.0)
