"""The same loop through TraCI, e.g. with sumo-gui:

    python examples/traci_gui.py [SCENARIO.sumocfg] [--nogui]

With --nogui it runs plain ``sumo`` over the TraCI socket (as the tests do).
"""

from __future__ import annotations

import json
import os
import sys

import sumo
import traci

import avp_sumo

args = [a for a in sys.argv[1:] if not a.startswith("--")]
gui = "--nogui" not in sys.argv
cfg = args[0] if args else os.path.join(os.path.dirname(__file__), "..", "networks", "paper_lot", "paper_lot.sumocfg")
binary = os.path.join(sumo.SUMO_HOME, "bin", "sumo-gui" if gui else "sumo")
traci.start([binary, "-c", cfg, "--step-length", "0.5", "--time-to-teleport", "-1", "--no-step-log", "true",
             *(["--start", "--quit-on-end"] if gui else [])])
avp = avp_sumo.attach(traci)
while traci.simulation.getTime() < 600 and not avp.all_parked():
    traci.simulationStep()
traci.close()
print(json.dumps([{k: a.get(k) for k in ("id", "parked", "bay", "replans", "collisions")} for a in avp.summary()]))
