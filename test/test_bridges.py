"""The autopilot conversions against their documented conventions, and the bridge relay.

PX4 (msg/TrajectorySetpoint.msg, offboard guide): local frame NED, metres, microseconds, NaN
for what is not controlled, yaw from north clockwise in [-pi, pi]. Crazyswarm2 (FullState,
cmdFullState): world frame z up, SI units, yaw as a quaternion, int16 milli-units on the radio.
"""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swingfree_core.bridges.crazyflie import PACKET_LIMIT, full_state
from swingfree_core.bridges.frames import enu_to_ned, ned_to_enu, yaw_enu_to_ned
from swingfree_core.bridges.px4 import microseconds, offboard_control_mode, trajectory_setpoint
from swingfree_core.bridges.relay import FORWARDING, HOLDING, STOPPED, WAITING, SetpointRelay
from swingfree_core.errors import SwingfreeError
from swingfree_core.parameter_specs import Param

finite = st.floats(-100, 100, allow_nan=False)
angles = st.floats(-10, 10, allow_nan=False)


def test_px4_worked_example():
    # 1 m east, 2 m north, 3 m up, climbing at 0.5 m/s while heading north-east; facing north.
    sp = trajectory_setpoint([1.0, 2.0, 3.0], [0.3, 0.4, 0.5], [0.0, -1.0, 2.0], 12.3456789,
                             yaw_enu=math.pi / 2)
    assert sp.position == (2.0, 1.0, -3.0)        # north, east, down
    assert sp.velocity == (0.4, 0.3, -0.5)
    assert sp.acceleration == (-1.0, 0.0, -2.0)
    assert sp.timestamp == 12_345_679 and isinstance(sp.timestamp, int)
    assert sp.yaw == pytest.approx(0.0)           # facing north is yaw 0 in NED
    assert sp.yawspeed == 0.0
    assert all(math.isnan(j) for j in sp.jerk)    # for logging only: not ours to set


@pytest.mark.parametrize('yaw_enu, yaw_ned', [(0.0, math.pi / 2),      # east
                                              (math.pi / 2, 0.0),      # north
                                              (math.pi, -math.pi / 2),  # west
                                              (math.pi / 4, math.pi / 4),  # north-east
                                              (-3 * math.pi / 4, -3 * math.pi / 4)])  # sw
def test_px4_yaw_from_north_clockwise(yaw_enu, yaw_ned):
    assert trajectory_setpoint([0, 0, 1], [0, 0, 0], [0, 0, 0], 1.0,
                               yaw_enu).yaw == pytest.approx(yaw_ned)


def test_px4_facing_south_is_plus_or_minus_pi():
    yaw = trajectory_setpoint([0, 0, 1], [0, 0, 0], [0, 0, 0], 1.0, -math.pi / 2).yaw
    assert abs(yaw) == pytest.approx(math.pi)


def test_px4_without_a_heading_leaves_yaw_and_its_rate_uncontrolled():
    sp = trajectory_setpoint([0, 0, 1], [0, 0, 0], [0, 0, 0], 1.0)
    assert math.isnan(sp.yaw) and math.isnan(sp.yawspeed)
    assert all(math.isfinite(x) for x in sp.position + sp.velocity + sp.acceleration)


@given(angles)
def test_yaw_conversion_turns_the_heading_vector(psi):
    # The body x axis, (cos psi, sin psi, 0) in ENU, converted as a vector, has NED yaw chi.
    chi = yaw_enu_to_ned(psi)
    heading_ned = enu_to_ned([math.cos(psi), math.sin(psi), 0.0])
    assert heading_ned[0] == pytest.approx(math.cos(chi), abs=1e-9)
    assert heading_ned[1] == pytest.approx(math.sin(chi), abs=1e-9)
    assert -math.pi <= chi < math.pi


@given(st.tuples(finite, finite, finite))
def test_enu_ned_round_trip(v):
    assert np.array_equal(ned_to_enu(enu_to_ned(v)), np.asarray(v))


def test_enu_to_ned_is_a_proper_rotation():
    R = np.column_stack([enu_to_ned(e) for e in np.eye(3)])
    assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
    assert np.array_equal(enu_to_ned([0, 0, 1]), [0, 0, -1])  # up is minus down


