"""Reading flight logs (MCAP, ROS 2 profile, CDR) without ROS, and repairing truncated ones.

A log is read record by record from the start, so a file whose writer was killed (no footer,
no summary, a half-written last chunk) yields everything up to the damage; ``truncated``
says so. Works on our flight logs, on a lone ``.mcap`` and on a bag directory recorded by
``ros2 bag record -s mcap`` (its ``.mcap`` files in order). Topics are matched by suffix, so
namespaced recordings (``/quad1/vehicle/pose``) read the same.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from mcap_ros2.decoder import DecoderFactory

__all__ = ['FlightLog', 'LogError', 'read_flight_log', 'recover', 'mcap_files']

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


def _records(path: Path, problems: list) -> tuple[list, bool]:
    """All records of one file in order; True if the file ended before its footer."""
    records = []
    with open(path, 'rb') as fh:
        if fh.read(8)[1:5] != b'MCAP':
            raise LogError(f'{path}: not an MCAP file')
        fh.seek(0)
        try:
            for record in StreamReader(fh, skip_magic=False, emit_chunks=False).records:
                records.append(record)
        except Exception as exc:  # noqa: BLE001 - a damaged tail fails in many ways
            # (struct, zstd, lz4, CRC errors); whatever it is, everything before it is good.
            problems.append(f'{path.name}: truncated after {len(records)} records ({exc})')
            return records, True
    return records, False


def _stamp(header) -> float:
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def _topic_key(topic: str) -> str | None:
    for key in TOPICS:
        if topic == key or topic.endswith('/' + key):
            return key
    return None


def read_flight_log(path: str | Path) -> FlightLog:
    """Read a log (see the module docstring); raises :class:`LogError` if nothing is readable."""
    log = FlightLog(source=str(path))
    rows = {key: [] for key in TOPICS}
    decoders = DecoderFactory()
    for file in mcap_files(path):
        records, truncated = _records(file, log.problems)
        log.truncated |= truncated
        schemas, channels, decode = {}, {}, {}
        for record in records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Metadata) and record.name == 'swingfree':
                log.metadata.update({k: _json_or_text(v) for k, v in record.metadata.items()})
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                key = _topic_key(channel.topic) if channel else None
                if key is None:
                    continue
                if record.channel_id not in decode:
                    schema = schemas[channel.schema_id]
                    decode[record.channel_id] = decoders.decoder_for(channel.message_encoding,
                                                                     schema)
                rows[key].append(decode[record.channel_id](record.data))
                log.message_count += 1
    _fill(log, rows)
    return log


def _json_or_text(value: str):
    try:
        return json.loads(value)
    except (TypeError, ValueError):
        return value


def _fill(log: FlightLog, rows: dict) -> None:
    def poses(msgs):
        data = [(_stamp(m.header), m.pose.position.x, m.pose.position.y, m.pose.position.z)
                for m in msgs]
        arr = np.array(data, float).reshape(-1, 4)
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
            elif isinstance(record, Message) and record.channel_id in channel_ids:
                writer.add_message(channel_ids[record.channel_id], record.log_time,
                                   record.data, record.publish_time, record.sequence)
                messages += 1
            elif isinstance(record, Metadata):
                writer.add_metadata(record.name, dict(record.metadata))
        writer.finish()
    return {'source': str(source), 'out': str(out), 'truncated': truncated,
            'messages': messages, 'channels': len(channel_ids), 'problems': problems}
