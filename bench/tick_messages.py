"""What the nodes pay per message they send at their tick rates, the rclpy way against CDR
bytes from a layout made once (``swingfree_core/logs/cdr_encode.py``), side by side.

Per message, medians and 99th percentiles in microseconds over --n of each, the kinds
interleaved so that the machine's noise falls on all alike, on real rclpy publishers (Fast
DDS, no subscriber):

* ``setpoint``: the planner's each tick. Before: ``make_setpoint``, ``publish`` (rclpy
  serializes) and ``serialize_message`` for the flight log. Now: ``SetpointEncoder.encode``
  and ``publish`` of the bytes, which the log takes as they are;
* ``swing_estimate``: the same for the JointState the closed loop sends each tick;
* ``pose_pair``: the simulated vehicle's vehicle and load PoseStamped, each mocap frame
  (no log there).

    python bench/tick_messages.py [--n 20000]
"""

import argparse
import json
import os

import rclpy
from geometry_msgs.msg import PoseStamped
from interleaved import time_interleaved
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from swingfree_core.logs.cdr_encode import (
    PoseStampedEncoder,
    SetpointEncoder,
    SwingEstimateEncoder,
)
from swingfree_ros.conversions import (
    SETPOINT_JOINT,
    make_pose_stamped,
    make_setpoint,
    make_swing_estimate,
)


def measure(n: int) -> dict:
    node = rclpy.create_node('bench_tick_messages')
    setpoints = node.create_publisher(MultiDOFJointTrajectory, 'setpoint', 10)
    estimates = node.create_publisher(JointState, 'swing/estimate', 10)
    poses = node.create_publisher(PoseStamped, 'vehicle/pose', 10)
    setpoint_cdr, estimate_cdr = SetpointEncoder('world', SETPOINT_JOINT), \
        SwingEstimateEncoder('world')
    pose_cdr = PoseStampedEncoder('world')
    attitude = (0.0, 0.0, 0.0, 1.0)

    def setpoint_before(p, v, a, t):
        msg = make_setpoint('world', t, p, v, a, 1.0)
        setpoints.publish(msg)
        serialize_message(msg)

    def setpoint_now(p, v, a, t):
        setpoints.publish(setpoint_cdr.encode(t, p, v, a, 1.0))

    def swing_estimate_before(p, v, a, t):
        msg = make_swing_estimate('world', t, (p[0], p[1], v[0], v[1]))
        estimates.publish(msg)
        serialize_message(msg)

    def swing_estimate_now(p, v, a, t):
        estimates.publish(estimate_cdr.encode(t, (p[0], p[1], v[0], v[1])))

    def pose_pair_before(p, v, a, t):
        poses.publish(make_pose_stamped('world', t, p, attitude))
        poses.publish(make_pose_stamped('world', t, v))

    def pose_pair_now(p, v, a, t):
        poses.publish(pose_cdr.encode(t, p, attitude))
        poses.publish(pose_cdr.encode(t, v))

    out = time_interleaved({f.__name__: f for f in (
        setpoint_before, setpoint_now, swing_estimate_before, swing_estimate_now,
        pose_pair_before, pose_pair_now)}, n, t0=1.8e9)
    node.destroy_node()
    for kind in ('setpoint', 'swing_estimate', 'pose_pair'):
        out[f'{kind}_now_over_before'] = round(
            out[f'{kind}_now']['p50_us'] / out[f'{kind}_before']['p50_us'], 3)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--n', type=int, default=20000)
    args = ap.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    rclpy.init()
    try:
        print(json.dumps(measure(args.n), indent=1))
    finally:
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
