"""Flights: planning a waypoint request and sampling the plan as setpoints.

Everything the planner node decides lives here, free of ROS, so it is tested without it:
checking a request, planning from a world-frame state, and what to command at a given time.
World frame ENU, metres, seconds, radians.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..dynamics.protocol import Dynamics
from ..dynamics.state import ETA, STATE_DIM, P, V, load_offset
from ..planning.arrival import ArrivalRule
from ..planning.greedy import GreedyPlanner
from ..planning.min_time import MinTimeReference
from ..planning.rollout import rollout
from ..planning.summary import TrajectorySummary
from .geofence import Geofence, PlanningError, check_finite

__all__ = ['FlightPlan', 'plan_flight', 'Setpoint', 'predict', 'check_cable']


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
    reference : the minimum-time reference the plan follows (relative to the goal), or None;
        the closed loop flies the same one
    planning_s : how long the planner took to make it [s, wall clock] (:func:`plan_flight`;
        NaN for a plan made otherwise)
    """

    goal: np.ndarray
    states: np.ndarray
    actions: np.ndarray
    tau: float
    reached: bool
    reference: MinTimeReference | None = None
    planning_s: float = math.nan

    @property
    def duration(self) -> float:
        return len(self.actions) * self.tau

    @property
    def times(self) -> np.ndarray:
        """(T + 1,) planned time of each state [s] from the start of the flight."""
        return np.arange(len(self.states)) * self.tau

    def load_positions(self, cable_length: float) -> np.ndarray:
        """(T + 1, 3) predicted load positions [m]."""
        return self.states[:, P] + load_offset(self.states[:, ETA], cable_length)

    def sample(self, t: float) -> Setpoint:
        """The setpoint at ``t`` seconds after the flight began.

        Within a step the acceleration is constant, so position and velocity follow exactly
        from the step's start state. Before 0 the start is held; after the end, the final
        position with zero velocity and acceleration.
        """
        if not math.isfinite(t) or t <= 0.0:
            s = self.states[0]
            return Setpoint(s[P].copy(), s[V].copy(), np.zeros(3), 0.0)
        k = int(t // self.tau)
        if k >= len(self.actions):
            end = self.states[-1]
            return Setpoint(end[P].copy(), np.zeros(3), np.zeros(3), float(t))
        dt = t - k * self.tau
        s, a = self.states[k], self.actions[k]
        return Setpoint(s[P] + s[V] * dt + 0.5 * a * dt * dt, s[V] + a * dt, a.copy(),
                        float(t))

    def summary(self) -> TrajectorySummary:
        """The plan's :class:`TrajectorySummary` (distances to its goal)."""
        relative = self.states.copy()
        relative[:, P] -= self.goal
        return TrajectorySummary.of_states(relative, self.tau, self.reached)

    def describe(self) -> dict:
        """The few figures the node logs for a new plan, rounded for reading."""
        return self.summary().as_dict('duration_s', 'reached', 'steps', 'max_swing_deg',
                                      'final_distance_m',
                                      digits={'duration_s': 3, 'max_swing_deg': 3,
                                              'final_distance_m': 4})


def plan_flight(planner: GreedyPlanner, start: np.ndarray, goal, max_duration: float,
                arrival: ArrivalRule, geofence: Geofence | None = None,
                max_speed: float = math.inf) -> FlightPlan:
    """Plan from a world-frame state (10,) to ``goal`` (3,) with the greedy policy.

    Raises :class:`PlanningError` for a non-finite input, a goal or start outside the
    geofence, a goal whose hanging load would be outside it, a vehicle or load path that would
    leave it (the load predicted with the planning model's cable), a plan faster than
    ``max_speed`` [m/s], or a plan that cannot arrive within ``max_duration``.
    """
    start = check_finite('start state', start)
    goal = check_finite('goal', goal)
    if start.shape != (STATE_DIM,) or goal.shape != (3,):
        raise PlanningError('start must have 10 components and goal 3')
    cable = planner.model.load.cable_length
    if geofence is not None:
        if not geofence.contains(goal):
            raise PlanningError(f'goal {goal.tolist()} is outside the geofence '
                                f'{list(geofence.minimum)}..{list(geofence.maximum)}')
        hanging = goal - np.array([0.0, 0.0, cable])
        if not geofence.contains(hanging):
            raise PlanningError(f'at goal {goal.tolist()} the load would hang at '
                                f'{hanging.round(3).tolist()}, outside the geofence '
                                f'{list(geofence.minimum)}..{list(geofence.maximum)} '
                                f'(cable {cable:g} m)')
        if not geofence.contains(start[P]):
            raise PlanningError(f'start {start[P].tolist()} is outside the geofence')
    relative = start.copy()
    relative[P] -= goal
    started = time.perf_counter()
    result = rollout(planner, planner.model, relative[None], max_duration, arrival)
    planning_s = time.perf_counter() - started
    states, actions = result.trajectory(0)
    states = states.copy()
    states[:, P] += goal
    plan = FlightPlan(goal=goal, states=states, actions=actions.copy(), tau=result.tau,
                      reached=bool(result.reached[0]),
                      reference=result.references[0] if result.references else None,
                      planning_s=planning_s)
    if not plan.reached:
        left = np.linalg.norm(states[-1, P] - goal)
        raise PlanningError(f'cannot arrive within max_duration {max_duration:g} s '
                            f'({left:.2f} m short)')
    speeds = np.linalg.norm(states[:, V], axis=1)
    if speeds.max() > max_speed:
        k = int(np.argmax(speeds))
        raise PlanningError(f'the plan reaches {speeds[k]:.2f} m/s at t={k * plan.tau:.2f} s, '
                            f'faster than max_setpoint_speed {max_speed:g} m/s')
    if geofence is not None:
        for body, points in (('path', states[:, P]), ('load path', plan.load_positions(cable))):
            inside = geofence.contains(points)
            if not np.all(inside):
                k = int(np.argmin(inside))
                raise PlanningError(f'the planned {body} leaves the geofence at '
                                    f't={k * plan.tau:.2f} s ({points[k].round(2).tolist()})')
    return plan


def predict(model: Dynamics, state: np.ndarray, accelerations: np.ndarray) -> np.ndarray:
    """World-frame state (10,) after applying ``accelerations`` (k, 3), one per model step.

    Used to plan from where the vehicle and load will be when a new plan takes over, a short
    lead after the request, instead of where they were when it came in.
    """
    s = np.asarray(state, float)
    for a in np.asarray(accelerations, float).reshape(-1, 3):
        s = model.step(s, a)
    return s


def check_cable(distance: float, cable_length: float, tolerance: float) -> None:
    """Refuse to plan from a measured swing that cannot be real: the mocap vehicle-load
    distance ``distance`` [m] differs from ``cable_length`` [m] by more than the fraction
    ``tolerance`` (a slack cable, a swapped or wrong rigid body, a second publisher)."""
    if not abs(distance - cable_length) <= tolerance * cable_length:  # also catches NaN
        raise PlanningError(f'mocap puts the load {distance:.3g} m from the vehicle, but '
                            f'cable_length is {cable_length:g} m (cable_tolerance '
                            f'{tolerance:g}): slack cable or wrong load pose')
