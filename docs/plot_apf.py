"""Draw the artificial potential fields of the Local Planner (docs/apf.png).

    /work/venv/bin/python docs/plot_apf.py [output.png]

Uses the numpy form of avp_sumo.control.potentials with the MpcConfig defaults and the
VehicleConfig geometry; the costs shown are the terms of cost (2), W·P², for unit weights.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from avp_sumo.config import VehicleConfig  # noqa: E402
from avp_sumo.control import potentials as apf  # noqa: E402
from avp_sumo.control.config import MpcConfig  # noqa: E402
from avp_sumo.geometry import rectangle_corners  # noqa: E402


def main(out: str) -> None:
    veh, cfg = VehicleConfig(), MpcConfig()
    lane = 3.5
    half_free = 0.5 * lane - 0.5 * veh.width
    fig, ax = plt.subplots(2, 2, figsize=(11, 8.5))

    # (a) lane keeping
    e = np.linspace(-1.2, 1.2, 400)
    a = ax[0, 0]
    a.plot(e, apf.p_lane(e, half_free, cfg.lane_k_border) ** 2, label=f"P_L², k = {cfg.lane_k_border}")
    a.plot(e, (e / half_free) ** 2, "--", label="pure quadratic (k = 0)")
    for b in (-half_free, half_free):
        a.axvline(b, color="r", lw=0.8)
    a.set_ylim(0, 40)
    a.set_xlabel("lateral offset of the rear axle e (m)")
    a.set_ylabel("cost / W_L")
    a.set_title(f"P_L = r(1 + k r⁴), r = e/{half_free:.2f} m (lane {lane} m)\ncar side on the border at the red lines",
                fontsize=10)
    a.legend()

    # (b) obstacle: a parked car seen by the ego's evaluation points
    a = ax[0, 1]
    L, W, h = 4.5, 1.8, np.radians(20.0)
    infl = 0.5 * veh.width + cfg.obs_margin
    xs, ys = np.meshgrid(np.linspace(-7, 7, 300), np.linspace(-5, 5, 220))
    rho = apf.obstacle_rho(xs, ys, 0.0, 0.0, h, 0.5 * L + infl, 0.5 * W + infl, cfg.obs_power)
    cost = apf.p_obstacle(rho, cfg.obs_decay) ** 2
    cs = a.contourf(xs, ys, np.log10(np.maximum(cost, 1e-4)), levels=np.linspace(-4, 4, 17), cmap="magma_r",
                     extend="both")
    fig.colorbar(cs, ax=a, label="log10(P_o²)")
    a.contour(xs, ys, rho, levels=[1.0], colors="c", linewidths=1.5)
    r = rectangle_corners(0.0, 0.0, h, L, W)
    a.fill(r[:, 0], r[:, 1], fc="none", ec="k", lw=1.5)
    a.set_aspect("equal")
    a.set_title(f"P_o: 4.5×1.8 m car at 20°; ρ = 1 (cyan) = footprint + {infl:.2f} m\n"
                f"superellipse p = {cfg.obs_power}, P_o = exp(−{cfg.obs_decay}(ρ − 1))", fontsize=10)
    a.set_xlabel("x (m), evaluated at an ego point")
    a.set_ylabel("y (m)")

    # (c) ACC
    a = ax[1, 0]
    gap = np.linspace(0.0, 15.0, 400)
    a2 = a.twinx()
    for v in (0.0, 1.5, 3.0):
        p = apf.p_acc(gap, v, cfg.acc_d0, cfg.acc_time_headway, cfg.acc_sigma, cfg.acc_sat)
        pc = apf.p_acc_close(gap, v, cfg.acc_d0, cfg.acc_time_headway, cfg.acc_sigma, cfg.acc_k_close)
        safe = cfg.acc_d0 + cfg.acc_time_headway * v
        (ln,) = a.plot(gap, p ** 2 + pc ** 2, label=f"v = {v} m/s, safe gap {safe:.1f} m")
        a2.plot(gap, apf.acc_fade(gap, v, cfg.acc_d0, cfg.acc_time_headway, cfg.acc_fade_gap, cfg.acc_fade_width),
                ":", color=ln.get_color())
    a2.set_ylabel("speed-term fade g (dotted)")
    a2.set_ylim(0, 1.05)
    a.set_ylim(0, 40)
    a.legend(loc="center right")
    a.set_xlabel("gap to the leader, bumper to bumper (m)")
    a.set_ylabel("cost / W_ACC (solid)")
    a.set_title(f"P_ACC = {cfg.acc_sat}·tanh(e/{cfg.acc_sat})/σ, P_close = k·min(e,0)/σ, e = gap − (d0 + T_h v)\n"
                f"d0 = {cfg.acc_d0} m, T_h = {cfg.acc_time_headway} s, σ = {cfg.acc_sigma} m, k = {cfg.acc_k_close}",
                fontsize=9)

    # (d) sink
    a = ax[1, 1]
    s = np.linspace(-5.0, 30.0, 400)
    a.plot(s, apf.p_sink(s, cfg.sink_sigma) ** 2)
    a.set_xlabel("path length left to the target (m)")
    a.set_ylabel("cost / W_ACC")
    a.set_title(f"P_sink = s_left / σ, σ = {cfg.sink_sigma} m\n(active with a target, weighted by W_ACC)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else str(Path(__file__).with_name("apf.png")))
