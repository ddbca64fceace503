"""Reading flight logs (MCAP, ROS 2 profile, CDR) without ROS, and repairing truncated ones.

A log is read record by record from the start, so a file whose writer was killed (no footer,
no summary, a half-written last chunk) yields everything up to the damage; ``truncated``
says so. Works on our flight logs, on a lone ``.mcap`` and on a bag directory recorded by
``ros2 bag record -s mcap`` (its ``.mcap`` files in order). Topics are matched by suffix, so
namespaced recordings (``/quad1/vehicle/pose``) read the same.

CDR is decoded by mcap-ros2-support, a pure-Python decoder driven by the schemas stored in the
file: no ROS installation or message package is imported, so replay works on any machine.
"""

from __future__ import annotations

import io
import json
import struct
from dataclasses import dataclass, field
from pathlib import Path

import lz4.frame
import numpy as np
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Metadata, Schema
from mcap.writer import CompressionType, Writer
from mcap_ros2.decoder import DecoderFactory

__all__ = ['FlightLog', 'LogError', 'read_flight_log', 'recover', 'mcap_files',
           'decode_pose_stamped']

TOPICS = ('vehicle/pose', 'load/pose', 'setpoint', 'planned_path', 'predicted_load_path',
          'status')


class LogError(ValueError):
    """A log that cannot be read at all; the message says why, in one line."""


@dataclass
class FlightLog:
    """What a log holds, as arrays (times [s], positions [m], world frame).

    ``paths`` holds every planned path as ``(stamp, times (n,), positions (n, 3))``, likewise
    ``load_paths``; ``setpoints`` has columns t, x, y, z, vx, vy, vz, ax, ay, az, tfs.
    """

    source: str
    vehicle: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    load: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    setpoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 11)))
    paths: list = field(default_factory=list)
    load_paths: list = field(default_factory=list)
    statuses: list = field(default_factory=list)
    metadata: dict = field(default_factory=dict)
    truncated: bool = False
    problems: list = field(default_factory=list)
    message_count: int = 0


def mcap_files(path: str | Path) -> list[Path]:
    """The ``.mcap`` files of a log: the file itself, or a bag directory's, in name order."""
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob('*.mcap'))
        if not files:
            raise LogError(f'{path}: no .mcap files in this directory')
        return files
    if not path.is_file():
        raise LogError(f'{path}: no such file or directory')
    return [path]


@dataclass
class _Message:
    """A message record, without the cost of mcap's record classes (logs hold millions)."""

    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: bytes


_MESSAGE_HEAD = struct.Struct('<HIQQ')
_RECORD_HEAD = struct.Struct('<BQ')


def _decompress(chunk: Chunk) -> bytes:
    if chunk.compression == 'zstd':
        return zstandard.ZstdDecompressor().decompress(chunk.data,
                                                       max_output_size=chunk.uncompressed_size)
    if chunk.compression == 'lz4':
        return lz4.frame.decompress(chunk.data)
    if chunk.compression == '':
        return chunk.data
    raise LogError(f'unknown chunk compression {chunk.compression!r}')


_RECORD_TYPES = {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel, Opcode.METADATA: Metadata,
                 Opcode.CHUNK: Chunk}


def _parse(view: memoryview, out: list, top_level: bool = True) -> str | None:
    """Append the records of ``view`` (a data section or a chunk's content) to ``out``.

    Messages become :class:`_Message`; chunks are opened in place; indexes and statistics are
    skipped (they can be rebuilt). Returns None at the data section's end, else why it
    stopped early.
    """
    pos, end = 0, len(view)
    while pos < end:
        if pos + 9 > end:
            return f'a record header is cut off at byte {pos}'
        opcode, length = _RECORD_HEAD.unpack_from(view, pos)
        body = pos + 9
        if body + length > end:
            return f'record of type {opcode} at byte {pos} is cut off'
        if opcode == Opcode.MESSAGE:
            out.append(_Message(*_MESSAGE_HEAD.unpack_from(view, body),
                                view[body + 22:body + length].tobytes()))
        elif opcode in _RECORD_TYPES:
            record = _RECORD_TYPES[opcode].read(
                ReadDataStream(io.BytesIO(view[body:body + length])))
            if opcode == Opcode.CHUNK:
                reason = _parse(memoryview(_decompress(record)), out, top_level=False)
                if reason:
                    return f'damaged chunk: {reason}'
            else:
                out.append(record)
        elif opcode in (Opcode.DATA_END, Opcode.FOOTER):
            return None
        pos = body + length
    return 'the file ends before its footer' if top_level else None


