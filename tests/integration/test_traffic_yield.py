"""SUMO cars yield to a manoeuvring AVP: they stop before the corridor it will sweep (headless libsumo).

The AVP is kept off SUMO's lanes here (as SUMO sees a vehicle more than ~2.45 m off a lane
centre, or one the bridge places exactly), so SUMO's own car-following ignores it: only
:meth:`SumoBridge.hold_traffic` can stop the car, and without it the car drives into the
AVP (the control case shows the scenario is a real conflict). Contact is checked both by our
footprint check (:func:`avp_sumo.metrics.clearances`) and by SUMO (``getCollisions``).
One libsumo simulation per process: each case runs in a fresh spawned process.
"""

from __future__ import annotations

import concurrent.futures
import math
import multiprocessing
from pathlib import Path

import pytest

from avp_sumo.infrastructure.lotgen import LotParams, make_lot

REVERSE_SPEED = -1.0  # m/s, the paper's reverse speed
STAND_S = 3.0  # s the AVP restarting in the junction stands before it drives off


def _case(sumocfg: str, where: str, hold: bool) -> dict[str, object]:
    import libsumo as conn
    import numpy as np

    from avp_sumo.config import VehicleConfig
    from avp_sumo.control.interface import VehicleState
    from avp_sumo.metrics import clearances, footprint
    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true", "--collision.action", "warn",
                "--collision.check-junctions", "true", "--collision.mingap-factor", "0", "--time-to-teleport", "-1"])
    try:
        veh = VehicleConfig()
        br = SumoBridge(conn, veh.rear_to_front_bumper)
        east = "n1_0_n1_1"  # eastbound lane of the middle row
        (x0, y0) = conn.lane.getShape(f"{east}_0")[0]
        if where == "aisle":
            # backing out of a bay north of the road, across both lanes, into a bay south of it
            xm = x0 + 12.0
            start = VehicleState(xm, y0 + 1.0, math.pi / 2, REVERSE_SPEED)
            dur = 10.0
            conn.route.add("r_car", [east, "n1_1_n1_2"])
            conn.vehicle.add("car", "r_car", departPos="0", departSpeed="4")
        else:
            # reversing westward through the middle junction (a connection manoeuvre), while a
            # car comes north along the cross aisle through the same junction
            nx, _ = conn.junction.getPosition("n1_1")
            start = VehicleState(nx + 6.0, y0, 0.0, REVERSE_SPEED)
            dur = 18.0  # ends with its nose out of the junction (SUMO sees it standing there otherwise)
            conn.route.add("r_car", ["n0_0_n0_1", "n0_1_n1_1", "n1_1_n2_1"])
            conn.vehicle.add("car", "r_car", departPos="10", departSpeed="4")
        conn.route.add("r_avp", [east])
        conn.vehicle.add("avp", "r_avp", departPos="1")
        conn.simulationStep()
        br.update_membership()
        br.take_over("avp")
        dt = br.step_length()
        t, clear, sumo_hits, held_any, car_track = 0.0, [], 0, False, []
        passed_after = False
        while t < dur + 12.0:
            s = min(t, dur)  # the AVP moves for `dur` s at −1 m/s, then stands in its bay
            c, sn = math.cos(start.theta), math.sin(start.theta)
            st = VehicleState(start.x + REVERSE_SPEED * s * c, start.y + REVERSE_SPEED * s * sn, start.theta,
                              REVERSE_SPEED if t < dur else 0.0)
            # off SUMO's lanes: SUMO's own car-following cannot see it (worst case for the hold)
            br.reposition("avp", st, in_bay=True)
            if hold and t < dur:
                # the corridor: the body now and the rear-axle path of the next 6 s, as centre points
                ahead = np.arange(0.0, min(6.0, dur - s) + 0.5, 0.5) * REVERSE_SPEED
                cx = st.x + veh.rear_to_centre * c + ahead * c
                cy = st.y + veh.rear_to_centre * sn + ahead * sn
                body = np.linspace(-0.5 * veh.length, 0.5 * veh.length, 6)
                pts = np.concatenate([np.column_stack([cx[:1] + body * c, cy[:1] + body * sn]),
                                      np.column_stack([cx - 0.5 * veh.length * c, cy - 0.5 * veh.length * sn])])
                held = br.hold_traffic({"avp": (pts, 0.5 * veh.width + 0.3)})
                held_any = held_any or "car" in held
            else:
                br.hold_traffic({})
            conn.simulationStep()
            br.update_membership()
            t += dt
            sumo_hits += sum(1 for c_ in conn.simulation.getCollisions() if "car" in (c_.collider, c_.victim))
            if "car" not in conn.vehicle.getIDList():
                passed_after = passed_after or t > dur
                continue
            snap = br.snapshot()
            i = snap.index("car")
            ego = footprint(st.x, st.y, st.theta, veh)
            d = float(clearances(ego, snap.x[i:i + 1], snap.y[i:i + 1], snap.heading[i:i + 1],
                                 snap.length[i:i + 1], snap.width[i:i + 1])[0])
            clear.append(d)
            car_track.append((round(t, 1), round(float(conn.vehicle.getSpeed("car")), 2),
                              str(conn.vehicle.getLaneID("car"))))
            if t > dur + 1.0 and float(conn.vehicle.getSpeed("car")) > 0.5:
                passed_after = True
        return {"min_clearance": min(clear) if clear else math.inf, "sumo_collisions": sumo_hits,
                "held": held_any, "moved_on": passed_after, "track": car_track}
    finally:
        conn.close()


