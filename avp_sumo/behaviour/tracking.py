"""Object tracking and sensor-health monitoring (addition to the paper, issue 15).

Between the sensor model (:mod:`avp_sumo.behaviour.sensing`) and the detections
(:mod:`avp_sumo.behaviour.detections`) of one AVP:

* :class:`Tracker` keeps one constant-velocity Kalman filter per object (state
  x, y, vx, vy: m, m/s, internal frame), associates each step's measurements to
  the predicted tracks by minimum total Mahalanobis distance
  (``scipy.optimize.linear_sum_assignment``), and outputs a
  :class:`~avp_sumo.behaviour.sensing.Perception` of the tracks: filtered
  poses, footprints grown by the position uncertainty, speeds shrunk towards 0
  by the velocity uncertainty. A track missed although it should have been
  visible (dropout) is reported at its predicted pose until ``coast_time``;
  one that left the sensors' view (occluded, out of range) is not, exactly as
  the raw sensor model behaves.
* :class:`SensorHealth` compares, per sensor, the tracks it should have seen
  (predicted inside its sector, line of sight clear of the other tracks) with
  those it did see, over a sliding window, and reports how far the healthy
  sensors see ahead / behind (:class:`PerceptionHealth`).

With noise-free sensors (the paper scenario) the filter passes measurements
through unchanged and no margin is added, so the stack behaves as without it.

Association uses positions only; the ids carried by the measurements are kept
as the tracks' labels (bookkeeping for events and logs, never for decisions).
Everything is per vehicle and works on the arrays of one Perception, so it can
be batched over AVPs later.
"""

from __future__ import annotations

import math
import os
import sys
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from avp_sumo.behaviour.config import SensorConfig, TrackingConfig
from avp_sumo.behaviour.sensing import N_SAMPLES, SENSOR_BITS, Perception, Sensor, SensorModel, _occluded, _samples
from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import VehicleState
from avp_sumo.geometry import wrap_angles

_BIG = 1e12  # cost of an inadmissible pair in the assignment
_EYE4 = np.eye(4)
_V_STAND = 0.3  # m/s; a track slower than this is kept while out of view for hold_time
_ONES9 = np.ones(N_SAMPLES, dtype=np.uint8)


_LSA: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None


def _linear_sum_assignment() -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """``scipy.optimize.linear_sum_assignment``, loaded without importing the rest of scipy.optimize.

    That function is the compiled ``scipy.optimize._lsap`` module's own; importing it the usual way
    runs ``scipy/optimize/__init__.py``, which imports all of scipy.optimize (about 1 s, in every
    process of a sweep). The extension file is loaded by itself instead (the same function, so the
    same assignments), and the usual import is the fallback.
    """
    global _LSA
    if _LSA is None:
        so = sys.modules.get("scipy.optimize")
        if so is not None:
            _LSA = so.linear_sum_assignment
        else:
            _LSA = _load_lsap()
    return _LSA


def _load_lsap() -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    import importlib.machinery
    import importlib.util

    import scipy

    for folder in scipy.__path__:
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            path = os.path.join(folder, "optimize", "_lsap" + suffix)
            if not os.path.isfile(path):
                continue
            try:
                loader = importlib.machinery.ExtensionFileLoader("scipy.optimize._lsap", path)
                spec = importlib.util.spec_from_file_location("scipy.optimize._lsap", path, loader=loader)
                if spec is None:
                    continue
                mod = importlib.util.module_from_spec(spec)
                loader.exec_module(mod)
                return mod.linear_sum_assignment  # type: ignore[no-any-return]
            except (ImportError, AttributeError, OSError):
                break
    from scipy.optimize import linear_sum_assignment

    return linear_sum_assignment  # type: ignore[no-any-return]


@dataclass(frozen=True, eq=False)
class TrackedPerception:
    """The tracker's output at one instant.

    ``perception``: the tracks as a Perception (ids = track labels; length and
    width include the margins; ``sensors`` = 0 for a coasted track);
    ``sigma_pos``/``sigma_vel``: 1-σ position (m) and velocity (m/s)
    uncertainty per row; ``coasted``: reported at its predicted pose (missed
    this step); ``margin``: the footprint growth per side (m).
    """

    perception: Perception
    sigma_pos: np.ndarray
    sigma_vel: np.ndarray
    coasted: np.ndarray
    margin: np.ndarray


@dataclass(frozen=True, slots=True)
class SensorStatus:
    """One sensor over the health window: ``state`` ok / degraded / blind / unknown (too few expectations)."""

    name: str
    state: str
    expected: int
    hits: int
    range: float  # m, the free-space range it reports

    @property
    def ratio(self) -> float | None:
        return None if self.expected == 0 else self.hits / self.expected

    @property
    def usable(self) -> bool:
        """Trusted for free space: not degraded or blind (unknown counts as usable: no evidence against it)."""
        return self.state in ("ok", "unknown")


