# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The ``recorder`` console script against a live publisher process, through real DDS."""

from __future__ import annotations

import importlib
import os
import signal
import subprocess
import sys
import time

from mcap.reader import make_reader
from mcap.records import Channel, Message
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from recording_helpers import published_messages, record_session, RECORDER
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError
from std_msgs.msg import String
import yaml

from bipedplan_ros.ros.recorder import (BagWriter, iter_mcap_records, mcap_is_complete,
                                        read_metadata)
from bipedplan_ros.tools.plotting import plot_bag

TOPIC_TYPES = {
    '/zmp_reference': 'nav_msgs/msg/Path',
    '/com_reference': 'nav_msgs/msg/Path',
    '/dcm_reference': 'nav_msgs/msg/Path',
    '/footsteps': 'nav_msgs/msg/Path',
    '/plan_markers': 'visualization_msgs/msg/MarkerArray',
    '/com_state': 'nav_msgs/msg/Odometry',
    '/push': 'geometry_msgs/msg/Vector3Stamped',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}
LATCHED = ('/zmp_reference', '/com_reference', '/dcm_reference', '/footsteps')
BEST_EFFORT = ('/com_state',)


def message_class(msgtype) -> type:
    """Import the rclpy class of ``pkg/msg/Name``."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def bag_messages_rosbags(bag) -> dict[str, list[bytes]]:
    """Return ``{topic: [CDR bytes]}`` read with rosbags' reader, in time order."""
    messages = {}
    with Reader(bag) as reader:
        for connection, _, raw in reader.messages():
            messages.setdefault(connection.topic, []).append(bytes(raw))
    return messages


def metadata_counts(bag) -> dict[str, int]:
    """Return ``{topic: message_count}`` from metadata.yaml."""
    return {t['topic_metadata']['name']: t['message_count']
            for t in read_metadata(bag)['topics_with_message_count']}


def is_subsequence(recorded, published) -> bool:
    """Return whether ``recorded`` occurs in ``published`` in order."""
    remaining = iter(published)
    return all(any(item == candidate for candidate in remaining) for item in recorded)


@pytest.fixture(scope='module')
def clean_session(tmp_path_factory) -> dict:
    """Record the default topics from a publisher process; stop the recorder with SIGINT."""
    return record_session(str(tmp_path_factory.mktemp('sigint')), stop='SIGINT')


@pytest.fixture(scope='module')
def killed_session(tmp_path_factory) -> dict:
    """Record the default topics at 40 Hz and SIGKILL the recorder 2.5 s into the stream."""
    return record_session(str(tmp_path_factory.mktemp('sigkill')), stop='SIGKILL',
                          rounds=400, rate=40.0, kill_after=2.5)


