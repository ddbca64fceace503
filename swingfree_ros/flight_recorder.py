"""One MCAP file per flight, written off the control path and safe against a crash.

Callbacks only serialize the message (CDR, in C) and queue it; a writer thread owns the file.
The thread closes the current chunk and flushes it to the operating system at least every
``flush_period`` seconds, so a ``kill -9`` of the node loses at most that much data (the
operating system keeps what was written). ``swingfree recover`` turns such a truncated file
into a valid indexed MCAP.

Files use the ROS 2 profile, ``cdr`` messages and ``ros2msg`` schemas, the layout of
``ros2 bag record -s mcap``, so ``ros2 bag info``, Foxglove and rosbags read them.
"""

from __future__ import annotations

import errno
import json
import os
import queue
import tempfile
import threading
import time
from datetime import datetime, timezone
from pathlib import Path

from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, Writer
from rclpy.serialization import serialize_message

from .msgdefs import schema_text, type_name

__all__ = ['FlightRecorder', 'flight_file_name']

_CLOSE = object()


def flight_file_name(plan_id: int, when: float) -> str:
    """``YYYYmmddTHHMMSS.ffffffZ_plan0001.mcap`` (UTC)."""
    stamp = datetime.fromtimestamp(when, tz=timezone.utc).strftime('%Y%m%dT%H%M%S.%fZ')
    return f'{stamp}_plan{plan_id:04d}.mcap'


class _FlightFile:
    """An open MCAP file with its registered schemas and channels."""

    def __init__(self, path: Path, metadata: dict) -> None:
        self.path = path
        self.stream = open(path, 'xb')  # never overwrite an existing flight
        self.writer = Writer(self.stream, chunk_size=256 * 1024,
                             compression=CompressionType.ZSTD)
        self.writer.start(profile='ros2', library='swingfree flight recorder')
        self.channels: dict[str, int] = {}
        self.schemas: dict[str, int] = {}
        self.writer.add_metadata('swingfree', {k: v if isinstance(v, str) else json.dumps(v)
                                               for k, v in metadata.items()})
        self.messages = 0

    def write(self, topic: str, msg_type: str, data: bytes, log_ns: int, pub_ns: int) -> None:
        channel = self.channels.get(topic)
        if channel is None:
            schema = self.schemas.get(msg_type)
            if schema is None:
                schema = self.writer.register_schema(msg_type, SchemaEncoding.ROS2,
                                                     schema_text(msg_type).encode())
                self.schemas[msg_type] = schema
            channel = self.writer.register_channel(topic, MessageEncoding.CDR, schema)
            self.channels[topic] = channel
        self.writer.add_message(channel, log_time=log_ns, data=data, publish_time=pub_ns,
                                sequence=self.messages)
        self.messages += 1

    def close(self) -> None:
        try:
            self.writer.finish()
        finally:
            self.stream.close()


def _writable(directory: Path) -> bool:
    """Whether a file can be created there (os.access says yes to root even on read-only
    file systems, so try it)."""
    try:
        with tempfile.TemporaryFile(dir=directory, prefix='.swingfree-probe-'):
            return True
    except OSError:
        return False