def test_px4_setpoints_along_a_plan_stay_kinematically_consistent():
    # A plan sampled at 50 Hz: position differences match the mean velocity, in NED too.
    tau, t = 0.02, np.arange(0, 2, 0.02)
    p = np.stack([np.sin(t), 0.5 * t ** 2, 1 + 0.1 * t], axis=1)
    v = np.stack([np.cos(t), t, 0.1 * np.ones_like(t)], axis=1)
    a = np.stack([-np.sin(t), np.ones_like(t), np.zeros_like(t)], axis=1)
    sps = [trajectory_setpoint(p[k], v[k], a[k], 100 + t[k]) for k in range(len(t))]
    pos = np.array([s.position for s in sps])
    vel = np.array([s.velocity for s in sps])
    acc = np.array([s.acceleration for s in sps])
    assert np.allclose(np.diff(pos, axis=0) / tau, (vel[1:] + vel[:-1]) / 2, atol=1e-3)
    assert np.allclose(np.diff(vel, axis=0) / tau, (acc[1:] + acc[:-1]) / 2, atol=1e-3)
    assert np.all(np.diff([s.timestamp for s in sps]) == 20_000)


@pytest.mark.parametrize('bad', [[math.nan, 0, 1], [0, math.inf, 1], [0, 1], 'abc'])
def test_px4_refuses_a_non_finite_or_malformed_setpoint(bad):
    with pytest.raises(SwingfreeError, match='setpoint'):
        trajectory_setpoint(bad, [0, 0, 0], [0, 0, 0], 1.0)
    with pytest.raises(SwingfreeError, match='velocity'):
        trajectory_setpoint([0, 0, 1], bad, [0, 0, 0], 1.0)


@pytest.mark.parametrize('t', [-1.0, math.nan, math.inf])
def test_px4_timestamps_are_finite_and_not_negative(t):
    with pytest.raises(SwingfreeError, match='timestamp'):
        microseconds(t)


def test_offboard_control_mode_asks_for_position_control_only():
    mode = offboard_control_mode(2.5)
    assert mode['timestamp'] == 2_500_000 and mode['position'] is True
    assert not any(mode[k] for k in ('velocity', 'acceleration', 'attitude', 'body_rate',
                                     'thrust_and_torque', 'direct_actuator'))


def test_crazyflie_worked_example():
    fs = full_state([0.5, -0.25, 1.2], [0.1, 0.0, -0.2], [0.0, 1.5, 0.0], 7.25,
                    yaw=math.pi / 2)
    assert fs.position == (0.5, -0.25, 1.2)     # same world frame, z up: no change
    assert fs.velocity == (0.1, 0.0, -0.2) and fs.acceleration == (0.0, 1.5, 0.0)
    assert fs.angular_velocity == (0.0, 0.0, 0.0) and fs.stamp == 7.25
    x, y, z, w = fs.orientation
    assert (x, y) == (0.0, 0.0) and z == pytest.approx(math.sqrt(0.5))
    assert w == pytest.approx(math.sqrt(0.5))


@given(angles)
def test_crazyflie_orientation_is_the_unit_quaternion_of_the_yaw(yaw):
    x, y, z, w = full_state([0, 0, 1], [0, 0, 0], [0, 0, 0], 0.0, yaw).orientation
    assert math.hypot(x, y, z, w) == pytest.approx(1.0)
    # Rotating the body x axis by it gives (cos yaw, sin yaw, 0).
    rotated = np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])
    assert np.allclose(rotated, [math.cos(yaw), math.sin(yaw), 0.0], atol=1e-9)


def test_crazyflie_refuses_what_the_radio_packet_cannot_carry():
    full_state([PACKET_LIMIT, -PACKET_LIMIT, 1.0], [0, 0, 0], [0, 0, 0], 0.0)  # the edge fits
    with pytest.raises(SwingfreeError, match='full-state range'):
        full_state([33.0, 0.0, 1.0], [0, 0, 0], [0, 0, 0], 0.0)
    with pytest.raises(SwingfreeError, match='acceleration'):
        full_state([0, 0, 1], [0, 0, 0], [0, 0, -40.0], 0.0)
    with pytest.raises(SwingfreeError, match='finite yaw'):
        full_state([0, 0, 1], [0, 0, 0], [0, 0, 0], 0.0, yaw=math.nan)
    with pytest.raises(SwingfreeError, match='finite'):
        full_state([0, math.nan, 1], [0, 0, 0], [0, 0, 0], 0.0)


