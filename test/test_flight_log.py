"""Flight logs: real MCAP written by the node, read back by rosbags, crash recovery, replay."""

import base64
import json
import math
import re
import resource
import signal
import subprocess
import sys
import threading
import time
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from ros_harness import BIN, STREAM_STALL_S, NodeProcess, Probe
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from swingfree_core.dynamics.state import swing_angles_from_positions
from swingfree_core.evaluation.compare import compare_flight
from swingfree_core.flight.node_parameters import SIM_VEHICLE_PARAMETERS
from swingfree_core.logs.reader import read_flight_log
from swingfree_core.logs.records import LogError
from swingfree_ros.diagnostics import DIAGNOSTICS_TOPIC

pytestmark = pytest.mark.serial

TOPICS = {'vehicle/pose', 'load/pose', 'setpoint', 'planned_path', 'predicted_load_path',
          'status', 'swing/estimate', 'markers'}


# The perturbed flight's mocap. A busy machine perturbs a clean flight too (its swing
# matched the prediction to only 1.7-2.9 deg rms with a busy loop beside it), so each
# perturbation is set to stand well clear of that: 3 cm on both markers is about 4 deg of
# swing noise on the 0.62 m cable, and 10 dropouts in a row (0.1 s stale) have p ~ 6e-6.
NOISE_STD = 0.03  # [m] per axis
DROPOUT = 0.3  # share of captures lost


def fly(ns, tmp, sim_params=None, planner_params=None, goal=(1.0, 1.0, 1.0), wait_log=True):
    """One flight from (-1, -1, 1); returns the probe's statuses and the log files."""
    logs = tmp / 'logs'
    logs.mkdir(exist_ok=True)
    sim = NodeProcess('sim_vehicle', ns, sim_params or {}, tmp / 'sim.log')
    planner = NodeProcess('planner_node', ns, {'log_dir': str(logs), 'log_after_arrival': 1.0,
                                               **(planner_params or {})}, tmp / 'planner.log')
    probe = Probe(ns, poses=False)  # the log has the poses: no load on the machine for them
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0), planner.output()
        probe.plan(goal)
        assert probe.spin_until(lambda: probe.last_status(state='arrived') is not None, 20.0)
        probe.spin_for(1.5 if wait_log else 0.0)  # the log keeps recording 1 s after arrival
        statuses = list(probe.statuses)
    finally:
        probe.destroy_node()
        sim.stop()
        code = planner.stop()
    assert code == 0, planner.output()
    return statuses, sorted(logs.glob('*.mcap')), planner


def missed_ticks(statuses, sim_log: Path) -> int:
    """The ticks the planner's stream (its last heartbeat's count) and the simulator's loop
    (its closing log line) missed: a machine that stalled the processes."""
    beats = [s['stream']['missed'] for s in statuses if s.get('heartbeat') and 'stream' in s]
    return (beats[-1] if beats else 0) + sum(
        int(m) for m in re.findall(r'(\d+) missed', sim_log.read_text()))


def delivered_share(stamps: np.ndarray) -> float:
    """The logged poses over the mocap ticks their stamps [s] span (the sim's default rate):
    1 when every capture arrived, less for each dropout or tick the sim missed."""
    rate_hz = SIM_VEHICLE_PARAMETERS['mocap_rate_hz'].default
    ticks = round((stamps[-1] - stamps[0]) * rate_hz) + 1
    return len(stamps) / ticks


@pytest.fixture(scope='module')
def clean_flight(ros, tmp_path_factory):
    """A noise-free flight on a machine that kept up: one during which the processes missed
    more than a few ticks is flown again, up to three times in all, and the one that missed
    the fewest is kept. What the tests below check is the planner against its own
    prediction, not the machine's timing, which ``bench/node_timing.py`` measures. (Once,
    in a full run at a busy moment, the flown swing matched the prediction only to a
    correlation of 0.68; with two busy loops beside it, a flight that missed 22 ticks still
    matched to 0.96.)"""
    flights = []
    for attempt in range(3):
        tmp = tmp_path_factory.mktemp(f'clean{attempt}')
        flight = fly('/logclean', tmp)
        flights.append((missed_ticks(flight[0], tmp / 'sim.log'), attempt, flight))
        if flights[-1][0] <= 5:
            break
    return min(flights)[2]  # where none kept up, the one that missed the fewest


