"""Closed-loop flight over real Fast DDS: sim_vehicle and planner_node as OS processes, the
load knocked and blown through the simulated vehicle's disturbance topics, the mocap dark for
a while as the vehicle flies on, a second publisher making the cable look slack."""

import math
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, Vector3
from rclpy.qos import qos_profile_sensor_data
from ros_harness import NodeProcess, Probe, max_setpoint_speed
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

pytestmark = pytest.mark.serial

HOME = (-1.0, -1.0, 1.0)
GOAL = (1.0, 0.5, 1.2)


def measured_swing(probe, t0: float, t1: float) -> np.ndarray:
    """Swing [deg] from the probe's pose pairs stamped in [t0, t1] (node clock)."""
    swing = probe.pair_swing_deg(t0, t1)
    assert len(swing) > 50, len(swing)
    return swing


def fly_knocked(ns, tmp_path, execution, knock=(0.0, 0.35, 0.0), sim=None):
    """One flight from HOME to GOAL, knocked 2 s in; the swing 3-6 s after the plan's end."""
    sim = NodeProcess('sim_vehicle', ns, {'initial_position': HOME, **(sim or {})},
                      tmp_path / f'{ns[1:]}_sim.log')
    planner = NodeProcess('planner_node', ns, {'execution': execution},
                          tmp_path / f'{ns[1:]}_planner.log')
    probe = Probe(ns)
    knocker = probe.create_publisher(Vector3, 'disturbance/knock', 10)
    estimates = []
    probe.create_subscription(JointState, 'swing/estimate', estimates.append, 50)
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5 and probe.load, 20.0), \
            planner.output()
        probe.plan(GOAL)
        flying = probe.spin_until(lambda: probe.events('flying'), 5.0)
        assert flying
        start, duration = probe.events('flying')[0]['plan_start'], \
            probe.events('flying')[0]['plan_duration']
        probe.spin_until(lambda: probe.vehicle[-1][0] > start + 2.0, 10.0)
        knocker.publish(Vector3(x=knock[0], y=knock[1], z=knock[2]))
        assert probe.spin_until(lambda: probe.vehicle[-1][0] > start + duration + 6.0, 30.0)
        residual = float(np.max(measured_swing(probe, start + duration + 3.0,
                                               start + duration + 6.0)))
        statuses = list(probe.statuses)
    finally:
        probe.destroy_node()
        sim.stop()
        code = planner.stop()
    assert code == 0 and 'Traceback' not in planner.output(), planner.output()
    return residual, statuses, estimates, planner


def test_a_knocked_load_is_damped_in_closed_loop_and_not_in_open_loop(ros, tmp_path):
    closed, statuses, estimates, planner = fly_knocked('/clk', tmp_path, 'closed_loop')
    opened, open_statuses, _, _ = fly_knocked('/olk', tmp_path, 'open_loop')
    assert closed <= 0.3, (closed, opened)
    assert closed <= opened / 5, (closed, opened)
    assert all(s.get('execution') == 'closed_loop' for s in statuses
               if not s.get('refused'))
    assert all(s.get('execution') == 'open_loop' for s in open_statuses
               if not s.get('refused'))
    # The estimate is published for logs and plots: (phi, theta) and their rates.
    assert len(estimates) > 100 and list(estimates[-1].name) == ['phi', 'theta']
    assert 'knock' not in planner.output()  # the node itself never sees a knock coming


def test_a_steady_wind_only_tilts_the_load(ros, tmp_path):
    residual, statuses, _, _ = fly_knocked('/clw', tmp_path, 'closed_loop', knock=(0, 0, 0),
                                           sim={'wind': (0.2, -0.1, 0.0)})
    # A wind of 0.22 m/s^2 tilts the load by 1.3 deg for good: that is all that stays.
    tilt = math.degrees(math.atan(math.hypot(0.2, 0.1) / 9.81))
    assert residual <= tilt + 0.3, (residual, tilt)
    assert not any(s['state'] == 'aborted' for s in statuses), statuses