def _records(path: Path, problems: list) -> tuple[list, bool]:
    """All records of one file in order; True if the file ended before its footer."""
    data = path.read_bytes()
    if data[1:5] != b'MCAP':
        raise LogError(f'{path}: not an MCAP file')
    records: list = []
    try:
        reason = _parse(memoryview(data)[8:], records)
    except Exception as exc:  # noqa: BLE001 - a damaged tail fails in many ways
        # (struct, zstd, lz4 errors); whatever it is, everything before it is good.
        reason = f'{type(exc).__name__}: {exc}'
    if reason:
        problems.append(f'{path.name}: truncated after {len(records)} records ({reason})')
        return records, True
    return records, False


def _stamp(header) -> float:
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def _topic_key(topic: str) -> str | None:
    for key in TOPICS:
        if topic == key or topic.endswith('/' + key):
            return key
    return None


def read_flight_log(path: str | Path, setpoints: bool = True) -> FlightLog:
    """Read a log (see the module docstring); raises :class:`LogError` if nothing is readable.

    ``setpoints=False`` skips decoding the setpoint stream (the replay does not need it).
    """
    log = FlightLog(source=str(path))
    wanted = TOPICS if setpoints else tuple(t for t in TOPICS if t != 'setpoint')
    raw: dict[str, list[tuple[str, Schema, list]]] = {key: [] for key in TOPICS}
    for file in mcap_files(path):
        records, truncated = _records(file, log.problems)
        log.truncated |= truncated
        schemas, channels, data = {}, {}, {}
        for record in records:
            if isinstance(record, _Message):
                data.setdefault(record.channel_id, []).append(record.data)
            elif isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Metadata) and record.name == 'swingfree':
                log.metadata.update({k: _json_or_text(v) for k, v in record.metadata.items()})
        for cid, messages in data.items():
            channel = channels.get(cid)
            key = _topic_key(channel.topic) if channel else None
            if key in wanted and channel.schema_id in schemas:
                raw[key].append((channel.message_encoding, schemas[channel.schema_id],
                                 messages))
                log.message_count += len(messages)
    rows = {key: [] for key in TOPICS}
    factory = DecoderFactory()
    for key, groups in raw.items():
        for encoding, schema, messages in groups:
            if key.endswith('pose') and schema.name == 'geometry_msgs/msg/PoseStamped':
                fast = _pose_array(messages)
                if fast is not None:
                    rows[key].append(fast)
                    continue
            decode = factory.decoder_for(encoding, schema)
            rows[key].extend(decode(m) for m in messages)
    _fill(log, rows)
    return log


