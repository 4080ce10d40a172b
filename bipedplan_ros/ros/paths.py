# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The planner's references as ``nav_msgs/Path`` bytes, and a fast reader of such bytes.

- :func:`sample_plan` evaluates a plan every ``sample_period`` into :class:`ReferenceArrays`;
- :class:`CdrPath` is one ``nav_msgs/Path`` kept as a preallocated serialized buffer (laid
  out by the :data:`~.tables.PATH` table) whose stamps and coordinates are rewritten in
  place through strided numpy views; :class:`ReferenceMessages` holds the four of
  ``planner_node``;
- :func:`read_path` reads the numbers of serialized Path bytes (what a ``raw=True``
  subscription delivers) without building a message.
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import math
import struct
from typing import Any

import numpy as np

from .cdr import CdrWriter, ENCAPSULATION, HEAD, leaves, packed_format, read_u32, Template
from .checks import stamp_to_ns
from .tables import HEADER, PATH, POSE, POSE_STAMPED, TIME
from ..core.constants import NS_PER_S
from ..fast.poses import write_poses
from ..fast.sampling import ALL_FINITE, FOOT_TIMES_FINITE

__all__ = ['CdrPath', 'MAX_POSES', 'PathArrays', 'ReferenceArrays', 'ReferenceMessages',
           'path_arrays', 'read_path', 'sample_plan']

#: Largest number of poses per reference path (a guard against a tiny sample_period with a
#: long horizon producing megabyte messages at the state rate).
MAX_POSES = 20000

_STAMP = struct.Struct(packed_format(TIME))          # sec, nanosec
_COUNT = struct.Struct('<I')                         # a sequence's length
_POSE = struct.Struct(packed_format(POSE))           # position x y z, orientation x y z w
_SEC, _NANOSEC = (field.dtype for _, field in TIME.fields)
_COORDINATES = {field.dtype for _, field in leaves(POSE)}
(_COORDINATE,) = _COORDINATES                        # (one type, for the strided views)
_POSE_WIDTH = len(leaves(POSE))
_IDENTITY = {'orientation': {'w': 1.0}}
_NONE = np.zeros(0)                                  # (a column not given)


def _path_layout(frame_id: str, count: int) -> tuple[bytearray, dict[str, Any]]:
    """An all-zero Path of ``count`` >= 3 poses, and the offsets of its parts.

    Orientations are the identity and every frame is ``frame_id``; the offsets are those of its
    count, pose stamps and poses.
    """
    writer = CdrWriter(record=True)
    pose = {'header': {'frame_id': frame_id}, 'pose': _IDENTITY}
    writer.write(PATH, {'header': {'frame_id': frame_id}, 'poses': [pose] * 3})
    spans = writer.spans
    stamps = [spans[f'poses[{i}].header.stamp'][0] for i in range(3)]
    poses = [spans[f'poses[{i}].pose'][0] for i in range(3)]
    # After the first (whose padding depends on the header's frame), every pose starts
    # at the same alignment and so has the same bytes: the rest repeat the third.
    last = bytes(writer.buf[stamps[2]:])
    if len(last) != stamps[2] - stamps[1]:
        raise RuntimeError('nav_msgs/Path: the poses after the first differ in layout')
    buf = writer.buf + last * (count - 3)
    count_offset = spans['poses'][0]
    _COUNT.pack_into(buf, count_offset, count)
    return buf, {'count': count_offset, 'stamps': stamps, 'poses': poses}


