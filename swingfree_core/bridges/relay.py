"""When a bridge forwards, holds or falls silent: the timing every autopilot bridge shares.

The planner streams setpoints all the time (a hold between plans), so the bridge forwards
each one the moment it arrives. When the stream stops (planner killed, network cut) the
bridge does not simply go quiet:

- ``forwarding``: the last setpoint is at most ``setpoint_timeout`` old; each new one is
  forwarded as it comes;
- ``holding``: it is older; the bridge commands the last setpoint's position at rest, every
  tick, for ``hold_after_loss`` seconds (a brief planner restart is bridged);
- ``stopped``: then the bridge sends nothing, so the autopilot's own loss failsafe acts
  (PX4 leaves offboard ``COM_OF_LOSS_T`` later; a Crazyflie bridge hands back to the
  high-level commander). A new setpoint resumes forwarding.

The keep-alive (PX4's ``OffboardControlMode``) goes out every ``keepalive_period`` whenever
the state is not ``stopped`` and a setpoint was ever received, whether or not a plan flies.
A setpoint with a non-finite field is refused and never forwarded. Times are seconds on one
monotonic clock.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import SwingfreeError

__all__ = ['SetpointRelay', 'RelayTick', 'WAITING', 'FORWARDING', 'HOLDING', 'STOPPED']

WAITING, FORWARDING, HOLDING, STOPPED = 'waiting', 'forwarding', 'holding', 'stopped'


@dataclass
class RelayTick:
    """What one tick of the bridge must send."""

    hold: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # position, 0, 0 to send
    keepalive: bool = False
    change: str = ''  # a one-line description when the state changed this tick
    state: str = WAITING


@dataclass
class SetpointRelay:
    """The bridge's state machine (see the module docstring)."""

    setpoint_timeout: float = 0.2
    hold_after_loss: float = 1.0
    keepalive_period: float = 0.1
    state: str = WAITING
    received: int = 0
    refused: int = 0
    held_ticks: int = 0
    _last_time: float = field(default=float('nan'), repr=False)
    _last_position: np.ndarray | None = field(default=None, repr=False)
    _next_keepalive: float = field(default=-np.inf, repr=False)

    def receive(self, now: float, position, velocity, acceleration):
        """Take a setpoint arriving at ``now``; the (position, velocity, acceleration) to
        forward at once. Raises :class:`SwingfreeError` for a non-finite setpoint (refused;
        the relay keeps its last good one)."""
        p, v, a = (np.asarray(x, float) for x in (position, velocity, acceleration))
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(v)) and np.all(np.isfinite(a))):
            self.refused += 1
            raise SwingfreeError('setpoint with a non-finite field refused: position '
                                 f'{p.tolist()}, velocity {v.tolist()}, acceleration '
                                 f'{a.tolist()}')
        self.received += 1
        self._last_time, self._last_position = now, p
        return p, v, a

    def tick(self, now: float) -> RelayTick:
        """Advance to ``now``: whether to send a hold and the keep-alive, and what changed."""
        previous = self.state
        if self._last_position is None:
            self.state = WAITING
        else:
            age = now - self._last_time
            if age <= self.setpoint_timeout:
                self.state = FORWARDING
            elif age <= self.setpoint_timeout + self.hold_after_loss:
                self.state = HOLDING
            else:
                self.state = STOPPED
        out = RelayTick(state=self.state, change=self._describe(previous, now))
        if self.state == HOLDING and self._last_position is not None:
            zero = np.zeros(3)
            out.hold = (self._last_position.copy(), zero, zero.copy())
            self.held_ticks += 1
        if self.state in (FORWARDING, HOLDING) and now >= self._next_keepalive:
            out.keepalive = True
            # On a fixed grid from the first one: a late tick does not shift the next.
            following = self._next_keepalive + self.keepalive_period
            self._next_keepalive = following if following > now else now + self.keepalive_period
        return out

    def _describe(self, previous: str, now: float) -> str:
        if self.state == previous:
            return ''
        age = now - self._last_time
        if self.state == FORWARDING:
            return 'setpoints arriving: forwarding'
        if self.state == HOLDING:
            return (f'no setpoint for {age:.2f} s: holding the last position at rest for '
                    f'{self.hold_after_loss:g} s')
        if self.state == STOPPED:
            return (f"no setpoint for {age:.2f} s: stopped sending; the autopilot's loss "
                    'failsafe takes over')
        return ''