def decode_pose_stamped(data: bytes) -> tuple[float, tuple[float, float, float], str]:
    """(stamp [s], position [m], frame id) of one CDR-serialized geometry_msgs/PoseStamped.

    Layout after the 4-byte encapsulation header: int32 sec, uint32 nanosec, uint32 length and
    the frame id with its NUL, padding to a multiple of 8 (counted from after the header), then
    the position's three float64. Raises ValueError on a message too short for its layout.
    """
    order = '<' if data[1] == 1 else '>'
    sec, nsec, strlen = struct.unpack_from(order + 'iII', data, 4)
    start = 4 + -(-(12 + strlen) // 8) * 8
    if strlen == 0 or start + 24 > len(data):
        raise ValueError('not a PoseStamped: too short for its frame id')
    frame = data[16:16 + strlen - 1].decode('utf-8', 'replace')
    x, y, z = struct.unpack_from(order + 'ddd', data, start)
    return sec + 1e-9 * nsec, (x, y, z), frame


def _pose_array(messages: list[bytes]) -> np.ndarray | None:
    """(n, 4) stamp and position of PoseStamped CDR messages that share one layout (the same
    frame id length), decoded in one go; None if they do not (then the generic decoder runs).

    Layout after the 4-byte encapsulation header (little-endian CDR): int32 sec, uint32
    nanosec, uint32 string length, the frame id with its NUL, padding to 8, 7 float64.
    """
    if not messages or len({len(m) for m in messages}) != 1:
        return None
    buf = np.frombuffer(b''.join(messages), dtype=np.uint8).reshape(len(messages), -1)
    if np.any(buf[:, 1] != 1):  # not little-endian plain CDR
        return None
    strlen = buf[:, 12:16].copy().view('<u4')[:, 0]
    if np.any(strlen != strlen[0]):
        return None
    start = 4 + -(-(12 + int(strlen[0])) // 8) * 8
    if start + 24 > buf.shape[1]:
        return None
    sec = buf[:, 4:8].copy().view('<i4')[:, 0]
    nsec = buf[:, 8:12].copy().view('<u4')[:, 0]
    xyz = buf[:, start:start + 24].copy().view('<f8')
    return np.column_stack([sec + 1e-9 * nsec, xyz])


def _json_or_text(value: str):
    try:
        return json.loads(value)
    except (TypeError, ValueError):
        return value


def _fill(log: FlightLog, rows: dict) -> None:
    def poses(items):
        parts = [item for item in items if isinstance(item, np.ndarray)]
        decoded = [(_stamp(m.header), m.pose.position.x, m.pose.position.y, m.pose.position.z)
                   for m in items if not isinstance(m, np.ndarray)]
        arr = np.concatenate(parts + [np.array(decoded, float).reshape(-1, 4)])
        return arr[np.argsort(arr[:, 0], kind='stable')] if len(arr) else arr

    log.vehicle = poses(rows['vehicle/pose'])
    log.load = poses(rows['load/pose'])
    sp = []
    for m in rows['setpoint']:
        if not m.points:
            continue
        p = m.points[0]
        t, v, a = p.transforms[0].translation, p.velocities, p.accelerations
        vel = (v[0].linear.x, v[0].linear.y, v[0].linear.z) if v else (0.0, 0.0, 0.0)
        acc = (a[0].linear.x, a[0].linear.y, a[0].linear.z) if a else (0.0, 0.0, 0.0)
        tfs = p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec
        sp.append((_stamp(m.header), t.x, t.y, t.z, *vel, *acc, tfs))
    log.setpoints = np.array(sp, float).reshape(-1, 11)
    for key, target in (('planned_path', log.paths), ('predicted_load_path', log.load_paths)):
        for m in rows[key]:
            if not m.poses:
                continue
            target.append((_stamp(m.header), np.array([_stamp(p.header) for p in m.poses]),
                           np.array([(p.pose.position.x, p.pose.position.y, p.pose.position.z)
                                     for p in m.poses])))
    for m in rows['status']:
        try:
            log.statuses.append(json.loads(m.data))
        except ValueError:
            log.problems.append(f'unreadable status: {m.data[:60]!r}')
    for key, present in (('vehicle/pose', len(log.vehicle)), ('load/pose', len(log.load)),
                         ('planned_path', len(log.paths))):
        if not present:
            log.problems.append(f'no {key} messages')


def recover(source: str | Path, out: str | Path) -> dict:
    """Rewrite a (possibly truncated) MCAP as a valid, indexed one; returns counts.

    Everything that reached the disk up to the damage is kept: schemas, channels, messages and
    metadata. ``out`` must not exist.
    """
    problems: list[str] = []
    records, truncated = _records(Path(source), problems)
    if not records:
        raise LogError(f'{source}: nothing readable')
    schema_ids, channel_ids = {}, {}
    messages = 0
    with open(out, 'xb') as fh:
        writer = Writer(fh, compression=CompressionType.ZSTD)
        writer.start(profile='ros2', library='swingfree recover')
        for record in records:
            if isinstance(record, Schema) and record.id not in schema_ids:
                schema_ids[record.id] = writer.register_schema(record.name, record.encoding,
                                                               record.data)
            elif isinstance(record, Channel) and record.id not in channel_ids:
                channel_ids[record.id] = writer.register_channel(
                    record.topic, record.message_encoding, schema_ids.get(record.schema_id, 0),
                    dict(record.metadata))
            elif isinstance(record, _Message) and record.channel_id in channel_ids:
                writer.add_message(channel_ids[record.channel_id], record.log_time,
                                   record.data, record.publish_time, record.sequence)
                messages += 1
            elif isinstance(record, Metadata):
                writer.add_metadata(record.name, dict(record.metadata))
        writer.finish()
    return {'source': str(source), 'out': str(out), 'truncated': truncated,
            'messages': messages, 'channels': len(channel_ids), 'problems': problems}
