# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What a plot needs from a recording: the bag read into arrays, the plans stitched.

The planner publishes a new plan per cycle, each stamped with the state it was planned
from; the executed trajectory is stitched from them (:func:`stitch_plans`: the plan in force
at time t is the latest with stamp <= t). Bags are read with ``rosbags`` (messages
deserialised by its Jazzy typestore); a bag whose recorder was killed (MCAP without footer)
is read record by record instead. A ``bipedplan plan`` JSON is read by
:func:`read_plan_json`, which says what a file is when it is not one. No drawing here (see
:mod:`.plotting`).
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from ..core.constants import FOOT_LENGTH, FOOT_WIDTH
from ..ros.checks import stamp_to_seconds, yaw_from_quaternion

__all__ = ['MARKER_PERIOD', 'REFERENCE_TOPICS', 'break_gaps', 'executed_footholds',
           'foot_sides', 'iter_bag_messages', 'not_capturable_spans', 'read_bag',
           'read_plan_json', 'sample_spacing', 'stitch_plans']

MARKER_PERIOD = 0.25  # [s] between the marker arrays read for the feet's sides

REFERENCE_TOPICS = {'zmp': 'zmp_reference', 'com': 'com_reference', 'dcm': 'dcm_reference'}
_REFERENCE_KEYS = {os.path.basename(v): k for k, v in REFERENCE_TOPICS.items()}


def iter_bag_messages(bag_dir: str, skip: Callable[[str, float], bool] | None = None
                      ) -> Iterator[tuple[str, float, Any]]:
    """Yield ``(topic, receive_time [s], message)`` of every message in a bag, time-ordered.

    Messages are deserialised with rosbags' Jazzy typestore. A bag left by a killed
    recorder (MCAP without summary and footer) is streamed up to its last complete chunk.

    :param skip: optional ``skip(topic, receive_time) -> bool``, asked before a message
        is deserialised; messages it returns True for are left out.
    """
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores

    from ..ros.recorder import mcap_is_complete, read_metadata

    typestore = get_typestore(Stores.ROS2_JAZZY)
    info = read_metadata(bag_dir)
    paths = [os.path.join(bag_dir, p) for p in info['relative_file_paths']]
    if all(mcap_is_complete(p) for p in paths if p.endswith('.mcap')):
        with Reader(bag_dir) as reader:
            for connection, timestamp, raw in reader.messages():
                if connection.msgtype not in typestore.fielddefs or (
                        skip and skip(connection.topic, timestamp * 1e-9)):
                    continue
                yield (connection.topic, timestamp * 1e-9,
                       typestore.deserialize_cdr(raw, connection.msgtype))
        return
    for log_time, topic, msgtype, data in _cut_bag_records(paths, typestore.fielddefs):
        if skip and skip(topic, log_time * 1e-9):
            continue
        yield topic, log_time * 1e-9, typestore.deserialize_cdr(data, msgtype)


def _cut_bag_records(paths: Sequence[str], known: Any) -> list[tuple[int, str, str, bytes]]:
    """Every message of known type in the MCAP files ``paths``, time-ordered.

    As ``(log_time [ns], topic, type, CDR)``, from complete files or not.
    """
    from mcap.records import Channel, Message, Schema

    from ..ros.recorder import iter_mcap_records

    records = []
    for path in paths:
        channels, schemas = {}, {}
        for record in iter_mcap_records(path):
            if isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, Channel):
                channels[record.id] = (record.topic, schemas.get(record.schema_id, ''))
            elif isinstance(record, Message):
                topic, msgtype = channels[record.channel_id]
                if msgtype in known:
                    records.append((record.log_time, topic, msgtype, record.data))
    records.sort(key=lambda r: r[0])
    return records


def _path_arrays(msg: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(times [s], xy [m] of shape (n, 2), yaw [rad])`` of a nav_msgs/Path."""
    poses = msg.poses
    times = np.array([stamp_to_seconds(p.header.stamp) for p in poses])
    xy = np.array([(p.pose.position.x, p.pose.position.y) for p in poses]).reshape(-1, 2)
    yaw = np.array([yaw_from_quaternion(p.pose.orientation) for p in poses])
    return times, xy, yaw


def stitch_plans(plans: Sequence[tuple[float, Any, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """Stitch per-cycle plans into the executed trajectory.

    The plan in force at time t is the latest one whose stamp is <= t, so each plan
    contributes its samples from its own stamp until the next plan's stamp; the first
    plan also contributes what it has before its stamp.

    :param plans: ``(stamp [s], times [s] shape (n,), values shape (n, ...))`` tuples.
    :returns: ``(times, values)`` of the stitched trajectory, time-ordered.
    """
    plans = sorted((p for p in plans if len(p[1])), key=lambda p: p[0])
    pieces_t, pieces_v = [], []
    for i, (stamp, times, values) in enumerate(plans):
        times = np.asarray(times)
        values = np.asarray(values)
        lower = -np.inf if i == 0 else stamp
        upper = plans[i + 1][0] if i + 1 < len(plans) else np.inf
        keep = (times >= lower) & (times < upper)
        pieces_t.append(times[keep])
        pieces_v.append(values[keep])
    if not pieces_t:
        return np.zeros(0), np.zeros((0, 2))
    times = np.concatenate(pieces_t)
    values = np.concatenate(pieces_v)
    order = np.argsort(times, kind='stable')
    return times[order], values[order]


def executed_footholds(footsteps: Sequence[tuple[float, Any, Any, Any]]
                       ) -> list[tuple[float, float, float, float]]:
    """The footholds stepped on, each as the plan in force at its touchdown had it.

    A plan's foothold whose touchdown falls from the plan's stamp up to and including the
    next plan's stamp (to a microsecond): a robot whose states come at fixed periods (a
    lockstep one) has a state, and so a plan, at the very time of a planned touchdown, and
    that plan no longer lists the step it has taken. The last plan's footholds are still to
    come.

    :param footsteps: ``(stamp [s], touchdowns [s] (n,), xy [m] (n, 2), yaw [rad] (n,))``.
    :returns: ``(touchdown [s], x [m], y [m], yaw [rad])`` in touchdown order.
    """
    plans = sorted(footsteps, key=lambda f: f[0])
    executed = []
    for (stamp, times, xy, yaw), after in zip(plans, plans[1:]):
        for t, (x, y), a in zip(times, xy, yaw):
            if stamp <= t <= after[0] + 1e-6:
                executed.append((float(t), float(x), float(y), float(a)))
    return sorted(executed)


def break_gaps(times: Any, values: Any, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Insert NaN rows where consecutive samples are more than 3 ``spacing`` apart.

    So a line is not drawn across time where no plan covered the trajectory.

    :param spacing: the plans' sample period [s].
    """
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    if len(times) < 2 or not spacing > 0:
        return times, values
    gaps = np.nonzero(np.diff(times) > 3.0 * spacing)[0]
    if not len(gaps):
        return times, values
    times = np.insert(times, gaps + 1, np.nan)
    values = np.insert(values, gaps + 1, np.nan, axis=0)
    return times, values


def sample_spacing(plans: Sequence[tuple[float, Any, Any]]) -> float:
    """Return the median sample period [s] of the plans' poses (0 if none has two)."""
    steps = [np.median(np.diff(times)) for _, times, _ in plans if len(times) >= 2]
    return float(np.median(steps)) if steps else 0.0


def not_capturable_spans(diagnostics: Sequence[tuple[float, bool]]
                         ) -> list[tuple[float, float]]:
    """Return ``[(start, end)]`` [s] where the planner reported ERROR "not capturable".

    :param diagnostics: time-ordered ``(time [s], not_capturable: bool)``; a span ends
        at the first report that is not "not capturable" (or at the last report).
    """
    spans, start = [], None
    for t, bad in diagnostics:
        if bad and start is None:
            start = t
        elif not bad and start is not None:
            spans.append((start, t))
            start = None
    if start is not None:
        spans.append((start, diagnostics[-1][0]))
    return spans


