"""Flights on a simulated vehicle with mocap, as the node flies them, without ROS.

One tick every ``tau`` (50 Hz): the mocap captures delivered by then go to the estimator, the
flight method chooses a setpoint, and the vehicle (:class:`TrackingVehicle`: PD tracking,
lag, rigid pendulum; or the MuJoCo quadrotor with ``plant='mujoco'``) moves until the next
tick while the mocap captures it at its own rate.
Disturbances: another cable than planned, initial swing, a knock, wind (steady or gusty),
mocap latency, noise and dropouts.

Methods:

* ``open_loop``: the greedy plan computed once per waypoint, sampled by time (the paper's);
* ``closed_loop``: :class:`~swingfree_core.flight.closed_loop.ClosedLoopPolicy` on the
  Kalman filter's swing, from take-off to the end of the hold;
* ``closed_loop_measured``: the same with position and velocity measured too (evidence for
  the choice of the reference);
* ``closed_loop_window``: the same on the least-squares estimator (evidence for the filter);
* ``dp``: the DP/LQR feedback (finite horizon of the open-loop plan's duration, then the
  infinite-horizon LQR) on the same reference and measured swing.

World frame ENU, metres, seconds, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_discrete_are

from ..defaults import HOLD_S, SWING_FEEDBACK_GAIN
from ..dynamics.estimation import MocapStateEstimator
from ..dynamics.kalman import KalmanSettings, SwingKalmanFilter
from ..dynamics.mocap import MocapChannel
from ..dynamics.models import PaperModel
from ..dynamics.state import ETA, LoadParams, P, V
from ..dynamics.vehicle import TrackingVehicle
from ..flight.closed_loop import ClosedLoopPolicy
from ..flight.plan import plan_flight
from ..planning.arrival import ArrivalRule
from ..planning.greedy import GreedyPlanner
from ..plants.mujoco_vehicle import MujocoVehicle
from .baselines import dp_lqr, linearize

__all__ = ['Disturbances', 'SegmentResult', 'fly_waypoints', 'METHODS']

METHODS = ('open_loop', 'closed_loop', 'closed_loop_measured', 'closed_loop_window', 'dp')


@dataclass(frozen=True)
class Disturbances:
    """What differs from the planning model. Angles in degrees, rates in deg/s."""

    cable_length: float = 0.62          # true cable [m]
    initial_swing_deg: tuple = (0.0, 0.0)
    knock_at: float | None = None        # seconds after the first take-off
    knock_deg_s: tuple = (40.0, 0.0)     # added (phi_dot, theta_dot)
    wind: tuple = (0.0, 0.0, 0.0)        # steady force on the load per unit mass [m/s^2]
    gust: float = 0.0                    # gust amplitude [m/s^2] (random, about 0.5 Hz)
    latency: float = 0.0                 # mocap [s]
    noise_std: float = 0.0               # mocap [m]
    dropout: float = 0.0
    mocap_rate_hz: float = 100.0
    missed_ticks: float = 0.0            # share of the node's ticks that never come (a loaded
                                         # ground station): the vehicle keeps the last setpoint
    seed: int = 0
    plant: str = 'point'                 # or 'mujoco': rotors, attitude control, slack cable


@dataclass
class SegmentResult:
    """One waypoint: figures from the true state."""

    goal: list
    max_swing_deg: float
    residual_swing_deg: float   # largest swing 3 s to 6 s after arrival
    residual_about_mean_deg: float  # the same about the window's mean angles (a wind's tilt)
    arrival_time_s: float | None
    final_distance_m: float
    series: dict = field(default_factory=dict, repr=False)


def _lqr_hold_gain(model: PaperModel) -> np.ndarray:
    A, B = linearize(model)
    Q = np.diag([1.0] * 3 + [0.1] * 3 + [50.0] * 2 + [5.0] * 2)
    R = np.eye(3)
    X = solve_discrete_are(A, B, Q, R)
    return np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A)


class _Flight:
    def __init__(self, planner: GreedyPlanner, start, dist: Disturbances, method: str,
                 kalman: KalmanSettings | None) -> None:
        self.planner, self.method, self.dist = planner, method, dist
        self.model = planner.model
        self.tau = self.model.tau
        load = LoadParams(cable_length=dist.cable_length)
        swing = np.radians(dist.initial_swing_deg)
        self.vehicle: TrackingVehicle | MujocoVehicle
        if dist.plant == 'mujoco':
            self.vehicle = MujocoVehicle(position=start, swing=swing, load=load)
        else:
            self.vehicle = TrackingVehicle(position=start, swing=swing, load=load)
        self.mocap = MocapChannel(dist.noise_std, dist.latency, dist.dropout, dist.seed)
        noise = max(dist.noise_std, 2e-4)
        self.kf = SwingKalmanFilter(self.model.load.cable_length,
                                    kalman or KalmanSettings(position_std=noise))
        self.window = MocapStateEstimator(window=0.05)
        self.rng = np.random.default_rng(dist.seed + 1)
        self._tick_rng = np.random.default_rng(dist.seed + 2)
        self.t = 0.0
        self.next_capture = 0.0
        self.reference = (np.asarray(start, float), np.zeros(3))
        self.knocked = False
        self.gust = np.zeros(3)
        self.limit = float(-planner.grid.lower[0])

    def swing(self, now: float) -> np.ndarray:
        if self.method == 'closed_loop_window':
            try:
                return self.window.state(now, 1.0)[6:10]
            except Exception:  # noqa: BLE001 - no mocap yet: assume no swing
                return np.zeros(4)
        if not self.kf.ready:
            return np.zeros(4)
        return self.kf.swing_at(now)

    def tick_missed(self) -> bool:
        """Whether the node's tick now never comes (:attr:`Disturbances.missed_ticks`)."""
        return self.dist.missed_ticks > 0.0 and self._tick_rng.random() < self.dist.missed_ticks

    def measured(self, now: float) -> np.ndarray:
        return self.kf.state_at(now) if self.kf.ready else np.zeros(10)

    def advance(self, t_first_takeoff: float) -> None:
        """Move the vehicle one tick, capturing mocap on the way."""
        t_end = self.t + self.tau
        d = self.dist
        period = 1.0 / d.mocap_rate_hz
        while True:
            t_next = min(self.next_capture, t_end)
            self.vehicle.advance(t_next - self.t)
            self.t = t_next
            if self.t >= self.next_capture - 1e-12:
                self.mocap.capture(self.t, self.vehicle.vehicle_position,
                                   self.vehicle.load_position)
                self.next_capture += period
            if self.t >= t_end - 1e-12:
                break
        if d.knock_at is not None and not self.knocked and self.t >= t_first_takeoff + d.knock_at:
            self.vehicle.knock(np.radians(d.knock_deg_s))
            self.knocked = True
        if d.gust > 0.0:  # first-order filtered noise, correlation time about 0.3 s
            self.gust += (self.tau / 0.3) * (-self.gust + d.gust * 2.5 * self.rng.normal(0, 1, 3))
        self.vehicle.load_force = np.asarray(d.wind, float) + self.gust * np.array([1, 1, 0])

    def deliver(self) -> None:
        for stamp, pv, pl in self.mocap.deliver(self.t):
            self.kf.add_vehicle(stamp, pv)
            self.kf.add_load(stamp, pl)
            self.window.add_vehicle(stamp, pv)
            self.window.add_load(stamp, pl)