@pytest.fixture(scope="module")
def lot(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("yield")
    return make_lot(LotParams(aisles=3, cross_aisles=3, occupancy=0.0, seed=3), d, "lot").sumocfg


def _run(lot: Path, where: str, hold: bool) -> dict[str, object]:
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as ex:
        return ex.submit(_case, str(lot), where, hold).result(timeout=180)


@pytest.mark.parametrize("where", ["aisle", "junction"])
def test_sumo_car_stops_before_a_reversing_avp(lot: Path, where: str) -> None:
    r = _run(lot, where, hold=True)
    assert r["held"], r["track"]
    assert r["sumo_collisions"] == 0, r["track"]
    assert r["min_clearance"] > 1.0, (r["min_clearance"], r["track"])
    # released once the manoeuvre is over: the car drives on
    assert r["moved_on"], r["track"]


def test_without_the_hold_the_car_drives_into_the_aisle_manoeuvre(lot: Path) -> None:
    r = _run(lot, "aisle", hold=False)
    assert r["min_clearance"] == 0.0, (r["min_clearance"], r["track"])


def _inside_case(sumocfg: str) -> dict[str, bool]:
    """A car held before a corridor, then inside the corridor of an AVP behind it / ahead of it."""
    import libsumo as conn
    import numpy as np

    from avp_sumo.config import VehicleConfig
    from avp_sumo.control.interface import VehicleState
    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true", "--time-to-teleport", "-1"])
    try:
        veh = VehicleConfig()
        br = SumoBridge(conn, veh.rear_to_front_bumper)
        east = "n1_0_n1_1"
        (x0, y0) = conn.lane.getShape(f"{east}_0")[0]
        length = float(conn.lane.getLength(f"{east}_0"))
        conn.route.add("r_car", [east, "n1_1_n1_2"])
        # standing 7.5 m before the junction (just outside the corridor that starts there: it reaches
        # back by the AVP's SUMO image); AVPs on the same lane behind it and beyond the junction
        conn.vehicle.add("car", "r_car", departPos=f"{length - 7.5:.2f}", departSpeed="0")
        conn.route.add("r_avp", [east])
        conn.vehicle.add("behind", "r_avp", departPos="3")
        conn.route.add("r_ahead", ["n1_1_n1_2"])
        conn.vehicle.add("ahead", "r_ahead", departPos="10")
        conn.simulationStep()
        br.update_membership()
        for v in ("behind", "ahead"):
            br.take_over(v)
        conn.vehicle.setSpeed("car", 0.0)  # it stands where it is
        pos = float(conn.vehicle.getLanePosition("car"))
        (ax, ay) = conn.lane.getShape("n1_1_n1_2_0")[0]
        br.reposition("behind", VehicleState(x0 + pos - 12.0, y0, 0.0, 0.0))
        br.reposition("ahead", VehicleState(ax + 10.0, ay, 0.0, 0.0))
        conn.simulationStep()
        hw = 0.5 * veh.width + 0.3

        def line(start: float) -> np.ndarray:  # a straight corridor along the lane from `start` (lane pos, m)
            xs = np.arange(x0 + start, x0 + length + 12.0, 0.5)
            return np.column_stack([xs, np.full(len(xs), y0)])

        out = {}
        # an AVP crossing the junction ahead: the car is held before it
        out["before"] = "car" in br.hold_traffic({"ahead": (line(length + 0.5), hw)})
        # the same corridor along the lane from behind the car on into the junction, of the AVP
        # behind it (its straight connection): the car stands inside it and must drive out of it
        out["inside, its AVP behind"] = "car" in br.hold_traffic({"behind": (line(pos - 8.0), hw)})
        br.hold_traffic({})
        out["before, again"] = "car" in br.hold_traffic({"ahead": (line(length + 0.5), hw)})
        # ... of an AVP not behind it on the lane (e.g. swinging back out of a bay beside the car):
        # held for the lanes further on, as before
        out["inside, its AVP not behind"] = "car" in br.hold_traffic({"ahead": (line(pos - 8.0), hw)})
        br.hold_traffic({})
        return out
    finally:
        conn.close()


def test_a_car_inside_the_corridor_of_the_avp_behind_it_is_not_held_for_it(lot: Path) -> None:
    """The car must clear the corridor; held at the junction inside the straight connection of an AVP
    queued behind it (which waited for that car), both stood for good (throughput bench, 240/h).
    Released for every corridor, a car inside a parking manoeuvre's corridor drove into the AVP
    (throughput bench, 240/h, seed 2): only the corridor of the AVP behind it releases it."""
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as ex:
        r = ex.submit(_inside_case, str(lot)).result(timeout=180)
    assert r == {"before": True, "inside, its AVP behind": False, "before, again": True,
                 "inside, its AVP not behind": True}, r


def _parked_case(sumocfg: str, hold: bool) -> dict[str, object]:
    """A SUMO car whose parking ends while an AVP stands across the lane at its way out (reversing
    into the bay beside it), kept off SUMO's lanes: SUMO puts the car back onto the lane at the
    stop's end position, inside the corridor."""
    import libsumo as conn
    import numpy as np

    from avp_sumo.config import VehicleConfig
    from avp_sumo.control.interface import VehicleState
    from avp_sumo.metrics import clearances, footprint
    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true", "--time-to-teleport", "-1"])
    try:
        veh = VehicleConfig()
        br = SumoBridge(conn, veh.rear_to_front_bumper)
        east = "n1_0_n1_1"  # its parkingArea pa_n1_0_n1_1 ends 2.2 m before the lane's end
        (x0, y0) = conn.lane.getShape(f"{east}_0")[0]
        end = 22.2  # the parkingArea's endPos: where SUMO puts the car back onto the lane
        conn.route.add("r_car", [east, "n1_1_n1_2"])
        conn.vehicle.add("car", "r_car", departPos="0", departSpeed="4")
        conn.vehicle.setParkingAreaStop("car", "pa_n1_0_n1_1", duration=3.0)
        conn.route.add("r_avp", [east])
        conn.vehicle.add("avp", "r_avp", departPos="1")
        conn.simulationStep()
        br.update_membership()
        br.take_over("avp")
        xa = x0 + end - 2.5  # the AVP's x: 2.5 m behind the car's way-out front, across the lane
        in_bay = VehicleState(xa, y0 - 8.0, -math.pi / 2, 0.0)  # in the bay south of the lane
        across = VehicleState(xa, y0 + 0.5, -math.pi / 2, 0.0)  # reversing south into it
        hw = 0.5 * veh.width + 0.3
        corridor = np.column_stack([np.full(16, xa), np.linspace(y0 + 3.0, y0 - 10.0, 16)])
        t, t_parked, t_left, covered_until = 0.0, None, None, None
        clear, kept_any = [], False
        while (t_left is None and t < 60.0) or (t_left is not None and t < t_left + 5.0):
            parked = bool(int(conn.vehicle.getStopState("car")) & 2) if "car" in conn.vehicle.getIDList() else False
            if parked and t_parked is None:
                t_parked, covered_until = t, t + 15.0  # the AVP arrives: it manoeuvres for 15 s
            manoeuvring = covered_until is not None and t < covered_until
            st = across if manoeuvring else in_bay
            br.reposition("avp", st, in_bay=True)  # off SUMO's lanes: SUMO ends the parking regardless
            if hold and manoeuvring:
                kept_any = "car" in br.hold_traffic({"avp": (corridor, hw)}) or kept_any
            else:
                br.hold_traffic({})
            conn.simulationStep()
            br.update_membership()
            t += br.step_length()
            if "car" not in conn.vehicle.getIDList():
                break
            if t_parked is not None and t_left is None and not int(conn.vehicle.getStopState("car")) & 2:
                t_left = t
            if t_left is not None:
                snap = br.snapshot()
                i = snap.index("car")
                d = float(clearances(footprint(st.x, st.y, st.theta, veh), snap.x[i:i + 1], snap.y[i:i + 1],
                                     snap.heading[i:i + 1], snap.length[i:i + 1], snap.width[i:i + 1])[0])
                clear.append(d)
        return {"parked_at": t_parked, "left_at": t_left, "covered_until": covered_until, "kept": kept_any,
                "min_clearance": min(clear) if clear else math.inf}
    finally:
        conn.close()


@pytest.mark.parametrize("hold", [True, False])
def test_a_parked_car_stays_parked_while_its_way_out_is_in_a_corridor(lot: Path, hold: bool) -> None:
    """SUMO ends a parking by putting the car onto the lane at the stop's end, past any speed cap:
    bg1 left its space straight into avp009 reversing into the bay beside it (throughput bench,
    240/h, seed 3). Held, it stays parked until the corridor has gone; without, it comes out into
    the AVP (the control case: a real conflict)."""
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as ex:
        r = ex.submit(_parked_case, str(lot), hold).result(timeout=180)
    assert r["parked_at"] is not None and r["left_at"] is not None, r
    if hold:
        assert r["kept"], r
        assert r["left_at"] >= r["covered_until"], r
        assert r["min_clearance"] > 1.0, r
    else:
        assert r["left_at"] < r["covered_until"], r
        assert r["min_clearance"] == 0.0, r


def _after_step(conn, br, st, veh) -> tuple[int, float | None]:
    """After a SUMO step: SUMO's collision reports involving "car", and the AVP's footprint clearance (m)
    to it at state ``st`` (None when the car has left)."""
    from avp_sumo.metrics import clearances, footprint

    hits = sum(1 for c_ in conn.simulation.getCollisions() if "car" in (c_.collider, c_.victim))
    if "car" not in conn.vehicle.getIDList():
        return hits, None
    snap = br.snapshot()
    i = snap.index("car")
    d = float(clearances(footprint(st.x, st.y, st.theta, veh), snap.x[i:i + 1], snap.y[i:i + 1],
                         snap.heading[i:i + 1], snap.length[i:i + 1], snap.width[i:i + 1])[0])
    return hits, d


def _restart_case(sumocfg: str, corridor: bool) -> dict[str, object]:
    """An AVP that ended a connection manoeuvre standing inside junction n1_1 (on the cross aisle's
    major link, heading south) drives off across it; a car comes east along the minor aisle
    n1_0_n1_1 (soak, ``small_noise_0.5_a480_o0.5_s5``: ego1 and bg4 at 127.5 s). ``corridor``: the
    AVP counts as off its lanes until its rear has left the junction (its corridor the rest of the
    crossing, the manoeuvring placement), as the agent now says; else the plain placement."""
    import libsumo as conn

    from avp_sumo.config import VehicleConfig
    from avp_sumo.control.interface import VehicleState
    from avp_sumo.corridor import corridor_half_width, corridor_points
    from avp_sumo.planning.path import Path as PPath
    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true", "--collision.action", "warn",
                "--collision.check-junctions", "true", "--collision.mingap-factor", "0", "--time-to-teleport", "-1"])
    try:
        import numpy as np

        veh = VehicleConfig()
        br = SumoBridge(conn, veh.rear_to_front_bumper)
        # the soak's pose: front bumper 5 m inside the junction box, 0.75 m west of the southbound link's
        # centre, heading 10 deg west of south (SUMO maps it onto the right turn :n1_1_0_0: no foe of the car)
        h = -math.pi / 2 - math.radians(10.0)
        xf, yf = 37.65, 24.15
        rx, ry = xf - veh.rear_to_front_bumper * math.cos(h), yf - veh.rear_to_front_bumper * math.sin(h)
        s = np.arange(0.0, 30.0, 0.25)
        path = PPath(rx + s * math.cos(h), ry + s * math.sin(h), np.full(len(s), h), np.zeros(len(s)),
                     np.ones(len(s)), s)
        box_exit_y = 13.7  # the junction box's south edge (n1_1's shape)
        s_clear = (ry - box_exit_y) / -math.sin(h) + veh.rear_overhang  # rear bumper out of the box
        # the route SUMO had given it after the connection (the lanes it was mapped onto on its way there;
        # sync_route sets the plan's again only on a normal edge): the right turn west
        conn.route.add("r_avp", ["n2_1_n1_1", "n1_1_n1_0"])
        conn.vehicle.add("avp", "r_avp", departPos="1")
        conn.route.add("r_car", ["n1_0_n1_1", "n1_1_n1_2"])
        conn.vehicle.add("car", "r_car", departPos="8", departSpeed="4")
        conn.simulationStep()
        br.update_membership()
        br.take_over("avp")
        dt = br.step_length()
        t, sa, v, clear, sumo_hits, held_any, track = 0.0, 0.0, 0.0, [], 0, False, []
        while t < 14.0:
            st = VehicleState(float(np.interp(sa, s, path.x)), float(np.interp(sa, s, path.y)), h, v)
            off = corridor and sa < s_clear
            br.reposition("avp", st, manoeuvring=off)
            held = br.hold_traffic({"avp": (corridor_points(path, sa, s_clear, veh), corridor_half_width(veh))}
                                   if off else {})
            held_any = held_any or "car" in held
            conn.simulationStep()
            br.update_membership()
            t += dt
            if t >= STAND_S:  # it stands a while (the car comes closer), then drives off at 1 m/s² to 2.5 m/s
                v2 = min(2.5, v + 1.0 * dt)
                sa += 0.5 * (v + v2) * dt
                v = v2
            hits, d = _after_step(conn, br, st, veh)
            sumo_hits += hits
            if d is None:
                continue
            clear.append(d)
            track.append((round(t, 1), round(float(conn.vehicle.getSpeed("car")), 2),
                          str(conn.vehicle.getLaneID("car")), str(conn.vehicle.getLaneID("avp")), round(d, 2)))
        return {"min_clearance": min(clear) if clear else math.inf, "sumo_collisions": sumo_hits,
                "held": held_any, "track": track}
    finally:
        conn.close()


