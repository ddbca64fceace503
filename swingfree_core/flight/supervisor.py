"""What the vehicle is told at every instant: the flight state machine of the planner node.

States (:class:`FlightState`): ``idle`` (holding a point), ``flying`` (following a plan),
``arrived`` (the plan has ended; holding its final point), ``aborted`` (a plan was replaced
before its end, or a fault stopped it). Each change, and each refused request, is a
:class:`StatusEvent`.
Once a hold point exists there is always a setpoint, so the autopilot's stream never breaks.
Times are seconds on the node's clock; positions world frame [m].
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics.state import P
from .events import FlightState, StatusEvent
from .plan import FlightPlan, Setpoint

__all__ = ['FlightSupervisor']


class FlightSupervisor:
    """Tracks the active plan and produces setpoints by elapsed time, never by tick count."""

    def __init__(self, execution: str = '') -> None:
        self.execution = execution  # 'closed_loop' or 'open_loop': named in every status
        self.state = FlightState.IDLE
        self.plan: FlightPlan | None = None
        self.plan_start = 0.0
        self.plan_id = 0
        self.reason = ''
        self._hold: np.ndarray | None = None
        self._events: list[StatusEvent] = []
        self._pending: tuple[FlightPlan, float, int] | None = None
        self._last_id = 0  # the newest plan id handed out; plan_id is the active plan's

    def set_hold_if_unset(self, position) -> None:
        """Hold the first measured vehicle position until a plan arrives."""
        if self._hold is None:
            self._hold = np.asarray(position, float).copy()

    def _event(self, now: float, state: FlightState, reason: str) -> None:
        self.state, self.reason = state, reason
        self._events.append(self.status(now, reason))

    def status(self, now: float, reason: str | None = None, **fields) -> StatusEvent:
        """The current state as an event, with the active plan's time zero, length and goal,
        and how long it took to plan (``planning_ms``, where known)."""
        event = StatusEvent(self.state, self.plan_id, self.reason if reason is None else reason,
                            now, **fields)
        if self.execution:
            event.details.setdefault('execution', self.execution)
        if self.plan is not None:
            event.plan_start = round(self.plan_start, 6)
            event.plan_duration = round(self.plan.duration, 3)
            event.goal = [round(float(x), 4) for x in self.plan.goal]
            if math.isfinite(self.plan.planning_s):
                event.details.setdefault('planning_ms', round(1e3 * self.plan.planning_s, 2))
        return event

    def pop_events(self) -> list[StatusEvent]:
        """Status changes since the last call, oldest first."""
        events, self._events = self._events, []
        return events

    def setpoint(self, now: float) -> Setpoint | None:
        """The setpoint at ``now``; None only before any vehicle pose or plan.

        A plan handed over for a later time zero takes over once ``now`` reaches it; until
        then the current plan or hold goes on, so the stream stays continuous.
        """
        if self._pending is not None and now >= self._pending[1]:
            self._activate(*self._pending, now)
        if self.state == FlightState.FLYING and self.plan is not None \
                and now - self.plan_start >= self.plan.duration:
            self._hold = self.plan.states[-1, P].copy()
            self._event(now, FlightState.ARRIVED, 'plan complete')
        return self.peek(now)

    def peek(self, t: float) -> Setpoint | None:
        """What the active plan or hold commands at ``t`` (also ahead of now); no side
        effects, and a pending plan is not looked at."""
        if self.state == FlightState.FLYING and self.plan is not None:
            elapsed = t - self.plan_start
            if elapsed < self.plan.duration:
                return self.plan.sample(elapsed)
            end = self.plan.states[-1, P]
            return Setpoint(end.copy(), np.zeros(3), np.zeros(3), 0.0)
        if self._hold is None:
            return None
        return Setpoint(self._hold.copy(), np.zeros(3), np.zeros(3), 0.0)

    def accelerations(self, t_from: float, t_to: float, tau: float) -> np.ndarray:
        """Commanded accelerations (k, 3) at ``t_from + i tau`` for the steps up to ``t_to``."""
        times = t_from + tau * np.arange(max(int(round((t_to - t_from) / tau)), 0))
        out = [self.peek(t) for t in times]
        return np.array([np.zeros(3) if sp is None else sp.acceleration for sp in out]
                        ).reshape(-1, 3)

    @property
    def flying(self) -> bool:
        return self.state == FlightState.FLYING

    def start(self, plan: FlightPlan, t0: float, now: float) -> int:
        """Fly ``plan`` from its time zero ``t0``; a running flight is preempted. Returns the
        new plan id. With ``t0`` ahead of ``now`` the switch waits for ``t0``; a plan handed
        over late starts at once, at ``now - t0`` into it."""
        self._last_id += 1
        if self._pending is not None:  # replaced before it began
            self._events.append(StatusEvent(
                FlightState.ABORTED, self._pending[2],
                f'replaced by plan {self._last_id} before it began', now))
        if t0 > now:
            self._pending = (plan, t0, self._last_id)
        else:
            self._activate(plan, t0, self._last_id, now)
        return self._last_id

    def _activate(self, plan: FlightPlan, t0: float, plan_id: int, now: float) -> None:
        self._pending = None
        if self.state == FlightState.FLYING:
            self._event(now, FlightState.ABORTED, f'preempted by plan {plan_id}')
        self.plan, self.plan_start, self.plan_id = plan, t0, plan_id
        self._event(now, FlightState.FLYING, 'plan accepted')

    def abort(self, now: float, reason: str, position) -> None:
        """Stop the flight and hold ``position`` (a fault seen in flight, not a request)."""
        self._pending = None
        self._hold = np.asarray(position, float).copy()
        self._event(now, FlightState.ABORTED, f'aborted to a hold: {reason}')

    def refuse(self, now: float, reason: str, request_id: int | None = None) -> None:
        """Report a refused request; the current flight, if any, goes on unchanged."""
        self._events.append(StatusEvent(self.state, self.plan_id, f'request refused: {reason}',
                                        now, refused=True, request_id=request_id))
