"""Time the lot generator on a 10 x 10-road lot with ~2000 bays (prints figures, asserts nothing)."""

from __future__ import annotations

import tempfile
import time

from avp_sumo.infrastructure.lotgen import LotParams, lot_layout, make_lot


def main() -> None:
    p = LotParams(aisles=10, cross_aisles=10, aisle_length=50.0, bays_per_side=12, occupancy=0.6,
                  arrivals_per_hour=200.0, duration=600.0)
    with tempfile.TemporaryDirectory() as d:
        for _ in range(3):
            t0 = time.perf_counter()
            make_lot(p, d, "big")
            dt = time.perf_counter() - t0
            print(f"10x10 roads, {lot_layout(p).total_bays} bays: make_lot {dt:.2f} s")


if __name__ == "__main__":
    main()