def test_one_file_per_flight_read_back_by_rosbags(clean_flight):
    _, files, _ = clean_flight
    assert len(files) == 1 and files[0].name.endswith('_plan0001.mcap')
    counts = {}
    with AnyReader([files[0]]) as reader:
        for conn in reader.connections:
            counts[conn.topic] = conn.msgcount
        types = {c.topic: c.msgtype for c in reader.connections}
        diagnostics = []
        for conn, _, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic.endswith('planned_path'):
                assert msg.header.frame_id == 'world' and len(msg.poses) > 100
            if conn.topic == DIAGNOSTICS_TOPIC:
                diagnostics.append({s.name: s.level for s in msg.status})
    namespaced = set(counts) - {DIAGNOSTICS_TOPIC}
    assert {t.split('/', 2)[-1] for t in namespaced} == TOPICS
    assert all(t.startswith('/logclean/') for t in namespaced)  # resolved names, like rosbag2
    # The planner's own diagnostics, once a second: the five components, none an error.
    assert types[DIAGNOSTICS_TOPIC] == 'diagnostic_msgs/msg/DiagnosticArray'
    assert len(diagnostics) >= 5
    assert set(diagnostics[-1]) == {f'logclean/swingfree_planner: {c}' for c in (
        'setpoint stream', 'mocap', 'swing filter', 'flight log', 'flight')}
    assert set(diagnostics[-1].values()) <= {0, 1}, diagnostics  # a busy machine misses ticks
    assert types['/logclean/vehicle/pose'] == 'geometry_msgs/msg/PoseStamped'
    assert types['/logclean/setpoint'] == 'trajectory_msgs/msg/MultiDOFJointTrajectory'
    # ~100 Hz poses and 50 Hz setpoints over the ~6 s flight plus 1 s after arrival
    assert counts['/logclean/vehicle/pose'] > 500 and counts['/logclean/setpoint'] > 250
    with open(files[0], 'rb') as fh:
        reader = make_reader(fh)
        assert reader.get_header().profile == 'ros2'
        (meta,) = [m for m in reader.iter_metadata() if m.name == 'swingfree']
    assert len(json.loads(meta.metadata['psi'])) == 4
    params = json.loads(meta.metadata['parameters'])
    assert params['frame_id'] == 'world' and float(meta.metadata['cable_length']) == 0.62
    assert meta.metadata['version']


def test_noise_free_flight_agrees_with_the_prediction(clean_flight):
    _, files, _ = clean_flight
    result = compare_flight(read_flight_log(files[0])).summary
    assert result['swing_correlation'] > 0.9
    assert result['swing_rms_error_deg'] < 2.5
    assert result['flown']['max_swing_deg'] == pytest.approx(
        result['predicted']['max_swing_deg'], abs=3.0)
    assert result['flown']['arrival_time_s'] is not None
    for key in ('cubic', 'dp'):
        assert set(result[key]) == {'max_swing_deg', 'residual_swing_deg', 'arrival_time_s'}


def test_a_perturbed_flight_moves_the_metrics(ros, tmp_path, clean_flight):
    _, clean_files, _ = clean_flight
    _, files, _ = fly('/logpert', tmp_path, sim_params={'noise_std': NOISE_STD,
                                                        'latency': 0.04, 'dropout': DROPOUT,
                                                        'seed': 3})
    clean = compare_flight(read_flight_log(clean_files[0])).summary
    noisy = compare_flight(read_flight_log(files[0])).summary
    assert noisy['swing_rms_error_deg'] > clean['swing_rms_error_deg']
    assert noisy['swing_correlation'] < clean['swing_correlation']
    # Dropouts: fewer poses per capture tick. A count would not do: the noisy flight may
    # take longer to arrive, and its log then spans more ticks. A busy machine loses poses
    # too (ticks the sim missed, samples the planner's sensor-data queue overflowed: a
    # "clean" flight on a loaded runner once delivered only 0.89), so the dropout rate is
    # set well above what a machine loses, and the margin is a third of its expected effect.
    clean_share = delivered_share(read_flight_log(clean_files[0]).vehicle[:, 0])
    noisy_share = delivered_share(read_flight_log(files[0]).vehicle[:, 0])
    assert noisy_share < clean_share - DROPOUT / 3, (noisy_share, clean_share)


