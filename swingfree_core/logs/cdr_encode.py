"""CDR bytes of the messages the nodes send at their tick rates, written by patching numbers
into a layout built once. Pure ``struct``, no ROS.

Why: once its strings (the frame id, the joint names) are fixed, a message's CDR layout is
fixed too, so sending one is a few ``struct.pack_into`` calls on a copy of the template.
Building the planner's setpoint as an rclpy message took about 100 us, publishing it 72 us
(rclpy serializes it) and serializing it again for the flight log 70 us; publishing bytes
takes 8 us and the log takes the same bytes (``docs/benchmarks.md``).

Layout: little-endian plain CDR (XCDR1), the 4-byte encapsulation header ``00 01 00 00``,
then each field aligned to its size counted from after that header; a string is a uint32
length (with its NUL), its bytes and the NUL; a sequence a uint32 count, then its items.
The alignment bytes are zeros here (rclpy's serializer leaves whatever was in its buffer;
no reader looks at them). The byte-for-byte agreement with rclpy's own serializer but for
those, and rclpy's reading of these bytes, are ``test/test_cdr_encode.py``.
"""

from __future__ import annotations

import math
import struct

from .messages import seconds_to_sec_nanosec

__all__ = ['PoseStampedEncoder', 'SetpointEncoder', 'SwingEstimateEncoder']


class _Layout:
    """Builds a template: fields appended in order, each at its aligned offset, and
    remembers where the ones named are."""

    def __init__(self) -> None:
        self.data = bytearray(b'\x00\x01\x00\x00')
        self.offsets: dict[str, int] = {}
        self.padding: list[range] = []  # the alignment bytes, whose value CDR leaves open

    def _align(self, size: int) -> None:
        pad = -(len(self.data) - 4) % size
        if pad:
            self.padding.append(range(len(self.data), len(self.data) + pad))
        self.data += bytes(pad)

    def _put(self, fmt: str, size: int, values, name: str | None) -> None:
        self._align(size)
        if name is not None:
            self.offsets[name] = len(self.data)
        self.data += struct.pack('<' + fmt, *values)

    def uint32(self, value: int) -> None:
        self._put('I', 4, (value,), None)

    def time(self, name: str) -> None:
        """A builtin_interfaces Time or Duration: int32 sec, uint32 nanosec."""
        self._put('iI', 4, (0, 0), name)

    def doubles(self, values, name: str | None = None) -> None:
        self._put(f'{len(values)}d', 8, values, name)

    def string(self, text: str) -> None:
        raw = text.encode('utf-8') + b'\x00'
        self.uint32(len(raw))
        self.data += raw

    def header(self, frame_id: str) -> None:
        """A std_msgs Header: its stamp is the field ``stamp``."""
        self.time('stamp')
        self.string(frame_id)


def _pack_time(data: bytearray, offset: int, seconds: float) -> None:
    struct.pack_into('<iI', data, offset, *seconds_to_sec_nanosec(seconds))


class PoseStampedEncoder:
    """geometry_msgs/PoseStamped in ``frame_id``."""

    type_name = 'geometry_msgs/msg/PoseStamped'

    def __init__(self, frame_id: str) -> None:
        layout = _Layout()
        layout.header(frame_id)
        layout.doubles((0.0, 0.0, 0.0), 'position')
        layout.doubles((0.0, 0.0, 0.0, 1.0), 'orientation')
        self._template, self._at, self.padding = bytes(layout.data), layout.offsets, \
            tuple(layout.padding)

    def encode(self, stamp: float, position, orientation=None) -> bytes:
        """``stamp`` [s], ``position`` (3,) [m], ``orientation`` (x, y, z, w) (None: the
        identity)."""
        data = bytearray(self._template)
        _pack_time(data, self._at['stamp'], stamp)
        struct.pack_into('<3d', data, self._at['position'], *map(float, position))
        if orientation is not None:
            struct.pack_into('<4d', data, self._at['orientation'], *map(float, orientation))
        return bytes(data)


class SetpointEncoder:
    """trajectory_msgs/MultiDOFJointTrajectory in ``frame_id`` holding exactly one point of
    the joint ``joint``: its transform (translation, identity rotation), velocity and
    acceleration (linear parts; angular zero) and time from start, as
    ``swingfree_ros.conversions.make_setpoint`` builds it."""

    type_name = 'trajectory_msgs/msg/MultiDOFJointTrajectory'

    def __init__(self, frame_id: str, joint: str) -> None:
        layout = _Layout()
        layout.header(frame_id)
        layout.uint32(1)  # joint_names
        layout.string(joint)
        layout.uint32(1)  # points
        layout.uint32(1)  # transforms
        layout.doubles((0.0, 0.0, 0.0), 'position')
        layout.doubles((0.0, 0.0, 0.0, 1.0))
        layout.uint32(1)  # velocities
        layout.doubles((0.0,) * 6, 'velocity')
        layout.uint32(1)  # accelerations
        layout.doubles((0.0,) * 6, 'acceleration')
        layout.time('time_from_start')
        self._template, self._at, self.padding = bytes(layout.data), layout.offsets, \
            tuple(layout.padding)

    def encode(self, stamp: float, position, velocity, acceleration,
               time_from_start: float) -> bytes:
        """``stamp`` [s]; ``position`` [m], ``velocity`` [m/s], ``acceleration`` [m/s^2],
        each (3,); ``time_from_start`` [s] (negative counts as 0)."""
        data = bytearray(self._template)
        at = self._at
        _pack_time(data, at['stamp'], stamp)
        struct.pack_into('<3d', data, at['position'], *map(float, position))
        struct.pack_into('<3d', data, at['velocity'], *map(float, velocity))
        struct.pack_into('<3d', data, at['acceleration'], *map(float, acceleration))
        _pack_time(data, at['time_from_start'], max(time_from_start, 0.0))
        return bytes(data)


class SwingEstimateEncoder:
    """sensor_msgs/JointState in ``frame_id``: names phi and theta, the swing angles [rad]
    in ``position``, their rates [rad/s] in ``velocity``, ``effort`` NaN (unknown), as
    ``swingfree_ros.conversions.make_swing_estimate`` builds it."""

    type_name = 'sensor_msgs/msg/JointState'

    def __init__(self, frame_id: str) -> None:
        layout = _Layout()
        layout.header(frame_id)
        layout.uint32(2)
        layout.string('phi')
        layout.string('theta')
        layout.uint32(2)
        layout.doubles((0.0, 0.0), 'position')
        layout.uint32(2)
        layout.doubles((0.0, 0.0), 'velocity')
        layout.uint32(2)
        layout.doubles((math.nan, math.nan))
        self._template, self._at, self.padding = bytes(layout.data), layout.offsets, \
            tuple(layout.padding)

    def encode(self, stamp: float, swing) -> bytes:
        """``stamp`` [s]; ``swing`` (phi, theta, phi_dot, theta_dot) [rad, rad/s]."""
        data = bytearray(self._template)
        _pack_time(data, self._at['stamp'], stamp)
        struct.pack_into('<2d', data, self._at['position'], float(swing[0]), float(swing[1]))
        struct.pack_into('<2d', data, self._at['velocity'], float(swing[2]), float(swing[3]))
        return bytes(data)
