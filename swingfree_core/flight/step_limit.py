"""The last guard before a setpoint leaves the node: how far it may move in one tick.

Plans are refused when they are faster than the limit (:func:`~.plan.plan_flight`), so in
normal flight the limit never acts. It bounds what any other path could command: a fault in
a hand-over, an estimate gone wrong, a bug. World frame, metres, seconds.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from .plan import Setpoint

__all__ = ['StepLimit']


class StepLimit:
    """Moves each setpoint at most ``max_speed`` times the time since the previous one (at
    least ``period``) from it.

    Parameters
    ----------
    max_speed : fastest the commanded position may move [m/s]
    period : time between setpoints [s]
    """

    def __init__(self, max_speed: float, period: float) -> None:
        if not (math.isfinite(max_speed) and max_speed > 0 and math.isfinite(period)
                and period > 0):
            raise ConfigError(f'step limit needs max_speed > 0 and period > 0, got '
                              f'{max_speed}, {period}')
        self.max_speed = float(max_speed)
        self.period = float(period)
        self.max_step = self.max_speed * self.period
        self.limited = 0  # setpoints moved less than asked

    def apply(self, wanted: Setpoint, previous: Setpoint | None,
              elapsed: float | None = None) -> tuple[Setpoint, bool]:
        """``wanted``, or a setpoint at most ``max_speed`` times ``elapsed`` (the time since
        ``previous`` was sent, at least one period) from ``previous`` towards it (velocity
        along the step at ``max_speed``, no feed-forward acceleration). A late tick may so
        move as far as the plan did meanwhile. True when it was limited."""
        if previous is None:
            return wanted, False
        limit = self.max_step if elapsed is None or not elapsed > self.period \
            else self.max_speed * min(elapsed, 1.0)
        step = wanted.position - previous.position
        length = float(np.linalg.norm(step))
        # Not finite: the previous position is kept (the NaN never reaches the vehicle).
        if length <= limit * (1.0 + 1e-9) and math.isfinite(length):
            return wanted, False
        self.limited += 1
        if not math.isfinite(length):
            return Setpoint(previous.position.copy(), np.zeros(3), np.zeros(3),
                            wanted.time_from_start), True
        direction = step / length
        return Setpoint(previous.position + direction * limit,
                        direction * self.max_speed, np.zeros(3), wanted.time_from_start), True
