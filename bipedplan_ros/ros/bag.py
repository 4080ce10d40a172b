# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""rosbag2 directories without rclpy: write one, and read its metadata.

A bag is what rosbag2 (Jazzy, metadata version 8, storage ``mcap``) writes: a
``ros2``-profile MCAP file ``DIR/DIR_0.mcap`` whose schemas are the ``ros2msg`` message
definitions and whose channels carry ``offered_qos_profiles`` and ``topic_type_hash``
metadata, zstd-compressed chunks, and a ``metadata.yaml`` with the topics, their types,
type hashes, offered QoS profiles and message counts. The MCAP file is written by the
maintained ``mcap`` library; the message definitions and type hashes come from the
``rosbags`` Jazzy typestore.

Why an abrupt kill loses at most what came after the last flush: ``BagWriter.flush``
closes the MCAP chunk in progress (``mcap.writer.Writer.flush``), writes it to the file
and forces it onto the disk (``fsync``), then rewrites ``metadata.yaml`` atomically
(temporary file + rename) with the counts of exactly what is now in the file. A SIGKILL
therefore leaves complete chunks, a ``metadata.yaml`` that matches them, and no MCAP
summary or footer; ``bag_recovery`` reads such a file and completes it.
``BagWriter.close`` writes the last chunk, the summary, the footer and the final
``metadata.yaml``.
"""

from __future__ import annotations

from collections.abc import Iterable
import dataclasses
import os
from typing import Any, IO

from mcap.writer import CompressionType, Writer
import yaml

from ..core.constants import NS_PER_S

#: rosbag2's representation of an infinite QoS duration [ns].
_INFINITE_NS = 9223372036854775807

#: libyaml's dumper when present: metadata.yaml is rewritten at every flush, so its
#: dumping is on the recorder's steady path.
_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)

ROSBAG2_VERSION = 8
ROS_DISTRO = 'jazzy'

#: One topic of a bag's metadata: ``(name, type, type_hash, offered_qos_dicts, count)``.
TopicInfo = tuple[str, str, str, list[dict[str, Any]], int]


def _duration_dict(nanoseconds: float) -> dict[str, int]:
    """Split a duration [ns] into rosbag2's ``{sec, nsec}`` form."""
    nanoseconds = min(int(nanoseconds), _INFINITE_NS)
    return {'sec': nanoseconds // NS_PER_S, 'nsec': nanoseconds % NS_PER_S}


def qos_to_dict(qos: Any) -> dict[str, Any]:
    """Return an ``rclpy.qos.QoSProfile`` as the dictionary rosbag2 stores per offer.

    The enumerations are rmw's numbers (reliability 1 reliable, 2 best effort; durability
    1 transient local, 2 volatile), which rclpy's policies share.
    """
    return {
        'history': int(qos.history),
        'depth': int(qos.depth),
        'reliability': int(qos.reliability),
        'durability': int(qos.durability),
        'deadline': _duration_dict(qos.deadline.nanoseconds),
        'lifespan': _duration_dict(qos.lifespan.nanoseconds),
        'liveliness': int(qos.liveliness),
        'liveliness_lease_duration': _duration_dict(qos.liveliness_lease_duration.nanoseconds),
        'avoid_ros_namespace_conventions': bool(qos.avoid_ros_namespace_conventions),
    }


def _dump_qos_profiles(profiles: Iterable[dict[str, Any]]) -> str:
    """Serialise offered QoS profiles as rosbag2 version 8 does: a YAML string."""
    profiles = list(profiles)
    if not profiles:
        return ''
    return _dump_yaml(profiles).strip()


def _dump_yaml(data: Any, stream: IO[str] | None = None) -> str | None:
    """Dump ``data`` as block-style YAML in insertion order (libyaml if available)."""
    return yaml.dump(data, stream, Dumper=_DUMPER, default_flow_style=False, sort_keys=False)


@dataclasses.dataclass
class TimeSpan:
    """First and last message time [ns] of a set of messages; None while it is empty."""

    start_ns: int | None = None
    end_ns: int | None = None

    def extend(self, timestamp_ns: int) -> None:
        """Widen the span to include ``timestamp_ns``."""
        if self.start_ns is None or timestamp_ns < self.start_ns:
            self.start_ns = timestamp_ns
        if self.end_ns is None or timestamp_ns > self.end_ns:
            self.end_ns = timestamp_ns


class BagWriter:
    """A rosbag2 directory being written: one MCAP file plus ``metadata.yaml``.

    No rclpy here: topics are added with their type, type hash and offered QoS
    dictionaries, messages are CDR bytes with a timestamp [ns].

    :param bag_dir: directory to create; it must not exist.
    :param chunk_size: chunk size [bytes] at which a chunk is closed even before a flush.
    :param fsync: whether ``flush`` also forces the data onto the disk.
    """

    def __init__(self, bag_dir: str, chunk_size: int = 4 * 1024 * 1024,
                 fsync: bool = True) -> None:
        """Create the directory, the MCAP file with its header, and an empty metadata.yaml."""
        from rosbags.typesys import get_typestore, Stores

        self.bag_dir = os.path.abspath(bag_dir)
        os.makedirs(self.bag_dir)  # raises FileExistsError like rosbag2 refuses
        self.file_name = os.path.basename(self.bag_dir.rstrip('/')) + '_0.mcap'
        self.mcap_path = os.path.join(self.bag_dir, self.file_name)
        self._fsync = fsync
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self._stream = open(self.mcap_path, 'wb')
        self._writer = Writer(self._stream, chunk_size=chunk_size,
                              compression=CompressionType.ZSTD)
        self._writer.start(profile='ros2', library='bipedplan recorder (mcap python)')
        self._schemas: dict[str, int] = {}  # type name -> schema id
        #: topic -> dict(type, hash, qos, channel, count); count is what has been flushed.
        self.topics: dict[str, dict[str, Any]] = {}
        self._pending: dict[str, int] = {}  # topic -> count written since the last flush
        self._span = TimeSpan()            # every message written
        self._flushed = TimeSpan()         # the messages metadata.yaml counts
        self.closed = False
        self._dirty = False
        self.write_metadata()

    @property
    def start_ns(self) -> int | None:
        """Time [ns] of the earliest message written, None before the first."""
        return self._span.start_ns

    @property
    def end_ns(self) -> int | None:
        """Time [ns] of the latest message written, None before the first."""
        return self._span.end_ns

    def has_type(self, msgtype: str) -> bool:
        """Return whether the typestore knows ``msgtype`` (e.g. ``nav_msgs/msg/Path``)."""
        return msgtype in self._typestore.fielddefs

    def add_topic(self, topic: str, msgtype: str, offered_qos: Iterable[dict[str, Any]] = (),
                  type_hash: str | None = None) -> None:
        """Add a channel for ``topic`` of type ``msgtype`` (nothing if it has one).

        :param offered_qos: QoS dictionaries (``qos_to_dict``) of the publishers.
        :param type_hash: ``RIHS01_…`` hash; computed from the typestore if None.
        :raises KeyError: if the typestore does not know the type.
        """
        if topic in self.topics:
            return
        if msgtype not in self._schemas:
            msgdef, _ = self._typestore.generate_msgdef(msgtype, ros_version=2)
            self._schemas[msgtype] = self._writer.register_schema(
                name=msgtype, encoding='ros2msg', data=msgdef.encode())
        if type_hash is None:
            type_hash = self._typestore.hash_rihs01(msgtype)
        offered_qos = list(offered_qos)
        channel = self._writer.register_channel(
            topic=topic, message_encoding='cdr', schema_id=self._schemas[msgtype],
            metadata={'offered_qos_profiles': _dump_qos_profiles(offered_qos),
                      'topic_type_hash': type_hash})
        self.topics[topic] = {'type': msgtype, 'hash': type_hash, 'qos': offered_qos,
                              'channel': channel, 'count': 0}
        self._pending[topic] = 0
        self._dirty = True

    def update_offered_qos(self, topic: str, offered_qos: Iterable[dict[str, Any]]) -> None:
        """Replace the offered QoS profiles listed for ``topic`` in metadata.yaml."""
        self.topics[topic]['qos'] = list(offered_qos)
        self._dirty = True

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Append one CDR message of ``topic`` with log and publish time ``timestamp_ns``."""
        self._writer.add_message(self.topics[topic]['channel'], timestamp_ns, data,
                                 timestamp_ns)
        self._pending[topic] += 1
        self._dirty = True
        self._span.extend(timestamp_ns)

    def flush(self) -> None:
        """Write the chunk in progress to the file (and disk), then update metadata.yaml.

        Does nothing if nothing changed since the last flush.
        """
        if not self._dirty:
            return
        self._dirty = False
        self._writer.flush()
        if self._fsync:
            os.fsync(self._stream.fileno())
        for topic, pending in self._pending.items():
            self.topics[topic]['count'] += pending
            self._pending[topic] = 0
        self._flushed = dataclasses.replace(self._span)
        self.write_metadata()

    def message_counts(self, include_pending: bool = True) -> dict[str, int]:
        """Return ``{topic: messages}``, with or without those not flushed yet."""
        return {t: d['count'] + (self._pending[t] if include_pending else 0)
                for t, d in self.topics.items()}

    def metadata(self) -> dict[str, Any]:
        """Return the ``rosbag2_bagfile_information`` of what has been flushed."""
        return make_metadata(
            self.file_name,
            [(t, d['type'], d['hash'], d['qos'], d['count']) for t, d in self.topics.items()],
            self._flushed.start_ns, self._flushed.end_ns)

    def write_metadata(self) -> None:
        """Rewrite metadata.yaml atomically (temporary file, then rename)."""
        write_metadata(self.bag_dir, self.metadata())

    def close(self) -> None:
        """Finish the MCAP (last chunk, rosbag2 metadata record, summary, footer)."""
        if self.closed:
            return
        self.flush()
        finish_mcap(self._writer, self.metadata())
        self._stream.flush()
        if self._fsync:
            os.fsync(self._stream.fileno())
        self._stream.close()
        self.write_metadata()
        self.closed = True


def make_metadata(file_name: str, topics: Iterable[TopicInfo], start_ns: int | None,
                  end_ns: int | None) -> dict[str, Any]:
    """Build rosbag2 (version 8) bag information for one storage file.

    :param topics: ``(name, type, type_hash, offered_qos_dicts, message_count)`` tuples.
    :param start_ns: first message time [ns] or None; ``end_ns`` the last.
    """
    topics = list(topics)
    total = sum(t[4] for t in topics)
    start = int(start_ns) if start_ns is not None else 0
    duration = int(end_ns - start_ns) if start_ns is not None else 0
    return {
        'version': ROSBAG2_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': total,
        'topics_with_message_count': [
            {'topic_metadata': {'name': name, 'type': msgtype, 'serialization_format': 'cdr',
                                'offered_qos_profiles': _dump_qos_profiles(qos),
                                'type_description_hash': type_hash},
             'message_count': count}
            for name, msgtype, type_hash, qos, count in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': total}],
        'custom_data': None,
        'ros_distro': ROS_DISTRO,
    }


def write_metadata(bag_dir: str, info: dict[str, Any]) -> None:
    """Write ``{'rosbag2_bagfile_information': info}`` to ``bag_dir/metadata.yaml`` atomically."""
    path = os.path.join(bag_dir, 'metadata.yaml')
    tmp = path + '.tmp'
    with open(tmp, 'w', encoding='utf-8') as stream:
        _dump_yaml({'rosbag2_bagfile_information': info}, stream)
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(tmp, path)


def read_metadata(bag_dir: str) -> dict[str, Any]:
    """Return the ``rosbag2_bagfile_information`` dictionary of a bag directory."""
    with open(os.path.join(bag_dir, 'metadata.yaml'), encoding='utf-8') as stream:
        return yaml.safe_load(stream)['rosbag2_bagfile_information']


def finish_mcap(writer: Writer, info: dict[str, Any]) -> None:
    """End an MCAP file as rosbag2 does.

    The bag information ``info`` goes in as a ``rosbag2`` metadata record, followed by the
    last chunk, the summary and the footer.
    """
    writer.add_metadata('rosbag2', {'serialized_metadata': _dump_yaml(info)})
    writer.finish()