class CdrPath:
    """A ``nav_msgs/Path`` held as its serialized bytes, updated in place.

    The buffer holds ``capacity`` poses (grown by doubling when needed); :meth:`write`
    rewrites the header stamp, the pose count and, through strided numpy views, the pose
    stamps, positions and (optionally) headings; :meth:`data` returns the bytes of the first
    ``count`` poses, ready for ``Publisher.publish``. All pose frames equal ``frame_id``.
    """

    def __init__(self, frame_id: str, capacity: int = 128) -> None:
        self.frame_id = frame_id
        self.count = 0
        self._allocate(max(3, capacity))

    def _allocate(self, capacity: int) -> None:
        """Lay out ``capacity`` poses and make the views of their stamps and poses."""
        buf, offsets = _path_layout(self.frame_id, capacity)
        self.capacity = capacity
        self._buf = buf
        self._count_offset = offsets['count']
        stamps, poses = offsets['stamps'], offsets['poses']
        # The first pose may be padded differently: it is written field by field; all
        # later ones share one stride and are written through strided numpy views.
        self._stride = s = stamps[2] - stamps[1]
        self._size_head = stamps[1]
        n = capacity - 1
        self._first = (np.ndarray((1,), _SEC, buf, stamps[0], (_SEC.itemsize,)),
                       np.ndarray((1,), _NANOSEC, buf, stamps[0] + _SEC.itemsize,
                                  (_NANOSEC.itemsize,)),
                       np.ndarray((1, _POSE_WIDTH), _COORDINATE, buf, poses[0],
                                  (s, _COORDINATE.itemsize)))
        self._sec = np.ndarray((n,), _SEC, buf, stamps[1], (s,))
        self._nsec = np.ndarray((n,), _NANOSEC, buf, stamps[1] + _SEC.itemsize, (s,))
        self._pose = np.ndarray((n, _POSE_WIDTH), _COORDINATE, buf, poses[1],
                                (s, _COORDINATE.itemsize))
        self._turned = False          # some heading is not the identity

    def size(self, count: int) -> int:
        """Length of the serialized message with ``count`` poses [bytes]."""
        if count == 0:
            return self._count_offset + 4
        return self._size_head + (count - 1) * self._stride

    def write(self, stamp_ns: int, pose_ns: np.ndarray, xy: np.ndarray, z: Any = 0.0,
              yaw: np.ndarray | None = None) -> None:
        """Set the header stamp and all poses.

        Args:
            stamp_ns: Header stamp [ns].
            pose_ns: (N,) integer stamps of the poses [ns].
            xy: (N, 2) horizontal positions [m], or (N, 3) positions (then ``z`` is unused).
            z: Height of every pose [m], a scalar or an (N,) array.
            yaw: (N,) headings [rad] or None for the identity orientation.
        """
        count = len(pose_ns)
        if count > self.capacity:
            self._allocate(max(count, 2 * self.capacity))
        buf = self._buf
        _STAMP.pack_into(buf, HEAD, *divmod(int(stamp_ns), NS_PER_S))
        _COUNT.pack_into(buf, self._count_offset, count)
        self.count = count
        if count == 0:
            return
        xy = np.asarray(xy, dtype=float)
        if xy.shape[1] == 3:
            xy, z = xy[:, :2], xy[:, 2]
        scalar_z = isinstance(z, (int, float)) or getattr(z, 'ndim', 1) == 0
        z_column = _NONE if scalar_z else np.asarray(z, dtype=float)
        yaws = _NONE if yaw is None else np.asarray(yaw, dtype=float)
        if len(xy) != count or len(z_column) not in (0, count) or len(yaws) not in (0, count):
            raise ValueError(f'a Path of {count} pose stamps got {len(xy)} positions, '
                             f'{len(z_column)} heights and {len(yaws)} headings')
        write_poses(*self._first, self._sec, self._nsec, self._pose,
                    np.ascontiguousarray(pose_ns, dtype=np.int64), xy, z_column,
                    float(z) if scalar_z else 0.0, not scalar_z, yaws, yaw is not None)
        if yaw is not None:
            self._turned = True
        elif self._turned:
            self._pose[:, 5] = 0.0
            self._pose[:, 6] = 1.0
            self._turned = False

    def data(self) -> bytes:
        """The serialized message (a copy)."""
        return bytes(memoryview(self._buf)[:self.size(self.count)])


@dataclass(frozen=True)
class PathArrays:
    """The numbers of a ``nav_msgs/Path``."""

    stamp_ns: int
    frame_id: str
    times_ns: np.ndarray      # (N,) int64 pose stamps [ns]
    positions: np.ndarray     # (N, 3) [m]
    orientations: np.ndarray  # (N, 4) quaternions x, y, z, w

    @property
    def times(self) -> np.ndarray:
        """(N,) pose stamps [s]."""
        return self.times_ns / NS_PER_S

    @property
    def yaws(self) -> np.ndarray:
        """(N,) headings of the poses [rad]."""
        x, y, z, w = self.orientations.T
        return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


_HEADER_READER = Template(HEADER, ('stamp', 'frame_id'))
_POSE_READER = Template(POSE_STAMPED, ('header', 'pose'))
_AT_SEC = _POSE_READER.paths.index('header.stamp.sec')
_AT_FRAME = _POSE_READER.paths.index('header.frame_id')
_AT_POSE = _POSE_READER.paths.index('pose.position.x')


