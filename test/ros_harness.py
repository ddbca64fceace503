"""Helpers for node tests: start the executables as OS processes, talk to them over DDS.

Processes are started from their console scripts (what ``ros2 run`` does), in the test run's
own ROS_DOMAIN_ID. Every wait has a deadline; nothing sleeps for a fixed time.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
from nav_msgs.srv import GetPlan
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory

from swingfree_core.dynamics.state import swing_angles_from_positions
from swingfree_core.logs.messages import stamp_nanoseconds
from swingfree_ros.conversions import pose_position, setpoint_fields
from swingfree_ros.diagnostics import DIAGNOSTICS_TOPIC
from swingfree_ros.mission import refusal_reason, waiting_for_mocap
from swingfree_ros.planner_node import LATCHED, STATUS_QOS
from swingfree_ros.runner import spin_until

BIN = Path(sys.executable).parent
#: The longest gap between setpoints [s] that is not a stalled stream: both autopilots go on
#: through it (PX4 needs more than 2 Hz to stay in offboard; a Crazyflie's commander
#: watchdog levels the vehicle after 0.5 s without a setpoint). Shorter gaps are the
#: machine's as much as the node's: on a loaded machine ticks are skipped (with three busy
#: loops beside the processes, 0.06-0.28 s), which ``bench/node_timing.py`` measures.
STREAM_STALL_S = 0.5


def max_setpoint_speed(setpoints) -> float:
    """The largest speed [m/s] from one received setpoint (a :class:`Probe` row) to the
    next, by their stamps: a tick that a loaded machine skipped stamps the next setpoint
    40 ms on and moves it twice as far, which is no jump. Stamps closer than the stream's
    20 ms count as 20 ms."""
    return max((math.dist(a[2], b[2]) / max(b[1] - a[1], 0.02)
                for a, b in zip(setpoints, setpoints[1:])), default=0.0)


class NodeProcess:
    """One executable with ROS arguments; stopped with SIGINT like Ctrl-C, killed if stuck.
    Every one started is in :attr:`started`, so that :func:`stop_leftovers` can stop those a
    failed test left running."""

    started: list['NodeProcess'] = []

    def __init__(self, exe: str, namespace: str = '/', params: dict | None = None,
                 log_path: Path | None = None, env: dict | None = None) -> None:
        args = [str(BIN / exe), '--ros-args', '-r', f'__ns:={namespace}']
        for key, value in (params or {}).items():
            if isinstance(value, (list, tuple)):
                value = '[' + ','.join(str(float(v)) for v in value) + ']'
            args += ['-p', f'{key}:={value}']
        self.log_path = log_path
        self._log = open(log_path, 'w') if log_path else subprocess.DEVNULL
        self.proc = subprocess.Popen(args, stdout=self._log, stderr=subprocess.STDOUT,
                                     env=dict(env or os.environ))
        NodeProcess.started.append(self)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, sig=signal.SIGINT, timeout: float = 10.0) -> int:
        if self.alive():
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        if self.log_path:
            self._log.close()
        return self.proc.returncode

    def output(self) -> str:
        return self.log_path.read_text() if self.log_path else ''


def stop_leftovers() -> None:
    """Stop every node process still running (a test that failed before stopping its own)."""
    for proc in NodeProcess.started:
        proc.stop(timeout=5.0)  # nothing for those already stopped
    NodeProcess.started.clear()


class Echo:
    """``test/echo_messages.py`` in its own process: every message on some topics, as the
    autopilot's side of a bridge would receive them, with the receive time (monotonic)."""

    def __init__(self, topics: dict[str, str], env: dict, buffered: bool = False) -> None:
        """``buffered``: the messages arrive only when the process is stopped (for timing)."""
        args = [sys.executable, str(Path(__file__).with_name('echo_messages.py'))]
        if buffered:
            args.append('--buffer')
        for topic, type_name in topics.items():
            args += [type_name, topic]
        self.lines: list[dict] = []
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, env=env)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(json.loads(line))

    def wait_ready(self, timeout: float = 20.0) -> None:
        deadline = time.monotonic() + timeout
        while not any(m.get('ready') for m in self.lines):
            assert self.proc.poll() is None, self.proc.stderr.read()
            assert time.monotonic() < deadline, 'echo_messages did not start'
            time.sleep(0.02)

    def messages(self, topic: str, since: float = -np.inf) -> list[dict]:
        """(receive time, fields) of each message on ``topic`` received after ``since``."""
        return [m for m in list(self.lines) if m.get('topic') == topic and m['t'] > since]

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self._reader.join(timeout=10)


