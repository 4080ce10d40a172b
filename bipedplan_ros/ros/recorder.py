# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Record ROS 2 topics into a rosbag2 directory: ``metadata.yaml`` plus MCAP storage.

``recorder -o DIR [TOPIC ...]`` is the package's stand-in for ``ros2 bag record`` where
rosbag2 is not installed (contract section 4). The bag is what rosbag2 (Jazzy, metadata
version 8, storage ``mcap``) writes: a ``ros2``-profile MCAP file ``DIR/DIR_0.mcap`` whose
schemas are the ``ros2msg`` message definitions and whose channels carry
``offered_qos_profiles`` and ``topic_type_hash`` metadata, zstd-compressed chunks, and a
``metadata.yaml`` with the topics, their types, type hashes, offered QoS profiles and
message counts. The MCAP file is written by the maintained ``mcap`` library; the message
definitions and type hashes come from the ``rosbags`` Jazzy typestore (and the hash from
the DDS graph when it has one).

How messages get in:

- Topics are resolved against the node's namespace and remappings, so relative names
  (the defaults) move with ``--ros-args -r __ns:=/robot1``.
- A topic is subscribed once it has a publisher in the graph; its type is the graph's.
  The subscription's QoS is adapted to the publishers' offers as rosbag2 does: reliable
  only if every publisher is reliable, transient-local only if every publisher is (so the
  latest plan, published before the recorder started, is in the bag). A later
  publisher that the current subscription cannot match makes the recorder resubscribe
  with the weaker QoS.
- Callbacks take the CDR bytes (``raw=True``), stamped with the receive time of the
  node's clock; the bytes are stored unchanged.

