"""Sanity of mocap stamps: which poses may enter the state estimate, in node time.

A pose's stamp is the mocap host's capture time. The node trusts it only within limits:

* **future**: a stamp more than ``future_tolerance`` [s] ahead of the node's clock is refused
  and counted. One bogus pose (a second publisher, a corrupted message) can then never
  freeze the estimate or make stale mocap look fresh.
* **backwards**: a stamp at or before the latest accepted one of the same body is refused and
  counted, so the history stays monotonic.
* **re-synchronization**: the mocap clock may differ from the node's (no time sync between
  the hosts, or a clock step on the mocap host). When poses keep arriving but for
  ``resync_after`` seconds of node time every one has been refused, or has come more than
  ``resync_after`` late, the clock re-anchors on the newest pose: the offset
  ``node time - stamp`` is measured from it, the history is cleared, and later stamps are read
  as ``stamp + offset``. The estimate never freezes for longer than that, and each
  re-anchoring is counted and reported. The price: a latency that is steadily above
  ``resync_after`` is taken for a clock offset and no longer shows as stale mocap.

Times in seconds; ``now`` is the node's clock when the pose was received.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ['MocapClock', 'StampVerdict']


@dataclass
class StampVerdict:
    """What the clock made of one stamp: ``accepted`` with its node-time ``time`` [s], or
    refused for ``reason`` (``future``, ``backwards``, ``not finite``)."""

    accepted: bool
    time: float
    reason: str = ''
    resynced: bool = False

    def __bool__(self) -> bool:
        return self.accepted


@dataclass
class MocapClock:
    """Accepts or refuses pose stamps; see the module docstring.

    Attributes
    ----------
    future_tolerance : how far ahead of the node's clock a stamp may be [s]
    resync_after : how long every pose may be refused before re-anchoring [s]
    offset : node time minus mocap time [s], 0 until a re-anchoring measures it
    """

    future_tolerance: float = 0.05
    resync_after: float = 0.5
    offset: float = 0.0
    refused: dict = field(default_factory=lambda: {'future': 0, 'backwards': 0,
                                                   'not finite': 0})
    resyncs: int = 0
    _suspect_since: float | None = None

    def check(self, stamp: float, now: float | None, latest: float | None) -> StampVerdict:
        """Verdict on ``stamp`` received at node time ``now`` (None: no clock check), given
        the latest accepted node time ``latest`` of the same body (None if none)."""
        if not math.isfinite(stamp) or (now is not None and not math.isfinite(now)):
            self.refused['not finite'] += 1
            return StampVerdict(False, stamp, 'not finite')
        t = stamp + self.offset
        reason = ''
        if now is not None and t > now + self.future_tolerance:
            reason = 'future'
        elif latest is not None and t <= latest:
            reason = 'backwards'
        if reason:
            self.refused[reason] += 1
        if now is None:
            return StampVerdict(not reason, t, reason)
        late = now - t > self.resync_after
        if not reason and not late:
            self._suspect_since = None
            return StampVerdict(True, t)
        if self._suspect_since is None:
            self._suspect_since = now
        if now - self._suspect_since >= self.resync_after:
            self.offset = now - stamp
            self.resyncs += 1
            self._suspect_since = None
            return StampVerdict(True, now, reason or 'late', resynced=True)
        return StampVerdict(not reason, t, reason)

    def stats(self) -> dict:
        return {'offset_s': round(self.offset, 6), 'resyncs': self.resyncs,
                'refused': dict(self.refused)}
