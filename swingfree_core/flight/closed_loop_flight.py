"""The node's closed loop: which policy flies, what it does without mocap, when it aborts.

Each tick gets the swing measured now (or None when mocap is stale) and returns the
setpoint. A new plan's policy takes over at the plan's time zero from the reference then in
force, so the stream never jumps. Without mocap the policy flies on its own model's
prediction of the swing: the open-loop plan from where the flight is. It aborts to a hold
when the swing passes ``swing_limit_deg``, when the cable looks slack (the measured
vehicle-load distance is more than ``cable_tolerance`` off ``cable_length``), when its
reference gets faster than ``max_speed`` or when a setpoint or its hanging load would leave
the geofence.
World frame ENU, metres, seconds, radians.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from ..defaults import SWING_FEEDBACK_GAIN
from ..dynamics.state import ETA, ETA_DOT, STATE_DIM, P, V, load_offset
from ..planning.arrival import ArrivalRule
from ..planning.greedy import GreedyPlanner
from ..planning.min_time import MinTimeReference
from .closed_loop import ClosedLoopPolicy
from .geofence import Geofence
from .plan import Setpoint

__all__ = ['ClosedLoopFlight', 'ClosedLoopTick']


@dataclass
class ClosedLoopTick:
    """One tick's outcome: the setpoint (None: no policy is flying), status lines that
    change no state, and the reason to abort to a hold, if any."""

    setpoint: Setpoint | None
    notes: list[str] = field(default_factory=list)
    abort: str | None = None


@dataclass
class _Pending:
    goal: np.ndarray
    t0: float
    plan_id: int
    arrival: ArrivalRule
    reference: MinTimeReference | None = None


class ClosedLoopFlight:
    """Runs :class:`ClosedLoopPolicy` for the planner node, tick by tick."""

    def __init__(self, planner: GreedyPlanner, geofence: Geofence | None,
                 swing_limit_deg: float, cable_length: float, cable_tolerance: float,
                 max_speed: float = math.inf,
                 feedback_gain: float = SWING_FEEDBACK_GAIN) -> None:
        self.planner = planner
        self.feedback_gain = float(feedback_gain)
        self.geofence = geofence
        self.swing_limit_deg = float(swing_limit_deg)
        self.cable_length = float(cable_length)
        self.cable_tolerance = float(cable_tolerance)
        self.max_speed = float(max_speed)
        self.policy: ClosedLoopPolicy | None = None
        self.plan_id: int | None = None
        self._pending: _Pending | None = None
        self.dead_reckoning = False
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # (swing, action) last tick
        self.ticks = 0
        self.dead_reckoned_ticks = 0

    def start(self, goal, t0: float, plan_id: int, arrival: ArrivalRule,
              reference: MinTimeReference | None = None) -> None:
        """Fly to ``goal`` from ``t0`` on (a pending start replaces an earlier one), along
        the plan's minimum-time ``reference`` where it has one."""
        self._pending = _Pending(np.asarray(goal, float).copy(), float(t0), plan_id, arrival,
                                 reference)

    def stop(self) -> None:
        self.policy = self._pending = self.plan_id = None
        self._last = None
        self.dead_reckoning = False

    @property
    def active(self) -> bool:
        return self.policy is not None or self._pending is not None

    def predicted_start(self, now: float, t_start: float, swing: np.ndarray) -> np.ndarray | None:
        """World state (10,) the flying policy is expected to reach at ``t_start``, if the
        swing follows the model from ``swing`` now; None when no policy flies."""
        if self.policy is None:
            return None
        p = self.policy
        ghost = ClosedLoopPolicy(self.planner, p.goal, p.position, p.velocity, p.arrival,
                                 feedback_gain=p.feedback_gain)
        ghost._t_last, ghost._action, ghost.used_swing = p._t_last, p._action, p.used_swing
        ghost._settles = copy.copy(p._settles)  # the settle or reference under way goes on
        s = np.asarray(swing, float)
        t = now
        for _ in range(max(int(round((t_start - now) / ghost.tau)), 0)):
            tick = ghost.tick(t, s)
            s = ghost.model_swing(s, tick.setpoint.acceleration)
            t += ghost.tau
        ghost.tick(t, s)  # the reference at t_start
        out = np.empty(STATE_DIM)
        out[P], out[V] = ghost.position, ghost.velocity
        out[ETA], out[ETA_DOT] = s[:2], s[2:]
        return out

    def tick(self, now: float, reference: Setpoint | None, swing: np.ndarray | None,
             cable_distance: float, previous: Setpoint | None = None) -> ClosedLoopTick:
        """The setpoint at ``now``. ``reference``: what the node commands otherwise (the
        hold or the open-loop plan); ``previous``: the setpoint sent last. A policy that
        takes over starts from the flying policy's reference, else from ``previous`` (so a
        plan handed over late never jumps), else from ``reference``. ``swing``: measured
        (phi, theta, phi_dot, theta_dot), None when mocap is stale."""
        if self._pending is not None and now >= self._pending.t0:
            start = self._pending
            origin = previous if previous is not None else reference
            if self.policy is not None:
                position, velocity = self.policy.position, self.policy.velocity
            elif origin is not None:
                position, velocity = origin.position, origin.velocity
            else:
                return ClosedLoopTick(None)
            self.policy = ClosedLoopPolicy(self.planner, start.goal, position, velocity,
                                           start.arrival, t0=start.t0,
                                           feedback_gain=self.feedback_gain,
                                           reference=start.reference)
            self.plan_id, self._pending = start.plan_id, None
        if self.policy is None:
            return ClosedLoopTick(None)
        notes = []
        if swing is None:
            if not self.dead_reckoning:
                notes.append("mocap stale: flying on the model's prediction of the swing "
                             '(open loop from here) until fresh mocap returns')
                self.dead_reckoning = True
            swing = (self.policy.model_swing(*self._last) if self._last is not None
                     else np.zeros(4))
            self.dead_reckoned_ticks += 1
        else:
            if self.dead_reckoning:
                notes.append('mocap fresh again: closed loop resumed')
                self.dead_reckoning = False
            angle = math.degrees(math.hypot(float(swing[0]), float(swing[1])))
            if angle > self.swing_limit_deg:
                return ClosedLoopTick(None, notes, f'swing {angle:.1f} deg is beyond '
                                      f'swing_limit {self.swing_limit_deg:g} deg')
            if not abs(cable_distance - self.cable_length) <= \
                    self.cable_tolerance * self.cable_length:
                return ClosedLoopTick(None, notes, f'cable looks slack: mocap puts the load '
                                      f'{cable_distance:.3g} m from the vehicle, cable_length '
                                      f'{self.cable_length:g} m')
        result = self.policy.tick(now, swing)
        sp = result.setpoint
        speed = float(np.linalg.norm(sp.velocity))
        if speed > self.max_speed:
            return ClosedLoopTick(None, notes, f'closed-loop reference reached {speed:.2f} m/s, '
                                  f'above max_setpoint_speed {self.max_speed:g} m/s')
        if self.geofence is not None:
            load = sp.position + load_offset(np.asarray(swing[:2]), self.cable_length)
            for body, point in (('setpoint', sp.position), ('its load', load)):
                if not self.geofence.contains(point):
                    return ClosedLoopTick(None, notes, f'closed-loop {body} '
                                          f'{np.round(point, 3).tolist()} would leave the '
                                          'geofence')
        self._last = (result.state[6:10], sp.acceleration)  # the swing the policy used
        self.ticks += 1
        return ClosedLoopTick(sp, notes)
