"""Repairing a truncated flight log: everything that reached the disk, rewritten as a valid,
indexed MCAP."""

from __future__ import annotations

from pathlib import Path

from mcap.records import Channel, Metadata, Schema
from mcap.writer import CompressionType, Writer

from .records import LogError, Message, read_records

__all__ = ['recover']


def recover(source: str | Path, out: str | Path) -> dict:
    """Rewrite a (possibly truncated) MCAP as a valid, indexed one; returns counts.

    Everything that reached the disk up to the damage is kept: schemas, channels, messages and
    metadata. ``out`` must not exist.
    """
    problems: list[str] = []
    records, truncated = read_records(Path(source), problems)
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