def _run(relay, times):
    return [relay.tick(t) for t in times]


def test_relay_waits_forwards_holds_then_stops_and_resumes():
    relay = SetpointRelay(setpoint_timeout=0.2, hold_after_loss=0.5, keepalive_period=0.1)
    assert relay.tick(0.0).state == WAITING and not relay.tick(0.01).keepalive
    ticks = []
    for k in range(50):  # 1 s of setpoints and ticks at 50 Hz
        t = 0.02 * k
        p = np.array([k * 0.01, 0.0, 1.0])
        assert np.array_equal(relay.receive(t, p, [0.5, 0, 0], [0, 0, 0])[0], p)
        ticks.append(relay.tick(t + 0.001))
    assert all(t.state == FORWARDING and t.hold is None for t in ticks)
    assert ticks[0].change == 'setpoints arriving: forwarding'
    assert sum(t.keepalive for t in ticks) == 10
    # The stream stopped at 0.98 s; ticks go on, 0.01 s off the setpoint times.
    later = _run(relay, 0.99 + 0.02 * np.arange(1, 60))
    states = [t.state for t in later]
    assert states.index(HOLDING) == 9    # at 1.19 s, more than 0.2 s after the last setpoint
    assert states.index(STOPPED) == 34   # at 1.69 s, after 0.5 s of hold
    for t in later:
        if t.state == HOLDING:
            assert np.array_equal(t.hold[0], [0.49, 0.0, 1.0])
            assert not t.hold[1].any() and not t.hold[2].any()
    assert all(t.hold is None and not t.keepalive for t in later if t.state == STOPPED)
    assert 'holding' in later[9].change and 'stopped' in later[34].change
    # Every 0.1 s through the hold (1.0 ... 1.6 s), none after.
    assert sum(t.keepalive for t in later) == 7
    relay.receive(2.5, [0, 0, 1], [0, 0, 0], [0, 0, 0])
    back = relay.tick(2.5)
    assert back.state == FORWARDING and back.keepalive and back.change


def test_relay_refuses_non_finite_setpoints_and_keeps_the_last_good_one():
    relay = SetpointRelay(setpoint_timeout=0.1, hold_after_loss=1.0, keepalive_period=0.1)
    relay.receive(0.0, [1, 2, 3], [0, 0, 0], [0, 0, 0])
    for bad in ([math.nan, 0, 0], [0, math.inf, 0]):
        with pytest.raises(SwingfreeError, match='non-finite'):
            relay.receive(0.05, bad, [0, 0, 0], [0, 0, 0])
        with pytest.raises(SwingfreeError, match='non-finite'):
            relay.receive(0.05, [0, 0, 0], [0, 0, 0], bad)
    assert relay.refused == 4 and relay.received == 1
    tick = relay.tick(0.3)  # the bad ones did not refresh the stream
    assert tick.state == HOLDING and np.array_equal(tick.hold[0], [1, 2, 3])


def test_relay_without_hold_stops_at_the_timeout_and_keeps_its_keepalive_grid():
    relay = SetpointRelay(setpoint_timeout=0.2, hold_after_loss=0.0, keepalive_period=0.1)
    relay.receive(0.0, [0, 0, 1], [0, 0, 0], [0, 0, 0])
    assert relay.tick(0.0).keepalive
    relay.receive(0.1, [0, 0, 1], [0, 0, 0], [0, 0, 0])
    assert relay.tick(0.13).keepalive          # a late tick sends the one due at 0.1 ...
    assert relay.tick(0.2).keepalive           # ... and the next is still due at 0.2
    assert relay.tick(0.31).state == STOPPED


def test_a_parameter_may_be_nan_only_where_nan_has_a_meaning():
    free = Param(math.nan, 'heading', minimum=-360, maximum=360, nan_means='not controlled')
    assert math.isnan(free.check('yaw_deg', math.nan))
    assert free.check('yaw_deg', 10) == 10.0
    with pytest.raises(Exception, match='out of range'):
        free.check('yaw_deg', math.inf)
    with pytest.raises(Exception, match='out of range'):
        Param(0.0, 'heading', minimum=-360, maximum=360).check('yaw_deg', math.nan)
