"""Ego localisation: simulated DGPS and IMU/odometry fused by an EKF (paper section II; issue 15).

:class:`LocalisationSensors` turns the true motion of one control interval
into what the car's sensors report: a DGPS fix of the rear-axle position (when
one is due and no outage is on), the wheel-odometry speed and the gyro's
heading increment. :class:`Ekf` fuses them; :class:`Localiser` is the pair, one
per vehicle, with the estimate the stack uses
(:attr:`Localiser.estimate`, a :class:`~avp_sumo.control.interface.VehicleState`).

EKF state s = (x, y, θ, v, b): rear-axle position (m, internal frame),
heading (rad), speed (m/s), gyro bias (rad/s). Prediction over dt with the
commanded acceleration a and the gyro increment Δθ_g (rad)::

    x += v·cos θ·dt,  y += v·sin θ·dt,  θ += Δθ_g − b·dt,  v += a·dt,  b += w_b

Updates: odometry v_odo = v (every step), DGPS (x, y) (when a fix came).
The steering angle δ and the acceleration of the estimate are the actuator
states the controller commands (known on board), not estimated.

Randomness: one numpy Generator per vehicle, seeded with the sensors' seed and
a CRC of the vehicle id, so the same seed gives the same run and two AVPs do
not share one noise stream.
"""

from __future__ import annotations

import math
import zlib

import numpy as np

from avp_sumo.behaviour.config import LocalisationConfig
from avp_sumo.behaviour.sensing import Perception
from avp_sumo.control.interface import VehicleState
from avp_sumo.geometry import wrap_angle


class LocalisationSensors:
    """DGPS, odometry and gyro of one vehicle, simulated from its true states."""

    def __init__(self, cfg: LocalisationConfig, seed: int, vehicle_id: str = "") -> None:
        self.cfg = cfg
        self.rng = np.random.default_rng([seed, zlib.crc32(vehicle_id.encode("utf-8"))])
        self._last_fix: float | None = None

    def gps_available(self, t: float) -> bool:
        """No outage at ``t`` (s)."""
        return not any(a <= t < b for a, b in self.cfg.gps_outages)

    def measure(self, t: float, dt: float, before: VehicleState, after: VehicleState
                ) -> tuple[tuple[float, float] | None, float, float]:
        """(DGPS fix (x, y) or None, odometry speed (m/s), gyro heading increment (rad)) at ``t``
        for the true motion ``before`` → ``after`` over the last ``dt`` s."""
        cfg, rng = self.cfg, self.rng
        fix = None
        period = 1.0 / cfg.gps_rate
        due = self._last_fix is None or t - self._last_fix >= period - 1e-9
        if due and self.gps_available(t):
            fix = (after.x + rng.normal(0.0, cfg.gps_std), after.y + rng.normal(0.0, cfg.gps_std))
            self._last_fix = t
        v_odo = after.v * (1.0 + cfg.odo_scale)
        if after.v != 0.0:  # a standing wheel reads 0
            v_odo += rng.normal(0.0, cfg.odo_std)
        dth = wrap_angle(after.theta - before.theta)
        gyro = dth + (math.radians(cfg.gyro_bias_deg) + rng.normal(0.0, math.radians(cfg.gyro_std_deg))) * dt
        return fix, v_odo, gyro


