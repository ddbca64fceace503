"""Messages to numpy and back: the only place where swingfree_ros touches message fields."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import PoseStamped, Transform, Twist
from nav_msgs.msg import Path
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

__all__ = ['stamp_to_seconds', 'seconds_to_stamp', 'pose_position', 'make_path',
           'make_setpoint', 'setpoint_fields', 'SETPOINT_JOINT']

SETPOINT_JOINT = 'base_link'


def stamp_to_seconds(stamp: Time) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


def seconds_to_stamp(t: float) -> Time:
    sec = int(np.floor(t))
    return Time(sec=sec, nanosec=min(int(round((t - sec) * 1e9)), 999_999_999))


def _duration(t: float) -> Duration:
    sec = int(np.floor(t))
    return Duration(sec=sec, nanosec=min(int(round((t - sec) * 1e9)), 999_999_999))


def pose_position(msg: PoseStamped) -> tuple[float, np.ndarray, str]:
    """(stamp [s], position (3,) [m], frame id) of a PoseStamped."""
    p = msg.pose.position
    return stamp_to_seconds(msg.header.stamp), np.array([p.x, p.y, p.z]), msg.header.frame_id


def make_path(frame_id: str, t0: float, tau: float, positions: np.ndarray) -> Path:
    """A Path with one pose per row of ``positions`` (n, 3), stamped ``t0 + k * tau``."""
    path = Path()
    path.header.frame_id = frame_id
    path.header.stamp = seconds_to_stamp(t0)
    for k, p in enumerate(np.asarray(positions, float)):
        pose = PoseStamped()
        pose.header.frame_id = frame_id
        pose.header.stamp = seconds_to_stamp(t0 + k * tau)
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in p)
        pose.pose.orientation.w = 1.0
        path.poses.append(pose)
    return path


def make_setpoint(frame_id: str, now: float, position, velocity, acceleration,
                  time_from_start: float) -> MultiDOFJointTrajectory:
    """A MultiDOFJointTrajectory holding exactly one point, stamped ``now``."""
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = frame_id
    msg.header.stamp = seconds_to_stamp(now)
    msg.joint_names = [SETPOINT_JOINT]
    point = MultiDOFJointTrajectoryPoint()
    tf = Transform()
    tf.translation.x, tf.translation.y, tf.translation.z = (float(v) for v in position)
    tf.rotation.w = 1.0
    vel, acc = Twist(), Twist()
    vel.linear.x, vel.linear.y, vel.linear.z = (float(v) for v in velocity)
    acc.linear.x, acc.linear.y, acc.linear.z = (float(v) for v in acceleration)
    point.transforms, point.velocities, point.accelerations = [tf], [vel], [acc]
    point.time_from_start = _duration(max(time_from_start, 0.0))
    msg.points = [point]
    return msg


def setpoint_fields(msg: MultiDOFJointTrajectory):
    """(stamp [s], position, velocity, acceleration, time_from_start [s]) of a setpoint."""
    point = msg.points[0]
    t, v, a = point.transforms[0].translation, point.velocities, point.accelerations
    vel = np.array([v[0].linear.x, v[0].linear.y, v[0].linear.z]) if v else np.zeros(3)
    acc = np.array([a[0].linear.x, a[0].linear.y, a[0].linear.z]) if a else np.zeros(3)
    tfs = point.time_from_start.sec + 1e-9 * point.time_from_start.nanosec
    return (stamp_to_seconds(msg.header.stamp), np.array([t.x, t.y, t.z]), vel, acc, tfs)
