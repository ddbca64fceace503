"""The records of MCAP files, read from the start so that a truncated file still yields
everything before its damage. Chunks are opened in place (zstd, lz4 or none); message records
are kept as raw bytes, since logs hold millions of them."""

from __future__ import annotations

import io
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import lz4.frame
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Metadata, Schema

from ..errors import SwingfreeError

__all__ = ['LogError', 'Message', 'read_records', 'mcap_files']


class LogError(SwingfreeError, ValueError):
    """A log that cannot be read at all; the message says why, in one line."""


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
class Message:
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


_RECORD_TYPES: dict[int, Any] = {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
                                 Opcode.METADATA: Metadata, Opcode.CHUNK: Chunk}


def _parse(view: memoryview, out: list, top_level: bool = True) -> str | None:
    """Append the records of ``view`` (a data section or a chunk's content) to ``out``.

    Messages become :class:`Message`; chunks are opened in place; indexes and statistics are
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
            channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(view, body)
            out.append(Message(channel_id, sequence, log_time, publish_time,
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


def read_records(path: Path, problems: list) -> tuple[list, bool]:
    """All records of one file in order; True if the file ended before its footer."""
    data = path.read_bytes()
    if not data:
        raise LogError(f'{path}: empty file, nothing recorded (0 bytes)')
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


