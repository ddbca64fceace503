"""What a mocap system makes of true positions: noisy, late, sometimes missing, sometimes
dark for a while.

Stamps are the capture time [s]; positions world frame [m].
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

__all__ = ['MocapChannel']


class MocapChannel:
    """Turns true positions into what a mocap system delivers: noisy, late, sometimes missing.

    Parameters
    ----------
    noise_std : Gaussian position noise per axis [m]
    latency : delay between capture and delivery [s]; the stamp stays the capture time
    dropout : probability that a capture is never delivered
    seed : random seed
    """

    def __init__(self, noise_std: float = 0.0, latency: float = 0.0, dropout: float = 0.0,
                 seed: int = 0) -> None:
        self.noise_std = float(noise_std)
        self.latency = float(latency)
        self.dropout = float(dropout)
        self.rng = np.random.default_rng(seed)
        self._queue: deque[tuple[float, np.ndarray, np.ndarray]] = deque()
        self.dark_from = self.dark_until = -math.inf

    def outage(self, start: float, duration: float) -> None:
        """No capture stamped in [start, start + duration) [s] is delivered, as when the
        cameras lose the markers or the mocap host stalls; captures already made still are.
        An outage that overlaps the last one extends it; one that does not replaces it."""
        if not (math.isfinite(start) and math.isfinite(duration)) or duration < 0.0:
            raise ValueError(f'outage needs a finite start and a duration >= 0, got {start}, '
                             f'{duration}')
        end = start + duration
        if start <= self.dark_until and end >= self.dark_from:
            self.dark_from, self.dark_until = min(self.dark_from, start), max(self.dark_until, end)
        else:
            self.dark_from, self.dark_until = start, end

    def capture(self, stamp: float, vehicle: np.ndarray, load: np.ndarray) -> None:
        if self.dark_until > stamp >= self.dark_from:
            return
        if self.dropout > 0.0 and self.rng.random() < self.dropout:
            return
        if self.noise_std > 0.0:
            vehicle = vehicle + self.rng.normal(0.0, self.noise_std, 3)
            load = load + self.rng.normal(0.0, self.noise_std, 3)
        self._queue.append((stamp, vehicle, load))

    def deliver(self, now: float) -> list[tuple[float, np.ndarray, np.ndarray]]:
        """Captures whose latency has passed at ``now``: (stamp, vehicle, load) each."""
        out = []
        while self._queue and self._queue[0][0] + self.latency <= now + 1e-9:
            out.append(self._queue.popleft())
        return out
