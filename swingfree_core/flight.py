"""Flights: planning a waypoint request and sampling the plan as setpoints.

Everything the planner node decides lives here, free of ROS, so it is tested without it:
checking a request, planning from a world-frame state, and what to command at a given time.
World frame ENU, metres, seconds, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .metrics import ArrivalRule, swing_deg
from .model import load_offset
from .planning import GreedyPlanner, rollout

__all__ = ['Geofence', 'FlightPlan', 'PlanningError', 'check_finite', 'plan_flight',
           'Setpoint', 'predict']


class PlanningError(ValueError):
    """A request that cannot be planned; the message is the reason shown to the user."""


@dataclass(frozen=True)
class Geofence:
    """Axis-aligned box in the world frame [m] that every planned position must stay in."""

    minimum: tuple[float, float, float]
    maximum: tuple[float, float, float]

    def __post_init__(self) -> None:
        lo, hi = np.asarray(self.minimum, float), np.asarray(self.maximum, float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(hi > lo):
            raise ValueError(f'geofence needs 3 components each with max > min, got {lo}, {hi}')

    def contains(self, points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, float)
        return np.all((p >= self.minimum) & (p <= self.maximum), axis=-1)


def check_finite(name: str, values) -> np.ndarray:
    """The values as a float array, or :class:`PlanningError` naming what is not finite."""
    arr = np.asarray(values, float)
    if not np.all(np.isfinite(arr)):
        raise PlanningError(f'{name} contains NaN or inf: {arr.tolist()}')
    return arr


@dataclass(frozen=True)
class Setpoint:
    """What the vehicle should do at one instant: world-frame position [m], velocity [m/s],
    acceleration [m/s^2], and the time since the flight began [s]."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    time_from_start: float


@dataclass
class FlightPlan:
    """A planned flight in the world frame.

    Attributes
    ----------
    goal : (3,) goal position [m]
    states : (T + 1, 10) planned states, positions in the world frame
    actions : (T, 3) accelerations [m/s^2], each held for ``tau``
    tau : step [s]
    reached : whether the plan meets the arrival rule at its end
    """

    goal: np.ndarray
    states: np.ndarray
    actions: np.ndarray
    tau: float
    reached: bool

    @property
    def duration(self) -> float:
        return len(self.actions) * self.tau

    @property
    def times(self) -> np.ndarray:
        """(T + 1,) planned time of each state [s] from the start of the flight."""
        return np.arange(len(self.states)) * self.tau

    def load_positions(self, cable_length: float) -> np.ndarray:
        """(T + 1, 3) predicted load positions [m]."""
        return self.states[:, :3] + load_offset(self.states[:, 6:8], cable_length)

    def sample(self, t: float) -> Setpoint:
        """The setpoint at ``t`` seconds after the flight began.

        Within a step the acceleration is constant, so position and velocity follow exactly
        from the step's start state. Before 0 the start is held; after the end, the final
        position with zero velocity and acceleration.
        """
        if not math.isfinite(t) or t <= 0.0:
            s = self.states[0]
            return Setpoint(s[:3].copy(), s[3:6].copy(), np.zeros(3), 0.0)
        k = int(t // self.tau)
        if k >= len(self.actions):
            end = self.states[-1]
            return Setpoint(end[:3].copy(), np.zeros(3), np.zeros(3), float(t))
        dt = t - k * self.tau
        s, a = self.states[k], self.actions[k]
        return Setpoint(s[:3] + s[3:6] * dt + 0.5 * a * dt * dt, s[3:6] + a * dt, a.copy(),
                        float(t))

    def summary(self) -> dict:
        return {'duration_s': round(self.duration, 3), 'reached': bool(self.reached),
                'steps': len(self.actions),
                'max_swing_deg': round(float(np.max(swing_deg(self.states))), 3),
                'final_distance_m': round(float(np.linalg.norm(self.states[-1, :3]
                                                                - self.goal)), 4)}


def plan_flight(planner: GreedyPlanner, start: np.ndarray, goal, max_duration: float,
                arrival: ArrivalRule, geofence: Geofence | None = None) -> FlightPlan:
    """Plan from a world-frame state (10,) to ``goal`` (3,) with the greedy policy.

    Raises :class:`PlanningError` for a non-finite input, a goal or start outside the
    geofence, a path that would leave it, or a plan that cannot arrive within
    ``max_duration``.
    """
    start = check_finite('start state', start)
    goal = check_finite('goal', goal)
    if start.shape != (10,) or goal.shape != (3,):
        raise PlanningError('start must have 10 components and goal 3')
    if geofence is not None:
        if not geofence.contains(goal):
            raise PlanningError(f'goal {goal.tolist()} is outside the geofence '
                                f'{list(geofence.minimum)}..{list(geofence.maximum)}')
        if not geofence.contains(start[:3]):
            raise PlanningError(f'start {start[:3].tolist()} is outside the geofence')
    relative = start.copy()
    relative[:3] -= goal
    result = rollout(planner, planner.model, relative[None], max_duration, arrival)
    states, actions = result.trajectory(0)
    states = states.copy()
    states[:, :3] += goal
    plan = FlightPlan(goal=goal, states=states, actions=actions.copy(), tau=result.tau,
                      reached=bool(result.reached[0]))
    if not plan.reached:
        left = np.linalg.norm(states[-1, :3] - goal)
        raise PlanningError(f'cannot arrive within max_duration {max_duration:g} s '
                            f'({left:.2f} m short)')
    if geofence is not None and not np.all(geofence.contains(states[:, :3])):
        k = int(np.argmin(geofence.contains(states[:, :3])))
        raise PlanningError(f'the planned path leaves the geofence at t={k * plan.tau:.2f} s '
                            f'({states[k, :3].round(2).tolist()})')
    return plan


def predict(model, state: np.ndarray, accelerations: np.ndarray) -> np.ndarray:
    """World-frame state (10,) after applying ``accelerations`` (k, 3), one per model step.

    Used to plan from where the vehicle and load will be when a new plan takes over, a short
    lead after the request, instead of where they were when it came in.
    """
    s = np.asarray(state, float)
    for a in np.asarray(accelerations, float).reshape(-1, 3):
        s = model.step(s, a)
    return s