Why an abrupt kill loses at most the last ``--flush-interval`` (default 0.5 s): every
interval the recorder closes the MCAP chunk in progress, writes it to the file and
``fsync``s it (``mcap.writer.Writer.flush``), then rewrites ``metadata.yaml`` atomically
(temporary file + rename) with the counts of exactly what is now in the file. A SIGKILL
therefore leaves complete chunks, a ``metadata.yaml`` that matches them, and no MCAP
summary or footer. MCAP readers that stream records (``mcap``'s ``StreamReader``) read
such a file as it is; ``recover_bag`` (``recorder --recover DIR``, the equivalent of
``ros2 bag reindex``) rewrites it as a complete MCAP with summary and footer so that
seeking readers (``rosbags``, Foxglove) open it too. SIGINT and SIGTERM stop the
recorder cleanly: the last chunk, the summary, the footer and the final ``metadata.yaml``
are written.

Measured on this machine (2 cores, Python 3.11) by replaying the bag of a bringup demo
run (18 s, 20 849 messages, about 1 160 a second: four Paths per plan cycle and 500 Hz
``com_state``): ``write`` costs 11 µs per message (the chunk is built in memory); a
flush (zstd of the half-second chunk, write, ``fsync``, then metadata.yaml dumped by
libyaml, written and ``fsync``ed) 5.7 ms median, 17 ms at most, about 1 % of the time;
each flush adds about 130 kB, the whole bag is 4.6 MB.
"""

import argparse
import datetime
import importlib
import os
import signal
import sys
import time

from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
import yaml

#: The planner's references, footsteps and markers, the simulated CoM state, the pushes
#: and the diagnostics (contract sections 2 and 3); relative, so a namespace moves them.
DEFAULT_TOPICS = (
    'zmp_reference', 'com_reference', 'dcm_reference', 'footsteps', 'plan_markers',
    'com_state', 'push', '/diagnostics',
)

#: rosbag2's representation of an infinite QoS duration.
_INFINITE_NS = 9223372036854775807

#: libyaml's dumper when present: it makes rewriting metadata.yaml ~8x cheaper.
_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)

ROSBAG2_VERSION = 8
ROS_DISTRO = 'jazzy'


def _duration_dict(nanoseconds):
    """Split a duration [ns] into rosbag2's ``{sec, nsec}`` form."""
    nanoseconds = int(nanoseconds)
    if nanoseconds >= _INFINITE_NS:
        nanoseconds = _INFINITE_NS
    return {'sec': nanoseconds // 1_000_000_000, 'nsec': nanoseconds % 1_000_000_000}


def qos_to_dict(qos):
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


def _dump_qos_profiles(profiles):
    """Serialise offered QoS profiles as rosbag2 version 8 does: a YAML string."""
    if not profiles:
        return ''
    return _dump_yaml(list(profiles)).strip()


def _dump_yaml(data, stream=None):
    """Dump ``data`` as block-style YAML in insertion order (libyaml if available)."""
    return yaml.dump(data, stream, Dumper=_DUMPER, default_flow_style=False, sort_keys=False)


class BagWriter:
    """A rosbag2 directory being written: one MCAP file plus ``metadata.yaml``.

    No rclpy here: topics are added with their type, type hash and offered QoS
    dictionaries, messages are CDR bytes with a timestamp [ns].

    :param bag_dir: directory to create; it must not exist.
    :param chunk_size: chunk size [bytes] at which a chunk is closed even before a flush.
    :param fsync: whether ``flush`` also forces the data onto the disk.
    """

    def __init__(self, bag_dir, chunk_size=4 * 1024 * 1024, fsync=True):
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
        self._schemas = {}          # type name -> schema id
        self.topics = {}            # topic -> dict(type, hash, qos, channel, count)
        self._pending = {}          # topic -> count written since the last flush
        self.start_ns = None
        self.end_ns = None
        self._flushed_start_ns = None
        self._flushed_end_ns = None
        self.closed = False
        self._dirty = False
        self.write_metadata()

    def has_type(self, msgtype):
        """Return whether the typestore knows ``msgtype`` (e.g. ``nav_msgs/msg/Path``)."""
        return msgtype in self._typestore.fielddefs

    def add_topic(self, topic, msgtype, offered_qos=(), type_hash=None):
        """Add a channel for ``topic`` of type ``msgtype``; return nothing.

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
        qos_text = _dump_qos_profiles(offered_qos)
        channel = self._writer.register_channel(
            topic=topic, message_encoding='cdr', schema_id=self._schemas[msgtype],
            metadata={'offered_qos_profiles': qos_text, 'topic_type_hash': type_hash})
        self.topics[topic] = {'type': msgtype, 'hash': type_hash, 'qos': list(offered_qos),
                              'channel': channel, 'count': 0}
        self._pending[topic] = 0
        self._dirty = True

    def update_offered_qos(self, topic, offered_qos):
        """Replace the offered QoS profiles listed for ``topic`` in metadata.yaml."""
        self.topics[topic]['qos'] = list(offered_qos)
        self._dirty = True

    def write(self, topic, timestamp_ns, data):
        """Append one CDR message of ``topic`` with log and publish time ``timestamp_ns``."""
        self._writer.add_message(self.topics[topic]['channel'], timestamp_ns, data,
                                 timestamp_ns)
        self._pending[topic] += 1
        self._dirty = True
        if self.start_ns is None or timestamp_ns < self.start_ns:
            self.start_ns = timestamp_ns
        if self.end_ns is None or timestamp_ns > self.end_ns:
            self.end_ns = timestamp_ns

    def flush(self):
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
        self._flushed_start_ns, self._flushed_end_ns = self.start_ns, self.end_ns
        self.write_metadata()

    def message_counts(self, include_pending=True):
        """Return ``{topic: messages}``, with or without those not flushed yet."""
        return {t: d['count'] + (self._pending[t] if include_pending else 0)
                for t, d in self.topics.items()}

    def metadata(self):
        """Return the ``rosbag2_bagfile_information`` of what has been flushed."""
        return make_metadata(
            self.file_name,
            [(t, d['type'], d['hash'], d['qos'], d['count']) for t, d in self.topics.items()],
            self._flushed_start_ns, self._flushed_end_ns)

    def write_metadata(self):
        """Rewrite metadata.yaml atomically (temporary file, then rename)."""
        write_metadata(self.bag_dir, self.metadata())

    def close(self):
        """Finish the MCAP (last chunk, rosbag2 metadata record, summary, footer)."""
        if self.closed:
            return
        self.flush()
        info = self.metadata()
        self._writer.add_metadata('rosbag2', {
            'serialized_metadata': _dump_yaml(info)})
        self._writer.finish()
        self._stream.flush()
        if self._fsync:
            os.fsync(self._stream.fileno())
        self._stream.close()
        self.write_metadata()
        self.closed = True


def make_metadata(file_name, topics, start_ns, end_ns):
    """Build rosbag2 (version 8) bag information for one storage file.

    :param topics: ``(name, type, type_hash, offered_qos_dicts, message_count)`` tuples.
    :param start_ns: first message time [ns] or None; ``end_ns`` the last.
    """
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


def write_metadata(bag_dir, info):
    """Write ``{'rosbag2_bagfile_information': info}`` to ``bag_dir/metadata.yaml`` atomically."""
    path = os.path.join(bag_dir, 'metadata.yaml')
    tmp = path + '.tmp'
    with open(tmp, 'w', encoding='utf-8') as stream:
        _dump_yaml({'rosbag2_bagfile_information': info}, stream)
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(tmp, path)


def read_metadata(bag_dir):
    """Return the ``rosbag2_bagfile_information`` dictionary of a bag directory."""
    with open(os.path.join(bag_dir, 'metadata.yaml'), encoding='utf-8') as stream:
        return yaml.safe_load(stream)['rosbag2_bagfile_information']


def mcap_is_complete(mcap_path):
    """Return whether an MCAP file ends with its closing magic (has a footer)."""
    with open(mcap_path, 'rb') as stream:
        stream.seek(0, os.SEEK_END)
        if stream.tell() < 16:
            return False
        stream.seek(-8, os.SEEK_END)
        return stream.read(8) == b'\x89MCAP0\r\n'


def iter_mcap_records(mcap_path):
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


def recover_bag(bag_dir):
    """Make a bag left by a killed recorder complete, like ``ros2 bag reindex``.

    Rewrites the MCAP file with every message of its complete chunks, followed by a
    summary and footer, and rewrites metadata.yaml with the counts found. A complete bag
    is left alone.

    :returns: ``{topic: message count}`` of the recovered bag.
    """
    info = read_metadata(bag_dir)
    file_name = info['relative_file_paths'][0]
    mcap_path = os.path.join(bag_dir, file_name)
    old_topics = {t['topic_metadata']['name']: t['topic_metadata']
                  for t in info['topics_with_message_count']}
    if mcap_is_complete(mcap_path):
        return {t['topic_metadata']['name']: t['message_count']
                for t in info['topics_with_message_count']}
    tmp_path = mcap_path + '.recovering'
    schemas, schema_names, channels, channel_map, counts = {}, {}, {}, {}, {}
    start_ns = end_ns = None
    with open(tmp_path, 'wb') as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD)
        writer.start(profile='ros2', library='bipedplan recorder --recover (mcap python)')
        for record in iter_mcap_records(mcap_path):
            if isinstance(record, Schema):
                schemas[record.id] = writer.register_schema(record.name, record.encoding,
                                                            record.data)
                schema_names[record.id] = record.name
            elif isinstance(record, Channel):
                channels[record.id] = record
                channel_map[record.id] = writer.register_channel(
                    record.topic, record.message_encoding, schemas.get(record.schema_id, 0),
                    dict(record.metadata))
                counts.setdefault(record.topic, 0)
            else:
                writer.add_message(channel_map[record.channel_id], record.log_time,
                                   record.data, record.publish_time, record.sequence)
                counts[channels[record.channel_id].topic] += 1
                start_ns = record.log_time if start_ns is None else min(start_ns,
                                                                        record.log_time)
                end_ns = record.log_time if end_ns is None else max(end_ns, record.log_time)
        topics = []
        for channel in channels.values():
            old = old_topics.get(channel.topic, {})
            qos_text = channel.metadata.get('offered_qos_profiles', '')
            qos = yaml.safe_load(qos_text) if qos_text else []
            schema_name = schema_names.get(channel.schema_id) or old.get('type', '')
            topics.append((channel.topic, schema_name,
                           channel.metadata.get('topic_type_hash',
                                                old.get('type_description_hash', '')),
                           qos or [], counts[channel.topic]))
        recovered = make_metadata(file_name, topics, start_ns, end_ns)
        writer.add_metadata('rosbag2', {'serialized_metadata': _dump_yaml(recovered)})
        writer.finish()
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(tmp_path, mcap_path)
    write_metadata(bag_dir, recovered)
    return counts


def _message_class(msgtype):
    """Import the rclpy message class of ``pkg/msg/Name``."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def _adapted_qos(publisher_infos):
    """Return the subscription QoS that matches every offer (rosbag2's adaptation)."""
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile,
                           ReliabilityPolicy)
    offers = [info.qos_profile for info in publisher_infos]
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offers)
    latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=100,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                    else DurabilityPolicy.VOLATILE))