def test_compare_cli_prints_json_and_writes_the_plot(clean_flight, tmp_path):
    _, files, _ = clean_flight
    out = subprocess.run([str(BIN / 'swingfree'), 'compare', str(files[0]), '--out',
                          str(tmp_path), '--json'], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    for key in ('flown', 'predicted', 'cubic', 'dp'):
        assert {'max_swing_deg', 'residual_swing_deg', 'arrival_time_s'} <= set(result[key])
    assert 'swing_rms_error_deg' in result and 'swing_correlation' in result
    assert Path(result['plot']).stat().st_size > 10_000


def test_a_rosbag2_directory_with_namespaced_topics_compares_too(clean_flight, tmp_path):
    """Rewrite our log as a rosbag2 bag (rosbags' own writer, mcap storage) under /quad1."""
    _, files, _ = clean_flight
    bag = tmp_path / 'bag'
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([files[0]]) as reader, Writer(bag, version=8,
                                                 storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {}
        for conn in reader.connections:
            topic = '/quad1/' + conn.topic.split('/', 2)[-1]
            conns[conn.id] = writer.add_connection(topic, conn.msgtype, typestore=store)
        for conn, stamp, raw in reader.messages():
            writer.write(conns[conn.id], stamp, raw)
    assert (bag / 'metadata.yaml').is_file()
    ours = compare_flight(read_flight_log(files[0])).summary
    theirs = compare_flight(read_flight_log(bag)).summary
    assert theirs['flown'] == ours['flown'] and theirs['predicted'] == ours['predicted']


def test_logs_without_a_flight_or_with_missing_topics_say_so(clean_flight, tmp_path):
    _, files, _ = clean_flight
    store = get_typestore(Stores.ROS2_JAZZY)
    only_poses, no_poses = tmp_path / 'poses', tmp_path / 'paths'
    with AnyReader([files[0]]) as reader, \
            Writer(only_poses, version=8, storage_plugin=StoragePlugin.MCAP) as w1, \
            Writer(no_poses, version=8, storage_plugin=StoragePlugin.MCAP) as w2:
        conns = {}
        for conn in reader.connections:
            target = w1 if conn.topic.endswith('/pose') else w2
            conns[conn.id] = (target, target.add_connection(conn.topic, conn.msgtype,
                                                            typestore=store))
        for conn, stamp, raw in reader.messages():
            target, c = conns[conn.id]
            target.write(c, stamp, raw)
    with pytest.raises(LogError, match='no flight in this log'):
        compare_flight(read_flight_log(only_poses))
    partial = compare_flight(read_flight_log(no_poses)).summary
    assert partial['flown']['max_swing_deg'] is None
    assert any('no vehicle/pose' in n for n in partial['notes'])
    assert partial['predicted']['max_swing_deg'] > 5.0
    with pytest.raises(LogError, match='not an MCAP file'):
        bad = tmp_path / 'x.mcap'
        bad.write_bytes(b'not an mcap at all')
        read_flight_log(bad)
    proc = subprocess.run([str(BIN / 'swingfree'), 'compare', str(only_poses)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and 'no flight in this log' in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_kill_9_mid_flight_loses_at_most_about_a_second(ros, tmp_path):
    logs = tmp_path / 'logs'
    logs.mkdir()
    sim = NodeProcess('sim_vehicle', '/crash', {}, tmp_path / 'sim.log')
    planner = NodeProcess('planner_node', '/crash', {'log_dir': str(logs)},
                          tmp_path / 'planner.log')
    probe = Probe('/crash')
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0)
        probe.plan((1.0, 1.0, 1.0))
        assert probe.spin_until(lambda: len(probe.vehicle) > 0 and probe.vehicle[-1][1][0]
                                > -0.2, 10.0)  # well into the flight
        planner.proc.send_signal(signal.SIGKILL)
        killed_at = probe.vehicle[-1][0]
        planner.proc.wait(10)
    finally:
        probe.destroy_node()
        sim.stop()
    (crashed,) = logs.glob('*.mcap')
    log = read_flight_log(crashed)
    assert log.truncated
    assert killed_at - log.vehicle[-1, 0] < 1.0
    fixed = tmp_path / 'fixed.mcap'
    proc = subprocess.run([str(BIN / 'swingfree'), 'recover', str(crashed), '--out', str(fixed)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert 'was truncated' in proc.stdout
    with AnyReader([fixed]) as reader:  # an independent reader accepts the repaired file
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts['/crash/vehicle/pose'] == len(log.vehicle)
    assert not read_flight_log(fixed).truncated
    again = subprocess.run([str(BIN / 'swingfree'), 'recover', str(crashed), '--out',
                            str(fixed)], capture_output=True, text=True, timeout=60)
    assert again.returncode == 2 and 'exists' in again.stderr  # never overwrites


def test_compare_of_a_directory_reports_good_flights_and_one_line_per_bad_file(clean_flight,
                                                                             tmp_path):
    _, files, _ = clean_flight
    folder = tmp_path / 'flights'
    folder.mkdir()
    good = folder / files[0].name
    good.write_bytes(files[0].read_bytes())
    (folder / 'a_empty.mcap').write_bytes(b'')
    (folder / 'b_text.mcap').write_text('notes, not a log')
    (folder / 'c_cut.mcap').write_bytes(files[0].read_bytes()[:600])  # header and metadata
    proc = subprocess.run([str(BIN / 'swingfree'), 'compare', str(folder)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 1  # some files were bad: a script can tell
    assert good.name in proc.stdout and 'Traceback' not in proc.stderr
    skipped = proc.stderr.strip().splitlines()
    assert len(skipped) == 3 and all(line.startswith('skipped ') for line in skipped)
    assert 'a_empty.mcap: empty file, nothing recorded' in skipped[0]
    assert 'b_text.mcap: not an MCAP file' in skipped[1]
    assert 'c_cut.mcap' in skipped[2]
    as_json = subprocess.run([str(BIN / 'swingfree'), 'compare', str(folder), '--json'],
                             capture_output=True, text=True, timeout=120)
    entries = json.loads(as_json.stdout)
    assert sum('error' in e for e in entries) == 3
    assert [e['flown']['max_swing_deg'] > 1.0 for e in entries if 'error' not in e] == [True]


def test_kill_9_in_the_first_second_leaves_a_recoverable_file(ros, tmp_path):
    """Killed at once, after 0.15 s and after 0.6 s of a flight: ``recover`` makes a readable
    log of each file, or says clearly that nothing was recorded."""
    sim = NodeProcess('sim_vehicle', '/early', {}, tmp_path / 'sim.log')
    outcomes = []
    try:
        for n, delay in enumerate((0.0, 0.15, 0.6)):
            logs = tmp_path / f'logs{n}'
            planner = NodeProcess('planner_node', '/early', {'log_dir': str(logs)},
                                  tmp_path / f'planner{n}.log')
            probe = Probe('/early')
            try:
                assert probe.spin_until(lambda p=probe: len(p.setpoints) > 5, 20.0)
                probe.plan((0.5, 0.5, 1.0))
                probe.spin_for(delay)
                planner.proc.send_signal(signal.SIGKILL)
                planner.proc.wait(10)
            finally:
                probe.destroy_node()
            (crashed,) = logs.glob('*.mcap')
            fixed = tmp_path / f'fixed{n}.mcap'
            proc = subprocess.run([str(BIN / 'swingfree'), 'recover', str(crashed), '--out',
                                   str(fixed)], capture_output=True, text=True, timeout=60)
            assert 'Traceback' not in proc.stderr
            if proc.returncode == 0 and 'nothing recorded' not in proc.stdout:
                with AnyReader([fixed]) as reader:
                    topics = {c.topic for c in reader.connections}
                assert '/early/planned_path' in topics  # the plan reached the disk
                outcomes.append('readable')
            else:
                assert 'nothing recorded' in proc.stdout + proc.stderr
                outcomes.append('nothing')
            # Back to a hover at the start before the next try.
            sim.stop()
            sim = NodeProcess('sim_vehicle', '/early', {}, tmp_path / f'sim{n}.log')
    finally:
        sim.stop()
    assert outcomes[1:] == ['readable', 'readable'], outcomes


@pytest.mark.parametrize('log_dir,reason', [('FILE/flights', 'cannot be created: Not a directory'),
                                            ('/sys', 'is not writable')])
def test_a_bad_log_dir_is_reported_and_flying_goes_on(ros, tmp_path, log_dir, reason):
    ns = '/nolog' + str(abs(hash(log_dir)) % 1000)
    if log_dir.startswith('FILE'):  # a path through a regular file can never be created
        (tmp_path / 'file').write_text('')
        log_dir = str(tmp_path / 'file' / 'flights')
    sim = NodeProcess('sim_vehicle', ns, {}, tmp_path / 'sim.log')
    planner = NodeProcess('planner_node', ns, {'log_dir': log_dir}, tmp_path / 'planner.log')
    probe = Probe(ns)
    try:
        assert probe.spin_until(lambda: any(reason in s['reason'] for s in probe.statuses),
                                20.0), planner.output()
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0)  # mocap is flowing
        probe.plan((0.0, 0.0, 1.0))
        assert probe.spin_until(lambda: probe.last_status(state='arrived') is not None, 20.0)
        # /diagnostics says it too, as an error of the flight log alone.
        assert probe.spin_until(lambda: probe.diagnostic('flight log', level=2), 5.0)
        assert reason in probe.diagnostic('flight log')['message']
        assert probe.diagnostic('setpoint stream')['level'] in (0, 1)
    finally:
        probe.destroy_node()
        planner.stop()
        sim.stop()
    assert f"flight logging disabled: log_dir '{log_dir}' {reason}" in planner.output()


def _limit_file_size():
    resource.setrlimit(resource.RLIMIT_FSIZE, (60_000, 60_000))


def test_running_out_of_space_mid_flight_never_stops_the_stream(ros, tmp_path):
    """A 60 kB file size limit makes the log's writes fail mid-flight (EFBIG, as ENOSPC)."""
    logs = tmp_path / 'logs'
    logs.mkdir()
    sim = NodeProcess('sim_vehicle', '/full', {}, tmp_path / 'sim.log')
    args = [str(BIN / 'planner_node'), '--ros-args', '-r', '__ns:=/full', '-p',
            f'log_dir:={logs}']
    with open(tmp_path / 'planner.log', 'w') as out:
        planner = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT,
                                   preexec_fn=_limit_file_size)
    probe = Probe('/full')
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 5, 20.0)
        probe.plan((1.0, 1.0, 1.0))
        assert probe.spin_until(lambda: probe.last_status(state='arrived') is not None, 20.0)
        failed = [s['stamp'] for s in probe.statuses if 'failed' in str(s.get('logging', ''))]
        assert failed
        probe.setpoint_after(probe.last_status(state='arrived'))  # the flight's last ones too
        flight = [s for s in probe.setpoints if s[5] > 0]
        stamps = np.array([s[1] for s in flight])
        # The stream went on after the failure, to the end of the plan, and never stalled
        # (flights with and without the size limit show the same shorter gaps on a loaded
        # machine).
        arrival = probe.last_status(state='arrived')
        assert stamps[-1] > failed[0] and flight[-1][5] >= arrival['plan_duration'] - 0.05
        assert np.diff(stamps).max() < STREAM_STALL_S, np.diff(stamps).max()
    finally:
        probe.destroy_node()
        planner.send_signal(signal.SIGINT)
        planner.wait(10)
        sim.stop()
    assert 'flight logging lost data: writing' in (tmp_path / 'planner.log').read_text()


def test_an_existing_file_is_never_overwritten(tmp_path):
    from swingfree_ros.flight_recorder import _FlightFile, flight_file_name
    name = flight_file_name(3, time.time())
    assert name.endswith('Z_plan0003.mcap') and math.isfinite(float(name[9:15]))
    (tmp_path / name).write_bytes(b'precious')
    with pytest.raises(FileExistsError):
        _FlightFile(tmp_path / name, {})
    assert (tmp_path / name).read_bytes() == b'precious'


def test_recover_refuses_garbage(tmp_path):
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(b'\x89MCAP0\r\n')
    proc = subprocess.run([sys.executable, '-m', 'swingfree_core', 'recover', str(bad), '--out',
                           str(tmp_path / 'out.mcap')], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2 and 'nothing readable' in proc.stderr


def test_fast_pose_decoding_matches_rosbags(clean_flight):
    _, files, _ = clean_flight
    ours = read_flight_log(files[0])
    theirs = []
    with AnyReader([files[0]]) as reader:
        conns = [c for c in reader.connections if c.topic.endswith('vehicle/pose')]
        for conn, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            theirs.append((m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
                           m.pose.position.x, m.pose.position.y, m.pose.position.z))
    np.testing.assert_array_equal(ours.vehicle, np.array(sorted(theirs)))


@pytest.mark.parametrize('frame', ['world', '', 'w', 'vicon_world_frame_01'])
def test_pose_decoding_matches_rclpy_serialization(frame):
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message

    from swingfree_core.logs.cdr import decode_pose_stamped
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1797000000, 123456789
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = 1.5, -2.25, 1e-3
    stamp, position, decoded_frame = decode_pose_stamped(serialize_message(msg))
    assert stamp == pytest.approx(1797000000.123456789, abs=1e-6)
    assert position == (1.5, -2.25, 1e-3) and decoded_frame == frame
    with pytest.raises(ValueError):
        decode_pose_stamped(serialize_message(msg)[:30])


def test_a_missing_log_dir_is_created_and_a_removed_one_is_recreated(tmp_path):
    """Like `ros2 bag record -o`: the directory is made; a directory removed mid-flight loses
    that flight's file, which is reported, and the next flight recreates it."""
    import shutil

    from std_msgs.msg import String

    from swingfree_ros.flight_recorder import FlightRecorder
    log_dir = tmp_path / 'new' / 'flights'
    rec = FlightRecorder(str(log_dir), metadata={'cable_length': 0.62}, flush_period=0.05)
    try:
        assert rec.enabled and log_dir.is_dir() and not rec.error
        rec.start_flight(1, 0.0)
        for k in range(20):
            rec.write('/status', String(data=f'a{k}'), 0.01 * k)
        deadline = time.monotonic() + 5.0
        while rec.written < 20 and time.monotonic() < deadline:
            time.sleep(0.01)
        shutil.rmtree(tmp_path / 'new')
        deadline = time.monotonic() + 5.0
        while not rec.error and time.monotonic() < deadline:
            rec.write('/status', String(data='lost'), 1.0)
            time.sleep(0.02)
        assert 'removed' in rec.error and rec.stats()['lost_files'] == 1
        rec.finish_flight(1)
        rec.start_flight(2, 2.0)
        for k in range(10):
            rec.write('/status', String(data=f'b{k}'), 2.0 + 0.01 * k)
        deadline = time.monotonic() + 5.0
        while not list(log_dir.glob('*plan0002.mcap')) and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        rec.close()
    (second,) = log_dir.glob('*plan0002.mcap')
    assert not rec.error
    with AnyReader([second]) as reader:
        assert [c.msgcount for c in reader.connections] == [10]


def test_the_plan_is_a_flights_first_message_whatever_other_threads_write(tmp_path):
    """Poses and setpoints come from other threads while a flight opens; none of them may
    come before the plan in the file, or a kill -9 right after the flush would leave a
    readable log without its plan (seen once in a full run of the suite)."""
    from std_msgs.msg import String

    from swingfree_ros.flight_recorder import FlightRecorder
    rec = FlightRecorder(str(tmp_path), metadata={}, flush_period=0.05)
    stop = threading.Event()

    def poses():
        k = 0
        while not stop.is_set():
            rec.write('/vehicle/pose', String(data=f'pose {k}'), 1.0 + 1e-3 * k)
            k += 1
            time.sleep(0)

    writer = threading.Thread(target=poses)
    writer.start()
    try:
        for plan_id in (1, 2, 3):
            rec.start_flight(plan_id, 2.0 * plan_id, [('/planned_path', String(data='path')),
                                                      ('/predicted_load_path',
                                                       String(data='load'))])
            time.sleep(0.1)
            rec.finish_flight(plan_id)
    finally:
        stop.set()
        writer.join()
        rec.close()
    files = sorted(tmp_path.glob('*.mcap'))
    assert len(files) == 3
    for path in files:
        with open(path, 'rb') as fh:
            order = [channel.topic for _, channel, _ in
                     make_reader(fh).iter_messages(log_time_order=False)]
        assert order[:2] == ['/planned_path', '/predicted_load_path'], (path.name, order[:5])
        assert order.count('/vehicle/pose') > 10  # the other thread did write meanwhile
    assert rec.written == rec.queued - rec.stats()['backlog'] - rec.dropped


def _log_messages(path, topics):
    """{topic: [(log time [s], message)]} of the given topics, read by rosbags."""
    out = {t: [] for t in topics}
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic in out]
        for conn, t, raw in reader.messages(connections=conns):
            out[conn.topic].append((t * 1e-9, reader.deserialize(raw, conn.msgtype)))
    return out


def test_the_logged_markers_show_the_load_swinging(clean_flight):
    _, files, _ = clean_flight
    ns = '/logclean'
    logged = _log_messages(files[0], [f'{ns}/markers', f'{ns}/predicted_load_path',
                                      f'{ns}/vehicle/pose', f'{ns}/load/pose'])
    arrays = logged[f'{ns}/markers']
    duration = arrays[-1][0] - arrays[0][0]
    assert len(arrays) > 10 and abs(len(arrays) / duration - 20.0) < 4.0  # marker_rate_hz
    (_, predicted), = logged[f'{ns}/predicted_load_path']
    predicted = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                          for p in predicted.poses])
    swing = []
    for _, msg in arrays:
        by_id = {m.id: m for m in msg.markers}
        assert set(by_id) == {0, 1, 2, 3, 4, 5}
        assert {m.ns for m in msg.markers} == {'swingfree'}
        assert {m.header.frame_id for m in msg.markers} == {'world'}
        vehicle = np.array([by_id[0].pose.position.x, by_id[0].pose.position.y,
                            by_id[0].pose.position.z])
        load = np.array([by_id[2].pose.position.x, by_id[2].pose.position.y,
                         by_id[2].pose.position.z])
        ends = np.array([[p.x, p.y, p.z] for p in by_id[1].points])
        assert np.allclose(ends, [vehicle, load])  # the cable joins vehicle and load
        assert abs(np.linalg.norm(load - vehicle) - 0.62) < 0.01
        deg = float(np.degrees(np.linalg.norm(swing_angles_from_positions(vehicle, load))))
        assert by_id[5].text == f'swing {deg:.1f} deg'
        path = np.array([[p.x, p.y, p.z] for p in by_id[4].points])
        assert len(path) <= 81 and np.allclose(path[-1], predicted[-1])
        assert all(np.min(np.abs(predicted - q).max(axis=1)) < 1e-9 for q in path)
        swing.append(deg)
    swing = np.array(swing)
    # The load swings during the move and settles after it: a replay shows both.
    assert swing.max() > 2.0 and swing[-5:].max() < 0.5 * swing.max()
    # Each marker frame shows poses the node received: vehicle and load are exactly poses
    # logged (stamped) in the 0.5 s before the marker was (at 100 Hz mocap that is usually
    # the last 10 ms; a loaded 2-core machine has stalled a node for 0.3 s).
    for body, marker_id in (('vehicle', 0), ('load', 2)):
        poses = logged[f'{ns}/{body}/pose']
        stamps = np.array([t for t, _ in poses])
        points = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                           for _, m in poses])
        for t, msg in arrays[::5]:
            (marker,) = [m for m in msg.markers if m.id == marker_id]
            shown = np.array([marker.pose.position.x, marker.pose.position.y,
                              marker.pose.position.z])
            recent = (stamps <= t + 1e-6) & (stamps >= t - 0.5)
            assert np.any(np.all(points[recent] == shown, axis=1)), (body, t)