@pytest.mark.parametrize("corridor", [True, False])
def test_an_avp_restarting_inside_a_junction_is_crossed_only_with_its_corridor(lot: Path, corridor: bool) -> None:
    """After a connection manoeuvre that ends inside a junction SUMO has the AVP on the junction lane
    nearest its pose, not its route's link: the car on the minor road does not yield to it (the
    control case drives into it). With the corridor of the rest of the crossing (the agent's
    ``_connection_until``) the car is held before it."""
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as ex:
        r = ex.submit(_restart_case, str(lot), corridor).result(timeout=180)
    if corridor:
        assert r["held"], r["track"]
        assert r["min_clearance"] > 1.0, (r["min_clearance"], r["track"])
        assert r["sumo_collisions"] == 0, r["track"]
    else:
        assert r["min_clearance"] == 0.0, (r["min_clearance"], r["track"])


def _crossing_case(sumocfg: str, announce: bool, car_pos: float) -> dict[str, object]:
    """An AVP enters the lot and drives straight through its entry junction n1_0 on its lanes at the
    lot's 2.78 m/s without looking (the FSM yields only at a precedence node); a car leaving the lot
    turns left across it from the perimeter n0_0_n1_0 onto n1_0_entry, a link SUMO ranks above the
    AVP's (throughput bench 240/h: bay seeds 5 and 6, proximity seed 2, four collisions).
    ``announce``: the AVP's crossing corridor (``AvpAgent._crossing_corridor``: from its front
    ``CROSSING_ANNOUNCE_M`` before the junction until its rear has left) goes to ``hold_traffic``."""
    import libsumo as conn
    import numpy as np

    from avp_sumo.agent import CROSSING_ANNOUNCE_M
    from avp_sumo.config import VehicleConfig
    from avp_sumo.control.interface import VehicleState
    from avp_sumo.corridor import corridor_half_width, corridor_points
    from avp_sumo.planning.path import Path as PPath
    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true", "--collision.action", "warn",
                "--collision.check-junctions", "true", "--collision.mingap-factor", "0", "--time-to-teleport", "-1"])
    try:
        veh = VehicleConfig()
        br = SumoBridge(conn, veh.rear_to_front_bumper)
        (x0, y0), (xe, _) = conn.lane.getShape("entry_n1_0_0")  # the entry lane, eastbound, to the box's edge
        box_w = float(conn.lane.getLength(":n1_0_10_0"))  # the straight link across the box
        s = np.arange(0.0, 80.0, 0.25)
        rx0 = x0 + 4.0 - veh.rear_to_front_bumper
        path = PPath(rx0 + s, np.full(len(s), y0), np.zeros(len(s)), np.zeros(len(s)), np.ones(len(s)), s)
        s_entry = xe - rx0  # front-bumper arc length of the box entry (rear axle + rear_to_front_bumper)
        s_exit = s_entry + box_w
        conn.route.add("r_avp", ["entry_n1_0", "n1_0_n1_1"])  # its plan's edges (sync_route)
        conn.vehicle.add("avp", "r_avp", departPos="4")
        conn.route.add("r_car", ["n0_1_n0_0", "n0_0_n1_0", "n1_0_entry"])
        conn.vehicle.add("car", "r_car", departPos=f"{car_pos:g}", departSpeed="4")
        conn.simulationStep()
        br.update_membership()
        br.take_over("avp")
        dt, v = br.step_length(), 25.0 / 9.0
        t, sa, clear, sumo_hits, held_any, track = 0.0, 0.0, [], 0, False, []
        while t < 20.0:
            st = VehicleState(float(np.interp(sa, s, path.x)), y0, 0.0, v)
            br.reposition("avp", st)
            front, rear = sa + veh.rear_to_front_bumper, sa - veh.rear_overhang
            on = announce and front >= s_entry - CROSSING_ANNOUNCE_M and rear < s_exit
            pts = corridor_points(path, max(sa, s_entry - veh.rear_to_front_bumper), s_exit + veh.rear_overhang, veh)
            held = br.hold_traffic({}, {"avp": (pts, corridor_half_width(veh))} if on else {})
            held_any = held_any or "car" in held
            conn.simulationStep()
            br.update_membership()
            t += dt
            sa += v * dt
            hits, d = _after_step(conn, br, st, veh)
            sumo_hits += hits
            if d is None:
                continue
            clear.append(d)
            track.append((round(t, 1), round(float(conn.vehicle.getSpeed("car")), 2),
                          str(conn.vehicle.getLaneID("car")), round(front, 1), round(d, 2)))
        return {"min_clearance": min(clear) if clear else math.inf, "sumo_collisions": sumo_hits,
                "held": held_any, "moved_on": "car" not in conn.vehicle.getIDList()
                or str(conn.vehicle.getRoadID("car")) == "n1_0_entry", "track": track}
    finally:
        conn.close()