def read_path(data: bytes) -> PathArrays:
    """Read serialized ``nav_msgs/Path`` bytes (a ``raw=True`` subscription's message).

    Reading the numbers straight from the CDR is far cheaper than ``deserialize_message``
    (which builds every pose as a Python object). Other encodings than XCDR1 little
    endian fall back to ``deserialize_message``.
    """
    if data[:2] != ENCAPSULATION[:2]:
        return _read_path_slow(data)
    (sec, nanosec, frame_id), _, offset = _HEADER_READER.read(data, HEAD)
    count, offset = read_u32(data, offset)
    times = np.empty(count, dtype=np.int64)
    poses = np.empty((count, _POSE_WIDTH))
    # Walk the first two poses; if every later pose has the same frame_id length (always,
    # for a publisher with one frame), they share one stride and are read as strided views.
    walked = []
    for _ in range(min(count, 2)):
        values, offsets, offset = _POSE_READER.read(data, offset)
        walked.append(values)
    if count > 2:
        if _read_strided(data, count, offsets, times, poses):
            del walked[1:]
        else:
            for _ in range(2, count):
                values, _, offset = _POSE_READER.read(data, offset)
                walked.append(values)
    for i, values in enumerate(walked):
        times[i] = values[_AT_SEC] * NS_PER_S + values[_AT_SEC + 1]
        poses[i] = values[_AT_POSE:_AT_POSE + _POSE_WIDTH]
    return PathArrays(sec * NS_PER_S + nanosec, frame_id, times, poses[:, :3], poses[:, 3:])


def _read_strided(data: bytes, count: int, second: list[int], times: np.ndarray,
                  poses: np.ndarray) -> bool:
    """Fill poses 1.. from strided views if they all have the layout of the second.

    ``second``: its offsets, see :meth:`~.cdr.Template.read`.
    """
    stamp, frame, pose = second[_AT_SEC], second[_AT_FRAME], second[_AT_POSE]
    stride = pose + _POSE.size - stamp
    if stamp + (count - 1) * stride > len(data):
        return False
    lengths = np.ndarray((count - 1,), '<u4', data, frame, (stride,))
    if not np.all(lengths == lengths[0]):
        return False
    poses[1:] = np.ndarray((count - 1, _POSE_WIDTH), _COORDINATE, data, pose,
                           (stride, _COORDINATE.itemsize))
    sec = np.ndarray((count - 1,), _SEC, data, stamp, (stride,))
    nsec = np.ndarray((count - 1,), _NANOSEC, data, stamp + _SEC.itemsize, (stride,))
    times[1:] = sec.astype(np.int64) * NS_PER_S + nsec
    return True


def _read_path_slow(data: bytes) -> PathArrays:
    """:func:`read_path` of bytes in another encoding, through rclpy."""
    from nav_msgs.msg import Path
    from rclpy.serialization import deserialize_message

    return path_arrays(deserialize_message(data, Path))


def path_arrays(msg: Any) -> PathArrays:
    """The numbers of a deserialized ``nav_msgs/Path``."""
    times = np.array([stamp_to_ns(p.header.stamp) for p in msg.poses], dtype=np.int64)
    poses = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z,
                       p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z,
                       p.pose.orientation.w] for p in msg.poses]).reshape(-1, 7)
    return PathArrays(stamp_to_ns(msg.header.stamp), msg.header.frame_id, times,
                      poses[:, :3], poses[:, 3:])


# --------------------------------------------------------------------------------------------
# planner references
# --------------------------------------------------------------------------------------------

@dataclass
class ReferenceArrays:
    """A plan sampled for publishing; times relative to the plan's first instant."""

    offsets_ns: np.ndarray     # (N,) pose times minus t0 [ns]
    zmp: np.ndarray            # (N, 2) [m]
    com: np.ndarray            # (N, 2) [m]
    dcm: np.ndarray            # (N, 2) [m]
    foot_offsets_ns: np.ndarray  # (K,) touchdown times minus t0 [ns]
    foot_xy: np.ndarray        # (K, 2) [m]
    foot_yaw: np.ndarray       # (K,) [rad]
    left: np.ndarray | None = None       # (N, 3) [m] left sole, as the ZMP's samples
    left_yaw: np.ndarray | None = None   # (N,) [rad]
    right: np.ndarray | None = None
    right_yaw: np.ndarray | None = None

    foot_times_finite: bool = True  # the touchdown times were (before the conversion)
    # What sample_plan found: every number above finite (None: not known; is_finite checks).
    sampled_finite: bool | None = None

    def is_finite(self) -> bool:
        """True when no number of the sampled plan is NaN or infinite.

        One sum of them all: it is finite if and only if they all are, as these numbers are far
        below 1e300 (one concatenation and one sum cost half the ten sums of each array).
        """
        arrays = [self.zmp.ravel(), self.com.ravel(), self.dcm.ravel(), self.foot_xy.ravel(),
                  self.foot_yaw]
        if self.left is not None:
            arrays += [self.left.ravel(), self.right.ravel(), self.left_yaw, self.right_yaw]
        return self.foot_times_finite and math.isfinite(np.add.reduce(np.concatenate(arrays)))