def _weaker(new, old):
    """Return whether QoS ``new`` accepts publishers that ``old`` cannot match."""
    return (int(new.reliability) > int(old.reliability)
            or int(new.durability) > int(old.durability))


class _Recording:
    """The recorder node's state: wanted topics, subscriptions and the bag."""

    def __init__(self, node, bag, topics, log):
        """Keep the node, the ``BagWriter`` and the resolved topic names."""
        self.node = node
        self.bag = bag
        self.log = log
        self.wanted = []
        for name in topics:
            resolved = node.resolve_topic_name(name)
            if resolved not in self.wanted:
                self.wanted.append(resolved)
        self.subscriptions = {}     # topic -> (subscription, qos)
        self.warned = set()

    def _callback(self, topic):
        """Return the raw-CDR callback that writes messages of ``topic``."""
        clock = self.node.get_clock()

        def callback(data):
            """Write the CDR bytes stamped with the receive time."""
            self.bag.write(topic, clock.now().nanoseconds, data)
        return callback

    def poll_graph(self):
        """Subscribe to wanted topics that gained publishers; adapt QoS to new offers."""
        types = dict(self.node.get_topic_names_and_types())
        for topic in self.wanted:
            if topic not in types:
                continue
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            msgtype = types[topic][0]
            if len(types[topic]) > 1 and ('types', topic) not in self.warned:
                self.warned.add(('types', topic))
                self.log(f'{topic} has several types {types[topic]}; recording {msgtype}')
            if topic not in self.subscriptions:
                self._subscribe(topic, msgtype, infos)
                continue
            subscription, qos = self.subscriptions[topic]
            wanted_qos = _adapted_qos([i for i in infos if i.topic_type == self.bag.topics[
                topic]['type']] or infos)
            seen = self.bag.topics[topic]['qos']
            new = [q for q in (qos_to_dict(i.qos_profile) for i in infos) if q not in seen]
            if new:  # every offer seen during the recording, as publishers come and go
                self.bag.update_offered_qos(topic, seen + new)
            if _weaker(wanted_qos, qos):
                self.log(f'{topic}: a new publisher needs weaker QoS; resubscribing')
                self.node.destroy_subscription(subscription)
                self._create(topic, self.bag.topics[topic]['type'], wanted_qos)

    def _subscribe(self, topic, msgtype, infos):
        """Add ``topic`` to the bag and subscribe to it with QoS matched to ``infos``."""
        if not self.bag.has_type(msgtype):
            if ('type', topic) not in self.warned:
                self.warned.add(('type', topic))
                self.log(f'{topic}: type {msgtype} is not in the Jazzy typestore; skipped')
            return
        try:
            _message_class(msgtype)
        except (ImportError, AttributeError, ValueError):
            if ('import', topic) not in self.warned:
                self.warned.add(('import', topic))
                self.log(f'{topic}: cannot import {msgtype}; skipped')
            return
        same_type = [i for i in infos if i.topic_type == msgtype] or infos
        self.bag.add_topic(topic, msgtype, [qos_to_dict(i.qos_profile) for i in infos],
                           str(same_type[0].topic_type_hash) or None)
        qos = _adapted_qos(same_type)
        self._create(topic, msgtype, qos)
        self.log(f'subscribed to {topic} [{msgtype}] '
                 f'{qos.reliability.name.lower()} {qos.durability.name.lower()}')

    def _create(self, topic, msgtype, qos):
        """Create the raw subscription and remember it with its QoS."""
        subscription = self.node.create_subscription(
            _message_class(msgtype), topic, self._callback(topic), qos, raw=True)
        self.subscriptions[topic] = (subscription, qos)