def _segment_figures(times, states, goal, t_start, t_arrival, cable) -> SegmentResult:
    swing = np.degrees(np.hypot(states[:, 6], states[:, 7]))
    rel = times - t_start
    dist = np.linalg.norm(states[:, P] - goal, axis=1)
    speed = np.linalg.norm(states[:, V], axis=1)
    rule = ArrivalRule(cable_length=cable)
    inside = (dist <= rule.radius) & (speed <= rule.speed)
    # Arrival: inside the radius and slow, and never out of the radius afterwards.
    outside = np.flatnonzero(dist > rule.radius)
    after = outside[-1] + 1 if outside.size else 0
    ok = np.flatnonzero(inside & (np.arange(len(inside)) >= after))
    arrival = float(rel[ok[0]]) if ok.size else None
    t_ref = t_arrival if arrival is None else arrival
    window = (rel >= t_ref + 3.0) & (rel <= t_ref + 6.0)
    during = rel <= t_ref
    return SegmentResult(
        goal=[round(float(x), 3) for x in goal],
        max_swing_deg=float(swing[during].max()) if during.any() else float(swing.max()),
        residual_swing_deg=float(swing[window].max()) if window.any() else math.nan,
        residual_about_mean_deg=float(np.degrees(np.max(np.linalg.norm(
            states[window][:, ETA] - states[window][:, ETA].mean(axis=0), axis=1))))
        if window.any() else math.nan,
        arrival_time_s=arrival, final_distance_m=float(dist[-1]),
        series={'t': rel, 'swing_deg': swing, 'position': states[:, P]})