class Ekf:
    """The extended Kalman filter over (x, y, θ, v, gyro bias); see the module docstring."""

    def __init__(self, cfg: LocalisationConfig, x: float, y: float, theta: float, v: float = 0.0) -> None:
        self.cfg = cfg
        self.s = np.array([x, y, theta, v, 0.0])
        bias0 = max(abs(math.radians(cfg.gyro_bias_deg)), math.radians(0.5))
        self.P = np.diag([cfg.init_std ** 2, cfg.init_std ** 2, math.radians(1.0) ** 2, cfg.odo_std ** 2,
                          bias0 ** 2])

    def predict(self, dt: float, a: float, gyro: float) -> None:
        """Propagate over ``dt`` (s) with the commanded acceleration ``a`` (m/s²) and gyro increment (rad)."""
        if dt <= 0.0:
            return
        cfg = self.cfg
        x, y, th, v, b = self.s
        # mid-interval speed and heading: the car accelerates and turns during dt
        vm = v + 0.5 * a * dt
        thm = th + 0.5 * (gyro - b * dt)
        cm, sm = math.cos(thm), math.sin(thm)
        self.s = np.array([x + vm * cm * dt, y + vm * sm * dt, wrap_angle(th + gyro - b * dt), v + a * dt, b])
        F = np.eye(5)
        F[0, 2], F[0, 3], F[0, 4] = -vm * sm * dt, cm * dt, 0.5 * vm * sm * dt * dt
        F[1, 2], F[1, 3], F[1, 4] = vm * cm * dt, sm * dt, -0.5 * vm * cm * dt * dt
        F[2, 4] = -dt
        g2 = (math.radians(cfg.gyro_std_deg) * dt) ** 2  # gyro noise on the increment
        qa = (0.5 * dt) ** 2  # the commanded acceleration is not exactly what the car did (m/s per step)
        Q = np.diag([0.0, 0.0, g2, qa, (math.radians(cfg.gyro_bias_walk_deg) ** 2) * dt])
        self.P = F @ self.P @ F.T + Q

    def _update(self, z: np.ndarray, H: np.ndarray, R: np.ndarray) -> None:
        innov = z - H @ self.s
        S = H @ self.P @ H.T + R
        K = np.linalg.solve(S.T, (self.P @ H.T).T).T
        self.s = self.s + K @ innov
        self.s[2] = wrap_angle(float(self.s[2]))
        IK = np.eye(5) - K @ H
        self.P = IK @ self.P @ IK.T + K @ R @ K.T  # Joseph form

    def update_odometry(self, v_odo: float) -> None:
        H = np.zeros((1, 5))
        H[0, 3] = 1.0
        r = self.cfg.odo_std ** 2 + (abs(self.cfg.odo_scale) * abs(v_odo)) ** 2
        self._update(np.array([v_odo]), H, np.array([[r]]))

    def update_gps(self, x: float, y: float) -> None:
        H = np.zeros((2, 5))
        H[0, 0] = H[1, 1] = 1.0
        self._update(np.array([x, y]), H, np.eye(2) * self.cfg.gps_std ** 2)

    @property
    def sigma_pos(self) -> float:
        """1-σ position uncertainty (m): √ of the larger eigenvalue of the position block."""
        a, b, c = self.P[0, 0], self.P[0, 1], self.P[1, 1]
        return math.sqrt(max(0.5 * (a + c) + math.sqrt(0.25 * (a - c) ** 2 + b * b), 0.0))

    @property
    def sigma_heading(self) -> float:
        return math.sqrt(max(self.P[2, 2], 0.0))


class Localiser:
    """Sensors + EKF of one vehicle: :meth:`step` after each control interval, then read :attr:`estimate`."""

    def __init__(self, cfg: LocalisationConfig, start: VehicleState, seed: int, vehicle_id: str = "") -> None:
        self.cfg = cfg
        self.sensors = LocalisationSensors(cfg, seed, vehicle_id)
        self.ekf = Ekf(cfg, start.x, start.y, start.theta, start.v)
        self._truth = start
        self.estimate = start
        self.gps_fix = False

    def reset(self, state: VehicleState) -> None:
        """Re-initialise at a known pose (placed in a bay by the infrastructure, handed over)."""
        self.ekf = Ekf(self.cfg, state.x, state.y, state.theta, state.v)
        self._truth = state
        self.estimate = state

    def step(self, t: float, dt: float, truth: VehicleState, a_cmd: float) -> VehicleState:
        """The true state moved from the previous one to ``truth`` over ``dt`` s with the commanded
        acceleration ``a_cmd``; returns the new estimate (δ and a: the true actuator states)."""
        fix, v_odo, gyro = self.sensors.measure(t, dt, self._truth, truth)
        self.ekf.predict(dt, a_cmd, gyro)
        self.ekf.update_odometry(v_odo)
        self.gps_fix = fix is not None
        if fix is not None:
            self.ekf.update_gps(*fix)
        self._truth = truth
        x, y, th, v, _ = self.ekf.s
        self.estimate = VehicleState(float(x), float(y), float(th), float(v), truth.delta, truth.a)
        return self.estimate

    @property
    def sigma_pos(self) -> float:
        return self.ekf.sigma_pos

    def error(self) -> tuple[float, float]:
        """(position error m, heading error rad) of the estimate against the true state (for metrics only)."""
        e, s = self.estimate, self._truth
        return math.hypot(e.x - s.x, e.y - s.y), abs(wrap_angle(e.theta - s.theta))


def reexpress(p: Perception, true: VehicleState, est: VehicleState) -> Perception:
    """``p`` (perceived from the true pose, objects in the world frame) as the stack sees it.

    The sensors measure relative to the car; the stack places what they measure with its
    estimated pose. Every object is moved by the rigid transform that takes the true rear-axle
    pose to the estimated one, so relative geometry is kept and the localisation error becomes
    a common offset of the whole scene.
    """
    if len(p) == 0:
        return Perception.empty(p.t, est, p.coverage)
    dth = wrap_angle(est.theta - true.theta)
    c, s = math.cos(dth), math.sin(dth)
    dx, dy = p.x - true.x, p.y - true.y
    x = est.x + c * dx - s * dy
    y = est.y + s * dx + c * dy
    h = (p.heading + dth + math.pi) % (2.0 * math.pi) - math.pi
    return Perception(p.t, est, p.index, p.ids, x, y, h, p.length, p.width, p.speed, p.parked, p.sensors, p.person,
                      p.coverage)