@dataclass(frozen=True, slots=True)
class PerceptionHealth:
    """Sensor health at one instant.

    ``sensors`` in :data:`SENSOR_BITS` order; ``fused``: the all-sensor status
    (a track expected by any sensor, seen by any); ``seen_ahead`` /
    ``seen_behind``: how far (m) beyond the front / rear bumper the usable
    sensors reach along the vehicle axis; ``starting``: the start-up check is
    pending (see :class:`~avp_sumo.behaviour.config.TrackingConfig`).
    """

    t: float
    sensors: tuple[SensorStatus, ...]
    fused: SensorStatus
    seen_ahead: float
    seen_behind: float
    starting: bool = False

    def fault(self, direction: int, seen_min: float) -> str | None:
        """Why the path in ``direction`` (+1 forward, −1 reverse) cannot be seen as free, or None."""
        if self.starting:
            return "start-up check: no object seen again where it was expected yet"
        if self.fused.state in ("degraded", "blind"):
            return (f"detections missing: {self.fused.hits} of {self.fused.expected} expected returns "
                    f"in the last window")
        seen = self.seen_ahead if direction >= 0 else self.seen_behind
        if seen < seen_min:
            bad = [s.name for s in self.sensors if not s.usable]
            why = f" ({', '.join(bad)} {'is' if len(bad) == 1 else 'are'} not healthy)" if bad else ""
            return f"path {'ahead' if direction >= 0 else 'behind'} visible for {seen:.1f} m only{why}"
        return None

    def as_dict(self) -> dict[str, object]:
        return {"fused": self.fused.state, "seen_ahead_m": round(self.seen_ahead, 2),
                "seen_behind_m": round(self.seen_behind, 2),
                "sensors": {s.name: s.state for s in self.sensors}}


@dataclass(frozen=True, eq=False)
class Prediction:
    """The tracks predicted to ``t`` (s) from revision ``rev`` of a :class:`Tracker`: state ``X`` (N, 4),
    covariance ``P`` (N, 4, 4), heading variance ``ph`` (N,) (rad²)."""

    t: float
    rev: int
    X: np.ndarray
    P: np.ndarray
    ph: np.ndarray