def _layout_paths(layout: dict):
    """(topic, field path) of every message path the layout's panels read."""
    for key, panel in layout['configById'].items():
        if key.startswith('3D!'):
            yield from ((topic, '') for topic in panel['topics'])
        for series in panel.get('paths', []):
            topic, _, fields = series['value'].partition('.')
            yield topic, fields
        if 'topicPath' in panel:
            topic, _, fields = panel['topicPath'].partition('.')
            yield topic, fields
        if 'topicToRender' in panel:  # the diagnostics panels
            yield panel['topicToRender'], ''


def _panel_ids(node) -> set[str]:
    if isinstance(node, str):
        return {node}
    return _panel_ids(node['first']) | _panel_ids(node['second'])


def _resolve(msg, fields: str):
    for part in re.findall(r'([A-Za-z_]\w*)((?:\[\d+\])*)', fields):
        msg = getattr(msg, part[0])
        for index in re.findall(r'\[(\d+)\]', part[1]):
            msg = msg[int(index)]
    return msg


def test_the_foxglove_layout_opens_on_a_flight_log(clean_flight, repo):
    _, files, _ = clean_flight
    layout = json.loads((repo / 'foxglove' / 'swingfree.json').read_text())
    assert _panel_ids(layout['layout']) == set(layout['configById'])
    assert layout['configById']['3D!flight']['followTf'] == 'world'  # the markers' frame
    wanted = list(_layout_paths(layout))
    assert ('/diagnostics', '') in wanted
    ns = '/logclean'  # the test flight's namespace; the demo flies in '/'

    def logged_as(topic: str) -> str:  # /diagnostics is one topic in every namespace
        return topic if topic == DIAGNOSTICS_TOPIC else f'{ns}{topic}'
    logged = _log_messages(files[0], {logged_as(topic) for topic, _ in wanted})
    for topic, fields in wanted:
        messages = logged[logged_as(topic)]
        assert messages, f'the layout shows {topic}, which the log does not have'
        if fields:
            value = _resolve(messages[-1][1], fields)
            if topic != '/status':
                assert isinstance(value, (int, float)) and math.isfinite(value), (topic, fields)
            else:
                assert json.loads(value)['state']