def test_sigint_leaves_a_complete_bag(clean_session) -> None:
    """After SIGINT the recorder exits 0 with a summary, and the MCAP has its footer."""
    assert clean_session['returncode'] == 0, clean_session['stderr']
    assert 'stopped (SIGINT)' in clean_session['stderr']
    assert '/zmp_reference=' in clean_session['stderr']  # progress lines were printed
    info = read_metadata(clean_session['bag'])
    mcap_path = os.path.join(clean_session['bag'], info['relative_file_paths'][0])
    assert mcap_is_complete(mcap_path)
    with open(mcap_path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and summary.statistics.message_count == info['message_count']


def test_metadata_is_rosbag2_v8_with_types_and_offered_qos(clean_session) -> None:
    """metadata.yaml is version 8 MCAP with every topic's type, hash and offered QoS."""
    info = read_metadata(clean_session['bag'])
    assert info['version'] == 8 and info['storage_identifier'] == 'mcap'
    assert info['ros_distro'] == 'jazzy'
    topics = {t['topic_metadata']['name']: t['topic_metadata']
              for t in info['topics_with_message_count']}
    assert {name: t['type'] for name, t in topics.items()} == TOPIC_TYPES
    for name, topic in topics.items():
        assert topic['serialization_format'] == 'cdr'
        assert topic['type_description_hash'].startswith('RIHS01_')
        (offer,) = yaml.safe_load(topic['offered_qos_profiles'])
        assert offer['reliability'] == (2 if name in BEST_EFFORT else 1)   # 1 = reliable
        assert offer['durability'] == (1 if name in LATCHED else 2)        # 1 = latched
    assert info['message_count'] == sum(metadata_counts(clean_session['bag']).values())
    assert info['files'][0]['message_count'] == info['message_count']


def deserialised(topic_type, data) -> list:
    """Return the rclpy messages of a list of CDR byte strings."""
    cls = message_class(topic_type)
    return [deserialize_message(raw, cls) for raw in data]


def test_rosbags_reads_every_message_equal_to_what_was_published(clean_session) -> None:
    """Every message rosbags reads deserialises (rclpy) equal to the one published, in order."""
    published = published_messages(clean_session['log'])
    recorded = bag_messages_rosbags(clean_session['bag'])
    assert set(recorded) == set(TOPIC_TYPES)
    for topic, data in recorded.items():
        msgtype, sent = published[topic]
        got, expected = deserialised(msgtype, data), deserialised(msgtype, sent)
        assert is_subsequence(got, expected), topic
        if topic in BEST_EFFORT:
            assert len(got) >= len(expected) // 2, topic
        else:
            # Reliable: everything published once matched, plus the latched plan.
            assert got == expected, topic


def test_latched_plan_published_before_the_recorder_started_is_in_the_bag(clean_session) -> None:
    """The transient-local plan published before the recorder existed is its first message."""
    published = published_messages(clean_session['log'])
    recorded = bag_messages_rosbags(clean_session['bag'])
    for topic in LATCHED:
        msgtype, sent = published[topic]
        assert deserialised(msgtype, recorded[topic][:1]) == deserialised(msgtype, sent[:1])


def test_metadata_counts_match_both_readers(clean_session) -> None:
    """metadata.yaml counts equal what rosbags and the mcap reader find, with the same bytes."""
    bag = clean_session['bag']
    counts = metadata_counts(bag)
    by_rosbags = bag_messages_rosbags(bag)
    assert {t: len(m) for t, m in by_rosbags.items()} == counts
    info = read_metadata(bag)
    by_mcap = {}
    with open(os.path.join(bag, info['relative_file_paths'][0]), 'rb') as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == 'ros2'
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            assert schema.encoding == 'ros2msg' and schema.name == TOPIC_TYPES[channel.topic]
            assert channel.message_encoding == 'cdr'
            assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
            by_mcap.setdefault(channel.topic, []).append(message.data)
    assert by_mcap == by_rosbags


def test_sigkill_loses_at_most_the_last_second(killed_session) -> None:
    """A SIGKILLed recorder leaves metadata and MCAP chunks, readable up to the last flush."""
    assert killed_session['returncode'] == -9
    bag = killed_session['bag']
    info = read_metadata(bag)
    mcap_path = os.path.join(bag, info['relative_file_paths'][0])
    assert not mcap_is_complete(mcap_path)
    with pytest.raises(ReaderError):
        with Reader(bag):
            pass
    records = list(iter_mcap_records(mcap_path))
    topics = {r.id: r.topic for r in records if isinstance(r, Channel)}
    messages = [r for r in records if isinstance(r, Message)]
    # metadata.yaml was rewritten after the last flush: it counts exactly what is there.
    assert len(messages) == info['message_count'] > 0
    last = max(m.log_time for m in messages) * 1e-9
    assert killed_session['stop_time'] - last < 1.0
    published = published_messages(killed_session['log'])
    for topic in set(topics.values()):
        msgtype, sent = published[topic]
        data = [m.data for m in messages if topics[m.channel_id] == topic]
        assert is_subsequence(deserialised(msgtype, data), deserialised(msgtype, sent)), topic


def test_plot_reads_a_killed_bag_as_it_is(killed_session, tmp_path) -> None:
    """``plot_bag`` reads a killed bag without recovering it and leaves the bag untouched."""
    mcap_path = os.path.join(killed_session['bag'],
                             read_metadata(killed_session['bag'])['relative_file_paths'][0])
    size = os.path.getsize(mcap_path)
    out = str(tmp_path / 'killed.png')
    plot_bag(killed_session['bag'], out)
    assert os.path.getsize(out) > 20_000
    assert os.path.getsize(mcap_path) == size and not mcap_is_complete(mcap_path)


def test_recover_makes_a_killed_bag_complete_for_rosbags(killed_session, tmp_path) -> None:
    """``recorder --recover`` rewrites a killed bag so rosbags reads all it had."""
    bag = str(tmp_path / 'copy')
    subprocess.run(['cp', '-r', killed_session['bag'], bag], check=True)
    before = metadata_counts(bag)
    result = subprocess.run([RECORDER, '--recover', bag], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    assert metadata_counts(bag) == before
    assert {t['topic_metadata']['name']: t['topic_metadata']['type']
            for t in read_metadata(bag)['topics_with_message_count']} == TOPIC_TYPES
    assert {t: len(m) for t, m in bag_messages_rosbags(bag).items()} == \
        {t: c for t, c in before.items() if c}


def test_namespace_explicit_topics_and_sigterm(tmp_path) -> None:
    """Relative names follow a namespace, explicit topics come from the graph, SIGTERM is clean."""
    session = record_session(str(tmp_path), stop='SIGTERM', rounds=10, rate=20.0,
                             topics=('com_state', 'zmp_reference'),
                             ros_args=('-r', '__ns:=/robot1'))
    assert session['returncode'] == 0, session['stderr']
    assert 'stopped (SIGTERM)' in session['stderr']
    counts = metadata_counts(session['bag'])
    assert set(counts) == {'/robot1/com_state', '/robot1/zmp_reference'}
    published = published_messages(session['log'])
    recorded = bag_messages_rosbags(session['bag'])
    msgtype, sent = published['/zmp_reference']
    assert deserialised(msgtype, recorded['/robot1/zmp_reference']) == deserialised(msgtype, sent)
    assert counts['/robot1/zmp_reference'] == 11


def test_existing_output_directory_is_refused(tmp_path) -> None:
    """The recorder never overwrites: an existing output directory makes it exit 1."""
    result = subprocess.run([sys.executable, '-c',
                             'import sys; from bipedplan_ros.ros.recorder import main; '
                             'sys.exit(main(sys.argv[1:]))', '-o', str(tmp_path)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 1 and 'exists already' in result.stderr


def test_recording_of_the_live_planner_and_robot(tmp_path) -> None:
    """planner_node and sim_node recorded for a few seconds give a bag that reads and plots."""
    bindir = os.path.dirname(RECORDER)
    nodes = [os.path.join(bindir, name) for name in ('planner_node', 'sim_node')]
    if not all(os.path.exists(n) for n in nodes):
        pytest.skip('planner_node / sim_node are not installed')
    bag = str(tmp_path / 'bag')
    logs = [open(tmp_path / f'{i}.log', 'w', encoding='utf-8') for i in range(3)]
    processes = [subprocess.Popen([n], stdout=log, stderr=subprocess.STDOUT)
                 for n, log in zip(nodes, logs)]
    processes.append(subprocess.Popen([RECORDER, '-o', bag], stderr=logs[2]))
    try:
        deadline = time.monotonic() + 40
        counts = {}
        while time.monotonic() < deadline:    # (polls the bag the recorder flushes)
            if os.path.exists(os.path.join(bag, 'metadata.yaml')):
                counts = metadata_counts(bag)   # rewritten at every flush
                if counts.get('/zmp_reference', 0) >= 20 and counts.get('/com_state', 0) >= 20:
                    break
            time.sleep(0.1)
    finally:
        for process in reversed(processes):
            process.send_signal(signal.SIGINT)
        codes = []
        for process in reversed(processes):
            try:
                codes.append(process.wait(timeout=20))
            except subprocess.TimeoutExpired:
                process.kill()           # (a process that ignores SIGINT fails the test)
                codes.append(process.wait())
        for log in logs:
            log.close()
    assert codes[0] == 0, (tmp_path / '2.log').read_text()
    counts = metadata_counts(bag)
    assert counts['/zmp_reference'] >= 20 and counts['/com_state'] >= 20, counts
    topics = {t['topic_metadata']['name']: t['topic_metadata']
              for t in read_metadata(bag)['topics_with_message_count']}
    (offer,) = yaml.safe_load(topics['/zmp_reference']['offered_qos_profiles'])
    assert (offer['reliability'], offer['durability']) == (1, 1)
    assert {t: len(m) for t, m in bag_messages_rosbags(bag).items()} == \
        {t: c for t, c in counts.items() if c}
    out = str(tmp_path / 'live.png')
    plot_bag(bag, out)
    assert os.path.getsize(out) > 20_000


def test_a_bag_cut_at_any_byte_reads_as_a_prefix_of_its_messages(tmp_path) -> None:
    """Wherever an MCAP file is cut, the streaming reader yields a prefix of its messages."""
    bag = BagWriter(str(tmp_path / 'bag'), fsync=False)
    bag.add_topic('/chatter', 'std_msgs/msg/String')
    payloads = []
    for i in range(60):
        payloads.append(serialize_message(String(data=f'message {i} ' + 'x' * (i % 7))))
        bag.write('/chatter', 1_000_000_000 + i, payloads[-1])
        if i % 5 == 4:
            bag.flush()
    bag.close()
    with open(bag.mcap_path, 'rb') as stream:
        data = stream.read()
    cut_path = str(tmp_path / 'cut.mcap')
    lengths = set()
    for cut in range(0, len(data) - 8, 11):
        with open(cut_path, 'wb') as stream:
            stream.write(data[:cut])
        try:
            got = [r.data for r in iter_mcap_records(cut_path) if isinstance(r, Message)]
        except Exception as error:  # noqa: BLE001
            raise AssertionError(f'cut at byte {cut}: {error!r}') from error
        assert got == payloads[:len(got)], cut
        lengths.add(len(got))
    assert len(lengths) >= 12  # every flushed chunk shows up as the cut moves on
