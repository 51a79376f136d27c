"""The per-scenario caches of the V2I message building (netreader: lane base points, bay
projections, driving distances, lane flags) do not change any message.

Messages built one after another on one loaded scenario (warm caches, different occupancy and
vehicles, as the orchestrator builds them) must equal the message built on a freshly loaded
scenario for the same request. (Before the caches were added, the same comparison against the
uncached code gave identical pickles for the paper lot and the 10 × 10 lot.)
"""

from __future__ import annotations

from pathlib import Path

from avp_sumo.errors import NoFreeBayError
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot
from avp_sumo.infrastructure.netreader import Scenario, build_message, load_scenario
from avp_sumo.infrastructure.v2i import V2IMessage

ROOT = Path(__file__).resolve().parents[2]


def test_warm_cache_messages_equal_cold_ones(tmp_path: Path) -> None:
    p = LotParams(aisles=4, cross_aisles=4, occupancy=0.3, seed=5)
    gen = make_lot(p, tmp_path / "lot", "lot", avp=[AvpSpec(f"a{i}", 2.0 + 4.0 * i) for i in range(4)]).sumocfg
    built = 0
    for cfgf in (ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg", gen):
        warm = load_scenario(cfgf)
        bays = sorted(warm.bays)
        for k, vid in enumerate(warm.avp_ids[:4]):
            occ = set(bays[k: k + 9 * k])
            got = _message(warm, vid, occ)
            assert got == _message(load_scenario(cfgf), vid, occ), (cfgf.name, vid)
            built += isinstance(got, V2IMessage)
    assert built >= 6


def _message(sc: Scenario, vid: str, occ: set[str]) -> V2IMessage | str:
    try:
        return build_message(sc, vid, occupied=occ, rear_to_front=3.6)
    except NoFreeBayError as exc:  # a vehicle with fixed bays that are all occupied: the same error
        return str(exc)
