"""Flying the greedy policy as a state-feedback law, one tick at a time.

The open-loop flight samples a plan computed once. Here every tick chooses the greedy action
again, from a state made of

* the **reference** position and velocity: what the vehicle was last commanded to be at now
  (the integral of the actions chosen so far, exactly as the planning model moves), and
* the **measured** swing: the estimator's load angles and rates, predicted to now, taken in
  through a fixed observer gain: the swing the policy uses is the model's prediction from
  the last tick, corrected by ``feedback_gain`` times its disagreement with the measurement
  (1: the measurement as it is).

and commands the reference with the action as acceleration feed-forward; the reference moves
on under that action until the next tick, exactly as the planning model moves. If the load
swings as the model predicts, the setpoints are exactly those of the open-loop plan; when
it does not (another cable, a knock, wind, the autopilot's own lag), the policy answers the
swing it measures.

Why the reference and not the measured position and velocity: the autopilot already closes
the loop on position. Feeding its tracking error back through the policy as well puts two
controllers on one error, and mocap noise on position and velocity would reach the
setpoint directly. ``docs/results.md`` compares both (``closed_loop_measured``).

After arrival the same law goes on at the goal: it damps what swing is left instead of
holding still. With a terminal settle (``GreedyPlanner(settle_s=...)``, :mod:`..planning.settle`)
the last stretch is the settle's LQR feedback on the same state, and arrival counts once it
has ended.

Why the gain: the greedy action is close to deadbeat (it would cancel a velocity or swing
rate within one 20 ms step), so it reacts to every measured wiggle at full strength. On a
vehicle that must tilt before it accelerates (the MuJoCo plant's attitude loop lags about
0.1 s) that limit-cycles at about 6 deg; a gain of 0.05 per tick filters what the vehicle
cannot follow and keeps the slower feedback (``docs/results.md``).

World frame ENU, metres, seconds, radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..defaults import SWING_FEEDBACK_GAIN
from ..dynamics.state import ETA, ETA_DOT, STATE_DIM, P, V
from ..planning.arrival import ArrivalRule
from ..planning.greedy import GreedyPlanner
from ..planning.min_time import MinTimeReference
from .plan import Setpoint

__all__ = ['ClosedLoopPolicy', 'TickResult']


@dataclass(frozen=True)
class TickResult:
    """What one tick commands: the setpoint, and the state the action was chosen from
    (relative to the goal)."""

    setpoint: Setpoint
    state: np.ndarray
    arrived: bool


class ClosedLoopPolicy:
    """The greedy policy on (reference position and velocity, measured swing).

    Parameters
    ----------
    planner : greedy planner (its model is the one the reference follows)
    goal : (3,) world-frame goal [m]
    position, velocity : the reference to start from (the setpoint in force when the flight
        takes over) [m], [m/s]
    arrival : arrival rule (relative states)
    t0 : time the flight starts [s], for ``time_from_start``
    feedback_gain : observer gain on the measured swing per tick, in (0, 1]
    reference : the plan's minimum-time reference (:attr:`.plan.FlightPlan.reference`),
        flown from the first tick, tracked on the measured swing; no tick plans one
    """

    def __init__(self, planner: GreedyPlanner, goal, position, velocity,
                 arrival: ArrivalRule, t0: float = 0.0,
                 feedback_gain: float = SWING_FEEDBACK_GAIN,
                 reference: MinTimeReference | None = None) -> None:
        self.planner = planner
        self.goal = np.asarray(goal, float).copy()
        self.position = np.asarray(position, float).copy()
        self.velocity = np.asarray(velocity, float).copy()
        self.arrival = arrival
        self.t0 = float(t0)
        self.ticks = 0
        self.arrived_at: float | None = None
        self.tau = planner.model.tau
        self._t_last: float | None = None
        self._action = np.zeros(3)
        self.feedback_gain = float(feedback_gain)
        self.used_swing: np.ndarray | None = None  # what the policy used at the last tick
        self._settles = planner.settle_run(reference, solve=False)

    def relative_state(self, swing: np.ndarray) -> np.ndarray:
        """The state the policy sees: reference relative to the goal, with ``swing`` =
        (phi, theta, phi_dot, theta_dot)."""
        s = np.empty(STATE_DIM)
        s[P] = self.position - self.goal
        s[V] = self.velocity
        s[6:10] = swing
        return s

    def tick(self, now: float, swing: np.ndarray) -> TickResult:
        """Move the reference to ``now`` under the action in force (exactly, as the planning
        model moves: a late or early tick changes nothing but when the action is chosen),
        choose the action for the swing measured at ``now``, and command the reference at
        ``now`` with the action as feed-forward."""
        if self._t_last is not None:
            dt = min(max(now - self._t_last, 0.0), 0.1)
            self.position = self.position + self.velocity * dt + 0.5 * self._action * dt * dt
            self.velocity = self.velocity + self._action * dt
        self._t_last = float(now)
        swing = np.asarray(swing, float)
        if self.used_swing is not None and self.feedback_gain < 1.0:
            predicted = self.model_swing(self.used_swing, self._action)
            swing = predicted + self.feedback_gain * (swing - predicted)
        self.used_swing = swing
        state = self.relative_state(swing)
        action = self._settle_action(float(now), state)
        settling = action is not None
        if action is None:
            idx = self.planner.action_index_one(state)
            action = self.planner.grid.values(idx)
        self._action = action
        setpoint = Setpoint(self.position.copy(), self.velocity.copy(), action,
                            float(now - self.t0))
        self.ticks += 1
        arrived = not settling and bool(self.arrival.arrived_one(state.tolist()))
        if arrived and self.arrived_at is None:
            self.arrived_at = float(now)
        return TickResult(setpoint, state, arrived)

    def _settle_action(self, now: float, state: np.ndarray) -> np.ndarray | None:
        """The terminal settle's action at ``now`` [s], or None where the greedy action
        applies (:class:`..planning.settle_run.SettleRun`: a settle runs on its own clock from
        where the state is near; once one has ended, the greedy law goes on at the goal
        until the state leaves the near region)."""
        if self._settles is None:
            return None
        k = self._settles.step(state, now / self.tau)
        return None if k is None else self._settles.action(k, state)

    def model_swing(self, swing: np.ndarray, action: np.ndarray) -> np.ndarray:
        """The swing one step later as the planning model predicts it from ``swing`` under
        ``action``: what the policy flies on when mocap is lost (dead reckoning)."""
        s = self.relative_state(swing)
        nxt = self.planner.model.step(s, np.asarray(action, float))
        return np.concatenate([nxt[ETA], nxt[ETA_DOT]])
