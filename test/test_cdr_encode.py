"""The templated CDR encoders (swingfree_core.logs.cdr_encode) write exactly the bytes rclpy's
own serializer writes for the messages the nodes built before (but for the alignment bytes,
whose value CDR leaves open: rclpy leaves whatever its buffer held), whatever the frame id's
length (every alignment), the numbers (NaN, inf, huge, tiny) and the times; and rclpy reads
them back as those messages."""

import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from swingfree_core.logs.cdr import decode_pose_stamped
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
    setpoint_fields,
)

#: Frame ids of every length mod 8 and beyond, and one that is not ASCII.
FRAMES = ['', 'w', 'map', 'odom', 'world', 'quad_1', 'mocap_w', 'vicon_12', 'world_enu_frame',
          'wörld']


def numbers(rng, n: int) -> np.ndarray:
    """``n`` floats, some of them awkward."""
    values = rng.normal(0.0, 3.0, n) * 10.0 ** rng.integers(-12, 12, n)
    awkward = [0.0, -0.0, math.nan, math.inf, -math.inf, 1e308, 5e-324]
    mask = rng.random(n) < 0.2
    values[mask] = rng.choice(awkward, mask.sum())
    return values


def same_bytes(encoder, ours: bytes, theirs: bytes) -> bool:
    """Equal lengths, and equal bytes outside ``encoder.padding``; ours pad with zeros."""
    pad = {i for r in encoder.padding for i in r}
    return len(ours) == len(theirs) and all(
        (ours[i] == 0) if i in pad else (ours[i] == theirs[i]) for i in range(len(ours)))


def times(rng) -> list[float]:
    """Stamps [s]: now-like, zero, a nanosecond before a whole second, large, random."""
    return [1.8e9 + rng.random(), 0.0, 41.999999999, 2.1e9, float(rng.uniform(0, 1e6))]


@pytest.mark.parametrize('frame', FRAMES)
def test_the_setpoint_is_the_bytes_of_make_setpoint(frame):
    rng = np.random.default_rng(len(frame))
    encoder = SetpointEncoder(frame, SETPOINT_JOINT)
    for stamp in times(rng):
        for _ in range(20):
            p, v, a = numbers(rng, 3), numbers(rng, 3), numbers(rng, 3)
            tfs = float(rng.choice([0.0, -1.0, 3.21, 1e5, rng.uniform(0, 20)]))
            expected = serialize_message(make_setpoint(frame, stamp, p, v, a, tfs))
            assert same_bytes(encoder, encoder.encode(stamp, p, v, a, tfs), expected), frame
    msg = deserialize_message(encoder.encode(12.5, (1, 2, 3), (4, 5, 6), (7, 8, 9), 2.25),
                              MultiDOFJointTrajectory)
    assert msg.header.frame_id == frame and list(msg.joint_names) == [SETPOINT_JOINT]
    stamp, position, velocity, acceleration, tfs = setpoint_fields(msg)
    assert (stamp, tfs) == (12.5, 2.25)
    assert position.tolist() == [1, 2, 3] and acceleration.tolist() == [7, 8, 9]
    assert velocity.tolist() == [4, 5, 6] and msg.points[0].transforms[0].rotation.w == 1.0


@pytest.mark.parametrize('frame', FRAMES)
def test_the_swing_estimate_is_the_bytes_of_make_swing_estimate(frame):
    rng = np.random.default_rng(100 + len(frame))
    encoder = SwingEstimateEncoder(frame)
    for stamp in times(rng):
        for _ in range(20):
            swing = numbers(rng, 4)
            expected = serialize_message(make_swing_estimate(frame, stamp, swing))
            assert same_bytes(encoder, encoder.encode(stamp, swing), expected), (frame, swing)
    msg = deserialize_message(encoder.encode(3.5, (0.1, -0.2, 0.3, -0.4)), JointState)
    assert (msg.header.frame_id, list(msg.name)) == (frame, ['phi', 'theta'])
    assert list(msg.position) == [0.1, -0.2] and list(msg.velocity) == [0.3, -0.4]
    assert all(math.isnan(e) for e in msg.effort) and len(msg.effort) == 2


@pytest.mark.parametrize('frame', FRAMES)
def test_the_pose_is_the_bytes_of_a_pose_stamped_and_decodes_as_one(frame):
    rng = np.random.default_rng(200 + len(frame))
    encoder = PoseStampedEncoder(frame)
    for stamp in times(rng):
        for _ in range(20):
            position, orientation = numbers(rng, 3), numbers(rng, 4)
            expected = serialize_message(make_pose_stamped(frame, stamp, position, orientation))
            assert same_bytes(encoder, encoder.encode(stamp, position, orientation), expected)
            identity = serialize_message(make_pose_stamped(frame, stamp, position))
            assert same_bytes(encoder, encoder.encode(stamp, position), identity)
    # the planner's own decoder reads it back
    t, position, got = decode_pose_stamped(encoder.encode(7.25, (0.5, -1.0, 2.0)))
    assert (t, position, got) == (7.25, (0.5, -1.0, 2.0), frame)


def test_an_encoder_hands_out_a_new_message_each_time():
    encoder = SetpointEncoder('world', SETPOINT_JOINT)
    first = encoder.encode(1.0, (1, 1, 1), (0, 0, 0), (0, 0, 0), 0.0)
    second = encoder.encode(2.0, (2, 2, 2), (0, 0, 0), (0, 0, 0), 0.0)
    assert first != second and first == encoder.encode(1.0, (1, 1, 1), (0, 0, 0), (0, 0, 0),
                                                       0.0)