@pytest.mark.parametrize("announce", [True, False])
def test_a_car_with_right_of_way_is_held_before_an_avp_crossing_the_entry(lot: Path, announce: bool) -> None:
    """SUMO's car has the right of way over the AVP's straight link and the AVP does not yield there:
    without the crossing corridor it drives into the AVP (contact, SUMO's reports too); with it the
    car is held before the junction, then drives on."""
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as ex:
        r = ex.submit(_crossing_case, str(lot), announce, 0.0).result(timeout=180)
    if announce:
        assert r["held"], r["track"]
        assert r["min_clearance"] > 1.0, (r["min_clearance"], r["track"])
        assert r["sumo_collisions"] == 0, r["track"]
        assert r["moved_on"], r["track"]
    else:
        assert r["min_clearance"] == 0.0, (r["min_clearance"], r["track"])


# entry junction n2_0 (5 rows); the perimeter runs straight north through the T junction n1_0 into it
ENTRY_PARAMS = LotParams(aisles=5, cross_aisles=3, occupancy=0.5, seed=3)
ENTRY_BAY = "pa_n2_0_n2_1"  # beyond the entry junction, straight on along the entry row (its first free space)


def _yield_case(sumocfg: str, cue_m: float, car_pos: float = 0.0) -> dict[str, object]:
    """The whole stack (``avp_sumo.attach``): the AVP drives from the drop-off straight east through
    the entry junction n2_0 to a bay beyond it; when its front is ``cue_m`` before the junction box,
    a car leaving the lot is inserted on the perimeter (n0_0_n1_0 at ``car_pos``, 4 m/s), drives north
    straight through n1_0 and turns left at n2_0 across the AVP's link onto n2_0_entry. SUMO's request matrix
    ranks that left turn above the AVP's straight link (the link is minor, V2I ``yields``)."""
    import libsumo as conn

    import avp_sumo
    from avp_sumo.sumo.bridge import sumo_binary

    conn.start([sumo_binary(), "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true",
                "--time-to-teleport", "-1", "--collision.action", "warn", "--collision.check-junctions", "true",
                "--collision.mingap-factor", "0"])
    try:
        h = avp_sumo.attach(conn)
        box_x = float(conn.lane.getShape("entry_n2_0_0")[-1][0])  # the box's west edge
        added, hits, car_seen = None, 0, []
        while conn.simulation.getTime() < 150.0 and not h.all_parked():
            conn.simulationStep()
            hits += sum(1 for c in conn.simulation.getCollisions()
                        if {"car", "avp"} <= {c.collider, c.victim})
            ids = conn.vehicle.getIDList()
            if "avp" in ids and added is None and conn.vehicle.getPosition("avp")[0] > box_x - cue_m:
                added = conn.simulation.getTime()
                conn.route.add("r_car", ["n0_0_n1_0", "n1_0_n2_0", "n2_0_entry"])
                conn.vehicle.add("car", "r_car", departPos=f"{car_pos:g}", departSpeed="4")
            if "car" in ids:
                car_seen.append((conn.simulation.getTime(), str(conn.vehicle.getLaneID("car"))))
        s = next((a for a in h.summary() if a.get("id") == "avp"), {})
        trans = [(e.get("t"), e.get("number"), e.get("reason")) for e in h.events
                 if e.get("vehicle") == "avp" and e.get("event") == "transition"]
        return {"summary": s, "sumo_hits": hits, "transitions": trans, "cue_t": added,
                "car_left": bool(car_seen) and car_seen[-1][1].startswith("n2_0_entry")
                or "car" not in conn.vehicle.getIDList()}
    finally:
        conn.close()


