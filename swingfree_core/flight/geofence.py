"""Request checks: finite numbers, and the geofence that every planned position must stay in.
World frame ENU [m]."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, SwingfreeError

__all__ = ['Geofence', 'PlanningError', 'check_finite']


class PlanningError(SwingfreeError, ValueError):
    """A request that cannot be planned; the message is the reason shown to the user."""


@dataclass(frozen=True)
class Geofence:
    """Axis-aligned box in the world frame [m] that every planned position must stay in."""

    minimum: tuple[float, float, float]
    maximum: tuple[float, float, float]

    def __post_init__(self) -> None:
        lo, hi = np.asarray(self.minimum, float), np.asarray(self.maximum, float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(hi > lo):
            raise ConfigError(f'geofence needs 3 components each with max > min, got {lo}, {hi}')

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Whether each point (..., 3) is inside the box grown by ``margin`` [m] on every
        side."""
        p = np.asarray(points, float)
        lo = np.asarray(self.minimum) - margin
        hi = np.asarray(self.maximum) + margin
        return np.all((p >= lo) & (p <= hi), axis=-1)


def check_finite(name: str, values) -> np.ndarray:
    """The values as a float array, or :class:`PlanningError` naming what is not finite."""
    arr = np.asarray(values, float)
    if not np.all(np.isfinite(arr)):
        raise PlanningError(f'{name} contains NaN or inf: {arr.tolist()}')
    return arr
