# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Read a bag's MCAP file as it is on disk, and complete one that a killed recorder left.

A recorder stopped by SIGKILL leaves complete chunks and a ``metadata.yaml`` that counts
them, but no MCAP summary or footer (see ``bag``). Readers that stream records
(``mcap``'s ``StreamReader``, here ``iter_mcap_records``) read such a file as it is;
``recover_bag`` (``recorder --recover DIR``, the equivalent of ``ros2 bag reindex``)
rewrites it as a complete MCAP with summary and footer so that seeking readers
(``rosbags``, Foxglove) open it too.
"""

from __future__ import annotations

from collections.abc import Iterator
import dataclasses
import os
from typing import Any

from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
import yaml

from .bag import finish_mcap, make_metadata, read_metadata, TimeSpan, TopicInfo, write_metadata

#: The closing magic of a complete MCAP file (after its footer).
_MCAP_MAGIC = b'\x89MCAP0\r\n'


def mcap_is_complete(mcap_path: str) -> bool:
    """Return whether an MCAP file ends with its closing magic (has a footer)."""
    with open(mcap_path, 'rb') as stream:
        stream.seek(0, os.SEEK_END)
        if stream.tell() < 2 * len(_MCAP_MAGIC):
            return False
        stream.seek(-len(_MCAP_MAGIC), os.SEEK_END)
        return stream.read(len(_MCAP_MAGIC)) == _MCAP_MAGIC


def iter_mcap_records(mcap_path: str) -> Iterator[Schema | Channel | Message]:
    """Yield the schemas, channels and messages of an MCAP file, complete or cut short.

    Records are streamed in file order; a file without summary and footer (the recorder
    was killed) ends at its last complete chunk instead of raising.
    """
    with open(mcap_path, 'rb') as stream:
        reader = StreamReader(stream)
        try:
            for record in reader.records:
                if isinstance(record, (Schema, Channel, Message)):
                    yield record
        except Exception:  # noqa: BLE001 - any parse error at a cut-off tail ends the file
            if mcap_is_complete(mcap_path):
                raise


@dataclasses.dataclass
class _Copy:
    """The records of one MCAP file as they are copied into another one's writer."""

    writer: Writer
    schema_ids: dict[int, int] = dataclasses.field(default_factory=dict)  # old id -> new
    schema_names: dict[int, str] = dataclasses.field(default_factory=dict)
    channels: dict[int, Channel] = dataclasses.field(default_factory=dict)
    channel_ids: dict[int, int] = dataclasses.field(default_factory=dict)  # old id -> new
    counts: dict[str, int] = dataclasses.field(default_factory=dict)  # topic -> messages
    span: TimeSpan = dataclasses.field(default_factory=TimeSpan)

    def add(self, record: Schema | Channel | Message) -> None:
        """Register a schema or channel, or write a message, in the new file."""
        if isinstance(record, Schema):
            self.schema_ids[record.id] = self.writer.register_schema(
                record.name, record.encoding, record.data)
            self.schema_names[record.id] = record.name
        elif isinstance(record, Channel):
            self.channels[record.id] = record
            self.channel_ids[record.id] = self.writer.register_channel(
                record.topic, record.message_encoding, self.schema_ids.get(record.schema_id, 0),
                dict(record.metadata))
            self.counts.setdefault(record.topic, 0)
        else:
            self.writer.add_message(self.channel_ids[record.channel_id], record.log_time,
                                    record.data, record.publish_time, record.sequence)
            self.counts[self.channels[record.channel_id].topic] += 1
            self.span.extend(record.log_time)

    def topics(self, old_topics: dict[str, dict[str, Any]]) -> list[TopicInfo]:
        """Return the copied channels as ``make_metadata`` topics.

        A type or hash that a channel lacks is taken from ``old_topics``, the topics of
        the old metadata.yaml by name.
        """
        topics = []
        for channel in self.channels.values():
            old = old_topics.get(channel.topic, {})
            qos_text = channel.metadata.get('offered_qos_profiles', '')
            qos = yaml.safe_load(qos_text) if qos_text else []
            schema_name = self.schema_names.get(channel.schema_id) or old.get('type', '')
            type_hash = channel.metadata.get('topic_type_hash',
                                             old.get('type_description_hash', ''))
            topics.append((channel.topic, schema_name, type_hash, qos or [],
                           self.counts[channel.topic]))
        return topics


def recover_bag(bag_dir: str) -> dict[str, int]:
    """Make a bag left by a killed recorder complete, like ``ros2 bag reindex``.

    Rewrites the MCAP file with every message of its complete chunks, followed by a
    summary and footer, and rewrites metadata.yaml with the counts found. A complete bag
    is left alone.

    :returns: ``{topic: message count}`` of the recovered bag.
    """
    info = read_metadata(bag_dir)
    file_name = info['relative_file_paths'][0]
    mcap_path = os.path.join(bag_dir, file_name)
    if mcap_is_complete(mcap_path):
        return {t['topic_metadata']['name']: t['message_count']
                for t in info['topics_with_message_count']}
    old_topics = {t['topic_metadata']['name']: t['topic_metadata']
                  for t in info['topics_with_message_count']}
    tmp_path = mcap_path + '.recovering'
    with open(tmp_path, 'wb') as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD)
        writer.start(profile='ros2', library='bipedplan recorder --recover (mcap python)')
        copy = _Copy(writer)
        for record in iter_mcap_records(mcap_path):
            copy.add(record)
        recovered = make_metadata(file_name, copy.topics(old_topics), copy.span.start_ns,
                                  copy.span.end_ns)
        finish_mcap(writer, recovered)
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(tmp_path, mcap_path)
    write_metadata(bag_dir, recovered)
    return copy.counts
