"""What the planner node measures of the swing, and, in closed loop, what it does with it.

Poses accepted by the node go into a backlog on the intake thread; the swing filter takes
them at the next tick, on the stream thread, so the intake stays as light as a pose copy.
Each tick then gives the swing at the tick's time (None when mocap is stale) and, in closed
loop, the setpoint. Not thread-safe: the node calls it with its lock held.
World frame ENU, metres, seconds (node clock), radians.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from ..defaults import SWING_FEEDBACK_GAIN
from ..dynamics.kalman import KalmanSettings, SwingKalmanFilter
from ..planning.greedy import GreedyPlanner
from .closed_loop_flight import ClosedLoopFlight
from .geofence import Geofence
from .plan import Setpoint

__all__ = ['SwingFeedback', 'FeedbackTick']


@dataclass
class FeedbackTick:
    """One tick: the setpoint to send, the swing measured now (None: stale), status lines,
    and the reason the closed loop aborted to a hold (None: it did not)."""

    setpoint: Setpoint | None
    swing: np.ndarray | None
    notes: list[str]
    abort: str | None = None


class SwingFeedback:
    """The swing filter of the node, and its closed-loop flight when ``closed_loop``."""

    def __init__(self, planner: GreedyPlanner, geofence: Geofence, closed_loop: bool,
                 swing_limit_deg: float, cable_tolerance: float, noise_std: float,
                 max_speed: float, feedback_gain: float = SWING_FEEDBACK_GAIN) -> None:
        cable = planner.model.load.cable_length
        self.filter = SwingKalmanFilter(cable, KalmanSettings(position_std=noise_std))
        self.flight = ClosedLoopFlight(planner, geofence, swing_limit_deg, cable,
                                       cable_tolerance, max_speed,
                                       feedback_gain) if closed_loop else None
        self._backlog: deque = deque(maxlen=10000)
        # Faster mocap is averaged over this long before the filter takes it: 1000 Hz costs
        # about what 200 Hz does, with the noise of the average.
        self.bin_s = 0.005

    def add_pose(self, is_vehicle: bool, t: float, position: np.ndarray) -> None:
        """A pose the node accepted, at node time ``t`` [s]; the filter takes it later."""
        self._backlog.append((is_vehicle, t, position))

    def catch_up(self) -> None:
        """Feed the filter every pose accepted since the last call."""
        if not self._backlog:
            return
        # In stamp order, each frame's vehicle before its load: the intake hands poses over
        # by topic, several of one body before the other's, and the filter takes no pose
        # older than its estimate (and pairs a load with its frame's vehicle).
        poses = sorted(self._backlog, key=lambda item: (item[1], not item[0]))
        self._backlog.clear()
        kf = self.filter
        for is_vehicle, t, position in _binned(poses, self.bin_s):
            (kf.add_vehicle if is_vehicle else kf.add_load)(t, position)

    def swing(self, now: float) -> np.ndarray | None:
        """(phi, theta, phi_dot, theta_dot) at ``now`` about the wind's equilibrium, or
        None before the filter has a measurement."""
        self.catch_up()
        return self.filter.swing_at(now) if self.filter.ready else None

    def tick(self, now: float, reference: Setpoint | None, fresh: bool,
             cable_distance: float, previous: Setpoint | None = None) -> FeedbackTick:
        """The setpoint at ``now``: the closed loop's, or ``reference`` (the hold or the
        open-loop plan) when no closed loop flies. ``fresh``: mocap is recent enough;
        ``previous``: the setpoint sent last."""
        swing = self.swing(now) if fresh else None
        if self.flight is None:
            return FeedbackTick(reference, swing, [])
        result = self.flight.tick(now, reference, swing, cable_distance, previous)
        if result.abort is not None:
            self.flight.stop()
            return FeedbackTick(None, swing, result.notes, result.abort)
        setpoint = result.setpoint if result.setpoint is not None else reference
        return FeedbackTick(setpoint, swing, result.notes)

    def start(self, goal, t0: float, plan_id: int, arrival, reference=None) -> None:
        """A new plan: in closed loop, its policy takes over at ``t0`` (along the plan's
        minimum-time ``reference``, if any)."""
        if self.flight is not None:
            self.flight.start(goal, t0, plan_id, arrival, reference)

    def predicted_start(self, now: float, t_start: float, swing) -> np.ndarray | None:
        """Where the flying closed loop will be at ``t_start`` (None: none flies)."""
        if self.flight is None:
            return None
        return self.flight.predicted_start(now, t_start, swing)

    def stats(self) -> dict:
        """The filter's state of health, for the heartbeat."""
        kf = self.filter
        return {'cable_length_m': round(kf.cable_length, 4),
                'noise_std_m': round(float(np.sqrt(kf.position_variance)), 5),
                'refused': kf.refused, 'resets': kf.resets, 'updates': kf.updates}

    def commanded(self, now: float, acceleration: np.ndarray) -> None:
        """The acceleration sent at ``now``: the filter's loose measurement of the real one."""
        self.filter.add_acceleration(now, acceleration)


def _binned(poses: list, width: float) -> list:
    """(is_vehicle, t, position) sorted by time, averaged per body over bins of ``width``
    seconds: each bin gives one pose at its samples' mean time and mean position. Both
    bodies of the same frames get the same mean time, so the filter still pairs them."""
    out: list = []
    groups: dict = {}
    current = None
    for is_vehicle, t, position in poses:
        key = int(t // width)
        if key != current:
            out.extend(_flush(groups))
            current = key
        groups.setdefault(is_vehicle, []).append((t, position))
    out.extend(_flush(groups))
    return out


def _flush(groups: dict) -> list:
    flushed = []
    for is_vehicle in (True, False):  # a frame's vehicle before its load
        items = groups.pop(is_vehicle, None)
        if not items:
            continue
        if len(items) == 1:
            flushed.append((is_vehicle, items[0][0], items[0][1]))
        else:
            times = [t for t, _ in items]
            flushed.append((is_vehicle, sum(times) / len(times),
                            np.mean([p for _, p in items], axis=0)))
    return flushed
