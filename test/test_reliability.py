"""Faults a real flight meets, over real Fast DDS with the nodes as OS processes: bogus mocap
stamps, bad parameters, and SIGINT/SIGTERM mid-flight with logging on."""

import math
import signal
import time

import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.qos import qos_profile_sensor_data
from ros_harness import NodeProcess, Probe, max_setpoint_speed
from rosbags.highlevel import AnyReader

pytestmark = pytest.mark.serial

HOME = (-1.0, -1.0, 1.0)


def test_poses_stamped_in_the_future_or_past_never_freeze_or_move_the_vehicle(ros, tmp_path):
    sim = NodeProcess('sim_vehicle', '/fut', {'initial_position': HOME}, tmp_path / 's.log')
    planner = NodeProcess('planner_node', '/fut', {}, tmp_path / 'p.log')
    probe = Probe('/fut')
    bogus = probe.create_publisher(PoseStamped, 'vehicle/pose', qos_profile_sensor_data)
    bogus_load = probe.create_publisher(PoseStamped, 'load/pose', qos_profile_sensor_data)
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0), planner.output()
        # Best-effort poses sent before the planner's subscriptions match are lost: wait for
        # them (the probe's own subscriptions to the same topics are the other match).
        assert probe.spin_until(lambda: min(bogus.get_subscription_count(),
                                            bogus_load.get_subscription_count()) >= 2, 15.0)
        def refused_future() -> int:
            return (probe.last_status(heartbeat=True) or {}).get(
                'mocap_clock', {}).get('refused', {}).get('future', 0)

        # Best effort, into a queue the simulator's poses share: a burst can lose some of
        # its poses on a loaded machine, so it is sent again until enough were refused.
        deadline = time.monotonic() + 10.0
        while refused_future() < 4 and time.monotonic() < deadline:
            now = probe.get_clock().now().nanoseconds * 1e-9
            for offset in (100.0, 3.0, 1e6, -100.0, -5.0):  # a second publisher, a clock step
                for pub, z in ((bogus, 3.0), (bogus_load, 2.4)):
                    msg = PoseStamped()
                    msg.header.frame_id = 'world'
                    t = now + offset
                    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int((t % 1) * 1e9)
                    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = 1.5, 1.5, z
                    pub.publish(msg)
            probe.spin_until(lambda: refused_future() >= 4, 1.0)
        assert refused_future() >= 4
        beat = probe.last_status(heartbeat=True)
        assert beat['mocap_clock']['resyncs'] == 0
        assert 0.0 <= beat['mocap_age_s'] < 0.1  # still live, not frozen and not negative
        first = len(probe.setpoints)
        probe.plan((1.0, 1.0, 1.0))
        assert probe.spin_until(lambda: probe.last_status(state='arrived') is not None, 20.0)
        flown = probe.setpoints[first - 1:]
        assert max_setpoint_speed(flown) < 2.5  # a jump would be metres in 20 ms
        assert math.dist(flown[0][2], HOME) < 0.01
        assert planner.alive()
    finally:
        probe.destroy_node()
        sim.stop()
        planner.stop()


@pytest.mark.parametrize('params, message', [
    ({'rate_hz': -1.0}, "parameter 'rate_hz' = -1 is out of range: it must be from 1 to 500"),
    ({'max_duration': 1e12}, "parameter 'max_duration' = 1e+12 is out of range"),
    ({'replan_lead': -1.0}, "parameter 'replan_lead' = -1 is out of range"),
    ({'cable_lenght': 0.5}, "unknown parameter 'cable_lenght'; did you mean 'cable_length'?"),
    ({'geofence_min': [0.0, 0.0, 3.0]}, 'parameters geofence_min, geofence_max: geofence '
                                        'needs 3 components each with max > min'),
    ({'action_step': 0.07}, "parameter 'action_step': action step 0.07 does not divide"),
])
def test_a_bad_parameter_stops_the_node_with_one_line_naming_it(ros, tmp_path, params,
                                                                  message):
    proc = NodeProcess('planner_node', '/badp', params, tmp_path / 'out.log')
    proc.proc.wait(30)
    lines = [line for line in proc.output().splitlines() if line.strip()]
    assert proc.proc.returncode == 2, lines
    assert len(lines) == 1 and lines[0].startswith('planner_node: error: ') and \
        message in lines[0], lines


