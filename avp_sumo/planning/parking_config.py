"""Parking Planner configuration (the manoeuvre from the proximity pose into the bay, and out again).

Kept apart from :mod:`avp_sumo.planning.parking` so that :mod:`avp_sumo.config` can hold it
without importing the planner.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from avp_sumo.basetypes import ConfigError, ModeWeights
from avp_sumo.configtools import check_range


def _parking_weights() -> ModeWeights:
    # like Table II's Stop column (target-pose terms on) with a stiffer heading term: the
    # manoeuvre's end is a pose, not only a position
    return ModeWeights(W_L=10.0, W_ACC=0.0, Q1=20.0, Q2=20.0, Q3=30.0, Q4=8.0, Q5=6.0, R1=1.0, R2=2.0)


@dataclass(frozen=True)
class ParkingConfig:
    """Parameters of the Parking Planner and of the MPC's parking mode.

    Lengths in m, speeds in m/s. ``mode``: ``"auto"`` (cheapest of forward-in and
    reverse-in), ``"forward"`` or ``"reverse"``; ``max_cusps``: most direction
    changes a manoeuvre may have; ``margin``: safety margin added around the
    ego footprint for every collision check; ``radius_factor``: the planning
    turning radius is ``radius_factor · r_min`` (slack for the steering-rate
    limit of the tracking MPC); ``aisle_width``: free width in front of the bay
    row up to the aisle's far side, used when the caller gives none.

    Long because it is a flat list of parameters, each with its range check; a split would change the keys users
    write.
    """

    # True: the manoeuvre into the bay is planned and driven (parked_in = "bay"). False: the paper's
    # method, which ends at the parking proximity pose; the car is then placed in its bay as SUMO
    # parks its own cars (parked_in = "proximity"). None (default, the key left out): the scenario
    # decides by the avp.parking param of the vehicle or its vType ("bay" or "proximity"; the paper
    # lot says "proximity"), in the bay when it says nothing (docs/parking.md)
    enabled: bool | None = None
    mode: str = "auto"
    # "auto" prefers forward-in by this many m of cost (0: the cheaper manoeuvre wins; reverse-in
    # usually needs one cusp where forward-in needs three). A car reversed in has its front bumper
    # (SUMO's reference) 0.25 m inside the bay line; the bridge keeps parked vehicles off the net.
    forward_bonus: float = 0.0
    max_cusps: int = 4
    margin: float = 0.2
    wall_margin: float = 0.1  # m; margin to the bay's back line and the aisle's far side
    radius_factor: float = 1.05
    aisle_width: float = 6.4
    spacing: float = 0.1  # m between collision-check (and path) samples
    final_straight: tuple[float, ...] = (2.0, 1.5, 1.0, 0.5, 0.0)  # m, final straight into the bay tried
    preferred_straight: float = 1.5  # m; shorter final straights cost extra (tracking settles on them)
    cusp_cost: float = 3.0  # m of path a direction change is worth
    reverse_cost: float = 1.0  # factor on reverse length (1 = no penalty)
    # hybrid A* over Reeds–Shepp primitives (when no direct curve is free)
    search_step: float = 1.0  # m, primitive length
    search_xy_res: float = 0.5  # m, grid of visited states
    search_heading_res_deg: float = 10.0
    search_max_expansions: int = 4000
    search_heuristic_weight: float = 2.5  # weighted A* (1 = plain A*)
    search_shot_every: int = 4  # try an analytic Reeds–Shepp shot every n expansions
    search_extent: float = 14.0  # m, search region half size around start and goal
    # tracking (MPC parking mode)
    v_park: float = 1.0  # m/s, parking speed
    a_stop: float = 0.4  # m/s², braking profile towards a cusp / the goal
    target_distance: float = 2.0  # m; the target-pose terms act within this of a segment's end
    switch_distance: float = 0.25  # m; a segment is done within this of its end, standing still
    v_stopped: float = 0.05  # m/s
    presteer_tol_deg: float = 3.0  # steer at standstill until this close to the segment's steering
    lane_width: float = 4.0  # m passed to the MPC's lane potential while parking
    weights: ModeWeights = field(default_factory=_parking_weights)
    scene_radius: float = 12.0  # m; parked cars this close to the bay centre are the planner's obstacles
    hold_clearance: float = 1.0  # m; the manoeuvre waits while a moving vehicle is closer than this
    hold_horizon: float = 2.0  # s; ... now or when driven on at its speed for this long
    block_lookahead: float = 2.0  # m of the current segment checked against newly arrived vehicles
    block_margin: float = 0.1  # m; margin of that check
    replan_after: float = 3.0  # s held by a blocker before the manoeuvre is planned again from there
    max_replans: int = 4  # failed re-plans (each waits twice as long as the one before) before it only waits
    abandon_after: float = 30.0  # s still held after those: the bay is given up for the next assigned one
    summon_clearance: float = 4.0  # m; the way out starts only with no moving vehicle closer than this
    summon_retry: float = 2.0  # s between attempts to plan the way out when it is blocked
    summon_patience: float = 300.0  # s after the pick-up time before a blocked summon is given up
    max_manoeuvre_time: float = 180.0  # s; a manoeuvre not done by then is abandoned (reported)
    # final-pose tolerances relative to the bay's centre line (issue: parking)
    tol_lateral: float = 0.2
    tol_longitudinal: float = 0.3
    tol_heading_deg: float = 3.0
    # what the parking behaviour watches: "sensors" (the sensor model's perception, as driving does)
    # or "ground_truth" (every vehicle of the snapshot, unoccluded: the behaviour before issue 14)
    perception: str = "sensors"

    def __post_init__(self) -> None:
        if self.enabled is not None and not isinstance(self.enabled, bool):
            raise ConfigError(f"ParkingConfig.enabled must be true or false (or left out), got {self.enabled!r}")
        check_range(self, "max_cusps", 0, 20)
        check_range(self, "forward_bonus", 0.0, 1e3)
        check_range(self, "margin", 0.0, 2.0)
        check_range(self, "wall_margin", 0.0, 2.0)
        check_range(self, "radius_factor", 1.0, 3.0)
        check_range(self, "aisle_width", 2.0, 50.0)
        check_range(self, "spacing", 0.01, 0.5)
        check_range(self, "preferred_straight", 0.0, 10.0)
        check_range(self, "cusp_cost", 0.0, 1e3)
        check_range(self, "reverse_cost", 1.0, 10.0)
        check_range(self, "search_step", 0.1, 5.0)
        check_range(self, "search_xy_res", 0.05, 5.0)
        check_range(self, "search_heading_res_deg", 1.0, 45.0)
        check_range(self, "search_max_expansions", 0, 10**6)
        check_range(self, "search_heuristic_weight", 1.0, 10.0)
        check_range(self, "search_shot_every", 1, 1000)
        check_range(self, "search_extent", 2.0, 200.0)
        check_range(self, "v_park", 0.05, 3.0)
        check_range(self, "a_stop", 0.05, 3.0)
        check_range(self, "switch_distance", 0.01, 2.0)
        check_range(self, "target_distance", 0.0, 50.0)
        check_range(self, "v_stopped", 0.001, 1.0)
        check_range(self, "presteer_tol_deg", 0.1, 45.0)
        check_range(self, "lane_width", 1.0, 10.0)
        check_range(self, "scene_radius", 1.0, 100.0)
        check_range(self, "hold_clearance", 0.0, 10.0)
        check_range(self, "max_manoeuvre_time", 1.0, 3600.0)
        check_range(self, "summon_retry", 0.1, 600.0)
        check_range(self, "summon_clearance", 0.0, 50.0)
        check_range(self, "summon_patience", 0.0, 1e6)
        check_range(self, "block_lookahead", 0.0, 20.0)
        check_range(self, "block_margin", 0.0, 2.0)
        check_range(self, "replan_after", 0.5, 600.0)
        check_range(self, "max_replans", 0, 100)
        check_range(self, "abandon_after", 0.0, 3600.0)
        check_range(self, "hold_horizon", 0.0, 30.0)
        check_range(self, "tol_lateral", 0.01, 2.0)
        check_range(self, "tol_longitudinal", 0.01, 2.0)
        check_range(self, "tol_heading_deg", 0.1, 45.0)
        for d in self.final_straight:
            if not 0.0 <= d <= 10.0:
                raise ConfigError(f"ParkingConfig.final_straight entries must be in [0, 10] m, got {d!r}")
        if self.mode not in ("auto", "forward", "reverse"):
            raise ConfigError(f"ParkingConfig.mode must be 'auto', 'forward' or 'reverse', got {self.mode!r}")
        if self.perception not in ("sensors", "ground_truth"):
            raise ConfigError(f"ParkingConfig.perception must be 'sensors' or 'ground_truth', got {self.perception!r}")

    def in_bay(self, scenario: str = "") -> bool:
        """Whether an AVP drives into its bay: ``enabled`` when set, else the scenario's choice
        ``scenario`` (the V2I message's ``parking``: ``"bay"``, ``"proximity"`` or ``""`` = in the bay)."""
        if self.enabled is not None:
            return self.enabled
        return scenario != "proximity"
