"""``crazyflie_bridge``: our ``setpoint`` stream as Crazyswarm2 full-state setpoints.

Publishes ``crazyflie_interfaces/FullState`` on ``/<crazyflie>/cmd_full_state`` for every
setpoint (the planner streams at 50 Hz, within Crazyswarm2's 30-100 Hz, also between plans).
When the planner's stream stops, the bridge holds the last position for ``hold_after_loss``
(the firmware would level the vehicle after 500 ms without setpoints), then calls
``/<crazyflie>/notify_setpoints_stop`` so the high-level commander (land, go_to) takes over;
it calls it too when the bridge stops. Conversions: :mod:`swingfree_core.bridges.crazyflie`.
"""

from __future__ import annotations

import math
import sys

import rclpy

from swingfree_core.bridges.crazyflie import FullStateFields, full_state
from swingfree_core.bridges.parameters import CRAZYFLIE_BRIDGE_PARAMETERS
from swingfree_core.bridges.relay import FORWARDING, HOLDING

from .bridge_node import SetpointBridge, import_messages, run_bridge
from .conversions import seconds_to_stamp

__all__ = ['CrazyflieBridge', 'full_state_message', 'main']

PARAMETERS = CRAZYFLIE_BRIDGE_PARAMETERS
WHERE = 'https://github.com/IMRCLab/crazyswarm2 (its crazyflie_interfaces package)'
MESSAGES = ('crazyflie_interfaces.msg', 'crazyflie_interfaces', WHERE)


def full_state_message(message_class, fs: FullStateFields, frame_id: str):
    """A ``crazyflie_interfaces/FullState`` of ``message_class`` holding ``fs``."""
    msg = message_class()
    msg.header.stamp = seconds_to_stamp(fs.stamp)
    msg.header.frame_id = frame_id
    pose, twist = msg.pose, msg.twist
    pose.position.x, pose.position.y, pose.position.z = fs.position
    o = pose.orientation
    o.x, o.y, o.z, o.w = fs.orientation
    twist.linear.x, twist.linear.y, twist.linear.z = fs.velocity
    twist.angular.x, twist.angular.y, twist.angular.z = fs.angular_velocity
    msg.acc.x, msg.acc.y, msg.acc.z = fs.acceleration
    return msg


class CrazyflieBridge(SetpointBridge):
    """The ``swingfree_crazyflie_bridge`` node; ``msgs`` is ``crazyflie_interfaces.msg``."""

    def __init__(self, msgs, **kwargs) -> None:
        self.msgs = msgs
        srvs = import_messages('crazyflie_interfaces.srv', 'crazyflie_interfaces', WHERE)
        super().__init__('swingfree_crazyflie_bridge', PARAMETERS, **kwargs)
        name = self.p['crazyflie'].strip('/')
        self.yaw = math.radians(self.p['yaw_deg'])
        self.setpoint_pub = self.create_publisher(msgs.FullState, f'/{name}/cmd_full_state', 10)
        self.stop_client = self.create_client(srvs.NotifySetpointsStop,
                                              f'/{name}/notify_setpoints_stop')
        self.stop_request = srvs.NotifySetpointsStop.Request(
            group_mask=0, remain_valid_millisecs=int(self.p['remain_valid_ms']))
        self.stops_notified = 0
        self.get_logger().info(f'Crazyflie bridge: setpoint -> {self.setpoint_pub.topic_name}')
        self.start()

    def send(self, position, velocity, acceleration, now: float) -> None:
        fs = full_state(position, velocity, acceleration, now, self.yaw)
        self.setpoint_pub.publish(full_state_message(self.msgs.FullState, fs, self.frame_id))

    def status_extra(self) -> dict:
        return {'stops_notified': self.stops_notified}

    def on_stopped(self) -> None:
        self._notify_stop()

    def _notify_stop(self, answer_s: float = 0.0) -> None:
        # Called from the watchdog (nothing else to send by then) or at shutdown: waiting a
        # moment for discovery costs nothing, and a server found late is still told.
        if not self.stop_client.wait_for_service(timeout_sec=1.0):
            self.get_logger().warn(f'{self.stop_client.srv_name} is not available: the '
                                   'Crazyflie falls back on its own timeouts')
            return
        future = self.stop_client.call_async(self.stop_request)
        self.stops_notified += 1
        if answer_s > 0.0:
            # At shutdown the process can end before the request has left it; the node has
            # left the executor by then, so it is spun here until the answer comes.
            rclpy.spin_until_future_complete(self, future, timeout_sec=answer_s)
            if not future.done():
                self.get_logger().warn(f'{self.stop_client.srv_name} did not answer within '
                                       f'{answer_s:g} s of the stop')
        self.get_logger().info(f'called {self.stop_client.srv_name}: the high-level commander '
                               'takes over')

    def destroy_node(self) -> None:
        self.watchdog.stop()
        if self.relay.state in (FORWARDING, HOLDING):
            self._notify_stop(answer_s=1.0)
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run_bridge(CrazyflieBridge, 'crazyflie_bridge', MESSAGES, args)


if __name__ == '__main__':
    sys.exit(main())