class FlightRecorder:
    """Records flights into ``log_dir``; disabled (with ``error`` set) when it cannot.

    Parameters
    ----------
    log_dir : directory for the files; '' disables recording without an error
    metadata : JSON-able values stored in each file's ``swingfree`` metadata record
    logger : an rclpy logger for the one-line messages about problems
    flush_period : longest time data waits in memory [s]
    """

    def __init__(self, log_dir: str, metadata: dict, logger=None,
                 flush_period: float = 0.5) -> None:
        self.log_dir = Path(os.path.expanduser(log_dir)) if log_dir else None
        self.metadata = metadata
        self.logger = logger
        self.flush_period = float(flush_period)
        self.error = ''
        self.files_written: list[Path] = []
        self.queued = 0    # messages handed to the writer thread
        self.written = 0   # messages in files
        self.dropped = 0   # messages that reached no file (no file open, or a write failed)
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._count_lock = threading.Lock()  # messages come from the intake and stream threads
        self._plan_id: int | None = None
        self._close_at: float | None = None
        self._thread: threading.Thread | None = None
        self.lost_files = 0  # flights whose file failed (disk full, directory removed, ...)
        if self.log_dir is None:
            return
        # Like `ros2 bag record -o`, create the directory; give up only if that fails.
        try:
            self.log_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            self._fail(f"log_dir '{self.log_dir}' cannot be created: {exc.strerror or exc}")
            return
        if not _writable(self.log_dir):
            self._fail(f"log_dir '{self.log_dir}' is not writable")
        else:
            self._thread = threading.Thread(target=self._run, name='flight-recorder',
                                            daemon=True)
            self._thread.start()

    def stats(self) -> dict:
        return {'queued': self.queued, 'written': self.written, 'dropped': self.dropped,
                'files': len(self.files_written), 'lost_files': self.lost_files,
                'backlog': self._queue.qsize(), 'open': self._plan_id is not None}

    @property
    def enabled(self) -> bool:
        """Recording flights: the directory was usable at start. A later failure (``error``)
        loses that flight's file only; the next flight tries again."""
        return self._thread is not None and self._thread.is_alive()

    def _fail(self, message: str, disabled: bool = True) -> None:
        self.error = message
        if self.logger is not None:
            what = 'disabled' if disabled else 'lost data'
            self.logger.error(f'flight logging {what}: {message}; flying continues')

    def start_flight(self, plan_id: int, t0: float, plan_messages=()) -> None:
        """Open the file of ``plan_id`` (its plan started at ``t0`` [s]) with
        ``plan_messages``, ``(topic, msg)`` pairs logged at ``t0``, as its first messages:
        they travel with the opening, so no pose or setpoint queued meanwhile by another
        thread can come before them, and a file that holds any message holds the plan."""
        if self.enabled:
            first = [self._item(topic, type_name(msg), serialize_message(msg), t0)
                     for topic, msg in plan_messages]
            self._plan_id = plan_id
            self._close_at = None
            self._queue.put(('open', plan_id, t0, first))
            with self._count_lock:
                self.queued += len(first)

    def finish_flight(self, plan_id, after: float = 0.0) -> None:
        """Close the file of ``plan_id``, if it is the flight being recorded, ``after``
        seconds from now (so the swing after arrival is in the log too)."""
        if self.enabled and plan_id is not None and plan_id == self._plan_id:
            self._close_at = time.monotonic() + after
            self.poll()

    def poll(self) -> None:
        """Close the current file once its closing time has come (called at least at 1 Hz)."""
        if self._close_at is not None and time.monotonic() >= self._close_at:
            self._queue.put(('close', self._plan_id, None))
            self._plan_id = self._close_at = None

    def write(self, topic: str, msg, stamp: float) -> None:
        """Queue ``msg`` for the current flight; ``stamp`` [s] becomes its log time."""
        if self._recording():
            self._put(topic, type_name(msg), serialize_message(msg), stamp)

    def write_serialized(self, topic: str, msg_type: str, data: bytes, stamp: float) -> None:
        """Queue an already serialized (CDR) message of type ``pkg/msg/Type``."""
        if self._recording():
            self._put(topic, msg_type, data, stamp)

    def _recording(self) -> bool:
        if not self.enabled or self._plan_id is None:
            return False
        self.poll()
        return self._plan_id is not None

    @staticmethod
    def _item(topic: str, msg_type: str, data: bytes, stamp: float) -> tuple:
        return ('msg', topic, msg_type, data, int(stamp * 1e9), time.time_ns())

    def _put(self, topic: str, msg_type: str, data: bytes, stamp: float) -> None:
        self._queue.put(self._item(topic, msg_type, data, stamp))
        with self._count_lock:
            self.queued += 1

    def close(self) -> None:
        """Finish the open file and stop the thread (idempotent)."""
        if self._thread is not None and self._thread.is_alive():
            self._queue.put(_CLOSE)
            self._thread.join(timeout=5.0)

    def _run(self) -> None:
        current: _FlightFile | None = None
        last_flush = time.monotonic()
        while True:
            try:
                item = self._queue.get(timeout=self.flush_period / 2)
            except queue.Empty:
                item = None
            try:
                if item is _CLOSE:
                    if current is not None:
                        current.close()
                    return
                if item is not None and item[0] == 'open':
                    if current is not None:
                        current.close()
                    # Recreated if it was removed since (the loss was reported then).
                    self.log_dir.mkdir(parents=True, exist_ok=True)
                    path = self.log_dir / flight_file_name(item[1], time.time())
                    current = _FlightFile(path, dict(self.metadata, plan_id=item[1],
                                                     plan_start=item[2]))
                    self.files_written.append(path)
                    for first in item[3]:  # the plan, before anything queued after it
                        current.write(*first[1:])
                        self.written += 1
                    # Header and metadata reach the disk at once, and the plan's messages
                    # 0.1 s later, so a kill -9 early in a flight still leaves a readable file.
                    current.stream.flush()
                    last_flush = time.monotonic() - self.flush_period + min(0.1, self.flush_period)
                    if self.error:
                        self.error = ''
                        if self.logger is not None:
                            self.logger.info(f'flight logging resumed in {path}')
                elif item is not None and item[0] == 'close':
                    if current is not None:
                        current.close()
                        current = None
                elif item is not None and current is not None:
                    current.write(*item[1:])
                    self.written += 1
                elif item is not None:
                    self.dropped += 1
                if current is not None and time.monotonic() - last_flush >= self.flush_period:
                    current.writer.flush()
                    last_flush = time.monotonic()
                    if not current.path.exists():
                        # Writes to a removed file succeed and vanish: say so.
                        raise FileNotFoundError(errno.ENOENT, 'the file or its directory was '
                                                'removed')
            except OSError as exc:  # disk full, directory removed, ...
                self.lost_files += 1
                self._fail(f'writing {getattr(current, "path", self.log_dir)} failed: '
                           f'{exc.strerror or exc}; the rest of this flight is not recorded',
                           disabled=False)
                try:
                    if current is not None:
                        current.stream.close()
                except OSError:
                    pass
                current = None