def test_sim_vehicle_refuses_a_bad_parameter_too(ros, tmp_path):
    proc = NodeProcess('sim_vehicle', '/badp', {'mocap_rate_hz': 0.0}, tmp_path / 'out.log')
    proc.proc.wait(30)
    lines = [line for line in proc.output().splitlines() if line.strip()]
    assert proc.proc.returncode == 2 and len(lines) == 1 and \
        "parameter 'mocap_rate_hz' = 0 is out of range" in lines[0], lines


def test_an_integer_where_a_float_is_expected_is_accepted(ros, tmp_path):
    sim = NodeProcess('sim_vehicle', '/int', {'initial_position': HOME, 'cable_length': 1},
                      tmp_path / 's.log')
    planner = NodeProcess('planner_node', '/int', {'cable_length': 1, 'rate_hz': 50},
                          tmp_path / 'p.log')
    probe = Probe('/int', poses=False)
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0), planner.output()
        assert planner.alive() and sim.alive()
    finally:
        probe.destroy_node()
        sim.stop()
        planner.stop()


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT, signal.SIGTERM],
                         ids=['term', 'int', 'term-again'])
def test_both_nodes_exit_cleanly_mid_flight_and_the_log_is_readable(ros, tmp_path, sig):
    sim = NodeProcess('sim_vehicle', '/sig', {'initial_position': HOME, 'mocap_rate_hz': 200.0},
                      tmp_path / 's.log')
    planner = NodeProcess('planner_node', '/sig', {'log_dir': str(tmp_path / 'logs')},
                          tmp_path / 'p.log')
    probe = Probe('/sig', poses=False)
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0), planner.output()
        probe.plan((1.0, 1.0, 1.2))
        assert probe.spin_until(lambda: len(probe.events('flying')) > 0, 5.0)
        probe.spin_until(lambda: False, 1.0)  # a second into the flight
    finally:
        probe.destroy_node()
    for proc in (planner, sim):
        t0 = time.monotonic()
        proc.proc.send_signal(sig)
        proc.proc.wait(5.0)
        assert time.monotonic() - t0 < 2.0
        assert proc.proc.returncode == 0
        assert 'Traceback' not in proc.output() and 'Error' not in proc.output(), proc.output()
        proc.stop()
    files = sorted((tmp_path / 'logs').glob('*.mcap'))
    assert len(files) == 1
    with AnyReader(files) as reader:
        topics = {c.topic for c in reader.connections}
        count = sum(1 for _ in reader.messages())
    assert {'/sig/setpoint', '/sig/vehicle/pose', '/sig/planned_path'} <= topics and count > 100


def test_a_stalled_planner_says_its_loop_missed_ticks_and_streams_on(ros, tmp_path):
    """The planner process stopped for 0.4 s (a machine too busy to schedule it): once it
    runs again its log says the setpoint loop missed ticks, and the stream goes on."""
    sim = NodeProcess('sim_vehicle', '/stall', {'initial_position': HOME}, tmp_path / 's.log')
    planner = NodeProcess('planner_node', '/stall', {}, tmp_path / 'p.log')
    probe = Probe('/stall')
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0), planner.output()
        planner.proc.send_signal(signal.SIGSTOP)
        probe.spin_for(0.4)
        planner.proc.send_signal(signal.SIGCONT)
        n = len(probe.setpoints)
        assert probe.spin_until(lambda: 'setpoint stream: the 50 Hz loop missed' in
                                planner.output(), 5.0), planner.output()
        assert probe.spin_until(lambda: len(probe.setpoints) > n + 25, 5.0)
        # 0.4 s stopped: 20 ticks due. The heartbeat (1 Hz) counts them once one comes after
        # the stall; the last one received may still be from before it.
        assert probe.spin_until(lambda: (beat := probe.last_status(heartbeat=True)) is not None
                                and beat['stream']['missed'] >= 15, 5.0), \
            probe.last_status(heartbeat=True)
        # /diagnostics warns for the second the ticks were missed, then is OK again.
        warned = probe.spin_until(lambda: probe.diagnostic(
            'setpoint stream', level=1, contains='missed since'), 3.0)
        assert warned, probe.diagnostics[-5:]
        seen = len(probe.diagnostics)
        assert probe.spin_until(lambda: any(
            d['component'] == 'setpoint stream' and d['level'] == 0
            for d in probe.diagnostics[seen:]), 5.0), probe.diagnostics[-5:]
    finally:
        probe.destroy_node()
        assert planner.stop() == 0 and sim.stop() == 0
    assert 'Traceback' not in planner.output()