def fly_waypoints(planner: GreedyPlanner, start, waypoints, method: str = 'closed_loop',
                  disturbances: Disturbances = Disturbances(), max_duration: float = 15.0,
                  hold_s: float = 2 * HOLD_S, kalman: KalmanSettings | None = None,
                  keep_series: bool = False, feed_commands: bool = True,
                  feedback_gain: float = SWING_FEEDBACK_GAIN) -> list[SegmentResult]:
    """Fly ``waypoints`` in turn from ``start``, each followed by ``hold_s`` seconds at the
    goal, with ``method`` (one of :data:`METHODS`); one :class:`SegmentResult` each.
    ``feed_commands``: the filter takes the commanded accelerations too; ``feedback_gain``:
    the closed loop's observer gain on the measured swing."""
    if method not in METHODS:
        raise ValueError(f'method must be one of {METHODS}, got {method!r}')
    f = _Flight(planner, start, disturbances, method, kalman)
    arrival = ArrivalRule.for_load(planner.model.load)
    paper = PaperModel(planner.model.load, tau=planner.model.tau)
    hold_gain = _lqr_hold_gain(paper) if method == 'dp' else np.zeros((3, 10))
    results: list[SegmentResult] = []
    for goal in np.asarray(waypoints, float).reshape(-1, 3):
        # Settle the estimate before the first plan, as the node does on its first poses.
        if not results:
            for _ in range(10):
                f.advance(math.inf)
                f.deliver()
        t_start = f.t
        swing0 = f.swing(f.t)
        ref_p, ref_v = f.reference
        s0 = np.concatenate([ref_p, ref_v, swing0])
        plan = plan_flight(planner, s0, goal, max_duration, arrival)
        policy = ClosedLoopPolicy(planner, goal, ref_p, ref_v, arrival, t0=t_start,
                                  feedback_gain=feedback_gain, reference=plan.reference)
        gains = dp_lqr(plan.duration, paper).gains if method == 'dp' else []  # type: ignore
        times: list[float] = []
        states: list[np.ndarray] = []
        # Until ``hold_s`` after the later of the plan's end and the true arrival (within
        # the radius and slow), at most ``max_duration`` beyond the plan's end.
        end = t_start + plan.duration + hold_s
        cap = end + max_duration
        inside_since = None
        while f.t < end - 1e-9:
            rel_p = f.vehicle.state[P] - goal
            inside = (np.linalg.norm(rel_p) <= arrival.radius
                      and np.linalg.norm(f.vehicle.state[V]) <= arrival.speed)
            if not inside:
                inside_since = None
            elif inside_since is None:
                inside_since = f.t
            if inside_since is None and f.t >= t_start + plan.duration:
                end = min(max(end, f.t + hold_s), cap)
            now = f.t
            k = int(round((now - t_start) / f.tau))
            command = None
            if times and f.tick_missed():  # no setpoint this tick: the vehicle flies the last
                pass
            elif method == 'open_loop':
                sp = plan.sample(now - t_start)
                command = (sp.position, sp.velocity, sp.acceleration)
            elif method == 'dp':
                rel = policy.relative_state(f.swing(now))
                gain = gains[k] if k < len(gains) else hold_gain
                a = np.clip(-gain @ rel, -f.limit, f.limit)
                command = (policy.position.copy(), policy.velocity.copy(), a)
                nxt = planner.model.step(rel, a)
                policy.position, policy.velocity = nxt[P] + goal, nxt[V]
            else:
                swing = f.swing(now)
                if method == 'closed_loop_measured' and f.kf.ready:
                    m = f.measured(now)
                    policy.position, policy.velocity = m[P], m[V]
                    policy._t_last = now  # measured at now: nothing to move on
                tick = policy.tick(now, swing)
                sp = tick.setpoint
                command = (sp.position, sp.velocity, sp.acceleration)
            if command is not None:
                f.vehicle.command(*command)
                if feed_commands:
                    f.kf.add_acceleration(now, command[2])
                f.reference = (np.asarray(command[0], float), np.asarray(command[1], float))
            f.advance(t_start)
            f.deliver()
            times.append(f.t)
            states.append(f.vehicle.state.copy())
        if method == 'open_loop':
            f.reference = (plan.states[-1, P].copy(), np.zeros(3))
        else:
            f.reference = (policy.position.copy(), policy.velocity.copy())
        seg = _segment_figures(np.array(times), np.array(states), goal, t_start,
                               plan.duration, disturbances.cable_length)
        if not keep_series:
            seg.series = {}
        results.append(seg)
    return results


def true_swing_deg(state: np.ndarray) -> float:
    return float(np.degrees(np.hypot(*state[ETA])))
