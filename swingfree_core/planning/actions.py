"""Equidistant grids of vehicle accelerations [m/s^2], world frame.

A grid is described by its per-axis minimum, maximum and step. It is never materialized unless
a caller asks for it (:meth:`ActionGrid.chunks`), because the fine 3D set has 121^3 ~ 1.77 M
actions.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import ConfigError

__all__ = ['ActionGrid']


@dataclass(frozen=True)
class ActionGrid:
    """Axis-aligned grid of actions ``minimum + step * k`` for ``k = 0 .. count - 1``.

    An axis with ``minimum == maximum`` holds a single value (the 2D configuration's z).

    Attributes
    ----------
    minimum, maximum : tuple of 3 floats
        Per-axis bounds [m/s^2], inclusive.
    step : float
        Spacing [m/s^2], the same on every axis.
    """

    minimum: tuple[float, float, float] = (-3.0, -3.0, -3.0)
    maximum: tuple[float, float, float] = (3.0, 3.0, 3.0)
    step: float = 0.05

    def __post_init__(self) -> None:
        lo, hi = np.asarray(self.minimum, float), np.asarray(self.maximum, float)
        if lo.shape != (3,) or hi.shape != (3,):
            raise ConfigError('action minimum and maximum need three components each')
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi >= lo)):
            raise ConfigError(f'action bounds must be finite with max >= min, got {lo}, {hi}')
        if not (np.isfinite(self.step) and self.step > 0):
            raise ConfigError(f'action step must be positive, got {self.step}')
        spans = (hi - lo) / self.step
        if np.any(np.abs(spans - np.round(spans)) > 1e-6):
            raise ConfigError(f'action step {self.step} does not divide the bounds {lo}..{hi}')

    @property
    def lower(self) -> np.ndarray:
        """Per-axis minimum, shape (3,)."""
        return np.asarray(self.minimum, float)

    @property
    def counts(self) -> np.ndarray:
        """Number of values per axis, shape (3,), int."""
        span = (np.asarray(self.maximum, float) - self.lower) / self.step
        return np.round(span).astype(np.int64) + 1

    @property
    def size(self) -> int:
        """Total number of actions."""
        return int(np.prod(self.counts))

    def values(self, indices: npt.ArrayLike) -> np.ndarray:
        """Actions [m/s^2], shape (..., 3), of integer grid indices (..., 3)."""
        return self.lower + self.step * np.asarray(indices, float)

    def nearest_indices(self, actions: np.ndarray) -> np.ndarray:
        """Indices of the grid points nearest to ``actions`` (..., 3), clamped to the grid."""
        k = np.round((np.asarray(actions, float) - self.lower) / self.step)
        return np.clip(k, 0, self.counts - 1).astype(np.int64)

    def chunks(self, chunk_size: int = 65536) -> Iterator[np.ndarray]:
        """Yield the whole grid as arrays of actions (n, 3), at most ``chunk_size`` rows each."""
        counts = self.counts
        for start in range(0, self.size, chunk_size):
            flat = np.arange(start, min(start + chunk_size, self.size))
            idx = np.stack(np.unravel_index(flat, tuple(counts)), axis=-1)
            yield self.values(idx)

    @classmethod
    def from_dict(cls, spec: dict) -> 'ActionGrid':
        """Build from ``{'min': [..], 'max': [..], 'step': s}``."""
        lo = [float(x) for x in spec['min']]
        hi = [float(x) for x in spec['max']]
        if len(lo) != 3 or len(hi) != 3:
            raise ConfigError(f'actions.min and actions.max need 3 components, got {lo}, {hi}')
        return cls((lo[0], lo[1], lo[2]), (hi[0], hi[1], hi[2]), float(spec['step']))

    def to_dict(self) -> dict:
        return {'min': list(self.minimum), 'max': list(self.maximum), 'step': self.step}