def _progress_line(counts, elapsed):
    """Format ``{topic: count}`` as one progress line."""
    parts = ' '.join(f'{topic}={count}' for topic, count in counts.items())
    return f'[recorder] {elapsed:6.1f} s  {sum(counts.values())} msgs  {parts or "(waiting)"}'


def _parse_args(argv):
    """Parse the recorder's command line (ROS arguments already removed)."""
    parser = argparse.ArgumentParser(
        prog='recorder', description='Record topics into a rosbag2 directory (MCAP).')
    parser.add_argument('topics', nargs='*', metavar='TOPIC',
                        help='topics to record (default: %s)' % ' '.join(DEFAULT_TOPICS))
    parser.add_argument('-o', '--output', metavar='DIR',
                        help='bag directory to create (default: rosbag2_<date-time>)')
    parser.add_argument('--flush-interval', type=float, default=0.5, metavar='S',
                        help='seconds between flushes to disk, the most an abrupt kill '
                             'loses (default 0.5)')
    parser.add_argument('--progress-interval', type=float, default=3.0, metavar='S',
                        help='seconds between progress lines on stderr (default 3)')
    parser.add_argument('--duration', type=float, default=None, metavar='S',
                        help='stop after this many seconds')
    parser.add_argument('--recover', metavar='DIR',
                        help='complete the bag a killed recorder left in DIR, then exit')
    return parser.parse_args(argv)


