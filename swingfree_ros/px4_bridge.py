"""``px4_bridge``: our ``setpoint`` stream as PX4 offboard input over the uXRCE-DDS agent.

Publishes ``px4_msgs/TrajectorySetpoint`` on ``<fmu_prefix>/trajectory_setpoint`` (NED,
microseconds, position control with velocity and acceleration feed-forward) for every
setpoint, and ``px4_msgs/OffboardControlMode`` on ``<fmu_prefix>/offboard_control_mode`` at
``offboard_rate_hz``, also between plans (the planner streams its hold). When the planner's
stream stops, the bridge holds the last position for ``hold_after_loss`` and then goes quiet,
so PX4 leaves offboard after ``COM_OF_LOSS_T`` and flies its ``COM_OBL_RC_ACT`` failsafe.
Conversions: :mod:`swingfree_core.bridges.px4`.
"""

from __future__ import annotations

import math
import sys

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from swingfree_core.bridges.parameters import PX4_BRIDGE_PARAMETERS
from swingfree_core.bridges.px4 import offboard_control_mode, trajectory_setpoint

from .bridge_node import SetpointBridge, run_bridge

__all__ = ['Px4Bridge', 'main']

PARAMETERS = PX4_BRIDGE_PARAMETERS
MESSAGES = ('px4_msgs.msg', 'px4_msgs',
            'https://github.com/PX4/px4_msgs (the branch of your PX4 release)')
# The profile of PX4's own ROS 2 offboard examples for /fmu/in topics.
PX4_QOS = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     history=HistoryPolicy.KEEP_LAST, depth=1)


class Px4Bridge(SetpointBridge):
    """The ``swingfree_px4_bridge`` node; ``msgs`` is the imported ``px4_msgs.msg``."""

    def __init__(self, msgs, **kwargs) -> None:
        self.msgs = msgs
        super().__init__('swingfree_px4_bridge', PARAMETERS, **kwargs)
        prefix = self.p['fmu_prefix'].rstrip('/')
        self.yaw = math.radians(self.p['yaw_deg'])  # NaN stays NaN: yaw not controlled
        self.setpoint_pub = self.create_publisher(msgs.TrajectorySetpoint,
                                                  f'{prefix}/trajectory_setpoint', PX4_QOS)
        self.mode_pub = self.create_publisher(msgs.OffboardControlMode,
                                              f'{prefix}/offboard_control_mode', PX4_QOS)
        self.get_logger().info(f'PX4 bridge: setpoint -> {self.setpoint_pub.topic_name}, '
                               f'keep-alive {self.p["offboard_rate_hz"]:g} Hz on '
                               f'{self.mode_pub.topic_name}')
        self.start()

    def keepalive_period(self, p: dict) -> float:
        return 1.0 / p['offboard_rate_hz']

    def send(self, position, velocity, acceleration, now: float) -> None:
        sp = trajectory_setpoint(position, velocity, acceleration, now, self.yaw)
        self.setpoint_pub.publish(self.msgs.TrajectorySetpoint(
            timestamp=sp.timestamp, position=sp.position, velocity=sp.velocity,
            acceleration=sp.acceleration, jerk=sp.jerk, yaw=sp.yaw, yawspeed=sp.yawspeed))

    def send_keepalive(self, now: float) -> None:
        self.mode_pub.publish(self.msgs.OffboardControlMode(**offboard_control_mode(now)))


def main(args: list[str] | None = None) -> int:
    return run_bridge(Px4Bridge, 'px4_bridge', MESSAGES, args)


if __name__ == '__main__':
    sys.exit(main())
