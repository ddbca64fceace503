"""What ``px4_bridge`` and ``crazyflie_bridge`` share: the ``setpoint`` subscription, the
relay's forward / hold / stop timing (:mod:`swingfree_core.bridges.relay`), a status topic
and ``/diagnostics``, and importing the autopilot's message package with one clear line when
it is missing.

Each setpoint is forwarded from the subscription callback the moment it arrives, so the
bridge adds no period of delay; a watchdog on its own thread (fixed-rate, absolute deadlines)
sends the keep-alive and, when the stream has stopped, the hold.
"""

from __future__ import annotations

import importlib
import json
import math
import sys
import threading

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory

from swingfree_core.bridges.relay import FORWARDING, STOPPED, SetpointRelay
from swingfree_core.errors import SwingfreeError
from swingfree_core.flight.health import BridgeHealth

from .conversions import setpoint_fields
from .diagnostics import DiagnosticsPublisher
from .params import declare_parameters
from .runner import run_node
from .stream import FixedRateLoop, log_scheduling

__all__ = ['SetpointBridge', 'import_messages', 'run_bridge']

STATUS_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)


class MissingMessages(SwingfreeError):
    """The autopilot's message package cannot be imported."""


def import_messages(module: str, package: str, where: str):
    """``importlib.import_module(module)``, or :class:`MissingMessages` saying how to get it."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingMessages(f'{package} is not importable ({exc}); build {where} in your colcon '
                              'workspace and source its install/setup.bash') from None


class SetpointBridge(Node):
    """A node that turns ``setpoint`` into an autopilot's messages. Subclasses implement
    :meth:`send` (one setpoint) and may override :meth:`send_keepalive` and
    :meth:`on_stopped`."""

    def __init__(self, name: str, parameters: dict, **kwargs) -> None:
        super().__init__(name, **kwargs)
        self.p = declare_parameters(self, parameters)
        self.frame_id = self.p['frame_id']
        self.relay = SetpointRelay(self.p['setpoint_timeout'], self.p['hold_after_loss'],
                                   self.keepalive_period(self.p))
        self.lock = threading.Lock()  # setpoints arrive on the executor, ticks on the watchdog
        self.sent = 0
        self.refused_frames = 0
        self.status_pub = self.create_publisher(String, 'bridge/status', STATUS_QOS)
        self.diagnostics = DiagnosticsPublisher(self, BridgeHealth())
        self.create_subscription(MultiDOFJointTrajectory, 'setpoint', self._on_setpoint, 10)
        self.create_timer(1.0, self._publish_status)
        self.watchdog = FixedRateLoop(1.0 / self.p['rate_hz'], self._on_tick, f'{name}-watchdog',
                                      self.p['thread_priority'])

    def start(self) -> None:
        """Start the watchdog; subclasses call it once their publishers exist."""
        self.watchdog.start()
        log_scheduling(self.watchdog, self.get_logger(), 'watchdog')
        self._publish_status()

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def keepalive_period(self, p: dict) -> float:
        """Seconds between keep-alives, from the parameters; none by default."""
        return math.inf

    def send(self, position, velocity, acceleration, now: float) -> None:
        raise NotImplementedError

    def send_keepalive(self, now: float) -> None:
        """Called every ``keepalive_period`` while forwarding or holding."""

    def on_stopped(self) -> None:
        """Called when the bridge stops sending, after the hold."""

    def status_extra(self) -> dict:
        """More fields for ``bridge/status``."""
        return {}

    def _on_setpoint(self, msg: MultiDOFJointTrajectory) -> None:
        if msg.header.frame_id != self.frame_id:
            self.refused_frames += 1
            self.get_logger().warn(f"setpoint in frame '{msg.header.frame_id}', expected "
                                   f"'{self.frame_id}': ignored", throttle_duration_sec=2.0)
            return
        now = self.now()
        try:
            _, position, velocity, acceleration, _ = setpoint_fields(msg)
            with self.lock:
                setpoint = self.relay.receive(now, position, velocity, acceleration)
            self._send(*setpoint, now)
        except (IndexError, SwingfreeError) as exc:
            reason = 'no point' if isinstance(exc, IndexError) else str(exc)
            self.get_logger().error(f'setpoint refused: {reason}', throttle_duration_sec=2.0)

    def _send(self, position, velocity, acceleration, now: float) -> None:
        try:
            self.send(position, velocity, acceleration, now)
            self.sent += 1
        except SwingfreeError as exc:  # outside what the autopilot's message can carry
            self.get_logger().error(f'setpoint not sent: {exc}', throttle_duration_sec=2.0)

    def _on_tick(self) -> None:
        try:
            self._tick()
        except Exception as exc:  # noqa: BLE001 - the watchdog must go on whatever happens
            self.get_logger().error(f'bridge watchdog failed (it goes on): {exc!r}',
                                    throttle_duration_sec=2.0)

    def _tick(self) -> None:
        now = self.now()
        with self.lock:
            tick = self.relay.tick(now)
        if tick.keepalive:
            self.send_keepalive(now)
        if tick.hold is not None:
            self._send(*tick.hold, now)
        if tick.change:
            if tick.state == FORWARDING:
                self.get_logger().info(tick.change)
            else:
                self.get_logger().warn(tick.change)
            if tick.state == STOPPED:
                self.on_stopped()
            self._publish_status()

    def _publish_status(self) -> None:
        if (late := self.watchdog.rate_warning()) is not None:
            self.get_logger().warn(f'watchdog: {late}', throttle_duration_sec=10.0)
        with self.lock:
            relay = self.relay
            status = {'state': relay.state, 'received': relay.received, 'sent': self.sent,
                      'refused': relay.refused + self.refused_frames,
                      'held_ticks': relay.held_ticks, 'missed_ticks': self.watchdog.missed,
                      'priority': self.watchdog.priority,
                      **self.status_extra()}
        self.status_pub.publish(String(data=json.dumps(status)))
        self.diagnostics.report(status)

    def destroy_node(self) -> None:
        self.watchdog.stop()
        super().destroy_node()


def run_bridge(make_node, name: str, messages: tuple[str, str, str],
               args: list[str] | None = None) -> int:
    """Import the message package ``messages`` = (module, package, where to get it), then
    :func:`run_node`; a missing package is one line on stderr and exit status 2."""
    try:
        module = import_messages(*messages)
    except MissingMessages as exc:
        print(f'{name}: error: {exc}', file=sys.stderr)
        return 2
    return run_node(lambda: make_node(module), name, args, fatal=(SwingfreeError,))