def main(argv=None):
    """Run ``recorder -o DIR [TOPIC ...] [--ros-args ...]``; return the exit status."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    if argv is None:
        argv = sys.argv[1:]
    args = _parse_args(remove_ros_args(['recorder'] + list(argv))[1:])

    def log(text):
        """Print ``text`` on stderr, prefixed."""
        print(f'[recorder] {text}', file=sys.stderr, flush=True)

    if args.recover:
        counts = recover_bag(args.recover)
        log(f'recovered {args.recover}: {sum(counts.values())} messages {counts}')
        return 0
    output = args.output or datetime.datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
    try:
        bag = BagWriter(output)
    except FileExistsError:
        log(f'{output} exists already, not overwriting')
        return 1

    stop = {'signal': None}

    def on_signal(signum, _frame):
        """Remember the signal; the main loop stops and closes the bag."""
        stop['signal'] = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    rclpy.init(args=['recorder'] + list(argv),
               signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('bipedplan_recorder')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    recording = _Recording(node, bag, args.topics or DEFAULT_TOPICS, log)
    log(f'recording {" ".join(recording.wanted)} into {bag.bag_dir}')
    started = time.monotonic()
    next_graph = next_flush = started
    next_progress = started + args.progress_interval
    try:
        while stop['signal'] is None:
            now = time.monotonic()
            if args.duration is not None and now - started >= args.duration:
                break
            if now >= next_graph:
                recording.poll_graph()
                next_graph = now + 0.25
            if now >= next_flush:
                bag.flush()
                next_flush = now + args.flush_interval
            if now >= next_progress:
                print(_progress_line(bag.message_counts(), now - started), file=sys.stderr,
                      flush=True)
                next_progress = now + args.progress_interval
            executor.spin_once(timeout_sec=min(0.05, max(0.0, next_flush - now)))
    finally:
        bag.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    counts = bag.message_counts()
    size = os.path.getsize(bag.mcap_path)
    reason = signal.Signals(stop['signal']).name if stop['signal'] else 'done'
    log(f'stopped ({reason}) after {time.monotonic() - started:.1f} s: '
        f'{sum(counts.values())} messages, {size / 1024:.1f} kB in {bag.mcap_path}')
    for topic, count in counts.items():
        log(f'  {topic:32s} {count:8d}  [{bag.topics[topic]["type"]}]')
    return 0


if __name__ == '__main__':
    sys.exit(main())
