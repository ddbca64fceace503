"""The nodes' diagnostics verdicts (swingfree_core.flight.health): each component's level and
message from the heartbeat's figures, judged by what changed since the last report."""

import copy

import pytest

from swingfree_core.flight.events import FlightState, StatusEvent
from swingfree_core.flight.health import ERROR, OK, WARN, BridgeHealth, PlannerHealth


def heartbeat(**changes) -> dict:
    """A heartbeat as the planner publishes it (StatusEvent.to_dict), healthy, with
    ``changes`` applied (:func:`changed`)."""
    details = {
        'mocap_age_s': 0.004, 'logging': 'on',
        'log_stats': {'queued': 10, 'written': 10, 'dropped': 0, 'files': 1,
                      'lost_files': 0, 'backlog': 0, 'open': True},
        'poses_received': 200, 'mocap_wakes': 100,
        'mocap_clock': {'offset_s': 0.001, 'resyncs': 0, 'refused': {}},
        'poses_refused_frame': 0, 'poses_refused_bounds': 0,
        'swing_filter': {'cable_length_m': 0.62, 'noise_std_m': 0.001, 'refused': 0,
                         'resets': 0, 'updates': 100},
        'stream': {'ticks': 50, 'missed': 0, 'priority': 50, 'steps_limited': 0}}
    beat = StatusEvent(FlightState.FLYING, 3, 'plan 3', 12.0, plan_start=10.0,
                       plan_duration=5.0, goal=[1.0, 1.0, 1.0], heartbeat=True,
                       details={**details, 'execution': 'closed_loop'}).to_dict()
    return changed(beat, changes)


def changed(beat: dict, changes: dict) -> dict:
    """``beat`` with ``changes`` applied in place: ``stream__missed=3`` sets
    ``beat['stream']['missed']``."""
    for key, value in changes.items():
        *path, last = key.split('__')
        where = beat
        for part in path:
            where = where[part]
        where[last] = value
    return beat


def later(beat: dict, **changes) -> dict:
    """The next heartbeat: 50 more ticks, then ``changes``."""
    out = copy.deepcopy(beat)
    out['stream']['ticks'] += 50
    return changed(out, changes)


def by_name(checks) -> dict:
    return {c.name: c for c in checks}


def test_a_healthy_planner_is_ok_in_every_component_with_its_figures():
    health = PlannerHealth(0.25)
    beat = heartbeat()
    for _ in range(3):
        checks = by_name(health.checks(beat))
        beat = later(beat)
    assert list(checks) == ['setpoint stream', 'mocap', 'swing filter', 'flight log', 'flight']
    assert all(c.level == OK for c in checks.values()), checks
    assert checks['setpoint stream'].message == 'on time (SCHED_FIFO 50)'
    assert checks['setpoint stream'].values['ticks'] == '150'
    assert checks['mocap'].message == '4 ms old'
    assert checks['swing filter'].message == 'cable 0.620 m'
    assert checks['flight log'].message == 'recording'
    assert checks['flight'].message == 'flying'
    assert checks['flight'].values['execution'] == 'closed_loop'
    assert all(isinstance(v, str) for c in checks.values() for v in c.values.values())


def test_missed_ticks_warn_for_the_second_they_happen_then_the_stream_is_ok_again():
    health = PlannerHealth(0.25)
    beat = heartbeat()
    health.checks(beat)
    beat = later(beat, stream__missed=7)
    stream = by_name(health.checks(beat))['setpoint stream']
    assert (stream.level, stream.message) == (WARN, '7 ticks missed since the last heartbeat')
    beat = later(beat)  # the total stays 7: nothing new
    stream = by_name(health.checks(beat))['setpoint stream']
    assert stream.level == OK and stream.values['missed'] == '7'
    beat = later(beat, stream__missed=10)
    assert by_name(health.checks(beat))['setpoint stream'].message.startswith('3 ticks')
    beat = later(beat, stream__missed=11)
    assert by_name(health.checks(beat))['setpoint stream'].message == \
        '1 tick missed since the last heartbeat'


def test_missed_ticks_before_the_first_heartbeat_count_from_start_up():
    stream = by_name(PlannerHealth(0.25).checks(heartbeat(stream__missed=4)))['setpoint stream']
    assert stream.level == WARN and stream.message.startswith('4 ticks missed')


def test_a_stream_that_stopped_ticking_is_an_error_and_a_step_limit_too():
    health = PlannerHealth(0.25)
    beat = heartbeat()
    health.checks(beat)
    stalled = copy.deepcopy(beat)  # no tick since
    stream = by_name(health.checks(stalled))['setpoint stream']
    assert stream.level == ERROR and 'stalled' in stream.message
    limited = later(stalled, stream__steps_limited=2)
    stream = by_name(health.checks(limited))['setpoint stream']
    assert stream.level == ERROR and stream.message.startswith('2 setpoints step-limited')
    # the stall outranks missed ticks; the step limit outranks them too
    both = later(limited, stream__missed=5, stream__steps_limited=3)
    assert by_name(health.checks(both))['setpoint stream'].level == ERROR


@pytest.mark.parametrize('age, level, words', [
    (None, WARN, 'no poses yet'), (0.30, WARN, 'stale: the last pose is 0.30 s old'),
    (2.5, WARN, 'mocap_timeout 0.25 s'), (0.25, OK, '250 ms old'), (0.0, OK, '0 ms old')])
def test_mocap_missing_or_older_than_the_timeout_warns(age, level, words):
    mocap = by_name(PlannerHealth(0.25).checks(heartbeat(mocap_age_s=age)))['mocap']
    assert mocap.level == level and words in mocap.message, mocap


def test_refused_poses_warn_with_each_reason_and_only_while_they_come():
    health = PlannerHealth(0.25)
    beat = heartbeat()
    health.checks(beat)
    beat = later(beat, poses_refused_frame=3, poses_refused_bounds=1,
                 mocap_clock__refused={'future': 2, 'past': 1})
    mocap = by_name(health.checks(beat))['mocap']
    assert mocap.level == WARN
    assert mocap.message == ('poses refused since the last heartbeat: 3 (frame), '
                             '1 (outside the geofence), 3 (stamp)')
    assert mocap.values['refused_frame'] == '3'
    beat = later(beat, mocap_clock__refused={'future': 2, 'past': 2})
    assert by_name(health.checks(beat))['mocap'].message.endswith(': 1 (stamp)')
    beat = later(beat)
    assert by_name(health.checks(beat))['mocap'].level == OK


def test_the_flight_log_is_an_error_when_disabled_and_warns_when_it_drops():
    disabled = "flight logging disabled: log_dir '/sys' is not writable"
    log = by_name(PlannerHealth(0.25).checks(heartbeat(logging=disabled)))['flight log']
    assert (log.level, log.message) == (ERROR, disabled)
    off = by_name(PlannerHealth(0.25).checks(heartbeat(logging='off')))['flight log']
    assert (off.level, off.message) == (OK, 'off (no log_dir)')
    health = PlannerHealth(0.25)
    beat = heartbeat()
    health.checks(beat)
    beat = later(beat, log_stats__dropped=12)
    log = by_name(health.checks(beat))['flight log']
    assert log.level == WARN and log.message.startswith('12 messages dropped and 0 files')
    assert by_name(health.checks(later(beat)))['flight log'].level == OK


def test_an_aborted_flight_and_a_reset_filter_warn():
    beat = heartbeat(state='aborted', reason='closed loop: swing 31 deg beyond swing_limit')
    checks = by_name(PlannerHealth(0.25).checks(beat))
    assert checks['flight'].level == WARN
    assert checks['flight'].message == 'aborted: closed loop: swing 31 deg beyond swing_limit'
    for state in ('idle', 'arrived', 'flying'):
        assert by_name(PlannerHealth(0.25).checks(heartbeat(state=state)))['flight'].level == OK
    health = PlannerHealth(0.25)
    beat = heartbeat()
    health.checks(beat)
    reset = by_name(health.checks(later(beat, swing_filter__resets=1)))['swing filter']
    assert reset.level == WARN and reset.message == '1 reset since the last heartbeat'


def bridge_status(**changes) -> dict:
    status = {'state': 'forwarding', 'received': 100, 'sent': 100, 'refused': 0,
              'held_ticks': 0, 'missed_ticks': 0, 'priority': 0, 'mode': 'offboard'}
    status.update(changes)
    return status


@pytest.mark.parametrize('state, level, words', [
    ('waiting', WARN, 'waiting for the first setpoint'), ('forwarding', OK, 'forwarding'),
    ('holding', WARN, "holding the last setpoint's position"),
    ('stopped', ERROR, "the autopilot's loss failsafe acts"), ('lost', ERROR, "'lost'")])
def test_the_bridge_relay_level_follows_its_state(state, level, words):
    relay, watchdog = BridgeHealth().checks(bridge_status(state=state))
    assert relay.name == 'relay' and relay.level == level and words in relay.message
    assert relay.values['mode'] == 'offboard' and relay.values['scheduling'] == 'normal'
    assert (watchdog.name, watchdog.level, watchdog.message) == ('watchdog', OK,
                                                                 'on time (normal)')


def test_the_bridge_warns_of_refused_setpoints_and_missed_watchdog_ticks_while_they_come():
    health = BridgeHealth()
    health.checks(bridge_status())
    relay, watchdog = health.checks(bridge_status(refused=2, missed_ticks=3, priority=60))
    assert (relay.level, relay.message) == (WARN, '2 setpoints refused since the last report')
    assert (watchdog.level, watchdog.message) == (WARN, '3 ticks missed since the last report')
    relay, watchdog = health.checks(bridge_status(refused=2, missed_ticks=3, priority=60))
    assert relay.level == watchdog.level == OK
    assert watchdog.message == 'on time (SCHED_FIFO 60)'
