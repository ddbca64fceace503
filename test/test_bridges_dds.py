"""px4_bridge and crazyflie_bridge as OS processes over DDS, with the message packages built
by ``colcon build`` (test/interfaces) unless a sourced workspace provides them.

The test side publishes setpoints as the planner does; a separate process receives what the
autopilot would (``echo_messages.py``). Checked: every good setpoint forwarded and converted,
and nothing else; the keep-alive; the hold when the stream stops, then silence; resuming; bad
setpoints refused; a missing package or a bad parameter is one line and exit status 2.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import signal
import subprocess
import threading
import time
from contextlib import ExitStack

import numpy as np
import pytest
import rclpy
from interface_workspace import message_environment
from ros_harness import BIN, Echo, NodeProcess
from scheduling import fifo_permitted, fifo_threads
from trajectory_msgs.msg import MultiDOFJointTrajectory

from swingfree_core.bridges.frames import enu_to_ned
from swingfree_ros.conversions import make_setpoint

pytestmark = [pytest.mark.serial, pytest.mark.timeout(240)]
RATE = 50.0
TIMEOUT, HOLD = 0.2, 0.6  # the bridges' setpoint_timeout and hold_after_loss in these tests


@pytest.fixture(scope='module')
def message_env():
    return message_environment()


def circle(t: float):
    """A kinematically consistent setpoint (ENU): position, velocity, acceleration at t."""
    w, r = 1.5, 0.4
    p = np.array([0.3 + r * math.cos(w * t), -0.2 + r * math.sin(w * t), 1.0 + 0.1 * t])
    v = np.array([-r * w * math.sin(w * t), r * w * math.cos(w * t), 0.1])
    a = np.array([-r * w * w * math.cos(w * t), -r * w * w * math.sin(w * t), 0.0])
    return p, v, a


class Feeder:
    """The planner's side: publishes setpoints on ``<ns>/setpoint`` at 50 Hz."""

    def __init__(self, namespace: str) -> None:
        self.node = rclpy.create_node('feeder', namespace=namespace)
        self.pub = self.node.create_publisher(MultiDOFJointTrajectory, 'setpoint', 10)
        self.sent: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self.t = 0.0

    def wait_for_bridge(self, timeout: float = 20.0) -> None:
        deadline = time.monotonic() + timeout
        while self.pub.get_subscription_count() < 1:
            assert time.monotonic() < deadline, 'the bridge never subscribed to setpoint'
            rclpy.spin_once(self.node, timeout_sec=0.05)

    def warm_up(self, echo: Echo, topic: str, timeout: float = 20.0) -> float:
        """Hold setpoints (not counted as sent) until the autopilot's side receives the
        bridge's first message: the bridge's publisher and the receiver have matched. The
        time after which to count."""
        deadline = time.monotonic() + timeout
        while not echo.messages(topic):
            assert time.monotonic() < deadline, f'nothing arrived on {topic}'
            self.publish([0.0, 0.0, 0.5], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
            rclpy.spin_once(self.node, timeout_sec=1.0 / RATE)
        return time.monotonic()

    def publish(self, p, v, a, frame: str = 'world') -> None:
        self.pub.publish(make_setpoint(frame, time.time(), p, v, a, self.t))

    def stream(self, seconds: float, bad_at: dict | None = None) -> None:
        """Stream ``circle`` for ``seconds``; ``bad_at`` maps a tick index to a bad setpoint
        (frame, p, v, a) published instead."""
        start = time.monotonic()
        for k in range(int(seconds * RATE)):
            due = start + k / RATE
            while time.monotonic() < due:  # pacing a stream, not waiting for an event
                time.sleep(min(0.002, max(due - time.monotonic(), 0)))
            if bad_at and k in bad_at:
                self.publish(*bad_at[k][1:], frame=bad_at[k][0])
                continue
            p, v, a = circle(self.t)
            self.publish(p, v, a)
            self.sent.append((p, v, a))
            self.t += 1.0 / RATE

    def destroy(self) -> None:
        self.node.destroy_node()


def wait_until(predicate, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return bool(predicate())


def statuses(echo: Echo, topic: str) -> list[dict]:
    return [json.loads(m['msg']['data']) for m in echo.messages(topic)]


def bridge_diagnostics(echo: Echo, node: str, component: str) -> list[dict]:
    """Each status of ``node``'s ``component`` on /diagnostics, in order: ``level`` (an
    int), ``message``, ``hardware_id`` and ``values`` (a dict)."""
    return [{'level': status['level'][0], 'message': status['message'],
             'hardware_id': status['hardware_id'],
             'values': {kv['key']: kv['value'] for kv in status['values']}}
            for m in echo.messages('/diagnostics') for status in m['msg']['status']
            if status['name'] == f'{node}: {component}']


def relay_diagnostics(echo: Echo, node: str) -> list[tuple[int, str]]:
    """(level, message) of each ``relay`` status of ``node`` on /diagnostics, in order."""
    return [(d['level'], d['message']) for d in bridge_diagnostics(echo, node, 'relay')]


def match_each(received: list[np.ndarray], expected: list[np.ndarray], tol: float) -> list[int]:
    """Index into ``expected`` of each received vector (in order), or -1 when none is within
    ``tol``."""
    out, start = [], 0
    for r in received:
        found = -1
        for i in range(start, len(expected)):
            if np.allclose(r, expected[i], atol=tol, rtol=0):
                found, start = i, i + 1
                break
        out.append(found)
    return out


def test_px4_bridge_forwards_keeps_alive_holds_then_goes_quiet(ros, message_env, tmp_path):
    ns, prefix = '/px4t', '/px4t/fmu/in'
    sp_topic, mode_topic = f'{prefix}/trajectory_setpoint', f'{prefix}/offboard_control_mode'
    with ExitStack() as cleanup:
        echo = Echo({sp_topic: 'px4_msgs/msg/TrajectorySetpoint',
                     mode_topic: 'px4_msgs/msg/OffboardControlMode',
                     f'{ns}/bridge/status': 'std_msgs/msg/String',
                     '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray'}, message_env)
        cleanup.callback(echo.stop)
        bridge = NodeProcess('px4_bridge', ns, {'fmu_prefix': prefix,
                                                'setpoint_timeout': TIMEOUT,
                                                'hold_after_loss': HOLD},
                             log_path=tmp_path / 'bridge.log', env=message_env)
        cleanup.callback(bridge.stop)
        feeder = Feeder(ns)
        cleanup.callback(feeder.destroy)
        echo.wait_ready()
        feeder.wait_for_bridge()
        assert not echo.messages(mode_topic), 'keep-alive before any setpoint'
        t_begin = feeder.warm_up(echo, sp_topic)
        bad = {20: ('map', np.array([9.0, 9.0, 9.0]), np.zeros(3), np.zeros(3)),
               40: ('world', np.array([math.nan, 0.0, 1.0]), np.zeros(3), np.zeros(3)),
               60: ('world', np.array([0.0, 0.0, 1.0]), np.array([math.inf, 0, 0]),
                    np.zeros(3))}
        feeder.stream(2.0, bad_at=bad)
        t_stop = time.monotonic()
        status_topic = f'{ns}/bridge/status'
        assert wait_until(lambda: any(s['state'] == 'stopped'
                                      for s in statuses(echo, status_topic)), 10.0), \
            bridge.output()
        quiet_from = time.monotonic()
        # /diagnostics follows the relay: forwarding (a warning for the refused setpoints),
        # holding, then an error once stopped.
        assert wait_until(lambda: (relay_diagnostics(echo, 'px4t/swingfree_px4_bridge')
                                   or [(0, '')])[-1][0] == 2, 5.0)
        relay = relay_diagnostics(echo, 'px4t/swingfree_px4_bridge')
        said = ['forwarding' if 'refused' in message else message.split(':')[0]
                for _, message in relay]
        assert said[-1] == 'stopped' and said.index('forwarding') \
            < said.index("holding the last setpoint's position"), said
        assert any(level == 1 and 'refused' in message for level, message in relay), relay
        # By default the watchdog is left to the normal scheduler.
        assert statuses(echo, status_topic)[-1]['priority'] == 0
        assert fifo_threads(bridge.proc.pid) == []
        assert wait_until(lambda: False, 0.6) is False  # listen for 0.6 s of silence
        msgs = echo.messages(sp_topic, since=t_begin)
        streamed = [m for m in msgs if m['t'] <= t_stop + 0.05]
        held = [m for m in msgs if m['t'] > t_stop + 0.05]

        # Every forwarded setpoint is one of the good ones, converted to NED, in order. (Should
        # this process stall for more than setpoint_timeout, the bridge rightly holds: a hold
        # repeats the last position at rest and is not counted.)
        expected = [enu_to_ned(p) for p, _, _ in feeder.sent]
        streamed = [m for m in streamed if any(m['msg']['velocity'])]
        positions = [np.array(m['msg']['position']) for m in streamed]
        index = match_each(positions, expected, 2e-6)
        assert -1 not in index, (index, [p.round(4).tolist() for p in positions[:20]],
                                 [e.round(4).tolist() for e in expected[:20]])
        assert len(streamed) >= 0.9 * len(feeder.sent)
        for m, i in zip(streamed, index):
            p, v, a = feeder.sent[i]
            assert np.allclose(m['msg']['velocity'], enu_to_ned(v), atol=2e-6)
            assert np.allclose(m['msg']['acceleration'], enu_to_ned(a), atol=2e-6)
            assert all(math.isnan(j) for j in m['msg']['jerk'])
            assert math.isnan(m['msg']['yaw']) and math.isnan(m['msg']['yawspeed'])
        stamps = np.array([m['msg']['timestamp'] for m in streamed], float)
        assert np.all(np.diff(stamps) > 0)
        assert abs(np.median(np.diff(stamps)) - 1e6 / RATE) < 3000  # microseconds
        assert abs(stamps[-1] / 1e6 - time.time()) < 5.0  # the bridge's clock, in us

        # The hold: last position, at rest, for about hold_after_loss; then nothing.
        last = expected[-1]
        assert held, 'no hold after the stream stopped'
        for m in held:
            assert np.allclose(m['msg']['position'], last, atol=2e-6)
            assert m['msg']['velocity'] == [0.0, 0.0, 0.0]
            assert m['msg']['acceleration'] == [0.0, 0.0, 0.0]
        span = held[-1]['t'] - t_stop
        assert TIMEOUT + HOLD - 0.15 < span < TIMEOUT + HOLD + 0.3, span
        assert len(held) >= 0.5 * HOLD * RATE
        assert not echo.messages(sp_topic, since=quiet_from)
        assert not echo.messages(mode_topic, since=quiet_from)

        # The keep-alive: position control, 10 Hz, from the first setpoint to the silence.
        modes = echo.messages(mode_topic)
        assert all(m['msg'] == dict(m['msg'], position=True, velocity=False,
                                    acceleration=False, attitude=False, body_rate=False,
                                    thrust_and_torque=False, direct_actuator=False)
                   for m in modes)
        gaps = np.diff([m['t'] for m in modes])
        assert abs(np.median(gaps) - 0.1) < 0.02 and gaps.max() < 0.45
        assert modes[-1]['t'] > t_stop + TIMEOUT + HOLD - 0.2

        # A new setpoint resumes forwarding.
        resumed = time.monotonic()
        feeder.stream(0.5)
        assert wait_until(lambda: len(echo.messages(sp_topic, since=resumed)) >= 10, 5.0)
        assert echo.messages(mode_topic, since=resumed)
        status = statuses(echo, status_topic)[-1]
        assert status['state'] == 'forwarding' and status['refused'] == 3
        assert bridge.alive()
        assert bridge.stop() == 0
    log = bridge.output()
    assert "setpoint in frame 'map'" in log and 'non-finite' in log, log
    assert 'Traceback' not in log, log


class StopService:
    """Crazyswarm2's ``/<name>/notify_setpoints_stop``, counting its calls."""

    def __init__(self, name: str, env: dict) -> None:
        self.calls: list[dict] = []
        # The service type lives in the built package, which this process cannot load: the
        # server runs in the echo process's environment, as a second small process.
        code = (
            'import json, sys, rclpy\n'
            'from crazyflie_interfaces.srv import NotifySetpointsStop\n'
            'rclpy.init(); n = rclpy.create_node("cf_server")\n'
            'def cb(req, res):\n'
            '    print(json.dumps({"remain": req.remain_valid_millisecs,'
            ' "group": req.group_mask}), flush=True); return res\n'
            f'n.create_service(NotifySetpointsStop, "/{name}/notify_setpoints_stop", cb)\n'
            'print("ready", flush=True)\n'
            'try:\n    rclpy.spin(n)\nexcept BaseException:\n    pass\n')
        self.proc = subprocess.Popen([str(BIN / 'python'), '-c', code], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, env=env)
        try:
            assert self.proc.stdout.readline().strip() == 'ready', self.proc.stderr.read()
        except BaseException:
            self.stop()
            raise
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.calls.append(json.loads(line))

    def stop(self) -> None:
        self.proc.terminate()
        self.proc.wait(10)


def test_crazyflie_bridge_forwards_holds_and_hands_back(ros, message_env, tmp_path):
    ns, name = '/cft', 'cf_test'
    topic = f'/{name}/cmd_full_state'
    with ExitStack() as cleanup:
        echo = Echo({topic: 'crazyflie_interfaces/msg/FullState',
                     f'{ns}/bridge/status': 'std_msgs/msg/String',
                     '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray'}, message_env)
        cleanup.callback(echo.stop)
        server = StopService(name, message_env)
        cleanup.callback(server.stop)
        bridge = NodeProcess('crazyflie_bridge', ns, {
            'crazyflie': name, 'setpoint_timeout': TIMEOUT, 'hold_after_loss': HOLD,
            'yaw_deg': 90.0, 'remain_valid_ms': 250, 'thread_priority': 60},
            log_path=tmp_path / 'bridge.log', env=message_env)
        cleanup.callback(bridge.stop)
        feeder = Feeder(ns)
        cleanup.callback(feeder.destroy)
        echo.wait_ready()
        feeder.wait_for_bridge()
        t_begin = feeder.warm_up(echo, topic)
        too_far = ('world', np.array([40.0, 0.0, 1.0]), np.zeros(3), np.zeros(3))
        feeder.stream(1.5, bad_at={30: too_far})
        t_stop = time.monotonic()
        assert wait_until(lambda: server.calls, 10.0), bridge.output()
        assert server.calls[0] == {'remain': 250, 'group': 0}
        msgs = echo.messages(topic, since=t_begin)
        streamed = [m for m in msgs if m['t'] <= t_stop + 0.05
                    and any(m['msg']['twist']['linear'][k] for k in 'xyz')]  # not warm-up
        held = [m for m in msgs if m['t'] > t_stop + 0.05]
        positions = [np.array([m['msg']['pose']['position'][k] for k in 'xyz'])
                     for m in streamed]
        index = match_each(positions, [p for p, _, _ in feeder.sent], 1e-9)
        assert -1 not in index and len(streamed) >= 0.9 * len(feeder.sent)
        q = np.sqrt(0.5)
        for m, i in zip(streamed, index):
            p, v, a = feeder.sent[i]
            msg = m['msg']
            assert msg['header']['frame_id'] == 'world'
            assert np.allclose([msg['twist']['linear'][k] for k in 'xyz'], v, atol=1e-9)
            assert np.allclose([msg['acc'][k] for k in 'xyz'], a, atol=1e-9)
            assert np.allclose([msg['pose']['orientation'][k] for k in 'xyzw'],
                               [0, 0, q, q], atol=1e-9)
            assert [msg['twist']['angular'][k] for k in 'xyz'] == [0.0, 0.0, 0.0]
        assert held and all(
            np.allclose([m['msg']['pose']['position'][k] for k in 'xyz'], feeder.sent[-1][0])
            and [m['msg']['twist']['linear'][k] for k in 'xyz'] == [0.0, 0.0, 0.0]
            for m in held)
        assert held[-1]['t'] - t_stop < TIMEOUT + HOLD + 0.3
        # thread_priority 60: the watchdog's thread, and no other, under SCHED_FIFO
        priority = 60 if fifo_permitted(60) else 0
        assert fifo_threads(bridge.proc.pid) == ([priority] if priority else [])
        assert statuses(echo, f'{ns}/bridge/status')[-1]['priority'] == priority
        watchdog = bridge_diagnostics(echo, 'cft/swingfree_crazyflie_bridge', 'watchdog')
        assert watchdog and watchdog[-1]['hardware_id'] == 'cft'
        assert watchdog[-1]['values']['scheduling'] == (
            f'SCHED_FIFO {priority}' if priority else 'normal')
        assert wait_until(lambda: (relay_diagnostics(  # stopped: handed back
            echo, 'cft/swingfree_crazyflie_bridge') or [(0, '')])[-1][0] == 2, 5.0)
        # Stopping the bridge while it streams hands back to the high-level commander too.
        feeder.stream(0.5)
        assert bridge.stop() == 0
        assert wait_until(lambda: len(server.calls) == 2, 5.0), bridge.output()
    log = bridge.output()
    assert 'exceeds the Crazyflie full-state range' in log, log
    assert 'Traceback' not in log, log


def test_a_stalled_bridge_says_its_watchdog_missed_ticks(ros, message_env, tmp_path):
    """The bridge's process stopped for 0.4 s (a machine too busy to schedule it): once it
    runs again, its log says the watchdog missed ticks, and it keeps running."""
    bridge = NodeProcess('px4_bridge', '/stallb', {}, log_path=tmp_path / 'bridge.log',
                         env=message_env)
    try:
        assert wait_until(lambda: 'PX4 bridge: setpoint ->' in bridge.output(), 20.0), \
            bridge.output()
        bridge.proc.send_signal(signal.SIGSTOP)
        time.sleep(0.4)  # what is tested is a stop of this length
        bridge.proc.send_signal(signal.SIGCONT)
        assert wait_until(lambda: 'watchdog: the 50 Hz loop missed' in bridge.output(), 5.0), \
            bridge.output()
        assert bridge.alive()
    finally:
        assert bridge.stop() == 0
    assert 'Traceback' not in bridge.output()


@pytest.mark.parametrize('exe, package', [('px4_bridge', 'px4_msgs'),
                                          ('crazyflie_bridge', 'crazyflie_interfaces')])
def test_a_missing_message_package_is_one_line_and_exit_2(exe, package):
    if importlib.util.find_spec(package) is not None:
        pytest.skip(f'{package} is installed here')
    proc = subprocess.run([str(BIN / exe)], capture_output=True, text=True, timeout=60,
                          env=dict(os.environ))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f'{exe}: error: {package} is not importable')
    assert 'colcon workspace' in lines[0]


@pytest.mark.parametrize('exe, param', [('px4_bridge', 'offboard_rate_hz:=1.0'),
                                        ('px4_bridge', 'yaw_deg:=400.0'),
                                        ('crazyflie_bridge', 'yaw_deg:=.nan'),
                                        ('crazyflie_bridge', 'rate_hz:=0.0'),
                                        ('px4_bridge', 'hold_after_los:=1.0')])
def test_a_bad_parameter_is_one_line_and_exit_2(message_env, exe, param):
    proc = subprocess.run([str(BIN / exe), '--ros-args', '-p', param], capture_output=True,
                          text=True, timeout=60, env=message_env)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().startswith(f'{exe}: error: '), proc.stderr
    assert param.split(':=')[0] in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr


