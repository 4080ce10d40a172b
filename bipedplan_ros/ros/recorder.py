# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Record ROS 2 topics into a rosbag2 directory: ``metadata.yaml`` plus MCAP storage.

``recorder -o DIR [TOPIC ...]`` is the package's stand-in for ``ros2 bag record`` where
rosbag2 is not installed (contract section 4). The bag's format, and why an abrupt kill
loses at most the last ``--flush-interval`` (default 0.5 s), are in ``bag``; reading a
bag cut short and completing it (``recorder --recover DIR``) in ``bag_recovery``. This
module is the node that fills the bag.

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
  node's clock; the bytes are stored unchanged (deserialising the planner's Paths would
  cost more than writing them).
- Every ``--flush-interval`` the bag is flushed; SIGINT and SIGTERM stop the recorder
  cleanly: the last chunk, the summary, the footer and the final ``metadata.yaml`` are
  written.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterable, Sequence
import datetime
import importlib
import os
import signal
import sys
import time
from typing import Any, TYPE_CHECKING

from .bag import (BagWriter, make_metadata, qos_to_dict, read_metadata, ROS_DISTRO,
                  ROSBAG2_VERSION, write_metadata)
from .bag_recovery import iter_mcap_records, mcap_is_complete, recover_bag

if TYPE_CHECKING:
    from rclpy.executors import Executor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile

__all__ = [
    'BagWriter', 'DEFAULT_TOPICS', 'iter_mcap_records', 'main', 'make_metadata',
    'mcap_is_complete', 'qos_to_dict', 'read_metadata', 'recover_bag', 'ROS_DISTRO',
    'ROSBAG2_VERSION', 'write_metadata',
]

#: The planner's references, footsteps and markers, the simulated CoM state, the pushes
#: and the diagnostics (contract sections 2 and 3); relative, so a namespace moves them.
DEFAULT_TOPICS = (
    'zmp_reference', 'com_reference', 'dcm_reference', 'footsteps', 'plan_markers',
    'com_state', 'push', '/diagnostics',
)

#: How often the graph is looked at for new topics and publishers [s].
GRAPH_POLL_INTERVAL = 0.25
#: The longest one spin waits for a message, so the loop sees signals and timers [s].
SPIN_TIMEOUT = 0.05


def _log(text: str) -> None:
    """Print ``text`` on stderr, prefixed."""
    print(f'[recorder] {text}', file=sys.stderr, flush=True)


def _message_class(msgtype: str) -> type:
    """Import the rclpy message class of ``pkg/msg/Name``."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def _adapted_qos(publisher_infos: Iterable[Any]) -> QoSProfile:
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


def _weaker(new: QoSProfile, old: QoSProfile) -> bool:
    """Return whether QoS ``new`` accepts publishers that ``old`` cannot match."""
    return (int(new.reliability) > int(old.reliability)
            or int(new.durability) > int(old.durability))


class _Recording:
    """The recorder node's state: wanted topics, subscriptions and the bag."""

    def __init__(self, node: Node, bag: BagWriter, topics: Iterable[str],
                 log: Callable[[str], None]) -> None:
        """Keep the node, the ``BagWriter`` and the resolved topic names."""
        self.node = node
        self.bag = bag
        self.log = log
        self.wanted: list[str] = []
        for name in topics:
            resolved = node.resolve_topic_name(name)
            if resolved not in self.wanted:
                self.wanted.append(resolved)
        self.subscriptions: dict[str, tuple[Any, QoSProfile]] = {}  # topic -> (sub, qos)
        self.warned: set[tuple[str, str]] = set()

    def _callback(self, topic: str) -> Callable[[bytes], None]:
        """Return the raw-CDR callback that writes messages of ``topic``."""
        clock = self.node.get_clock()

        def callback(data: bytes) -> None:
            """Write the CDR bytes stamped with the receive time."""
            self.bag.write(topic, clock.now().nanoseconds, data)
        return callback

    def _warn_once(self, kind: str, topic: str, text: str) -> None:
        """Log ``text`` the first time a warning of ``kind`` comes up for ``topic``."""
        if (kind, topic) not in self.warned:
            self.warned.add((kind, topic))
            self.log(text)

    def poll_graph(self) -> None:
        """Subscribe to wanted topics that gained publishers; adapt QoS to new offers."""
        types = dict(self.node.get_topic_names_and_types())
        for topic in self.wanted:
            if topic not in types:
                continue
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            msgtype = types[topic][0]
            if len(types[topic]) > 1:
                self._warn_once('types', topic,
                                f'{topic} has several types {types[topic]}; recording {msgtype}')
            if topic not in self.subscriptions:
                self._subscribe(topic, msgtype, infos)
            else:
                self._follow_offers(topic, infos)

    def _follow_offers(self, topic: str, infos: Sequence[Any]) -> None:
        """List new offers of a recorded topic; resubscribe if one needs weaker QoS."""
        subscription, qos = self.subscriptions[topic]
        msgtype = self.bag.topics[topic]['type']
        wanted_qos = _adapted_qos([i for i in infos if i.topic_type == msgtype] or infos)
        seen = self.bag.topics[topic]['qos']
        new = [q for q in (qos_to_dict(i.qos_profile) for i in infos) if q not in seen]
        if new:  # every offer seen during the recording, as publishers come and go
            self.bag.update_offered_qos(topic, seen + new)
        if _weaker(wanted_qos, qos):
            self.log(f'{topic}: a new publisher needs weaker QoS; resubscribing')
            self.node.destroy_subscription(subscription)
            self._create(topic, msgtype, wanted_qos)

    def _subscribe(self, topic: str, msgtype: str, infos: Sequence[Any]) -> None:
        """Add ``topic`` to the bag and subscribe to it with QoS matched to ``infos``."""
        if not self.bag.has_type(msgtype):
            self._warn_once('type', topic,
                            f'{topic}: type {msgtype} is not in the Jazzy typestore; skipped')
            return
        try:
            _message_class(msgtype)
        except (ImportError, AttributeError, ValueError):
            self._warn_once('import', topic, f'{topic}: cannot import {msgtype}; skipped')
            return
        same_type = [i for i in infos if i.topic_type == msgtype] or infos
        self.bag.add_topic(topic, msgtype, [qos_to_dict(i.qos_profile) for i in infos],
                           str(same_type[0].topic_type_hash) or None)
        qos = _adapted_qos(same_type)
        self._create(topic, msgtype, qos)
        self.log(f'subscribed to {topic} [{msgtype}] '
                 f'{qos.reliability.name.lower()} {qos.durability.name.lower()}')

    def _create(self, topic: str, msgtype: str, qos: QoSProfile) -> None:
        """Create the raw subscription and remember it with its QoS."""
        subscription = self.node.create_subscription(
            _message_class(msgtype), topic, self._callback(topic), qos, raw=True)
        self.subscriptions[topic] = (subscription, qos)


