"""The nodes' state of health as ROS diagnostics report it: one verdict per component, at
the levels of diagnostic_msgs/DiagnosticStatus (OK, WARN, ERROR, STALE), from the same
figures as the JSON heartbeat.

Counters (missed ticks, refused poses, dropped log messages) are judged by how much they
grew since the previous heartbeat, so that one bad second shows as a warning for that
second, and the component is OK again once it recovers; the totals stay in the values.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..bridges.relay import FORWARDING, HOLDING, STOPPED, WAITING
from .events import FlightState

__all__ = ['OK', 'WARN', 'ERROR', 'STALE', 'Check', 'PlannerHealth', 'BridgeHealth']

#: Levels of diagnostic_msgs/DiagnosticStatus.
OK, WARN, ERROR, STALE = 0, 1, 2, 3


@dataclass(frozen=True)
class Check:
    """One component's verdict: ``name`` (e.g. ``setpoint stream``), ``level`` (:data:`OK`
    to :data:`STALE`), a one-line ``message``, and ``values``, the figures behind it as
    strings (diagnostic_msgs/KeyValue)."""

    name: str
    level: int
    message: str
    values: dict[str, str] = field(default_factory=dict)


def _get(beat: dict, path: str, default=0):
    """``beat['a']['b']`` for ``path`` ``'a.b'``; ``default`` where any part is missing."""
    value = beat
    for key in path.split('.'):
        if not isinstance(value, dict) or key not in value:
            return default
        value = value[key]
    return value


class _Growth:
    """How much counters grew from one report to the next (the first report counts from
    zero: what went wrong since start-up)."""

    def __init__(self) -> None:
        self._last: dict = {}

    def advance(self, report: dict) -> dict:
        """Make ``report`` the current one; returns the previous."""
        last, self._last = self._last, report
        return last

    def of(self, report: dict, last: dict, path: str) -> int:
        return int(_get(report, path)) - int(_get(last, path))


def _values(**figures) -> dict[str, str]:
    return {key: '' if value is None else str(value) for key, value in figures.items()}


def _count(n: int, noun: str) -> str:
    """``1 tick``, ``3 ticks``."""
    return f'{n} {noun}' if n == 1 else f'{n} {noun}s'


def _scheduling(priority: int) -> str:
    return f'SCHED_FIFO {priority}' if priority else 'normal'


class PlannerHealth:
    """The planner's components from its heartbeats: the setpoint stream, the mocap, the
    swing filter, the flight log and the flight. ``mocap_timeout_s`` [s] is the node's:
    older mocap is stale."""

    def __init__(self, mocap_timeout_s: float) -> None:
        self.mocap_timeout_s = float(mocap_timeout_s)
        self._growth = _Growth()

    def checks(self, beat: dict) -> list[Check]:
        """The verdicts for the heartbeat ``beat`` (its JSON object)."""
        last = self._growth.advance(beat)
        return [self._stream(beat, last), self._mocap(beat, last),
                self._swing_filter(beat, last), self._log(beat, last), self._flight(beat)]

    def _stream(self, beat: dict, last: dict) -> Check:
        grew = self._growth.of
        stream = beat.get('stream', {})
        values = _values(ticks=stream.get('ticks'), missed=stream.get('missed'),
                         steps_limited=stream.get('steps_limited'),
                         scheduling=_scheduling(int(stream.get('priority', 0))))
        if last and grew(beat, last, 'stream.ticks') <= 0:
            return Check('setpoint stream', ERROR, 'stalled: no tick since the last '
                         'heartbeat', values)
        if (limited := grew(beat, last, 'stream.steps_limited')) > 0:
            return Check('setpoint stream', ERROR, f'{_count(limited, "setpoint")} '
                         'step-limited (max_setpoint_speed) since the last heartbeat', values)
        if (missed := grew(beat, last, 'stream.missed')) > 0:
            return Check('setpoint stream', WARN, f'{_count(missed, "tick")} missed since '
                         'the last heartbeat', values)
        return Check('setpoint stream', OK, f'on time ({values["scheduling"]})', values)

    def _mocap(self, beat: dict, last: dict) -> Check:
        grew = self._growth.of
        age = beat.get('mocap_age_s')
        values = _values(age_s=age, poses_received=beat.get('poses_received'),
                         refused_frame=beat.get('poses_refused_frame'),
                         refused_bounds=beat.get('poses_refused_bounds'),
                         clock_offset_s=_get(beat, 'mocap_clock.offset_s', None),
                         clock_resyncs=_get(beat, 'mocap_clock.resyncs', None))
        if age is None:
            return Check('mocap', WARN, 'no poses yet: plans are refused until vehicle and '
                         'load are seen', values)
        if age > self.mocap_timeout_s:
            return Check('mocap', WARN, f'stale: the last pose is {age:.2f} s old '
                         f'(mocap_timeout {self.mocap_timeout_s:g} s)', values)
        refused = {reason: grew(beat, last, key) for reason, key in (
            ('frame', 'poses_refused_frame'), ('outside the geofence', 'poses_refused_bounds'))}
        stamps = sum(int(n) for n in _get(beat, 'mocap_clock.refused', {}).values()) - sum(
            int(n) for n in _get(last, 'mocap_clock.refused', {}).values())
        refused['stamp'] = stamps
        if any(n > 0 for n in refused.values()):
            said = ', '.join(f'{n} ({reason})' for reason, n in refused.items() if n > 0)
            return Check('mocap', WARN, f'poses refused since the last heartbeat: {said}',
                         values)
        return Check('mocap', OK, f'{1e3 * age:.0f} ms old', values)

    def _swing_filter(self, beat: dict, last: dict) -> Check:
        swing = beat.get('swing_filter', {})
        values = _values(**swing)
        if (resets := self._growth.of(beat, last, 'swing_filter.resets')) > 0:
            return Check('swing filter', WARN,
                         f'{_count(resets, "reset")} since the last heartbeat', values)
        return Check('swing filter', OK, f'cable {swing.get("cable_length_m", 0.0):.3f} m',
                     values)

    def _log(self, beat: dict, last: dict) -> Check:
        grew = self._growth.of
        logging = str(beat.get('logging', 'off'))
        values = _values(**beat.get('log_stats', {}))
        if logging not in ('on', 'off'):
            return Check('flight log', ERROR, logging, values)
        dropped = grew(beat, last, 'log_stats.dropped')
        lost = grew(beat, last, 'log_stats.lost_files')
        if dropped > 0 or lost > 0:
            return Check('flight log', WARN, f'{_count(dropped, "message")} dropped and '
                         f'{_count(lost, "file")} lost since the last heartbeat', values)
        return Check('flight log', OK, 'recording' if logging == 'on' else 'off (no log_dir)',
                     values)

    @staticmethod
    def _flight(beat: dict) -> Check:
        state = str(beat.get('state', FlightState.IDLE.value))
        values = _values(state=state, plan_id=beat.get('plan_id'),
                         execution=beat.get('execution'), reason=beat.get('reason'),
                         goal=beat.get('goal'))
        if state == FlightState.ABORTED.value:
            return Check('flight', WARN, f'aborted: {beat.get("reason", "")}', values)
        return Check('flight', OK, state, values)


class BridgeHealth:
    """A bridge's relay and watchdog from its ``bridge/status`` reports
    (:mod:`swingfree_core.bridges.relay`): forwarding is OK; waiting for the first setpoint,
    holding after the stream stopped, refused setpoints and missed watchdog ticks warn;
    ``stopped`` (the hold has run out, the autopilot's own failsafe acts) is an error."""

    def __init__(self) -> None:
        self._growth = _Growth()

    def checks(self, status: dict) -> list[Check]:
        last = self._growth.advance(status)
        grew = self._growth.of
        state = str(status.get('state', WAITING))
        values = _values(**{key: value for key, value in status.items()
                            if not isinstance(value, (dict, list))})
        values['scheduling'] = _scheduling(int(status.get('priority', 0)))
        if state == STOPPED:
            relay = Check('relay', ERROR, 'stopped: no setpoint for longer than '
                          "hold_after_loss; the autopilot's loss failsafe acts", values)
        elif state == HOLDING:
            relay = Check('relay', WARN, "holding the last setpoint's position: none came "
                          'within setpoint_timeout', values)
        elif state == WAITING:
            relay = Check('relay', WARN, 'waiting for the first setpoint', values)
        elif state != FORWARDING:
            relay = Check('relay', ERROR, f'unknown state {state!r}', values)
        elif (refused := grew(status, last, 'refused')) > 0:
            relay = Check('relay', WARN,
                          f'{_count(refused, "setpoint")} refused since the last report', values)
        else:
            relay = Check('relay', OK, 'forwarding', values)
        missed = grew(status, last, 'missed_ticks')
        watchdog = Check('watchdog', WARN if missed > 0 else OK,
                         f'{_count(missed, "tick")} missed since the last report' if missed > 0
                         else f'on time ({values["scheduling"]})',
                         _values(missed_ticks=status.get('missed_ticks'),
                                 scheduling=values['scheduling']))
        return [relay, watchdog]