def test_another_cable_is_measured_and_flown_without_abort(ros, tmp_path):
    residual, statuses, _, _ = fly_knocked('/clc', tmp_path, 'closed_loop', knock=(0, 0, 0),
                                           sim={'cable_length': 0.48})
    beat = [s for s in statuses if s.get('heartbeat')][-1]
    assert beat['swing_filter']['cable_length_m'] == pytest.approx(0.48, abs=0.005)
    assert not any(s['state'] == 'aborted' for s in statuses), statuses
    # Over DDS a cable 23% shorter than planned settles to 0.01-0.2 deg in about half the
    # runs and keeps a 0.5-1.4 deg oscillation in the others (docs/method.md): bounded, not
    # yet 0.3.
    assert residual < 2.0, residual


@pytest.mark.parametrize('after, outage, knock', [(1.0, 1.0, 0.0), (0.4, 2.5, 0.3)])
def test_a_mocap_outage_mid_flight_is_flown_on_the_model_and_closed_again(ros, tmp_path, after,
                                                                          outage, knock):
    ns = f'/clf{int(outage * 10)}'
    sim = NodeProcess('sim_vehicle', ns, {'initial_position': HOME}, tmp_path / 's.log')
    planner = NodeProcess('planner_node', ns, {}, tmp_path / 'p.log')
    probe = Probe(ns)
    dark = probe.create_publisher(Float64, 'disturbance/mocap_outage', 10)
    knocker = probe.create_publisher(Vector3, 'disturbance/knock', 10)
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5 and probe.load, 20.0), \
            planner.output()
        probe.plan(GOAL)
        assert probe.spin_until(lambda: probe.events('flying'), 5.0)
        start = probe.events('flying')[0]['plan_start']
        duration = probe.events('flying')[0]['plan_duration']
        assert probe.spin_until(lambda: probe.vehicle[-1][0] > start + after, 10.0)
        n, poses = len(probe.setpoints), len(probe.vehicle)
        dark.publish(Float64(data=outage))  # the cameras lose the markers, mid-flight
        if knock:  # and the load is knocked where the model cannot see it
            knocker.publish(Vector3(x=knock, y=0.0, z=0.0))
        assert probe.spin_until(lambda: any('mocap stale' in s['reason']
                                            for s in probe.statuses), 5.0)
        assert probe.spin_until(lambda: any('closed loop resumed' in s['reason']
                                            for s in probe.statuses), outage + 5.0)

        def gap() -> tuple[float, float]:  # the longest gap in the poses, from and to [s]
            stamps = np.array([t for t, _ in probe.vehicle[poses - 1:]])
            k = int(np.argmax(np.diff(stamps))) if len(stamps) > 1 else 0
            return float(stamps[k]), float(stamps[min(k + 1, len(stamps) - 1)])
        assert probe.spin_until(lambda: gap()[1] - gap()[0] > outage - 0.15, 5.0), gap()
        dark_from, dark_to = gap()
        # The stream goes on through the outage, and the vehicle flies on.
        assert probe.spin_until(lambda: sum(dark_from < sp[1] < dark_to
                                            for sp in probe.setpoints[n:])
                                > 0.8 * (dark_to - dark_from) * 50, 5.0)
        assert probe.spin_until(lambda: probe.last_status(state='arrived') is not None,
                                40.0), [(s['state'], s['reason']) for s in probe.statuses][-8:]
        arrived = probe.vehicle[-1][0]
        assert probe.spin_until(lambda: probe.vehicle[-1][0] > arrived + 3.0, 10.0)
        assert not probe.events('aborted'), probe.events('aborted')
        # Never a jump: no faster than max_setpoint_speed (4 m/s) from one setpoint to the next.
        assert max_setpoint_speed(probe.setpoints[n:]) < 4.0 + 1e-6
        # The swing the outage left unanswered (a 0.3 m/s knock is about 7 deg) is damped once
        # mocap is back: 0.1-0.2 deg here, up to 0.5 with two busy loops beside the processes.
        residual = float(np.max(measured_swing(probe, arrived + 1.0, arrived + 3.0)))
        assert residual <= 1.0, (residual, start + duration, arrived)
    finally:
        probe.destroy_node()
        sim.stop()
        code = planner.stop()
    assert code == 0 and 'Traceback' not in planner.output(), planner.output()
    assert f'mocap outage: no poses for {outage:g} s' in sim.output()


