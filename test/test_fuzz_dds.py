"""Random requests and random mocap over real Fast DDS, while the simulated vehicle flies.

A second publisher on both pose topics sends non-finite, huge and ordinary positions in random
frames, with stamps backwards, forwards, duplicated and far off, singly and in bursts; a
client sends random requests (valid goals too, so the vehicle flies meanwhile). The planner
must stay up, answer every request, keep its stream going and never step a setpoint more
than ``max_setpoint_speed / rate_hz``.
"""

import math
import os
import random
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.srv import GetPlan
from rclpy.qos import qos_profile_sensor_data
from ros_harness import STREAM_STALL_S, NodeProcess, Probe

pytestmark = pytest.mark.serial

FUZZ_S = float(os.environ.get('SWINGFREE_FUZZ_SECONDS', '12'))
SPEED = 2.5                  # max_setpoint_speed for this run [m/s]
STEP = SPEED / 50.0          # the bound on one tick's step [m]
FRAMES = ['', 'map', 'odom', 'World', 'wörld', 'world ', 'x' * 300]
VALUES = [0.0, -0.0, 1e-300, 1e300, -1e300, math.nan, math.inf, -math.inf, 1e9, -7.5]


def _frame(rng: random.Random) -> str:
    return rng.choice(FRAMES) if rng.random() < 0.3 else 'world'


def _number(rng: random.Random, typical: float, spread: float) -> float:
    return rng.choice(VALUES) if rng.random() < 0.25 else rng.gauss(typical, spread)


def _stamp(msg, t: float) -> None:
    if not math.isfinite(t) or t < 0 or t > 4e9:
        t = 0.0
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), min(int((t % 1) * 1e9), 999999999)


def random_pose(rng: random.Random, now: float, last: list) -> PoseStamped:
    """A pose near the vehicle, or wild; stamped now, late, ahead, again or far off."""
    msg = PoseStamped()
    msg.header.frame_id = _frame(rng)
    kind = rng.random()
    if kind < 0.2 and last:
        t = last[-1]                                   # duplicated
    elif kind < 0.4:
        t = now - rng.choice([0.01, 0.2, 1.0, 100.0])  # backwards
    elif kind < 0.6:
        t = now + rng.choice([0.01, 0.04, 0.2, 5.0, 1e6])  # forwards
    else:
        t = now
    last.append(t)
    _stamp(msg, t)
    p = msg.pose.position
    p.x, p.y, p.z = (_number(rng, c, 0.3) for c in (0.0, 0.0, 1.0))
    q = msg.pose.orientation
    q.x, q.y, q.z, q.w = (_number(rng, 0.0, 1.0) for _ in range(4))
    return msg


def random_request(rng: random.Random) -> GetPlan.Request:
    req = GetPlan.Request()
    req.goal.header.frame_id = _frame(rng)
    g = req.goal.pose.position
    g.x, g.y, g.z = (_number(rng, c, 1.0) for c in (0.0, 0.0, 1.3))
    if rng.random() < 0.2:
        req.start.header.frame_id = _frame(rng)
        s = req.start.pose.position
        s.x, s.y, s.z = (_number(rng, c, 1.0) for c in (0.0, 0.0, 1.3))
    req.tolerance = rng.choice([0.0, 0.0, 0.1, -1.0, math.nan, math.inf, 1e30, 0.5])
    return req


def test_random_requests_and_poses_never_stop_freeze_or_jump_the_stream(ros, tmp_path):
    seed = int(os.environ.get('SWINGFREE_FUZZ_SEED', str(time.time_ns() % 100000)))
    rng = random.Random(seed)
    sim = NodeProcess('sim_vehicle', '/fuzz', {'initial_position': (0.0, 0.0, 1.0)},
                      tmp_path / 'sim.log')
    planner = NodeProcess('planner_node', '/fuzz', {'max_setpoint_speed': SPEED,
                                                    'log_dir': str(tmp_path / 'logs')},
                          tmp_path / 'planner.log')
    probe = Probe('/fuzz', poses=False)
    pubs = [probe.create_publisher(PoseStamped, topic, qos_profile_sensor_data)
            for topic in ('vehicle/pose', 'load/pose')]
    context = f'seed {seed} (SWINGFREE_FUZZ_SEED={seed} repeats it)'
    sent = answered = 0
    try:
        assert probe.spin_until(lambda: len(probe.setpoints) > 10, 20.0), planner.output()
        assert probe.client.wait_for_service(timeout_sec=15.0)
        first = len(probe.setpoints)
        stamps: list[float] = []
        pending = []
        end = time.monotonic() + FUZZ_S
        while time.monotonic() < end:
            now = probe.get_clock().now().nanoseconds * 1e-9
            burst = rng.choice([1, 1, 1, 5, 50, 300])
            for _ in range(burst):
                rng.choice(pubs).publish(random_pose(rng, now, stamps))
            if rng.random() < 0.15 and len(pending) < 4:
                pending.append((time.monotonic(), probe.client.call_async(
                    random_request(rng))))
                sent += 1
            probe.spin_for(rng.choice([0.0, 0.005, 0.02, 0.1]))
            for item in [p for p in pending if p[1].done()]:
                pending.remove(item)
                assert item[1].result() is not None, context
                answered += 1
            assert all(time.monotonic() - t0 < 20.0 for t0, _ in pending), \
                f'a request went unanswered for 20 s; {context}'
        assert probe.spin_until(lambda: all(f.done() for _, f in pending), 20.0), context
        answered += len(pending)
        # Still a working planner: once only the real mocap is left, a sane request is flown.
        probe.spin_for(0.5)
        assert planner.alive(), f'{context}\n{planner.output()[-3000:]}'
        probe.plan((0.5, -0.5, 1.2), timeout=15.0)
        assert probe.spin_until(lambda: probe.last_status(heartbeat=True)['stream']['ticks']
                                > 0, 5.0)
        beat = probe.last_status(heartbeat=True)
    finally:
        probe.destroy_node()
        sim.stop()
        code = planner.stop()
    assert code == 0, f'{context}\n{planner.output()[-3000:]}'
    assert sent > 10 and answered == sent, context
    assert 'Traceback' not in planner.output(), f'{context}\n{planner.output()[-3000:]}'
    setpoints = probe.setpoints[first:]
    stamps_sp = np.array([s[1] for s in setpoints])
    positions = np.array([s[2] for s in setpoints])
    assert np.all(np.isfinite(positions)) and np.all(np.isfinite([s[3] for s in setpoints]))
    # Steps: at most the bound per tick between two received setpoints (the stamps say how
    # many ticks apart they are).
    ticks_apart = np.maximum(np.round(np.diff(stamps_sp) * 50.0), 1.0)
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    worst = float(np.max(steps / ticks_apart))
    assert worst <= STEP + 1e-9, f'a setpoint stepped {worst:.4f} m in one tick; {context}'
    # The stream never stalled, and kept most of its ticks. How many it misses under this
    # flood of poses is the machine's as much as the node's: 8 and 30 of about 650 with one
    # seed on 2 otherwise idle cores, 180 with a process spinning beside it (98 with
    # another seed), so the count is bounded only where a node that had stopped keeping
    # its time would break it. docs/benchmarks.md measures the stream's timing.
    gaps = np.diff(stamps_sp)
    assert gaps.max() < STREAM_STALL_S, f'the stream paused {gaps.max():.3f} s; {context}'
    due = beat['stream']['ticks'] + beat['stream']['missed']
    assert beat['stream']['missed'] <= 0.5 * due, (beat, context)
    assert beat['stream']['steps_limited'] == 0, (beat, context)  # no path got that fast