def foot_sides(footholds: Sequence[tuple[float, float, float, float]], com_times: Any,
               com_xy: Any, marker_feet: Sequence[tuple[float, float, int]] = ()) -> list[int]:
    """Return +1 (left) or -1 (right) per foothold.

    The side of a footprint marker (``plan_markers``, namespace ``footsteps``, blue left,
    orange right) within 2 cm decides; otherwise a foothold is left if it lies left of the
    CoM at its touchdown time, seen along the foot's yaw; without a CoM trajectory the
    sides alternate, starting from the side the second foothold's offset says.

    :param footholds: ``(touchdown [s], x [m], y [m], yaw [rad])`` tuples.
    :param marker_feet: ``(x [m], y [m], side)`` of footprint markers.
    """
    if not footholds:
        return []
    known = np.array([(x, y) for x, y, _ in marker_feet]).reshape(-1, 2)
    known_side = [side for _, _, side in marker_feet]
    if len(com_times) >= 2 or len(known):
        sides = []
        for t, x, y, yaw in footholds:
            if len(known):
                distance = np.hypot(known[:, 0] - x, known[:, 1] - y)
                nearest = int(np.argmin(distance))
                if distance[nearest] < 0.02:
                    sides.append(known_side[nearest])
                    continue
            if len(com_times) < 2:
                sides.append(-sides[-1] if sides else 1)
                continue
            cx = np.interp(t, com_times, com_xy[:, 0])
            cy = np.interp(t, com_times, com_xy[:, 1])
            lateral = -math.sin(yaw) * (x - cx) + math.cos(yaw) * (y - cy)
            sides.append(1 if lateral >= 0 else -1)
        return sides
    first = 1
    if len(footholds) >= 2:
        _, x0, y0, yaw0 = footholds[0]
        _, x1, y1, _ = footholds[1]
        first = 1 if (-math.sin(yaw0) * (x1 - x0) + math.cos(yaw0) * (y1 - y0)) < 0 else -1
    return [first * (1 if i % 2 == 0 else -1) for i in range(len(footholds))]


class _BagReading:
    """The lists :func:`read_bag` fills while it walks the bag."""

    def __init__(self) -> None:
        self.plans: dict[str, list] = {k: [] for k in REFERENCE_TOPICS}
        self.footsteps: list = []
        self.measured_t: list[float] = []
        self.measured_xy: list[tuple[float, float]] = []
        self.cop_t: list[float] = []
        self.cop_xy: list[tuple[float, float]] = []
        self.pushes: list[tuple[float, float, float]] = []
        self.diagnostics: list[tuple[float, bool]] = []
        self.foot_size: tuple[float, float] | None = None
        self.marker_feet: dict[tuple[float, float], int] = {}
        self.last_markers = -math.inf

    def skip(self, topic: str, received: float) -> bool:
        """Return True for marker arrays closer than MARKER_PERIOD to the last one read."""
        # Footprint markers only tell the feet's sides: a few per second are plenty.
        if not topic.endswith('plan_markers'):
            return False
        if received - self.last_markers < MARKER_PERIOD:
            return True
        self.last_markers = received
        return False

    def take(self, name: str, received: float, msg: Any) -> None:
        """File one message of topic ``name`` (its last name component)."""
        stamp = stamp_to_seconds(msg.header.stamp) if hasattr(msg, 'header') else 0.0
        if name in _REFERENCE_KEYS:
            times, xy, _ = _path_arrays(msg)
            self.plans[_REFERENCE_KEYS[name]].append((stamp, times, xy))
        elif name == 'footsteps':
            self.footsteps.append((stamp, *_path_arrays(msg)))
        elif name == 'com_state':
            self.measured_t.append(stamp or received)
            self.measured_xy.append((msg.pose.pose.position.x, msg.pose.pose.position.y))
        elif name == 'measured_zmp':
            self.cop_t.append(stamp or received)
            self.cop_xy.append((msg.point.x, msg.point.y))
        elif name == 'push':
            self.pushes.append((stamp or received, msg.vector.x, msg.vector.y))
        elif name == 'diagnostics':
            for status in msg.status:
                if status.name.endswith(': planner') or status.hardware_id in ('bipedplan', ''):
                    bad = status.level >= 2 and 'not capturable' in status.message
                    self.diagnostics.append((stamp or received, bad))
        elif name == 'plan_markers':
            for marker in msg.markers:
                if marker.type == 1 and marker.ns == 'footsteps' and marker.scale.x > 0:
                    self.foot_size = self.foot_size or (marker.scale.x, marker.scale.y)
                    key = (round(marker.pose.position.x, 3), round(marker.pose.position.y, 3))
                    self.marker_feet[key] = 1 if marker.color.b > marker.color.r else -1