def _progress_line(counts: dict[str, int], elapsed: float) -> str:
    """Format ``{topic: count}`` as one progress line."""
    parts = ' '.join(f'{topic}={count}' for topic, count in counts.items())
    return f'[recorder] {elapsed:6.1f} s  {sum(counts.values())} msgs  {parts or "(waiting)"}'


def _parse_args(argv: Sequence[str]) -> argparse.Namespace:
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


class _StopSignal:
    """The SIGINT or SIGTERM that asked the recorder to stop, once one has."""

    def __init__(self) -> None:
        """Catch SIGINT and SIGTERM from now on."""
        self.signum: int | None = None
        signal.signal(signal.SIGINT, self._on_signal)
        signal.signal(signal.SIGTERM, self._on_signal)

    def _on_signal(self, signum: int, _frame: Any) -> None:
        """Remember the signal; the main loop stops and closes the bag."""
        self.signum = signum


def _spin(executor: Executor, recording: _Recording, args: argparse.Namespace,
          stop: _StopSignal, started: float) -> None:
    """Poll the graph, flush the bag and print progress until a signal or ``--duration``."""
    bag = recording.bag
    next_graph = next_flush = started
    next_progress = started + args.progress_interval
    while stop.signum is None:
        now = time.monotonic()
        if args.duration is not None and now - started >= args.duration:
            break
        if now >= next_graph:
            recording.poll_graph()
            next_graph = now + GRAPH_POLL_INTERVAL
        if now >= next_flush:
            bag.flush()
            next_flush = now + args.flush_interval
        if now >= next_progress:
            print(_progress_line(bag.message_counts(), now - started), file=sys.stderr,
                  flush=True)
            next_progress = now + args.progress_interval
        executor.spin_once(timeout_sec=min(SPIN_TIMEOUT, max(0.0, next_flush - now)))


def _record(bag: BagWriter, args: argparse.Namespace, argv: Sequence[str],
            stop: _StopSignal) -> float:
    """Record into ``bag`` with a node of its own, then close it; return the start [s]."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    # The recorder's own handlers stop it, so that the bag is closed before rclpy shuts down.
    rclpy.init(args=['recorder'] + list(argv),
               signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('bipedplan_recorder')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    recording = _Recording(node, bag, args.topics or DEFAULT_TOPICS, _log)
    _log(f'recording {" ".join(recording.wanted)} into {bag.bag_dir}')
    started = time.monotonic()
    try:
        _spin(executor, recording, args, stop, started)
    finally:
        bag.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return started


def _report(bag: BagWriter, signum: int | None, started: float) -> None:
    """Log why the recorder stopped and what the bag holds, topic by topic."""
    counts = bag.message_counts()
    size = os.path.getsize(bag.mcap_path)
    reason = signal.Signals(signum).name if signum else 'done'
    _log(f'stopped ({reason}) after {time.monotonic() - started:.1f} s: '
         f'{sum(counts.values())} messages, {size / 1024:.1f} kB in {bag.mcap_path}')
    for topic, count in counts.items():
        _log(f'  {topic:32s} {count:8d}  [{bag.topics[topic]["type"]}]')


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``recorder -o DIR [TOPIC ...] [--ros-args ...]``; return the exit status."""
    from rclpy.utilities import remove_ros_args

    if argv is None:
        argv = sys.argv[1:]
    args = _parse_args(remove_ros_args(['recorder'] + list(argv))[1:])
    if args.recover:
        counts = recover_bag(args.recover)
        _log(f'recovered {args.recover}: {sum(counts.values())} messages {counts}')
        return 0
    output = args.output or datetime.datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
    try:
        bag = BagWriter(output)
    except FileExistsError:
        _log(f'{output} exists already, not overwriting')
        return 1
    stop = _StopSignal()
    started = _record(bag, args, argv, stop)
    _report(bag, stop.signum, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())
