"""Where a greedy plan aims: the goal, or a point on the way to it.

A quadratic value asks for a speed that grows with the distance; far from the goal that is
more than the actions (or the swing budget) can brake from in time, and the plan overshoots.
Aiming at a point on the way, no further than a horizon, keeps the speed to what the value
asks at that distance (``goal_horizon``).

Under a swing budget ``b`` two more limits hold the aim closer:

* the *reference governor* (:mod:`.governor`): the aim is no further than the closed loop,
  as the linearized planning model predicts it, can head for over the next second without
  swinging beyond the budget;
* the *braking horizon*: at a distance ``d`` the plan aims at most
  ``sqrt(BRAKING_HORIZON_M tan(b) d)`` ahead. The budget's braking acceleration is about
  ``g tan(b)``, and a speed ``v`` needs ``v^2 / (2 g tan b)`` to stop; without this limit a
  governed plan comes in too fast to stop, and in noise (5% on every state component) 29 of
  100 trials from (-20,-20,15) arrived, against 99 with it (``bench/governor_sweep.py``).

States are relative to the goal (:mod:`..dynamics.state`); metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .governor import ReferenceGovernor

__all__ = ['GoalAim', 'BRAKING_HORIZON_M', 'within_goal_horizon']

#: With a swing budget ``b``, plans aim at most ``sqrt(BRAKING_HORIZON_M tan(b) d)`` ahead at
#: a distance ``d`` [m] from the goal; ``bench/governor_sweep.py`` measures the choice (10, 14
#: and 20 m: 95, 99 and 91 of 100 noisy trials from (-20,-20,15); 10 m 0.24 s slower from
#: (-2,-2,1)). Over 4000 trials 12 m arrived in 98.78% against 97.98%, but every budgeted
#: flight is slower with it (0.46 s from (-20,-20,15)): ``docs/method.md``.
BRAKING_HORIZON_M = 14.0


@dataclass(frozen=True)
class GoalAim:
    """How far ahead a planner aims.

    horizon_m : the goal horizon [m]; inf: none
    braking_m : ``BRAKING_HORIZON_M tan(budget)`` [m]; None without a budget
    governor : the reference governor of the budget, or None
    """

    horizon_m: float = math.inf
    braking_m: float | None = None
    governor: ReferenceGovernor | None = None

    @classmethod
    def of(cls, goal_horizon_m: float, max_swing_deg: float,
           governor: ReferenceGovernor | None = None,
           braking_horizon_m: float = BRAKING_HORIZON_M) -> 'GoalAim':
        """The aim of a planner with this goal horizon [m] (0: none), budget [deg] (0: none)
        and the budget's governor (None: none)."""
        horizon = goal_horizon_m if goal_horizon_m > 0.0 else math.inf
        if max_swing_deg <= 0.0:
            return cls(horizon)
        return cls(horizon, braking_horizon_m * math.tan(math.radians(max_swing_deg)),
                   governor)

    @property
    def at_goal(self) -> bool:
        """True when the plan always aims at the goal itself."""
        return self.braking_m is None and self.horizon_m == math.inf

    def shift_one(self, state):
        """The position offset (3 floats) that moves the goal to the aim, or None."""
        x, y, z = float(state[0]), float(state[1]), float(state[2])
        d = math.sqrt(x * x + y * y + z * z)
        h = self.horizon_m
        if self.braking_m is not None:
            h = min(h, math.sqrt(self.braking_m * d))
        if self.governor is not None and d > 0.0:
            h = d * self.governor.fraction_one(state, min(1.0, h / d))
        if d <= h:
            return None
        f = h / d - 1.0
        return (x * f, y * f, z * f)

    def aimed(self, states: np.ndarray) -> np.ndarray:
        """States (N, 10) with the goal moved to the aim (:meth:`shift_one` for each, the same
        arithmetic); the states themselves where the plan aims at the goal."""
        if self.at_goal:
            return states
        if self.governor is not None:
            out = np.array(states, float)
            for row in out:
                shift = self.shift_one(row)
                if shift is not None:
                    row[:3] += shift
            return out
        horizon = np.full(len(states), self.horizon_m)
        if self.braking_m is not None:
            p = states[:, :3]
            d = np.sqrt(p[:, 0] * p[:, 0] + p[:, 1] * p[:, 1] + p[:, 2] * p[:, 2])
            horizon = np.minimum(horizon, np.sqrt(self.braking_m * d))
        return within_goal_horizon(states, horizon)


def within_goal_horizon(states: np.ndarray, horizon) -> np.ndarray:
    """States (N, 10) with the goal moved to at most ``horizon`` [m] away, one horizon for
    all or one per state (the arithmetic of :meth:`GoalAim.shift_one`, so that both give the
    same actions)."""
    p = states[:, :3]
    d = np.sqrt(p[:, 0] * p[:, 0] + p[:, 1] * p[:, 1] + p[:, 2] * p[:, 2])
    f = np.where(d > horizon, horizon / np.maximum(d, 1e-300) - 1.0, 0.0)
    out = states.copy()
    out[:, :3] = p + p * f[:, None]
    return out
