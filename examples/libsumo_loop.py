"""A user's own libsumo loop with avp_sumo attached (headless).

    python examples/libsumo_loop.py [SCENARIO.sumocfg]
"""

from __future__ import annotations

import json
import os
import sys

import libsumo
import sumo

import avp_sumo

cfg = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "networks", "paper_lot",
                                                         "paper_lot.sumocfg")
libsumo.start([os.path.join(sumo.SUMO_HOME, "bin", "sumo"), "-c", cfg, "--step-length", "0.5",
               "--time-to-teleport", "-1", "--no-step-log", "true"])
avp = avp_sumo.attach(libsumo)  # a StepListener: controls every AVP-tagged vehicle from now on
while libsumo.simulation.getTime() < 600 and not avp.all_parked():
    libsumo.simulationStep()  # the user's loop stays in charge of time
    if int(libsumo.simulation.getTime() * 2) % 40 == 0:
        print(f"t={libsumo.simulation.getTime():6.1f}", avp.modes())
libsumo.close()
print(json.dumps([{k: a.get(k) for k in ("id", "parked", "bay", "replans", "collisions")} for a in avp.summary()]))