def test_a_bad_mocap_outage_request_is_ignored_and_the_poses_go_on(ros, tmp_path):
    sim = NodeProcess('sim_vehicle', '/clfx', {'initial_position': HOME}, tmp_path / 's.log')
    probe = Probe('/clfx')
    dark = probe.create_publisher(Float64, 'disturbance/mocap_outage', 10)
    try:
        assert probe.spin_until(lambda: len(probe.vehicle) > 5, 20.0), sim.output()
        for bad in (math.nan, -1.0, 1e9):
            dark.publish(Float64(data=bad))
        assert probe.spin_until(lambda: sim.output().count('mocap outage of') >= 3, 10.0), \
            sim.output()
        n = len(probe.vehicle)
        probe.spin_for(1.0)
        # An accepted request would stop the poses for good (NaN, 1e9 s) or not at all;
        # a shorter gap is the loaded machine's.
        stamps = [t for t, _ in probe.vehicle[n - 1:]]
        assert len(stamps) > 40 and max(np.diff(stamps)) < 0.5
    finally:
        probe.destroy_node()
        assert sim.stop() == 0


@pytest.mark.parametrize('offset', [(0.0, 0.0, -1.4), (0.0, 0.0, -0.1)])
def test_a_cable_that_looks_slack_aborts_to_a_hold(ros, tmp_path, offset):
    ns = '/cls' + str(int(abs(offset[2]) * 10))
    sim = NodeProcess('sim_vehicle', ns, {'initial_position': HOME}, tmp_path / 's.log')
    planner = NodeProcess('planner_node', ns, {}, tmp_path / 'p.log')
    probe = Probe(ns)
    fake = probe.create_publisher(PoseStamped, 'load/pose', qos_profile_sensor_data)
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5 and probe.vehicle, 20.0)
        probe.plan(GOAL)
        probe.spin_until(lambda: probe.events('flying'), 5.0)
        probe.spin_for(0.5)
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline and not probe.events('aborted'):
            # A second load publisher, at the vehicle's latest position plus offset.
            t, p = probe.vehicle[-1]
            msg = PoseStamped()
            msg.header.frame_id = 'world'
            msg.header.stamp = probe.get_clock().now().to_msg()
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = \
                (float(a + b) for a, b in zip(p, offset))
            fake.publish(msg)
            probe.spin_for(0.005)
        (aborted,) = probe.events('aborted')
        assert 'cable looks slack' in aborted['reason']
        held = probe.setpoint_after(aborted)
        probe.spin_for(1.0)
        assert math.dist(probe.setpoints[-1][2], held) < 1e-6  # holding still
        assert planner.alive()
    finally:
        probe.destroy_node()
        sim.stop()
        planner.stop()


@pytest.mark.parametrize('params, knock, reason', [
    ({'swing_limit': 5.0}, None, 'beyond swing_limit 5 deg'),
    ({'geofence_max': (1.25, 2.0, 2.5)}, (0.6, 0.0, 0.0), 'would leave the geofence'),
], ids=['swing_limit', 'geofence'])
def test_the_closed_loop_aborts_to_a_hold_over_dds(ros, tmp_path, params, knock, reason):
    ns = '/cla' + ('s' if knock is None else 'g')
    sim = NodeProcess('sim_vehicle', ns, {'initial_position': HOME}, tmp_path / 's.log')
    planner = NodeProcess('planner_node', ns, params, tmp_path / 'p.log')
    probe = Probe(ns, poses=False)
    knocker = probe.create_publisher(Vector3, 'disturbance/knock', 10)
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0), planner.output()
        # The goal's hanging load is 5 cm inside the x fence in the second case.
        probe.plan((1.2, 0.0, 1.2))
        assert probe.spin_until(lambda: probe.last_status(state='arrived') is not None
                                or probe.events('aborted'), 20.0)
        if knock is not None:
            assert not probe.events('aborted')
            knocker.publish(Vector3(x=knock[0], y=knock[1], z=knock[2]))
            assert probe.spin_until(lambda: probe.events('aborted'), 5.0)
        (aborted,) = probe.events('aborted')
        assert reason in aborted['reason'] and 'aborted to a hold' in aborted['reason']
        held = probe.setpoint_after(aborted)
        probe.spin_for(0.5)
        assert math.dist(probe.setpoints[-1][2], held) < 1e-6
        assert planner.alive()
        # /diagnostics: the flight warns, with the same reason.
        assert probe.spin_until(lambda: probe.diagnostic('flight', level=1), 3.0)
        assert probe.diagnostic('flight')['message'] == f"aborted: {aborted['reason']}"
    finally:
        probe.destroy_node()
        sim.stop()
        planner.stop()


