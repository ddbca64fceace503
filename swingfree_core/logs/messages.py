"""Fields of the messages the nodes exchange and the logs hold, read the same way whether the
message is an rclpy object or one decoded from a log (both expose the ROS field names).

No ROS import: these functions only read attributes. Times are seconds, positions metres,
world frame ENU.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ['stamp_seconds', 'stamp_nanoseconds', 'seconds_to_sec_nanosec', 'pose_fields',
           'setpoint_fields', 'path_arrays']


def stamp_seconds(stamp) -> float:
    """Seconds of a builtin_interfaces Time or Duration (``sec`` + ``nanosec``)."""
    return stamp.sec + 1e-9 * stamp.nanosec


def stamp_nanoseconds(stamp) -> int:
    """Integer nanoseconds of a builtin_interfaces Time (exact, for use as an identifier)."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def seconds_to_sec_nanosec(t: float) -> tuple[int, int]:
    """(sec, nanosec) of ``t`` seconds, nanosec in [0, 1e9), for a Time or Duration."""
    sec = math.floor(t)
    return sec, min(int(round((t - sec) * 1e9)), 999_999_999)


def pose_fields(msg) -> tuple[float, np.ndarray, str]:
    """(stamp [s], position (3,) [m], frame id) of a geometry_msgs/PoseStamped."""
    p = msg.pose.position
    return stamp_seconds(msg.header.stamp), np.array([p.x, p.y, p.z]), msg.header.frame_id


def setpoint_fields(msg) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, float]:
    """(stamp [s], position, velocity, acceleration, time_from_start [s]) of the first point of
    a trajectory_msgs/MultiDOFJointTrajectory setpoint; a missing velocity or acceleration
    reads as zero. Raises IndexError for a message without points."""
    point = msg.points[0]
    t, v, a = point.transforms[0].translation, point.velocities, point.accelerations
    vel = np.array([v[0].linear.x, v[0].linear.y, v[0].linear.z]) if v else np.zeros(3)
    acc = np.array([a[0].linear.x, a[0].linear.y, a[0].linear.z]) if a else np.zeros(3)
    return (stamp_seconds(msg.header.stamp), np.array([t.x, t.y, t.z]), vel, acc,
            stamp_seconds(point.time_from_start))


def path_arrays(msg) -> tuple[float, np.ndarray, np.ndarray]:
    """(stamp [s], pose stamps (n,) [s], positions (n, 3) [m]) of a nav_msgs/Path."""
    return (stamp_seconds(msg.header.stamp),
            np.array([stamp_seconds(p.header.stamp) for p in msg.poses]),
            np.array([(p.pose.position.x, p.pose.position.y, p.pose.position.z)
                      for p in msg.poses]).reshape(-1, 3))