@functools.lru_cache(maxsize=8)
def _sample_offsets(count: int, sample_period: float) -> tuple[np.ndarray, np.ndarray]:
    """Pose times relative to t0 of ``count`` samples.

    Integer [ns] and float [s] (read only: shared by every plan with that count).
    """
    offsets_ns = np.rint(np.arange(count) * (sample_period * NS_PER_S)).astype(np.int64)
    offsets = offsets_ns / NS_PER_S
    offsets_ns.setflags(write=False)
    offsets.setflags(write=False)
    return offsets_ns, offsets


def sample_plan(plan: Any, sample_period: float) -> ReferenceArrays:
    """Evaluate a :class:`~bipedplan_ros.online.plan.Plan` over its horizon.

    Every ``sample_period`` [s].
    """
    # The horizon's length comes from the plan; the pose times are counted in integer
    # nanoseconds from t0 so that the stamps are spaced by exactly sample_period (absolute
    # float seconds carry rounding of a fraction of a microsecond).
    count = min(plan.sample_count(sample_period), MAX_POSES)
    offsets_ns, offsets = _sample_offsets(count, sample_period)
    times = plan.t0 + offsets
    foot_xy, foot_yaw, foot_times = plan.footstep_arrays()
    sampled = plan.sample(times)
    if sampled is not None:                # (the usual case: one compiled call)
        out, poses, support, foot_offsets_ns, flags = sampled
        return ReferenceArrays(
            offsets_ns=offsets_ns, zmp=out[0], com=out[1], dcm=out[3],
            foot_offsets_ns=foot_offsets_ns, foot_xy=foot_xy, foot_yaw=foot_yaw,
            left=poses[0, :, :3], left_yaw=poses[0, :, 3],
            right=poses[1, :, :3], right_yaw=poses[1, :, 3],
            foot_times_finite=bool(flags & FOOT_TIMES_FINITE),
            sampled_finite=bool(flags & ALL_FINITE))
    out = plan.evaluate(times)
    foot_offsets = (foot_times - plan.t0) * NS_PER_S
    finite = math.isfinite(foot_offsets.sum())
    soles = plan.feet(times)
    return ReferenceArrays(
        offsets_ns=offsets_ns,
        zmp=np.asarray(out['zmp'], dtype=float).reshape(-1, 2),
        com=np.asarray(out['com'], dtype=float).reshape(-1, 2),
        dcm=np.asarray(out['dcm'], dtype=float).reshape(-1, 2),
        foot_offsets_ns=(np.rint(foot_offsets).astype(np.int64) if finite
                         else np.zeros(len(foot_offsets), np.int64)),
        foot_xy=foot_xy,
        foot_yaw=foot_yaw,
        left=soles['left_foot'], left_yaw=soles['left_foot_yaw'],
        right=soles['right_foot'], right_yaw=soles['right_foot_yaw'],
        foot_times_finite=finite,
    )


class ReferenceMessages:
    """The reference paths of ``planner_node`` as reusable serialized buffers."""

    def __init__(self, frame_id: str) -> None:
        self.frame_id = frame_id
        self.zmp = CdrPath(frame_id)
        self.com = CdrPath(frame_id)
        self.dcm = CdrPath(frame_id)
        self.left_foot = CdrPath(frame_id)
        self.right_foot = CdrPath(frame_id)
        self.footsteps = CdrPath(frame_id, capacity=16)

    def write(self, stamp_ns: int, refs: ReferenceArrays, com_height: float) -> None:
        """Stamp every message with ``stamp_ns`` and each pose with its absolute time.

        ZMP and capture point lie on the ground (z = 0), the CoM at ``com_height``, the
        soles where they are planned (z the swing height, oriented by their yaw);
        footholds are stamped with their touchdown time and oriented by their yaw.
        """
        times = refs.offsets_ns + stamp_ns
        self.zmp.write(stamp_ns, times, refs.zmp, 0.0)
        self.com.write(stamp_ns, times, refs.com, com_height)
        self.dcm.write(stamp_ns, times, refs.dcm, 0.0)
        if refs.left is not None:
            self.left_foot.write(stamp_ns, times, refs.left, 0.0, refs.left_yaw)
            self.right_foot.write(stamp_ns, times, refs.right, 0.0, refs.right_yaw)
        self.footsteps.write(stamp_ns, refs.foot_offsets_ns + stamp_ns, refs.foot_xy, 0.0,
                             refs.foot_yaw)
