"""One summary of a trajectory, whatever produced it: a plan, a baseline, a simulated or a
flown flight. Swing in degrees, distances in metres, times in seconds."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..dynamics.state import P, V, swing_deg

__all__ = ['TrajectorySummary']


@dataclass(frozen=True)
class TrajectorySummary:
    """What a trajectory achieved. A field is None where it is not known (a flown flight
    without poses, a baseline that does not arrive).

    Attributes
    ----------
    reached : whether it met the arrival rule at its end
    duration_s : how long it ran [s]
    arrival_time_s : when it arrived [s]; None if it did not
    final_distance_m : distance from the goal at the end [m]
    start_swing_deg, final_swing_deg, max_swing_deg : swing ``|eta|`` at the start, at the
        end and the largest over the trajectory [deg]
    residual_swing_deg : largest swing while holding position after the end [deg]
    max_speed_m_s : largest vehicle speed [m/s]
    steps : number of steps
    """

    reached: bool | None = None
    duration_s: float | None = None
    arrival_time_s: float | None = None
    final_distance_m: float | None = None
    start_swing_deg: float | None = None
    final_swing_deg: float | None = None
    max_swing_deg: float | None = None
    residual_swing_deg: float | None = None
    max_speed_m_s: float | None = None
    steps: int | None = None

    @classmethod
    def of_states(cls, states: np.ndarray, tau: float, reached: bool,
                  held: np.ndarray | None = None) -> 'TrajectorySummary':
        """Summary of states (steps + 1, 10) relative to the goal, ``tau`` [s] apart; ``held``
        (k, 10) are the states while holding position afterwards, if simulated."""
        states = np.asarray(states, float)
        steps = len(states) - 1
        duration = steps * tau
        return cls(
            reached=bool(reached), duration_s=float(duration),
            arrival_time_s=float(duration) if reached else None,
            final_distance_m=float(np.linalg.norm(states[-1, P])),
            start_swing_deg=float(swing_deg(states[0])),
            final_swing_deg=float(swing_deg(states[-1])),
            max_swing_deg=float(np.max(swing_deg(states))),
            residual_swing_deg=None if held is None else float(np.max(swing_deg(held))),
            max_speed_m_s=float(np.max(np.linalg.norm(states[:, V], axis=1))),
            steps=int(steps))

    def as_dict(self, *keys: str, digits: dict[str, int] | None = None) -> dict:
        """The named fields (all, in declaration order, if none are named) as a JSON-able
        dict; non-finite numbers become None and ``digits`` rounds the fields it names."""
        digits = digits or {}
        out = {}
        for name in keys or tuple(f.name for f in fields(self)):
            value = getattr(self, name)
            if isinstance(value, float) and not math.isfinite(value):
                value = None
            if value is not None and name in digits:
                value = round(value, digits[name])
            out[name] = value
        return out