def test_on_the_mujoco_plant_knock_and_wind_are_answered_and_mocap_sees_the_tilt(ros,
                                                                                tmp_path):
    ns = '/mjc'
    sim = NodeProcess('sim_vehicle', ns, {'initial_position': HOME, 'physics': 'mujoco'},
                      tmp_path / 'sim.log')
    planner = NodeProcess('planner_node', ns, {}, tmp_path / 'planner.log')
    probe = Probe(ns)
    knocker = probe.create_publisher(Vector3, 'disturbance/knock', 10)
    blower = probe.create_publisher(Vector3, 'disturbance/wind', 10)
    attitudes = []  # (stamp, (x, y, z, w)) of the vehicle poses
    probe.create_subscription(PoseStamped, 'vehicle/pose', lambda m: attitudes.append((
        m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
        (m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z,
         m.pose.orientation.w))), qos_profile_sensor_data)
    try:
        # Its own subscription to the attitudes may be matched later than the probe's.
        assert probe.spin_until(lambda: len(probe.setpoints) > 5 and probe.load
                                and len(attitudes) > 25, 20.0), sim.output()
        probe.plan(GOAL)
        assert probe.spin_until(lambda: probe.events('flying'), 5.0)
        flying = probe.events('flying')[0]
        start, duration = flying['plan_start'], flying['plan_duration']
        probe.spin_until(lambda: probe.vehicle[-1][0] > start + 2.0, 10.0)
        knocker.publish(Vector3(x=0.0, y=0.35, z=0.0))
        assert probe.spin_until(lambda: probe.vehicle[-1][0] > start + duration + 6.0, 30.0)
        residual = float(np.max(measured_swing(probe, start + duration + 3.0,
                                               start + duration + 6.0)))
        # A steady wind at the goal: the load settles at atan(w / g) from the vertical.
        blower.publish(Vector3(x=1.0, y=0.0, z=0.0))
        t_wind = probe.vehicle[-1][0]
        assert probe.spin_until(lambda: probe.vehicle[-1][0] > t_wind + 9.0, 20.0)
        tilt = float(np.mean(measured_swing(probe, t_wind + 6.0, t_wind + 9.0)))
    finally:
        probe.destroy_node()
        sim.stop()
        code = planner.stop()
    assert code == 0 and 'Traceback' not in planner.output(), planner.output()
    assert 'mujoco physics' in sim.output()
    assert residual < 0.5, residual
    assert abs(tilt - math.degrees(math.atan2(1.0, 9.81))) < 1.0, tilt
    q = np.array([a for _, a in attitudes])
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-6)
    vehicle_tilt = np.degrees(2 * np.arcsin(np.clip(np.hypot(q[:, 0], q[:, 1]), 0, 1)))
    in_flight = np.array([start + 0.5 <= t <= start + duration - 0.5 for t, _ in attitudes])
    assert vehicle_tilt[in_flight].max() > 5.0      # it tilts to accelerate
    before = np.array([t < start for t, _ in attitudes])
    assert before.sum() > 20 and vehicle_tilt[before].max() < 1.0  # level before the plan