def read_bag(bag_dir: str) -> dict[str, Any]:
    """Read what the plot needs from a bag; return a dictionary of arrays and lists.

    Keys: ``plans`` (``{'zmp'|'com'|'dcm': [(stamp, times, xy)]}``), ``footsteps``
    (``[(stamp, times, xy, yaw)]``), ``measured`` (``(times, xy)``), ``measured_zmp``
    (``(times, xy)`` of the robot's centre of pressure, empty without one), ``pushes``
    (``[(t, vx, vy)]``), ``diagnostics`` (``[(t, not_capturable)]``), ``foot_size``
    (length, width [m]: the markers', else the planner's foot) and ``marker_feet``
    (``[(x, y, side)]`` of footprint markers).
    """
    reading = _BagReading()
    for topic, received, msg in iter_bag_messages(bag_dir, skip=reading.skip):
        reading.take(topic.rsplit('/', 1)[-1], received, msg)
    reading.diagnostics.sort(key=lambda d: d[0])
    return {
        'plans': reading.plans, 'footsteps': reading.footsteps,
        'measured': (np.array(reading.measured_t),
                     np.array(reading.measured_xy).reshape(-1, 2)),
        'measured_zmp': (np.array(reading.cop_t), np.array(reading.cop_xy).reshape(-1, 2)),
        'pushes': reading.pushes, 'diagnostics': reading.diagnostics,
        'foot_size': reading.foot_size or (FOOT_LENGTH, FOOT_WIDTH),
        'marker_feet': [(x, y, side) for (x, y), side in reading.marker_feet.items()],
    }


def _what_it_is(json_path: str, text: str) -> str:
    """What a file that is not JSON is, with what to do instead ('' when unknown)."""
    import yaml

    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        return ''
    if not isinstance(data, dict):
        return ''
    if os.path.basename(json_path) == 'metadata.yaml':
        return ('this is the metadata of a rosbag2, not a plan JSON: give the bag directory '
                f'{os.path.dirname(json_path) or "."!r}')
    if 'steps' in data or 'model' in data or 'initial_state' in data:
        return ('this is a scenario file, not a plan JSON: plan it first with `bipedplan plan '
                f'{json_path} --json plan.json`, then `bipedplan plot plan.json`')
    return ''


def read_plan_json(json_path: str) -> dict[str, Any]:
    """The plan in a ``bipedplan plan --json`` file, with its ``t``, ``zmp`` and ``com``.

    :raises ValueError: if it is not such a file, saying what it is instead where it can
        (a scenario YAML, a bag's metadata.yaml).
    :raises OSError: if it cannot be read.
    """
    with open(json_path, encoding='utf-8') as stream:
        text = stream.read()
    try:
        plan = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(_what_it_is(json_path, text) or (
            'not a `bipedplan plan` JSON file nor a rosbag2 directory (invalid JSON: '
            f'{exc.msg} at line {exc.lineno} column {exc.colno})')) from None
    missing = [key for key in ('t', 'zmp', 'com')
               if not isinstance(plan, dict) or key not in plan]
    if missing:
        raise ValueError(f'not a `bipedplan plan` JSON file: it has no {", ".join(missing)}')
    return plan
