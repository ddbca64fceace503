"""CDR layout of geometry_msgs/PoseStamped: what the real-time node decodes per pose, and what
the log reader decodes a million at a time. Pure ``struct`` and numpy, no MCAP.

Layout after the 4-byte encapsulation header: int32 sec, uint32 nanosec, uint32 length and
the frame id with its NUL, padding to a multiple of 8 (counted from after the header), then
the pose's seven float64 (position x, y, z, orientation x, y, z, w).
"""

from __future__ import annotations

import struct

import numpy as np

__all__ = ['position_offset', 'decode_pose_stamped', 'pose_array']


def position_offset(frame_id_length: int) -> int:
    """Byte offset of the position in a PoseStamped whose frame id string (with its NUL) has
    ``frame_id_length`` bytes."""
    return 4 + -(-(12 + frame_id_length) // 8) * 8


def decode_pose_stamped(data: bytes) -> tuple[float, tuple[float, float, float], str]:
    """(stamp [s], position [m], frame id) of one CDR-serialized geometry_msgs/PoseStamped.

    Raises ValueError on a message too short for its layout (see the module docstring).
    """
    order = '<' if data[1] == 1 else '>'
    sec, nsec, strlen = struct.unpack_from(order + 'iII', data, 4)
    start = position_offset(strlen)
    if strlen == 0 or start + 24 > len(data):
        raise ValueError('not a PoseStamped: too short for its frame id')
    frame = data[16:16 + strlen - 1].decode('utf-8', 'replace')
    x, y, z = struct.unpack_from(order + 'ddd', data, start)
    return sec + 1e-9 * nsec, (x, y, z), frame


def pose_array(messages: list[bytes]) -> np.ndarray | None:
    """(n, 4) stamp and position of PoseStamped CDR messages that share one layout (the same
    frame id length), decoded in one go; None if they do not (then the generic decoder runs).
    """
    if not messages or len({len(m) for m in messages}) != 1:
        return None
    buf = np.frombuffer(b''.join(messages), dtype=np.uint8).reshape(len(messages), -1)
    if np.any(buf[:, 1] != 1):  # not little-endian plain CDR
        return None
    strlen = buf[:, 12:16].copy().view('<u4')[:, 0]
    if np.any(strlen != strlen[0]):
        return None
    start = position_offset(int(strlen[0]))
    if start + 24 > buf.shape[1]:
        return None
    sec = buf[:, 4:8].copy().view('<i4')[:, 0]
    nsec = buf[:, 8:12].copy().view('<u4')[:, 0]
    xyz = buf[:, start:start + 24].copy().view('<f8')
    return np.column_stack([sec + 1e-9 * nsec, xyz])
