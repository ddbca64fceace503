"""Messages to numpy and back: the only place where swingfree_ros builds message fields.

Reading a message's fields is :mod:`swingfree_core.logs.messages`, shared with the log reader,
so a setpoint or a stamp is decoded the same way live and in replay. What the nodes send at
their tick rates goes out as CDR bytes from :mod:`swingfree_core.logs.cdr_encode`
(:class:`EncodedPublisher`); the ``make_*`` builders are the messages those bytes are.
"""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import PoseStamped, Transform, Twist
from nav_msgs.msg import Path
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from swingfree_core.logs.messages import (
    pose_fields,
    seconds_to_sec_nanosec,
    setpoint_fields,
    stamp_seconds,
)

__all__ = ['stamp_seconds', 'seconds_to_stamp', 'pose_position', 'make_path', 'make_pose_stamped',
           'make_setpoint', 'setpoint_fields', 'SETPOINT_JOINT', 'EncodedPublisher']

SETPOINT_JOINT = 'base_link'


class EncodedPublisher:
    """A publisher on ``node`` of ``msg_type`` messages (depth 10) that sends what an encoder
    of :mod:`swingfree_core.logs.cdr_encode` writes: the bytes are published as they are
    (rclpy then has nothing to build or serialize) and, with a ``recorder``, written to the
    flight log as sent, stamped with the message's own stamp."""

    def __init__(self, node, msg_type, topic: str, encoder, recorder=None) -> None:
        self.publisher = node.create_publisher(msg_type, topic, 10)
        self.encoder, self.recorder = encoder, recorder
        self.topic = self.publisher.topic_name  # resolved, as the log names it

    def send(self, stamp: float, *fields) -> bytes:
        """Encode ``stamp`` [s] and ``fields`` (the encoder's), publish, log; the bytes."""
        data = self.encoder.encode(stamp, *fields)
        self.publisher.publish(data)
        if self.recorder is not None:
            self.recorder.write_serialized(self.topic, self.encoder.type_name, data, stamp)
        return data


def seconds_to_stamp(t: float) -> Time:
    sec, nanosec = seconds_to_sec_nanosec(t)
    return Time(sec=sec, nanosec=nanosec)


def _duration(t: float) -> Duration:
    sec, nanosec = seconds_to_sec_nanosec(t)
    return Duration(sec=sec, nanosec=nanosec)


def pose_position(msg: PoseStamped) -> tuple[float, np.ndarray, str]:
    """(stamp [s], position (3,) [m], frame id) of a PoseStamped."""
    return pose_fields(msg)


def make_path(frame_id: str, t0: float, tau: float, positions: np.ndarray) -> Path:
    """A Path with one pose per row of ``positions`` (n, 3), stamped ``t0 + k * tau``."""
    path = Path()
    path.header.frame_id = frame_id
    path.header.stamp = seconds_to_stamp(t0)
    path.poses = [make_pose_stamped(frame_id, t0 + k * tau, p)
                  for k, p in enumerate(np.asarray(positions, float))]
    return path


def make_pose_stamped(frame_id: str, stamp: float, position, orientation=None) -> PoseStamped:
    """A PoseStamped at ``position`` (3,) [m] with ``orientation`` (x, y, z, w) (None: the
    identity), stamped ``stamp`` [s]."""
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = seconds_to_stamp(stamp)
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in position)
    o = msg.pose.orientation
    if orientation is None:
        o.w = 1.0
    else:
        o.x, o.y, o.z, o.w = (float(c) for c in orientation)
    return msg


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


def make_swing_estimate(frame_id: str, now: float, swing) -> JointState:
    """The swing (phi, theta, phi_dot, theta_dot) [rad, rad/s] as a JointState stamped
    ``now``: names phi and theta, angles in ``position``, rates in ``velocity``."""
    msg = JointState()
    msg.header.stamp = seconds_to_stamp(now)
    msg.header.frame_id = frame_id
    msg.name = ['phi', 'theta']
    msg.position = [float(swing[0]), float(swing[1])]
    msg.velocity = [float(swing[2]), float(swing[3])]
    # Unknown, so NaN: an empty last array is valid CDR, but rosbags refuses it.
    msg.effort = [math.nan, math.nan]
    return msg