@pytest.fixture(scope="module")
def entry_lot(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from avp_sumo.infrastructure.lotgen import AvpSpec

    d = tmp_path_factory.mktemp("give_way")
    return make_lot(ENTRY_PARAMS, d, "lot", avp=[AvpSpec("avp", 2.0, (_entry_bay(),))]).sumocfg


def _entry_bay() -> str:
    from avp_sumo.infrastructure.lotgen import lot_layout

    return lot_layout(ENTRY_PARAMS).free_spaces(ENTRY_BAY)[0].bay_id


def test_an_avp_gives_way_at_a_minor_straight_link_to_a_car_turning_left_out_of_the_lot(entry_lot: Path) -> None:
    """The AVP's straight link through the entry junction is minor against the car's left turn out of
    the lot (SUMO lets the car go). The V2I message marks the link and its foes; the FSM enters
    Precedence (2) when it sees the car on a foe link, waits before the junction and drives on once
    the car has gone (1): no contact by our footprint check nor by SUMO's. Before the yields (the FSM
    gave way only at stop nodes and its own left turn) the same run hit the car: 1 collision, 2 SUMO
    collision steps."""
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as ex:
        r = ex.submit(_yield_case, str(entry_lot), 22.0).result(timeout=300)
    s = r["summary"]
    assert r["cue_t"] is not None and r["car_left"], r
    assert s.get("parked"), (s, r["transitions"])
    assert s["collisions"] == 0 and r["sumo_hits"] == 0, (s, r["transitions"])
    gave_way = [t for t, n, why in r["transitions"] if n == 2 and "gives way" in str(why)]
    assert gave_way, r["transitions"]
    assert any(n == 1 and t > gave_way[0] for t, n, _ in r["transitions"]), r["transitions"]


def _two_corridors_case(sumocfg: str) -> dict[str, object]:
    """Two AVPs off SUMO's lanes stand across the eastbound lane of the middle row, one 20 m in (A),
    one 2 m in (B, behind the car); a car starts between them (8 m) at 4 m/s. Both corridors go to
    ``hold_traffic`` every step."""
    import libsumo as conn
    import numpy as np

    from avp_sumo.config import VehicleConfig
    from avp_sumo.control.interface import VehicleState
    from avp_sumo.corridor import corridor_half_width, corridor_points
    from avp_sumo.planning.path import Path as PPath
    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true", "--collision.action", "warn",
                "--collision.check-junctions", "true", "--collision.mingap-factor", "0", "--time-to-teleport", "-1"])
    try:
        veh = VehicleConfig()
        br = SumoBridge(conn, veh.rear_to_front_bumper)
        east = "n1_0_n1_1"
        (x0, y0) = conn.lane.getShape(f"{east}_0")[0]

        def across(x: float) -> tuple[VehicleState, np.ndarray]:
            st = VehicleState(x, y0 - 1.5, math.radians(100.0), 0.0)  # nose north, across the lane
            c, sn = math.cos(st.theta), math.sin(st.theta)
            here = PPath(np.array([st.x, st.x + 0.01 * c]), np.array([st.y, st.y + 0.01 * sn]), np.full(2, st.theta),
                         np.zeros(2), np.ones(2), np.array([0.0, 0.01]))
            return st, corridor_points(here, 0.0, 0.0, veh)

        a_state, a_pts = across(x0 + 20.0)
        _, b_pts = across(x0 + 2.0)
        hw = corridor_half_width(veh)
        conn.route.add("r_car", [east, "n1_1_n1_2"])
        conn.vehicle.add("car", "r_car", departPos="8", departSpeed="4")
        conn.simulationStep()
        br.update_membership()
        clear, hits, t = [], 0, 0.0
        while t < 20.0:
            br.hold_traffic({"avpA": (a_pts, hw), "avpB": (b_pts, hw)})
            conn.simulationStep()
            br.update_membership()
            t += br.step_length()
            h, d = _after_step(conn, br, a_state, veh)
            hits += h
            if d is not None:
                clear.append(d)
        return {"min_clearance": min(clear) if clear else math.inf, "sumo_collisions": hits,
                "car_lane": str(conn.vehicle.getLaneID("car")) if "car" in conn.vehicle.getIDList() else None,
                "car_pos": float(conn.vehicle.getLanePosition("car")) if "car" in conn.vehicle.getIDList() else None}
    finally:
        conn.close()


def test_a_car_between_two_corridors_on_its_lane_is_held_before_the_one_ahead(lot: Path) -> None:
    """Each corridor's lane interval counts on its own: the hull of both (from B's, behind the car, to
    A's) had the car "past" the covered interval, so it was not held and drove into A (240/h bay seed 7:
    bg6 released when avp028's corridor began behind it, into the timed-out avp012)."""
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as ex:
        r = ex.submit(_two_corridors_case, str(lot)).result(timeout=180)
    assert r["min_clearance"] > 1.0, r
    assert r["car_lane"] == "n1_0_n1_1_0" and r["car_pos"] < 20.0 - 2.0, r