class Probe(Node):
    """Test-side node for one namespace: records setpoints, statuses, paths and poses."""

    def __init__(self, namespace: str = '/', poses: bool = True) -> None:
        super().__init__('test_probe', namespace=namespace)
        self.setpoints: list[tuple] = []   # (receive time, stamp, pos, vel, acc, tfs)
        self.statuses: list[dict] = []
        self.paths: list[PathMsg] = []
        self.vehicle: list[tuple] = []
        self.load: list[tuple] = []
        self.refusal: str | None = None  # the reason the last request was refused
        self.create_subscription(MultiDOFJointTrajectory, 'setpoint', self._on_setpoint, 100)
        self.create_subscription(String, 'status', self._on_status, STATUS_QOS)
        self.create_subscription(PathMsg, 'planned_path', self.paths.append, LATCHED)
        if poses:
            self.watch_poses()
        self.client = self.create_client(GetPlan, 'plan_to_waypoint')
        # /diagnostics is one topic for every node: this namespace's statuses only.
        self.diagnostics: list[dict] = []
        self.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diagnostics, 50)

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            node, _, component = status.name.partition(': ')
            namespace, _, name = node.rpartition('/')
            if namespace == self.get_namespace().strip('/'):
                self.diagnostics.append({
                    'node': name, 'component': component,
                    'level': status.level[0], 'message': status.message,
                    'hardware_id': status.hardware_id,
                    'values': {kv.key: kv.value for kv in status.values}})

    def diagnostic(self, component: str, node: str = 'swingfree_planner', level=None,
                   contains: str = '') -> dict | None:
        """The latest status of ``node``'s ``component`` on /diagnostics, or of those at
        ``level`` whose message holds ``contains``."""
        for status in reversed(self.diagnostics):
            if (status['node'] == node and status['component'] == component
                    and (level is None or status['level'] == level)
                    and contains in status['message']):
                return status
        return None

    def watch_poses(self, load: bool = True) -> None:
        """Record the mocap poses from now on: the vehicle's, and the load's unless not
        asked for. 100 Hz each is a load on the test process; tests that look at the poses
        only at the end start watching then."""
        self.create_subscription(PoseStamped, 'vehicle/pose', self._on_pose,
                                 qos_profile_sensor_data)
        if load:
            self.create_subscription(PoseStamped, 'load/pose',
                                     lambda m: self.load.append(pose_position(m)[:2]),
                                     qos_profile_sensor_data)

    def _on_setpoint(self, msg) -> None:
        self.setpoints.append((time.monotonic(),) + setpoint_fields(msg))

    def _on_status(self, msg) -> None:
        self.statuses.append(json.loads(msg.data))

    def _on_pose(self, msg) -> None:
        self.vehicle.append(pose_position(msg)[:2])

    def spin_until(self, predicate, timeout: float) -> bool:
        return spin_until(self, predicate, timeout)

    def pair_swing_deg(self, t0: float, t1: float) -> np.ndarray:
        """Swing [deg] of the vehicle/load pose pairs (same stamp) stamped in [t0, t1]."""
        vehicle = {round(t, 4): p for t, p in self.vehicle}
        pairs = [(vehicle[round(t, 4)], q) for t, q in self.load
                 if t0 <= t <= t1 and round(t, 4) in vehicle]
        if not pairs:
            return np.zeros(0)
        eta = swing_angles_from_positions(np.array([a for a, _ in pairs]),
                                          np.array([b for _, b in pairs]))
        return np.degrees(np.hypot(eta[:, 0], eta[:, 1]))

    def spin_for(self, seconds: float) -> None:
        self.spin_until(lambda: False, seconds)

    def request(self, goal, frame='world', start=None, start_frame='world', tolerance=0.0,
                timeout: float = 10.0) -> PathMsg:
        """One plan_to_waypoint call; a refusal's reason (from `status`) lands in
        ``self.refusal``, paired with the call by the goal's stamp."""
        assert self.client.wait_for_service(timeout_sec=15.0), 'service not available'
        req = GetPlan.Request()
        req.goal.header.frame_id = frame
        req.goal.header.stamp = self.get_clock().now().to_msg()
        request_id = stamp_nanoseconds(req.goal.header.stamp)
        req.goal.pose.position.x, req.goal.pose.position.y, req.goal.pose.position.z = \
            (float(v) for v in goal)
        if start is not None:
            req.start.header.frame_id = start_frame
            req.start.pose.position.x, req.start.pose.position.y, \
                req.start.pose.position.z = (float(v) for v in start)
        req.tolerance = float(tolerance)
        future = self.client.call_async(req)
        assert self.spin_until(future.done, timeout), 'no service response'
        plan = future.result().plan
        self.refusal = None
        if not plan.poses:
            self.spin_until(lambda: refusal_reason(self.statuses, request_id) is not None, 2.0)
            self.refusal = refusal_reason(self.statuses, request_id) or \
                'refused (no status for this request)'
        return plan

    def plan(self, goal, deadline: float = 20.0, **request) -> PathMsg:
        """A plan to ``goal`` that must be accepted. Refusals for want of mocap (none yet, or
        stale for a moment on a loaded machine) are retried for ``deadline`` [s]; any
        other refusal fails at once, with its reason."""
        give_up = time.monotonic() + deadline
        while True:
            plan = self.request(goal, **request)
            if plan.poses:
                return plan
            reason = self.refusal or ''
            assert waiting_for_mocap(reason) and time.monotonic() < give_up, reason
            self.spin_for(0.2)

    def setpoint_after(self, event: dict, timeout: float = 5.0) -> np.ndarray:
        """Position of the first setpoint stamped after ``event`` (a status change). The
        status and setpoint topics are delivered apart, so the setpoints received when the
        event arrives may still be from before it."""
        def first():
            return next((s[2] for s in self.setpoints if s[1] > event['stamp']), None)
        assert self.spin_until(lambda: first() is not None, timeout), \
            f"no setpoint stamped after {event['state']} at {event['stamp']}"
        return first()

    def events(self, state: str) -> list[dict]:
        """Status changes (not heartbeats or notices) with the given state."""
        return [s for s in self.statuses if s['state'] == state and not s.get('heartbeat')
                and not s.get('notice')]

    def last_status(self, **match) -> dict | None:
        for status in reversed(self.statuses):
            if status.get('heartbeat') and 'heartbeat' not in match:
                continue
            if all(status.get(k) == v for k, v in match.items()):
                return status
        return None