class Tracker:
    """Multi-object tracker of one AVP: :meth:`update` once per step with the step's Perception.

    Long class: predict, associate, update and output work on the same track arrays (a struct of arrays);
    :meth:`update` says why it is one pass.
    """

    def __init__(self, cfg: TrackingConfig, sensors: SensorConfig) -> None:
        self.cfg = cfg
        self.r_pos = sensors.noise_std ** 2
        self.r_speed = sensors.speed_noise_std ** 2
        self.r_head = math.radians(sensors.heading_noise_std_deg) ** 2
        self.exact = self.r_pos == 0.0 and self.r_speed == 0.0 and self.r_head == 0.0
        self._next = 0
        self._t: float | None = None  # s, time the tracks were last predicted to
        self._t_update: float | None = None  # s, time of the last update (the miss clock's step)
        z = np.zeros(0)
        self.X = np.zeros((0, 4))  # x, y, vx, vy
        self.P = np.zeros((0, 4, 4))
        self.h = z  # heading (rad)
        self.ph = z  # heading variance (rad²)
        self.length = z
        self.width = z
        self.parked = np.zeros(0, dtype=bool)
        self.person = np.zeros(0, dtype=bool)
        self.last_seen = z
        self.hits = np.zeros(0, dtype=int)
        self.missed = z  # s missed while it should have been seen
        self.in_view = np.zeros(0, dtype=bool)  # expected at every step since its last hit
        self.last_evidence = np.zeros(0, dtype=bool)
        self.last_born = np.zeros(0, dtype=int)  # measurement rows that started a track in the last update
        self.last_born_excused = np.zeros(0, dtype=bool)
        self.labels: list[str] = []
        self.last_keep = np.zeros(0, dtype=bool)
        self.last_jumped = np.zeros(0, dtype=bool)  # rows (after the update) kept this step although jumped
        self._rev = 0  # changes with every change of the tracks (a Prediction is for one revision)
        self._fq: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def __len__(self) -> int:
        return len(self.labels)

    def reset(self) -> None:
        """Forget every track."""
        keep = np.zeros(len(self), dtype=bool)
        self._select(keep)
        self._rev += 1
        self._t = None
        self._t_update = None

    # -- the filter ------------------------------------------------------------------------
    def predict(self, t: float) -> None:
        """Propagate every track to time ``t`` (s) at constant velocity."""
        self.adopt(self.predicted(t))

    def predicted(self, t: float) -> Prediction:
        """What :meth:`predict` to ``t`` would make of the tracks, without changing them (the batched
        tick computes it ahead, :mod:`avp_sumo.behaviour.batch_tracking`)."""
        dt = 0.0 if self._t is None else max(0.0, t - self._t)
        if dt <= 0.0 or len(self) == 0:
            return Prediction(t, self._rev, self.X, self.P, self.ph)
        F, Q = self._motion(dt)
        return Prediction(t, self._rev, self.X @ F.T, F @ self.P @ F.T + Q,
                          self.ph + (math.radians(self.cfg.heading_rate_std_deg) * dt) ** 2)

    def adopt(self, pred: Prediction) -> None:
        """Take ``pred`` (from :meth:`predicted` on the present tracks) as the tracks' state."""
        if pred.rev != self._rev:
            raise ValueError("Tracker.adopt: the prediction was made for other tracks")
        self._t = pred.t
        self.X, self.P, self.ph = pred.X, pred.P, pred.ph
        self._rev += 1

    def _motion(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """The transition F and process noise Q over ``dt`` s (read-only; cached: dt is nearly always Ts)."""
        fq = self._fq.get(dt)
        if fq is None:
            F = np.array([[1, 0, dt, 0], [0, 1, 0, dt], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=float)
            q = self.cfg.accel_std ** 2
            a, b, c = q * dt ** 4 / 4.0, q * dt ** 3 / 2.0, q * dt ** 2
            Q = np.array([[a, 0, b, 0], [0, a, 0, b], [b, 0, c, 0], [0, b, 0, c]])
            F.setflags(write=False)
            Q.setflags(write=False)
            if len(self._fq) > 8:  # irregular steps: keep the cache small
                self._fq.clear()
            fq = self._fq[dt] = (F, Q)
        return fq

    def _meas(self, p: Perception) -> tuple[np.ndarray, np.ndarray | None]:
        """Measurement vectors (K, 4) and their covariances (K, 4, 4) from the sensors' noise figures
        (None for exact sensors: all zero)."""
        z = np.empty((len(p), 4))
        z[:, 0], z[:, 1] = p.x, p.y
        z[:, 2], z[:, 3] = p.speed * np.cos(p.heading), p.speed * np.sin(p.heading)
        if self.exact:
            return z, None
        rv = self.r_speed + p.speed ** 2 * self.r_head  # velocity variance: speed and heading noise
        R = np.zeros((len(p), 4, 4))
        R[:, 0, 0] = R[:, 1, 1] = self.r_pos
        R[:, 2, 2] = R[:, 3, 3] = rv
        return z, R

    def associate(self, p: Perception) -> tuple[np.ndarray, np.ndarray]:
        """(track rows, measurement rows) of the admissible minimum-cost assignment."""
        n, k = len(self), len(p)
        if n == 0 or k == 0:
            return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
        dx = p.x[None, :] - self.X[:, 0:1]
        dy = p.y[None, :] - self.X[:, 1:2]
        # position innovation covariance S = P_pos + R_pos (2x2 per track), inverted in closed form
        sxx = self.P[:, 0, 0][:, None] + self.r_pos
        syy = self.P[:, 1, 1][:, None] + self.r_pos
        sxy = self.P[:, 0, 1][:, None]
        det = np.maximum(sxx * syy - sxy * sxy, 1e-12)
        d2 = (syy * dx * dx - 2.0 * sxy * dx * dy + sxx * dy * dy) / det
        e2 = dx * dx + dy * dy
        ok = (d2 <= self.cfg.gate_sigma ** 2) | (e2 <= self.cfg.gate_min ** 2)
        cost = np.where(ok, d2, _BIG)
        rows, cols = _linear_sum_assignment()(cost)
        good = ok[rows, cols]
        return rows[good], cols[good]

    def update(self, t: float, p: Perception, expected: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Predict to ``t``, associate ``p``, correct, start and drop tracks.

        ``expected`` (N,): the tracks that should have been seen now (see
        :meth:`SensorHealth.expected`); only missing those counts towards
        ``coast_time``, a track out of view (occluded) is kept for
        ``hold_time`` if it stands, else ``coast_time``. Returns (track row of
        each measurement (K,), hit mask of the tracks (N,), sensor mask of the
        tracks this step (N,)), rows of the track arrays after the update.

        One pass on purpose: predict, associate, correct, start and drop act in this order on the same track arrays
        and masks of one step.
        """
        # the step since the last update, not since the last predict: the pipeline predicts to t before
        # it asks what should be seen, and a dt from the predict left the miss clock at 0 for ever
        dt = 0.0 if self._t_update is None else max(0.0, t - self._t_update)
        self._t_update = t
        self.predict(t)
        self._rev += 1
        n0 = len(self)
        if expected is None or expected.size != n0:
            expected = np.zeros(n0, dtype=bool)
        # evidence: expected now and in view at every step since its last hit (a track that was out of
        # view may have moved meanwhile: seeing it again or not says nothing about the sensors)
        evidence = self.in_view & expected
        stale = expected & ~self.in_view
        self.in_view = self.in_view & expected
        self.missed = self.missed + np.where(evidence, dt, 0.0)
        self.last_evidence = evidence
        ti, mi = self.associate(p)
        z, R = self._meas(p)
        if ti.size:
            if self.exact:
                # exact sensors: the estimate is the measurement (K = I, P = 0)
                self.X[ti] = z[mi]
                self.P[ti] = 0.0
                self.h[ti] = p.heading[mi]
                self.ph[ti] = 0.0
            else:
                assert R is not None
                Pp = self.P[ti]
                S = Pp + R[mi]
                K = np.linalg.solve(S.transpose(0, 2, 1), Pp.transpose(0, 2, 1)).transpose(0, 2, 1)  # P S⁻¹
                innov = z[mi] - self.X[ti]
                self.X[ti] = self.X[ti] + np.einsum("kij,kj->ki", K, innov)
                IK = _EYE4 - K
                # Joseph form: stays symmetric positive semi-definite
                self.P[ti] = IK @ Pp @ IK.transpose(0, 2, 1) + K @ R[mi] @ K.transpose(0, 2, 1)
                ph = self.ph[ti]
                g = ph / np.maximum(ph + self.r_head, 1e-12)
                self.h[ti] = wrap_angles(self.h[ti] + g * wrap_angles(p.heading[mi] - self.h[ti]))
                self.ph[ti] = (1.0 - g) * ph
            self.length[ti] = p.length[mi]
            self.width[ti] = p.width[mi]
            self.parked[ti] = p.parked[mi]
            self.person[ti] = p.person[mi]
            self.last_seen[ti] = t
            self.missed[ti] = 0.0
            self.in_view[ti] = True
            self.hits[ti] += 1
        n_old = len(self)
        hit = np.zeros(n_old, dtype=bool)
        hit[ti] = True
        smask = np.zeros(n_old, dtype=np.uint8)
        smask[ti] = p.sensors[mi]
        row_of = np.full(len(p), -1, dtype=int)
        row_of[mi] = ti
        unmatched = np.ones(len(p), dtype=bool)
        unmatched[mi] = False
        new = unmatched.nonzero()[0]  # = np.setdiff1d(np.arange(len(p)), mi)
        vanished, jumped = self._vanished(ti, new, p, n0)
        self.last_born = new
        self.last_born_excused = np.zeros(new.size, dtype=bool)
        if vanished.any() and new.size:  # the other half of a jump
            d = np.hypot(p.x[new][:, None] - self.X[:n0][vanished, 0][None, :],
                         p.y[new][:, None] - self.X[:n0][vanished, 1][None, :])
            self.last_born_excused = (d <= self.cfg.jump_gate).any(axis=1)
        if vanished.any():
            # not a missed return: the object moved off its prediction (parked into its bay, a
            # duplicate of another track); no evidence about the sensors, and the track goes
            self.last_evidence = evidence = evidence & ~vanished
        if new.size:
            P0 = np.zeros((new.size, 4, 4))
            if R is not None:
                P0[:, :, :] = R[new]
            self.X = np.vstack([self.X, z[new]])
            self.P = np.concatenate([self.P, P0])
            self.h = np.concatenate([self.h, p.heading[new]])
            self.ph = np.concatenate([self.ph, np.full(new.size, self.r_head)])
            self.length = np.concatenate([self.length, p.length[new]])
            self.width = np.concatenate([self.width, p.width[new]])
            self.parked = np.concatenate([self.parked, p.parked[new]])
            self.person = np.concatenate([self.person, p.person[new]])
            self.last_seen = np.concatenate([self.last_seen, np.full(new.size, t)])
            self.hits = np.concatenate([self.hits, np.ones(new.size, dtype=int)])
            self.missed = np.concatenate([self.missed, np.zeros(new.size)])
            self.in_view = np.concatenate([self.in_view, np.ones(new.size, dtype=bool)])
            used = set(self.labels)
            for m in new.tolist():
                self.labels.append(self._label(p.ids[m], used))
            row_of[new] = np.arange(n_old, n_old + new.size)
            hit = np.concatenate([hit, np.ones(new.size, dtype=bool)])
            smask = np.concatenate([smask, p.sensors[new]])
        unseen = t - self.last_seen
        standing = np.hypot(self.X[:, 2], self.X[:, 3]) < _V_STAND
        # a jump is kept (and reported at its prediction, out of view) for this step: with dropout a car
        # standing in the aisle was taken for one jumped into a bay whenever a parked car of its size was
        # seen again within jump_gate, dropped, and the AVP behind drove into it (soak, dropout 0.5)
        self.in_view[:n0] &= ~jumped
        self.last_jumped = np.concatenate([jumped, np.zeros(len(self) - n0, dtype=bool)])
        gone = np.concatenate([(stale & ~hit[:n0]) | (vanished & ~jumped),  # back in view and not there / moved away
                               np.zeros(len(self) - n0, dtype=bool)])
        keep = (self.missed <= self.cfg.coast_time + 1e-9) & ~gone & \
            (unseen <= np.where(standing, self.cfg.hold_time, self.cfg.coast_time) + 1e-9)
        self.last_keep = keep  # over the rows before the update, then the new tracks
        self.last_jumped = self.last_jumped[keep]
        if not keep.all():
            remap = np.cumsum(keep) - 1
            row_of = np.where(row_of >= 0, remap[np.maximum(row_of, 0)], -1)
            hit, smask = hit[keep], smask[keep]
            self._select(keep)
        return row_of, hit, smask

    def _vanished(self, ti: np.ndarray, new: np.ndarray, p: Perception, n0: int) -> tuple[np.ndarray, np.ndarray]:
        """Missed tracks (of the first ``n0``) explained without a missed return, and those of them
        explained by a jump only: two (N0,) booleans.

        A duplicate: its centre within half a car width of a track updated this step. A jump: a
        new measurement of the same size within ``jump_gate`` m (SUMO places a parking car into its
        bay in one step, as our instant placement does).
        """
        out = np.zeros(n0, dtype=bool)
        jump = np.zeros(n0, dtype=bool)
        missed = np.ones(n0, dtype=bool)
        missed[ti] = False
        cand = missed.nonzero()[0]
        if cand.size == 0:
            return out, jump
        cx, cy = self.X[cand, 0], self.X[cand, 1]
        if ti.size:
            d = np.hypot(cx[:, None] - self.X[ti, 0][None, :], cy[:, None] - self.X[ti, 1][None, :])
            lim = 0.5 * np.minimum(self.width[cand][:, None], self.width[ti][None, :])
            out[cand[(d < lim).any(axis=1)]] = True
        if new.size and self.cfg.jump_gate > 0.0:
            d = np.hypot(cx[:, None] - p.x[new][None, :], cy[:, None] - p.y[new][None, :])
            same = (np.abs(self.length[cand][:, None] - p.length[new][None, :]) < 0.5) & \
                (np.abs(self.width[cand][:, None] - p.width[new][None, :]) < 0.3)
            jump[cand[((d <= self.cfg.jump_gate) & same).any(axis=1)]] = True
            jump &= ~out
            out |= jump
        return out, jump

    def _label(self, oid: str, used: set[str]) -> str:
        """A unique label for a new track: the measurement's id, suffixed when a track already has it."""
        label = oid
        while label in used:
            self._next += 1
            label = f"{oid}#{self._next}"
        used.add(label)
        return label

    def _select(self, keep: np.ndarray) -> None:
        self.X, self.P, self.h, self.ph = self.X[keep], self.P[keep], self.h[keep], self.ph[keep]
        self.length, self.width, self.parked = self.length[keep], self.width[keep], self.parked[keep]
        self.person = self.person[keep]
        self.last_seen, self.hits, self.missed = self.last_seen[keep], self.hits[keep], self.missed[keep]
        self.in_view = self.in_view[keep]
        self.labels = [lb for lb, k in zip(self.labels, keep.tolist(), strict=True) if k]

    # -- uncertainty -------------------------------------------------------------------------
    def sigma_pos(self) -> np.ndarray:
        """1-σ position uncertainty (m) per track: √ of the larger eigenvalue of the 2x2 block."""
        return sigma_pos(self.P)

    def sigma_vel(self) -> np.ndarray:
        a, b, c = self.P[:, 2, 2], self.P[:, 2, 3], self.P[:, 3, 3]
        return np.sqrt(np.maximum(0.5 * (a + c) + np.sqrt(0.25 * (a - c) ** 2 + b * b), 0.0))

    def output(self, p: Perception, row_of: np.ndarray, report: np.ndarray, ego_sigma: float = 0.0,
               sigma_pos: np.ndarray | None = None) -> TrackedPerception:
        """The tracks as a Perception: the measured ones in measurement order, then the ``report``-ed coasted ones.

        ``report`` (N,) marks the missed tracks to report at their predicted pose; ``ego_sigma``
        (m): the ego's own position σ (localisation), which adds to every track's in the margins;
        ``sigma_pos``: :meth:`sigma_pos` of the present tracks when the caller has it already.
        """
        cfg = self.cfg
        measured = row_of >= 0
        rows = row_of[measured]
        seen = np.zeros(len(self), dtype=bool)
        seen[rows] = True
        extra = (report & ~seen).nonzero()[0]
        order = np.concatenate([rows, extra]).astype(int)
        sp_all = self.sigma_pos() if sigma_pos is None else sigma_pos
        sv_all = self.sigma_vel()
        sp, sv = sp_all[order], sv_all[order]
        margin = np.minimum(cfg.margin_sigma * np.sqrt(sp * sp + ego_sigma * ego_sigma), cfg.margin_max)
        h = self.h[order]
        c, s = np.cos(h), np.sin(h)
        speed = self.X[order, 2] * c + self.X[order, 3] * s
        if self.exact:  # exact sensors: the measured speed itself (the projection rounds it)
            speed[: rows.size] = p.speed[measured]
        if cfg.speed_margin_sigma > 0.0:
            speed = np.sign(speed) * np.maximum(np.abs(speed) - cfg.speed_margin_sigma * sv, 0.0)
        sensors = np.zeros(order.size, dtype=np.uint8)
        sensors[: rows.size] = p.sensors[measured]
        index = np.full(order.size, -1, dtype=int)
        index[: rows.size] = p.index[measured]
        coasted = np.zeros(order.size, dtype=bool)
        coasted[rows.size:] = True
        # (indexing with ``order`` copies already: the output shares no memory with the tracks)
        out = Perception(p.t, p.ego, index, tuple(self.labels[i] for i in order.tolist()),
                         self.X[order, 0], self.X[order, 1], h,
                         self.length[order] + 2.0 * margin, self.width[order] + 2.0 * margin, speed,
                         self.parked[order], sensors, self.person[order], p.coverage)
        return TrackedPerception(out, sp, sv, coasted, margin)


def sigma_pos(P: np.ndarray) -> np.ndarray:
    """:meth:`Tracker.sigma_pos` of covariances ``P`` (N, 4, 4): m."""
    a, b, c = P[:, 0, 0], P[:, 0, 1], P[:, 1, 1]
    return np.sqrt(np.maximum(0.5 * (a + c) + np.sqrt(0.25 * (a - c) ** 2 + b * b), 0.0))


class _Geometry:
    """The sensor set of :class:`SensorHealth` as arrays (one row per sensor, :data:`SENSOR_BITS` order).

    ``apex`` (S, 1, 1): each sensor's apex (m ahead of the rear axle); ``front``: rows of the
    sectored sensors, ``fov_lim`` (F, 1, 1) their shrunk half field of view (rad); ``origins``: the
    distinct line-of-sight origins (m), ``los`` (S,) the one of each sensor (the front-most front
    sensor's for the sectored ones, the footprint centre for the all-round ones).
    """

    __slots__ = ("apex", "front", "fov_lim", "origins", "origin_arr", "los", "los_sorted", "los_starts")

    def __init__(self, sensors: tuple[Sensor, ...], front_origin: float, centre: float, fov_margin_deg: float) -> None:
        fov_m = math.radians(fov_margin_deg)
        self.apex = np.array([sen.origin for sen in sensors], dtype=float)[:, None, None]
        self.front = np.array([i for i, sen in enumerate(sensors) if sen.half_fov < math.pi], dtype=np.intp)
        self.fov_lim = np.array([sensors[i].half_fov - fov_m for i in self.front.tolist()], dtype=float)[:, None, None]
        los = [front_origin if sen.half_fov < math.pi else centre for sen in sensors]
        self.origins = tuple(dict.fromkeys(los))
        self.origin_arr = np.array(self.origins, dtype=float)
        self.los = np.array([self.origins.index(o) for o in los], dtype=np.intp)
        self.los_sorted = bool(np.all(np.diff(self.los) >= 0))  # each origin's sensors in one run of rows
        self.los_starts = np.searchsorted(self.los, np.arange(len(self.origins)))


class SensorHealth:
    """Expected vs actual returns per sensor over a sliding window (see :class:`TrackingConfig`).

    Long class: its methods share the sliding-window bookkeeping of every sensor.
    """

    def __init__(self, cfg: TrackingConfig, sensors: SensorConfig, vehicle: VehicleConfig,
                 model: SensorModel | None = None) -> None:
        self.cfg = cfg
        self.vehicle = vehicle
        self.min_points = min(9, sensors.min_visible_points + 2)
        self.occlusion = sensors.occlusion
        sm = model if model is not None else SensorModel(sensors, vehicle)
        self.sensors: tuple[Sensor, ...] = tuple(sorted(sm.sensors, key=lambda sen: list(SENSOR_BITS).index(sen.name)))
        front = [sen.origin for sen in self.sensors if sen.half_fov < math.pi]
        self.front_origin = max(front) if front else vehicle.rear_to_centre
        self._geom = _Geometry(self.sensors, self.front_origin, vehicle.rear_to_centre, cfg.fov_margin_deg)
        self._hist: deque[tuple[float, np.ndarray, np.ndarray]] = deque()
        self._sums = np.zeros((2, len(self.sensors) + 1), dtype=np.int64)  # expected, hits over _hist
        self._bits = np.array([SENSOR_BITS[sen.name] for sen in self.sensors], dtype=np.uint8)[:, None]
        self._judged: dict[str, str] = {}
        self._t_first: float | None = None
        self._steps = 0
        self.confirmed = False  # a track seen again where it was expected (the start-up check)
        self._seen_any = False  # anything detected since the start
        self.total_expected = 0  # fused expectations since the start (a track expected by some sensor)
        self.total_missed = 0  # of which seen by none
        self.last: PerceptionHealth | None = None

    def expected(self, ego: VehicleState, tr: Tracker, ranges: np.ndarray) -> np.ndarray:
        """(S, N) which tracks each sensor should see now (predicted poses, ``ranges`` per sensor in m)."""
        return self.visible(ego, tr.X[:, 0], tr.X[:, 1], tr.h, tr.length, tr.width, ranges,
                            (tr.X[:, 0], tr.X[:, 1], tr.h, tr.length, tr.width, tr.sigma_pos()), owned=True)

    @property
    def geometry_key(self) -> tuple[object, ...]:
        """What :meth:`visible` depends on besides its arguments: monitors with equal keys compute alike
        (the batched tick groups them, :mod:`avp_sumo.behaviour.batch_tracking`)."""
        c = self.cfg
        return (self.sensors, self.front_origin, self.vehicle.rear_to_centre, c.fov_margin_deg, c.coverage_shrink,
                c.occlusion_margin, self.min_points, self.occlusion)

    def visible(self, ego: VehicleState, x: np.ndarray, y: np.ndarray, h: np.ndarray, length: np.ndarray,
                width: np.ndarray, ranges: np.ndarray, occluders: tuple[np.ndarray, ...], owned: bool = False
                ) -> np.ndarray:
        """(S, N) which of N footprints (centres x, y, headings h, sizes; internal frame) each sensor
        surely sees from ``ego``: ≥ ``min_points`` sample points inside its shrunk sector with lines
        of sight clear of the ``occluders`` (x, y, h, length, width, σ; grown by
        ``occlusion_margin`` + σ). ``owned``: the footprints are the occluders themselves (each
        one's own footprint does not hide it).

        All sensors at once, and the lines of sight of both origins in one call of the multi-scene
        occlusion routine, only for the sample points inside some sensor's sector: the same
        element-wise arithmetic as one test per sensor and origin (``tests/unit/test_tracking.py``
        keeps that version as the reference)."""
        n = len(x)
        if n == 0:
            return np.zeros((len(self.sensors), 0), dtype=bool)
        g = self._geom
        c, s = math.cos(ego.theta), math.sin(ego.theta)
        dx, dy = x - ego.x, y - ego.y
        u, v = c * dx + s * dy, -s * dx + c * dy
        hr = h - ego.theta
        ch, sh = np.cos(hr), np.sin(hr)
        px, py = _samples(u, v, ch, sh, length, width)  # (N, 9) ego frame, rear axle origin
        qx = px - g.apex  # (S, N, 9) relative to each sensor's apex
        inside = np.hypot(qx, py) < (self.cfg.coverage_shrink * ranges)[:, None, None]
        if g.front.size:
            inside[g.front] &= np.abs(np.arctan2(py, qx[g.front])) <= g.fov_lim
        ox = occluders[0]
        if self.occlusion and len(ox):
            hidden = self._hidden(ego, c, s, u, v, hr, ch, sh, px, py, inside, occluders, owned)
            inside &= ~hidden[g.los]
        return (inside.view(np.uint8).reshape(-1, N_SAMPLES) @ _ONES9).reshape(len(self.sensors), n) \
            >= self.min_points

    def _hidden(self, ego: VehicleState, c: float, s: float, u: np.ndarray, v: np.ndarray, hr: np.ndarray,
                ch: np.ndarray, sh: np.ndarray, px: np.ndarray, py: np.ndarray, inside: np.ndarray,
                occluders: tuple[np.ndarray, ...], owned: bool) -> np.ndarray:
        """(origins, N, 9): the sample points hidden from each line-of-sight origin (only those inside
        a sensor sector of that origin are tested; the others stay False)."""
        g = self._geom
        ox, oy, oh, ol, ow, osig = occluders
        if owned:  # the occluders are the footprints: the same ego-frame values
            ou, ov, ohr, oc, os_ = u, v, hr, ch, sh
        else:
            dx, dy = ox - ego.x, oy - ego.y
            ou, ov = c * dx + s * dy, -s * dx + c * dy
            ohr = oh - ego.theta
            oc, os_ = np.cos(ohr), np.sin(ohr)
        grow = self.cfg.occlusion_margin + osig
        hl, hw = 0.5 * ol + grow, 0.5 * ow + grow
        n_o = len(g.origins)
        need = np.logical_or.reduceat(inside, g.los_starts, axis=0) if g.los_sorted \
            else np.stack([inside[g.los == k].any(axis=0) for k in range(n_o)])
        kk = need.reshape(n_o, -1).nonzero()  # (origin, flat point) of the points to test
        hidden = np.zeros((n_o,) + px.shape, dtype=bool)
        if kk[0].size == 0:
            return hidden
        m = len(ox)
        org, flat = kk
        opos = g.origin_arr[org]
        ppx = px.ravel()[flat] - opos
        ppy = py.ravel()[flat]
        owner = (flat // N_SAMPLES + org * m) if owned else np.full(flat.size, -1)
        if n_o == 1:
            hid = _occluded(ppx, ppy, owner, None, ou - g.origins[0], ov, ohr, hl, hw, None, 1, oc, os_)
        else:
            rgrp = np.repeat(np.arange(n_o), m)
            hid = _occluded(ppx, ppy, owner, org, np.concatenate([ou - o for o in g.origins]), np.tile(ov, n_o),
                            np.tile(ohr, n_o), np.tile(hl, n_o), np.tile(hw, n_o), rgrp, n_o,
                            np.tile(oc, n_o), np.tile(os_, n_o))
        hidden.reshape(n_o, -1)[org[hid], flat[hid]] = True
        return hidden

    def update(self, t: float, ego: VehicleState, tr: Tracker, hit: np.ndarray, smask: np.ndarray,
               expected: np.ndarray, ranges: np.ndarray, births: np.ndarray | None = None,
               scene_clear: bool | None = None) -> PerceptionHealth:
        """Record this step's expectations (``expected`` (S, N) from :meth:`expected` before the update,
        re-indexed to the tracks after it) against the hits and sensor masks of the update;
        ``births`` (S, B): new tracks that should have been seen before (misses, see
        :meth:`PerceptionPipeline._births`); ``scene_clear``: the infrastructure reports nothing
        within the sensors' reach (None: not known).

        Long: the counts, each sensor's judgement, the usable range ahead and behind and the
        start-up check all read the same window of this step.
        """
        cfg = self.cfg
        got = (smask[None, :] & self._bits) != 0  # (S, N) seen by each sensor
        exp_n = expected.sum(axis=1)
        hit_n = (expected & got).sum(axis=1)
        any_exp = expected.any(axis=0)
        fused = np.array([any_exp.sum(), (any_exp & hit).sum()])
        if births is not None and births.size:
            exp_n = exp_n + births.sum(axis=1)
            fused[0] += int(births.any(axis=0).sum())
        if self._t_first is None:
            self._t_first = t
        self._steps += 1
        self.confirmed = self.confirmed or bool(fused[1] > 0)
        self.total_expected += int(fused[0])
        self.total_missed += int(fused[0] - fused[1])
        row_e, row_h = np.concatenate([exp_n, fused[:1]]), np.concatenate([hit_n, fused[1:]])
        self._hist.append((t, row_e, row_h))
        self._sums[0] += row_e
        self._sums[1] += row_h
        while self._hist and self._hist[0][0] < t - cfg.health_window + 1e-9:
            _, old_e, old_h = self._hist.popleft()
            self._sums[0] -= old_e
            self._sums[1] -= old_h
        e, g = self._sums.tolist()  # the window's totals (integers: a running sum is exact)

        def status(name: str, i: int, rng: float) -> SensorStatus:
            ei, gi = e[i], g[i]
            if rng <= 0.0:
                state = "blind"
            elif ei < cfg.health_min_expected:
                state = self._judged.get(name, "unknown")  # too little evidence: the last judgement stands
            elif gi == 0:
                state = "blind"
            elif gi < cfg.health_min * ei:
                state = "degraded"
            else:
                state = "ok"
            if rng > 0.0:
                self._judged[name] = state
            return SensorStatus(name, state, ei, gi, rng)

        rngs = ranges.tolist()
        sts = tuple(status(sen.name, i, float(rngs[i])) for i, sen in enumerate(self.sensors))
        fz = status("fused", len(self.sensors), math.inf)  # judged on the counts alone
        ahead, behind = 0.0, 0.0
        front = self.vehicle.rear_to_front_bumper
        rear = self.vehicle.rear_overhang
        for sen, st in zip(self.sensors, sts, strict=True):
            if not st.usable:
                continue
            ahead = max(ahead, sen.origin + st.range - front)
            if sen.half_fov >= math.pi:
                behind = max(behind, st.range - sen.origin - rear)
        # start-up check: from the second step on, until a track has been seen again where it was
        # expected, for at most startup_time (an empty scene cannot confirm anything)
        # (once anything was seen, only a confirmation ends it: dropout shows single returns, never pairs)
        t_first = t if self._t_first is None else self._t_first
        self._seen_any = self._seen_any or bool(smask.any())
        # an empty scene the infrastructure vouches for (nothing within the sensors' reach) needs no
        # confirmation: there is nothing to confirm, and nothing to run into
        vouched_empty = bool(scene_clear) and not self._seen_any
        starting = not self.confirmed and self._steps >= 2 and not vouched_empty and (
            t - t_first < cfg.startup_time - 1e-9 or self._seen_any)
        self.last = PerceptionHealth(t, sts, fz, max(ahead, 0.0), max(behind, 0.0), starting)
        return self.last


class PerceptionPipeline:
    """Tracker + sensor health of one AVP: raw Perception in, tracked Perception and health out."""

    def __init__(self, cfg: TrackingConfig, sensors: SensorConfig, vehicle: VehicleConfig,
                 model: SensorModel | None = None) -> None:
        self.cfg = cfg
        self.tracker = Tracker(cfg, sensors)
        self.health = SensorHealth(cfg, sensors, vehicle, model)
        nominal = model.coverage if model is not None else SensorModel(sensors, vehicle).coverage
        self._nominal = np.asarray(nominal, dtype=float)
        self._prev: tuple[VehicleState, float, np.ndarray, tuple[np.ndarray, ...]] | None = None
        self._prepared: tuple[tuple[float, float, float], np.ndarray, Prediction, np.ndarray] | None = None

    def prepare(self, ego: VehicleState, ranges: np.ndarray, pred: Prediction, expected: np.ndarray) -> None:
        """Hand in the start of the next :meth:`step`, computed elsewhere (the batched tick's one pass for
        all AVPs, :mod:`avp_sumo.behaviour.batch_tracking`): the tracks predicted to the step's time
        (``pred``, from :meth:`Tracker.predicted`) and what each sensor should see of them from ``ego``
        with ``ranges`` (``expected`` (S, N), as :meth:`SensorHealth.expected`). Used only by a step at
        ``pred.t`` from the same pose and ranges on the tracks it was made for, and only once."""
        self._prepared = ((ego.x, ego.y, ego.theta), ranges, pred, expected)

    def _take_prepared(self, t: float, ego: VehicleState, ranges: np.ndarray) -> np.ndarray | None:
        """The prepared expectations for this step (the prediction adopted), or None (then predict here)."""
        pre, self._prepared = self._prepared, None
        if pre is None:
            return None
        pose, rng, pred, exp = pre
        if pred.t != t or pred.rev != self.tracker._rev or pose != (ego.x, ego.y, ego.theta) or not (
                rng is ranges or np.array_equal(rng, ranges)):
            return None
        self.tracker.adopt(pred)
        return exp

    def step(self, t: float, ego: VehicleState, p: Perception, ego_sigma: float = 0.0,
             scene_clear: bool | None = None) -> tuple[TrackedPerception, PerceptionHealth]:
        """Track ``p`` (perceived from ``ego`` at ``t``); ``ego_sigma``: the ego's position σ (m);
        ``scene_clear``: the infrastructure reports nothing within the sensors' reach (start-up check)."""
        tr = self.tracker
        ranges = self._nominal if p.coverage is None else np.asarray(p.coverage, dtype=float)
        exp = self._take_prepared(t, ego, ranges)
        if exp is None:
            tr.predict(t)
            exp = self.health.expected(ego, tr, ranges)  # before the update: what should be seen now
        row_of, hit, smask = tr.update(t, p, exp.any(axis=0))
        exp &= tr.last_evidence[None, :]  # only tracks in view all along are evidence
        # onto the tracks after the update: tracks are only appended (new ones: not expected) and
        # filtered (tr.last_keep), so the survivors keep their order
        n_new = tr.last_keep.size - exp.shape[1]
        exp_now = np.concatenate([exp, np.zeros((exp.shape[0], n_new), dtype=bool)], axis=1)[:, tr.last_keep]
        births = self._births(t, p)
        health = self.health.update(t, ego, tr, hit, smask, exp_now, ranges, births, scene_clear)
        sig = tr.sigma_pos()  # of the tracks after the update: the next births' occluders and this output
        self._prev = (ego, t, ranges, (tr.X[:, 0].copy(), tr.X[:, 1].copy(), tr.h.copy(), tr.length.copy(),
                                       tr.width.copy(), sig))
        # a confirmed track missed where it should be visible coasts at its predicted pose (grown
        # margins) whatever the health: a car standing ahead that dropout hid for one step vanished
        # right after a resume to healthy, and the AVP drove into it (soak, dropout 0.5)
        missed = (exp_now.any(axis=0) & ~hit) | tr.last_jumped
        return tr.output(p, row_of, missed, ego_sigma, sig), health

    def _births(self, t: float, p: Perception) -> np.ndarray:
        """(S, B) new tracks each sensor should already have seen at the previous step (a missed return).

        A healthy sensor starts a track where an object enters its view (range, field of view,
        from behind another car); one that appears in the middle of its view was missed before.
        The object's previous pose is its present one moved back at its measured velocity.
        """
        tr = self.tracker
        k = tr.last_born[~tr.last_born_excused]
        if self._prev is None or k.size == 0:
            return np.zeros((len(self.health.sensors), 0), dtype=bool)
        ego0, t0, ranges0, occl = self._prev
        dt = t - t0
        c, s = np.cos(p.heading[k]), np.sin(p.heading[k])
        bx = p.x[k] - p.speed[k] * c * dt
        by = p.y[k] - p.speed[k] * s * dt
        return self.health.visible(ego0, bx, by, p.heading[k], p.length[k], p.width[k], ranges0, occl)
