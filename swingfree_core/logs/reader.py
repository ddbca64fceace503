"""Reading flight logs (MCAP, ROS 2 profile, CDR) without ROS.

A log is read record by record from the start (:mod:`.records`), so a file whose writer was
killed (no footer, no summary, a half-written last chunk) yields everything up to the damage;
``truncated`` says so. Works on our flight logs, on a lone ``.mcap`` and on a bag directory
recorded by ``ros2 bag record -s mcap`` (its ``.mcap`` files in order). Topics are matched by
suffix, so namespaced recordings (``/quad1/vehicle/pose``) read the same.

CDR is decoded by mcap-ros2-support, a pure-Python decoder driven by the schemas stored in the
file, except poses, which :mod:`.cdr` decodes in bulk: no ROS installation or message package
is imported, so replay works on any machine.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.records import Channel, Metadata, Schema
from mcap_ros2.decoder import DecoderFactory

from .cdr import pose_array
from .messages import path_arrays, pose_fields, setpoint_fields
from .records import LogError, Message, mcap_files, read_records

__all__ = ['FlightLog', 'LogError', 'read_flight_log', 'TOPICS']

TOPICS = ('vehicle/pose', 'load/pose', 'setpoint', 'planned_path', 'predicted_load_path',
          'status', 'swing/estimate')


@dataclass
class FlightLog:
    """What a log holds, as arrays (times [s], positions [m], world frame).

    ``paths`` holds every planned path as ``(stamp, times (n,), positions (n, 3))``, likewise
    ``load_paths``; ``setpoints`` has columns t, x, y, z, vx, vy, vz, ax, ay, az, tfs;
    ``swing_estimate`` the node's filter: t, phi, theta, phi_dot, theta_dot [s, rad, rad/s].
    """

    source: str
    vehicle: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    load: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    setpoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 11)))
    paths: list = field(default_factory=list)
    load_paths: list = field(default_factory=list)
    statuses: list = field(default_factory=list)
    swing_estimate: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))
    metadata: dict = field(default_factory=dict)
    truncated: bool = False
    problems: list = field(default_factory=list)
    message_count: int = 0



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
        records, truncated = read_records(file, log.problems)
        log.truncated |= truncated
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        data: dict[int, list[bytes]] = {}
        for record in records:
            if isinstance(record, Message):
                data.setdefault(record.channel_id, []).append(record.data)
            elif isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Metadata) and record.name == 'swingfree':
                log.metadata.update({k: _json_or_text(v) for k, v in record.metadata.items()})
        for cid, messages in data.items():
            channel = channels.get(cid)
            if channel is None:
                continue
            key = _topic_key(channel.topic)
            if key in wanted and channel.schema_id in schemas:
                raw[key].append((channel.message_encoding, schemas[channel.schema_id],
                                 messages))
                log.message_count += len(messages)
    rows: dict[str, list] = {key: [] for key in TOPICS}
    factory = DecoderFactory()
    for key, groups in raw.items():
        for encoding, schema, messages in groups:
            if key.endswith('pose') and schema.name == 'geometry_msgs/msg/PoseStamped':
                fast = pose_array(messages)
                if fast is not None:
                    rows[key].append(fast)
                    continue
            decode = factory.decoder_for(encoding, schema)
            if decode is None:
                log.problems.append(f'{key}: no decoder for {encoding!r} {schema.name}')
                continue
            rows[key].extend(decode(m) for m in messages)
    _fill(log, rows)
    return log



def _json_or_text(value: str):
    try:
        return json.loads(value)
    except (TypeError, ValueError):
        return value



def _fill(log: FlightLog, rows: dict) -> None:
    def poses(items):
        parts = [item for item in items if isinstance(item, np.ndarray)]
        decoded = [(t, *p) for t, p, _ in (pose_fields(m) for m in items
                                            if not isinstance(m, np.ndarray))]
        arr = np.concatenate(parts + [np.array(decoded, float).reshape(-1, 4)])
        return arr[np.argsort(arr[:, 0], kind='stable')] if len(arr) else arr

    log.vehicle = poses(rows['vehicle/pose'])
    log.load = poses(rows['load/pose'])
    sp = [np.concatenate([[stamp], p, v, a, [tfs]])
          for stamp, p, v, a, tfs in (setpoint_fields(m) for m in rows['setpoint'] if m.points)]
    log.setpoints = np.array(sp, float).reshape(-1, 11)
    for key, target in (('planned_path', log.paths), ('predicted_load_path', log.load_paths)):
        target.extend(path_arrays(m) for m in rows[key] if m.poses)
    estimates = [(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, *m.position[:2],
                  *m.velocity[:2]) for m in rows['swing/estimate']
                 if len(m.position) >= 2 and len(m.velocity) >= 2]
    log.swing_estimate = np.array(estimates, float).reshape(-1, 5)
    for m in rows['status']:
        try:
            log.statuses.append(json.loads(m.data))
        except ValueError:
            log.problems.append(f'unreadable status: {m.data[:60]!r}')
    for key, present in (('vehicle/pose', len(log.vehicle)), ('load/pose', len(log.load)),
                         ('planned_path', len(log.paths))):
        if not present:
            log.problems.append(f'no {key} messages')
