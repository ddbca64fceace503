"""What the vehicle is told at every instant: the flight state machine of the planner node.

States: ``idle`` (holding a point), ``flying`` (following a plan), ``arrived`` (the plan has
ended; holding its final point), ``aborted`` (a plan was replaced before its end, or refused).
Once a hold point exists there is always a setpoint, so the autopilot's stream never breaks.
Times are seconds on the node's clock; positions world frame [m].
"""

from __future__ import annotations

import numpy as np

from .flight import FlightPlan, Setpoint

__all__ = ['FlightSupervisor']


class FlightSupervisor:
    """Tracks the active plan and produces setpoints by elapsed time, never by tick count."""

    def __init__(self) -> None:
        self.state = 'idle'
        self.plan: FlightPlan | None = None
        self.plan_start = 0.0
        self.plan_id = 0
        self.reason = ''
        self._hold: np.ndarray | None = None
        self._events: list[dict] = []

    @property
    def has_setpoint(self) -> bool:
        return self._hold is not None or self.plan is not None

    def set_hold_if_unset(self, position) -> None:
        """Hold the first measured vehicle position until a plan arrives."""
        if self._hold is None:
            self._hold = np.asarray(position, float).copy()

    def _event(self, now: float, state: str, reason: str) -> None:
        self.state, self.reason = state, reason
        event = {'state': state, 'plan_id': self.plan_id, 'reason': reason,
                 'stamp': round(now, 6)}
        if self.plan is not None:
            event['plan_start'] = round(self.plan_start, 6)
            event['plan_duration'] = round(self.plan.duration, 3)
            event['goal'] = [round(float(x), 4) for x in self.plan.goal]
        self._events.append(event)

    def pop_events(self) -> list[dict]:
        """Status changes since the last call, oldest first."""
        events, self._events = self._events, []
        return events

    def setpoint(self, now: float) -> Setpoint | None:
        """The setpoint at ``now``; None only before any vehicle pose or plan."""
        if self.state == 'flying' and self.plan is not None:
            elapsed = now - self.plan_start
            if elapsed >= self.plan.duration:
                self._hold = self.plan.states[-1, :3].copy()
                self._event(now, 'arrived', 'plan complete')
            else:
                return self.plan.sample(elapsed)
        if self._hold is None:
            return None
        return Setpoint(self._hold.copy(), np.zeros(3), np.zeros(3), 0.0)

    def commanded_state(self, now: float) -> tuple[np.ndarray, np.ndarray] | None:
        """Position and velocity being commanded at ``now`` (the start of a replan)."""
        sp = self.setpoint(now)
        return None if sp is None else (sp.position, sp.velocity)

    @property
    def flying(self) -> bool:
        return self.state == 'flying'

    def start(self, plan: FlightPlan, t0: float, now: float) -> int:
        """Fly ``plan`` whose time zero is ``t0``; a running flight is preempted. Returns the
        new plan id."""
        if self.state == 'flying':
            self._event(now, 'aborted', f'preempted by plan {self.plan_id + 1}')
        self.plan = plan
        self.plan_start = t0
        self.plan_id += 1
        self._event(now, 'flying', 'plan accepted')
        return self.plan_id

    def refuse(self, now: float, reason: str) -> None:
        """Report a refused request; the current flight, if any, goes on unchanged."""
        self._events.append({'state': self.state, 'plan_id': self.plan_id,
                             'reason': f'request refused: {reason}', 'stamp': round(now, 6),
                             'refused': True})
