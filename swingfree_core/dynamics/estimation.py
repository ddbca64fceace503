"""The 10-D state from Vicon-style position measurements of the vehicle and the load.

Mocap gives positions only. The estimator keeps a short history of both bodies and returns:

* ``p``: the latest vehicle position (no filter lag; only the mocap's own latency);
* ``v``: the slope of a least-squares line through the vehicle positions of the last
  ``window`` seconds. For a signal with constant velocity the slope is exact; its delay for a
  changing velocity is about ``window / 2`` (25 ms for the default 50 ms window);
* ``eta``: the load angles from the latest pair of positions (:func:`swing_angles_from_positions`);
* ``eta_dot``: the least-squares slope of the angles over the same window (same lag).

World frame ENU, metres, seconds (message stamps), radians.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from ..errors import SwingfreeError
from .mocap_clock import MocapClock, StampVerdict
from .state import swing_angles_from_positions

__all__ = ['MocapStateEstimator', 'StateUnavailable']


class StateUnavailable(SwingfreeError, RuntimeError):
    """No usable state: no mocap yet, or the latest sample is older than the timeout."""


def _slope(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Least-squares slope of ``values`` (n, k) against ``times`` (n,)."""
    t = times - times.mean()
    denom = float(t @ t)
    if denom <= 0.0:
        return np.zeros(values.shape[1])
    return t @ (values - values.mean(axis=0)) / denom


class MocapStateEstimator:
    """Estimates the state from timestamped vehicle and load positions.

    Parameters
    ----------
    window : float
        Length of the history used for the rates [s].
    max_samples : int
        Upper bound on the stored history per body.
    clock : MocapClock
        Stamp sanity (future, backwards, re-synchronization); times in the history are node
        times, ``stamp + clock.offset``.
    """

    def __init__(self, window: float = 0.05, max_samples: int = 200,
                 clock: MocapClock | None = None) -> None:
        self.window = float(window)
        self.vehicle: deque[tuple[float, np.ndarray]] = deque(maxlen=max_samples)
        self.load: deque[tuple[float, np.ndarray]] = deque(maxlen=max_samples)
        self.clock = clock if clock is not None else MocapClock()
        self.refused_positions = 0  # NaN, inf or wrong shape

    def _add(self, history: deque, stamp: float, position, now: float | None) -> StampVerdict:
        p = np.asarray(position, float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            self.refused_positions += 1
            return StampVerdict(False, stamp, 'position not finite')
        verdict = self.clock.check(float(stamp), now, history[-1][0] if history else None)
        if verdict.resynced:
            self.vehicle.clear()
            self.load.clear()
        if verdict.accepted:
            history.append((verdict.time, p))
        return verdict

    def add_vehicle(self, stamp: float, position, now: float | None = None) -> StampVerdict:
        """Record a vehicle position [m] at ``stamp`` [s], received at node time ``now``
        (None: no check against the node's clock); the verdict says whether it was taken."""
        return self._add(self.vehicle, stamp, position, now)

    def add_load(self, stamp: float, position, now: float | None = None) -> StampVerdict:
        """Record a load position [m]; see :meth:`add_vehicle`."""
        return self._add(self.load, stamp, position, now)

    @property
    def has_vehicle(self) -> bool:
        return bool(self.vehicle)

    def latest_vehicle(self) -> tuple[float, np.ndarray]:
        if not self.vehicle:
            raise StateUnavailable('no vehicle pose received yet')
        return self.vehicle[-1]

    def cable_distance(self) -> float:
        """Distance between the latest vehicle and load positions [m] (nan if either is
        missing): on a taut cable, its length."""
        if not self.vehicle or not self.load:
            return math.nan
        return float(np.linalg.norm(self.vehicle[-1][1] - self.load[-1][1]))

    def age(self, now: float) -> float:
        """Seconds since the older of the two bodies' latest samples (inf if none)."""
        if not self.vehicle or not self.load:
            return math.inf
        return now - min(self.vehicle[-1][0], self.load[-1][0])

    def _recent(self, history: deque) -> tuple[np.ndarray, np.ndarray]:
        t_end = history[-1][0]
        rows = [(t, p) for t, p in history if t >= t_end - self.window - 1e-9]
        return np.array([t for t, _ in rows]), np.array([p for _, p in rows])

    def state(self, now: float, timeout: float) -> np.ndarray:
        """World-frame state (10,): position, velocity, load angles and rates.

        Raises :class:`StateUnavailable` when a body has never been seen or its latest
        sample is older than ``timeout`` seconds at time ``now``.
        """
        if not self.vehicle:
            raise StateUnavailable('no vehicle pose received yet')
        if not self.load:
            raise StateUnavailable('no load pose received yet')
        age = self.age(now)
        if age > timeout:
            raise StateUnavailable(f'mocap is stale: latest sample is {age * 1e3:.0f} ms old '
                                   f'(mocap_timeout {timeout * 1e3:.0f} ms)')
        tv, pv = self._recent(self.vehicle)
        tl, pl = self._recent(self.load)
        # Pair each load sample with the vehicle position interpolated at its stamp.
        pv_at_load = np.stack([np.interp(tl, tv, pv[:, k]) for k in range(3)], axis=-1) \
            if len(tv) > 1 else np.broadcast_to(pv[-1], pl.shape)
        angles = swing_angles_from_positions(pv_at_load, pl)
        eta = swing_angles_from_positions(self.vehicle[-1][1], self.load[-1][1])
        return np.concatenate([self.vehicle[-1][1], _slope(tv, pv), eta, _slope(tl, angles)])