class _Page(HTMLParser):
    """The parts of the report page a reader relies on."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.rows: list[list[str]] = []
        self._cell: list[str] | None = None
        self._in_summary = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.append((tag, attrs))
        if tag == 'table' and attrs.get('class') == 'summary':
            self._in_summary = True
        elif tag == 'tr' and self._in_summary:
            self.rows.append([])
        elif tag in ('td', 'th') and self._in_summary:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ('td', 'th') and self._cell is not None:
            self.rows[-1].append(''.join(self._cell).strip())
            self._cell = None
        elif tag == 'table':
            self._in_summary = False

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def test_compare_html_is_one_self_contained_page_per_flight_directory(clean_flight, tmp_path):
    _, files, _ = clean_flight
    flights = tmp_path / 'flights'
    flights.mkdir()
    for name in ('a_plan0001.mcap', 'b_plan0002.mcap'):
        (flights / name).write_bytes(files[0].read_bytes())
    (flights / 'c_broken.mcap').write_bytes(b'not a flight log')
    page_path = tmp_path / 'report.html'
    out = subprocess.run([str(BIN / 'swingfree'), 'compare', str(flights), '--html',
                          str(page_path)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 1, out.stderr  # one file skipped
    assert f'report: {page_path}' in out.stdout
    text = page_path.read_text()
    page = _Page()
    page.feed(text)
    header, *rows = page.rows
    assert header[0] == 'flight' and len(header) == 11
    assert [r[0] for r in rows] == ['a_plan0001.mcap', 'b_plan0002.mcap']
    summary = json.loads(subprocess.run([str(BIN / 'swingfree'), 'compare', str(files[0]),
                                         '--json'], capture_output=True, text=True,
                                        timeout=300).stdout)
    assert rows[0][1] == f"{summary['flown']['max_swing_deg']:.2f}"
    assert rows[0][7] == f"{summary['dp']['max_swing_deg']:.2f}"
    images = [a for tag, a in page.tags if tag == 'img']
    assert len(images) == 2
    for image in images:
        assert image['src'].startswith('data:image/png;base64,')
        png = base64.b64decode(image['src'].split(',', 1)[1])
        assert png[:8] == b'\x89PNG\r\n\x1a\n' and len(png) > 20_000
    # Self-contained: nothing is fetched from anywhere else.
    for tag, attrs in page.tags:
        for key in ('src', 'href'):
            value = attrs.get(key, '')
            assert not value or value.startswith(('data:', '#')), (tag, attrs)
    assert 'c_broken.mcap' in text and {'section', 'h2'} <= {t for t, _ in page.tags}
