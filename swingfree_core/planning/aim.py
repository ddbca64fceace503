"""Where a greedy plan aims: the goal, or a point on the way to it.

A quadratic value asks for a speed that grows with the distance; far from the goal that is
more than the actions (or the swing budget) can brake from in time, and the plan overshoots.
Aiming at a point on the way, no further than a horizon, keeps the speed to what the value
asks at that distance (``goal_horizon``).

Under a swing budget ``b`` the braking acceleration is about ``g tan(b)``: a speed ``v``
needs ``v^2 / (2 g tan b)`` to stop, and the speed the value asks grows with how far ahead it
aims. So at a distance ``d`` the planner aims at most ``sqrt(BRAKING_HORIZON_M tan(b) d)``
ahead: far from the goal as far as the goal horizon, near it no faster than the budget can
brake from. A plan that comes in too fast overshoots, and the budget-limited pull toward the
goal then orbits it instead of arriving (``bench/budget_robustness.py``). While the swing is
beyond the budget (amplitude ``A > b``) the budget leaves still less to brake with, and the
horizon shrinks by ``(b / A)^2``.

States are relative to the goal (:mod:`..dynamics.state`); metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .arrival import swing_amplitude_sq, swing_amplitude_sq_one

__all__ = ['GoalAim', 'BRAKING_HORIZON_M', 'within_goal_horizon']

#: With a swing budget ``b``, plans aim at most ``sqrt(BRAKING_HORIZON_M tan(b) d)`` ahead at
#: a distance ``d`` [m] from the goal; ``bench/budget_robustness.py`` measures the choice.
BRAKING_HORIZON_M = 10.0


@dataclass(frozen=True)
class GoalAim:
    """How far ahead a planner aims.

    horizon_m : the goal horizon [m]; inf: none
    braking_m : ``BRAKING_HORIZON_M tan(budget)`` [m]; None without a budget
    budget2 : the squared budget [rad^2], with ``braking_m``
    omega2 : ``g / L`` of the planning model [1/s^2]
    """

    horizon_m: float = math.inf
    braking_m: float | None = None
    budget2: float = 0.0
    omega2: float = 1.0

    @classmethod
    def of(cls, goal_horizon_m: float, max_swing_deg: float, omega2: float,
           braking_horizon_m: float = BRAKING_HORIZON_M) -> 'GoalAim':
        """The aim of a planner with this goal horizon [m] (0: none) and budget [deg]
        (0: none)."""
        horizon = goal_horizon_m if goal_horizon_m > 0.0 else math.inf
        if max_swing_deg <= 0.0:
            return cls(horizon, None, 0.0, omega2)
        b = math.radians(max_swing_deg)
        return cls(horizon, braking_horizon_m * math.tan(b), b * b, omega2)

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
            amp2 = swing_amplitude_sq_one(state[6:10], self.omega2)
            if amp2 > self.budget2:
                h *= self.budget2 / amp2
        if d <= h:
            return None
        f = h / d - 1.0
        return (x * f, y * f, z * f)

    def aimed(self, states: np.ndarray) -> np.ndarray:
        """States (N, 10) with the goal moved to the aim (:meth:`shift_one` for each, the same
        arithmetic); the states themselves where the plan aims at the goal."""
        if self.at_goal:
            return states
        horizon = np.full(len(states), self.horizon_m)
        if self.braking_m is not None:
            p = states[:, :3]
            d = np.sqrt(p[:, 0] * p[:, 0] + p[:, 1] * p[:, 1] + p[:, 2] * p[:, 2])
            horizon = np.minimum(horizon, np.sqrt(self.braking_m * d))
            amp2 = swing_amplitude_sq(states, self.omega2)
            horizon = np.where(amp2 > self.budget2,
                               horizon * self.budget2 / np.maximum(amp2, 1e-300), horizon)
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
