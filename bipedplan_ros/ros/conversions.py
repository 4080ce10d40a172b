# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Numpy <-> ROS messages for the nodes; no Node, no planning.

Three groups:

- input: ``nav_msgs/Odometry`` -> :class:`StateSample`, ``geometry_msgs/PoseStamped`` ->
  goal ``(x, y, yaw)``, ``nav_msgs/Path`` -> footholds, each with a ``*_problem`` helper that
  returns the reason a message is unusable (or ``None``), so the node can ignore, count and
  report bad input instead of raising;
- references: :class:`CdrPath`, a ``nav_msgs/Path`` kept as a preallocated CDR buffer whose
  pose stamps and coordinates are updated in place and published as bytes, and
  :class:`ReferenceMessages`, the four reference paths of the planner;
- :func:`read_path`, a fast reader of serialized ``nav_msgs/Path`` bytes (what a
  ``raw=True`` subscription delivers), and :class:`MarkerBuilder` for RViz / Foxglove.

Why CDR buffers: with rclpy, building a 200-pose ``Path`` costs 1.2-1.4 ms and publishing a
prebuilt 75-pose one 0.7 ms (the Python -> C conversion of every pose), while publishing the
same message as bytes costs 5 us. The buffer is laid out once, exactly as
``rclpy.serialization.serialize_message`` lays it out (XCDR1, little endian; the tests
compare the bytes), and a reference update only rewrites stamps and coordinates through
strided numpy views.
"""

from __future__ import annotations

import functools
import math
import struct
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

#: A state or goal farther than this from the origin is absurd [m].
MAX_POSITION = 1.0e4
#: A CoM faster than this is absurd [m/s].
MAX_SPEED = 50.0
#: A quaternion whose norm is this far from 1 is garbage rather than rounding noise.
QUATERNION_TOLERANCE = 0.1

_NS = 1_000_000_000
_CDR_LE = b'\x00\x01\x00\x00'


# --------------------------------------------------------------------------------------------
# time stamps and quaternions
# --------------------------------------------------------------------------------------------

def stamp_to_ns(stamp: Any) -> int:
    """Integer nanoseconds of a ``builtin_interfaces/Time``."""
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def ns_to_seconds(ns: int) -> float:
    """Seconds [s] of an integer nanosecond time."""
    return ns / _NS


def set_stamp(stamp: Any, ns: int) -> None:
    """Write integer nanoseconds into a ``builtin_interfaces/Time`` in place."""
    stamp.sec, stamp.nanosec = divmod(int(ns), _NS)


def quaternion_problem(q: Any) -> str | None:
    """Why a ``geometry_msgs/Quaternion`` is not a rotation, or ``None`` if it is one."""
    values = (q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in values):
        return f'non-finite orientation {values}'
    norm = math.sqrt(sum(v * v for v in values))
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        return f'orientation quaternion has norm {norm:.3g}, not 1'
    return None


def yaw_from_quaternion(q: Any) -> float:
    """Heading [rad] about z of a (normalised on the fly) ``geometry_msgs/Quaternion``."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def rotate_vector(q: Any, v: Sequence[float]) -> np.ndarray:
    """Rotate a 3-vector by the unit quaternion ``q`` (normalised first): R(q) v."""
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    x, y, z, w = q.x / norm, q.y / norm, q.z / norm, q.w / norm
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    return rotation @ np.asarray(v, dtype=float)


def _frame_problem(what: str, frame_id: str, world_frame: str) -> str | None:
    if frame_id != world_frame:
        return f"{what} frame '{frame_id}' is not world_frame '{world_frame}'"
    return None


def _vector_problem(what: str, values: Sequence[float], limit: float, unit: str) -> str | None:
    if not all(math.isfinite(v) for v in values):
        return f'non-finite {what} {tuple(values)}'
    magnitude = math.hypot(*values)
    if magnitude > limit:
        return f'absurd {what} {magnitude:.3g} {unit} (limit {limit:g} {unit})'
    return None


# --------------------------------------------------------------------------------------------
# inputs
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class StateSample:
    """A measured CoM state in the world frame."""

    stamp_ns: int            # header stamp [ns]
    t: float                 # the same stamp [s]
    position: np.ndarray     # (2,) CoM position x, y [m]
    velocity: np.ndarray     # (2,) CoM velocity in the world frame [m/s]
    frame_id: str


def odometry_problem(msg: Any, world_frame: str) -> str | None:
    """Why a ``nav_msgs/Odometry`` com_state is unusable, or ``None``.

    Checks the frame, finiteness and magnitude of position and velocity, and that the
    orientation is a rotation (it turns the child-frame velocity into the world frame).
    """
    problem = _frame_problem('com_state', msg.header.frame_id, world_frame)
    if problem:
        return problem
    p = msg.pose.pose.position
    problem = _vector_problem('CoM position', (p.x, p.y, p.z), MAX_POSITION, 'm')
    if problem:
        return problem
    problem = quaternion_problem(msg.pose.pose.orientation)
    if problem:
        return problem
    v = msg.twist.twist.linear
    return _vector_problem('CoM velocity', (v.x, v.y, v.z), MAX_SPEED, 'm/s')


def state_from_odometry(msg: Any) -> StateSample:
    """Convert a checked ``nav_msgs/Odometry`` (see :func:`odometry_problem`).

    The velocity ``twist.twist.linear`` is expressed in ``child_frame_id`` and is rotated
    into the world frame by ``pose.pose.orientation``.
    """
    stamp_ns = stamp_to_ns(msg.header.stamp)
    p = msg.pose.pose.position
    v = msg.twist.twist.linear
    q = msg.pose.pose.orientation
    if q.x == 0.0 and q.y == 0.0 and q.z == 0.0:
        velocity = np.array([v.x, v.y])
    else:
        velocity = rotate_vector(q, (v.x, v.y, v.z))[:2]
    return StateSample(stamp_ns, stamp_ns / _NS, np.array([p.x, p.y]), velocity,
                       msg.header.frame_id)


def stamp_problem(stamp_ns: int, last_ns: int | None, now_ns: int, timeout: float,
                  future_tolerance: float = 0.5) -> str | None:
    """Why a state stamp is unusable: older than the last one, stale or in the future.

    Args:
        stamp_ns: Stamp of the new state [ns].
        last_ns: Stamp of the last accepted state [ns], or None.
        now_ns: The node's clock [ns].
        timeout: ``state_timeout`` [s]: a state older than this is stale.
        future_tolerance: How far ahead of the clock a stamp may be [s].
    """
    if last_ns is not None and stamp_ns < last_ns:
        return f'state stamp {(stamp_ns - last_ns) / _NS:.3f} s older than the last one'
    age = (now_ns - stamp_ns) / _NS
    if age > timeout:
        return f'stale state: stamp {age:.3f} s old (state_timeout {timeout:g} s)'
    if -age > future_tolerance:
        return f'state stamp {-age:.3f} s in the future'
    return None


def goal_problem(msg: Any, world_frame: str) -> str | None:
    """Why a ``geometry_msgs/PoseStamped`` goal is unusable, or ``None``."""
    problem = _frame_problem('goal', msg.header.frame_id, world_frame)
    if problem:
        return problem
    p = msg.pose.position
    problem = _vector_problem('goal position', (p.x, p.y), MAX_POSITION, 'm')
    return problem or quaternion_problem(msg.pose.orientation)


def goal_from_pose(msg: Any) -> tuple[float, float, float]:
    """Goal ``(x [m], y [m], yaw [rad])`` of a checked ``geometry_msgs/PoseStamped``."""
    return msg.pose.position.x, msg.pose.position.y, yaw_from_quaternion(msg.pose.orientation)


def footholds_problem(msg: Any, world_frame: str) -> str | None:
    """Why a ``nav_msgs/Path`` footstep list is unusable, or ``None``."""
    problem = _frame_problem('footstep_plan', msg.header.frame_id, world_frame)
    if problem:
        return problem
    if not msg.poses:
        return 'footstep_plan has no poses'
    for i, pose in enumerate(msg.poses):
        p = pose.pose.position
        problem = (_vector_problem(f'foothold {i} position', (p.x, p.y), MAX_POSITION, 'm')
                   or quaternion_problem(pose.pose.orientation))
        if problem:
            return f'foothold {i}: {problem}'
    return None


def footholds_from_path(msg: Any) -> tuple[np.ndarray, np.ndarray]:
    """Footholds ``(positions (N, 2) [m], yaws (N,) [rad])`` of a checked ``nav_msgs/Path``."""
    positions = np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses])
    yaws = np.array([yaw_from_quaternion(p.pose.orientation) for p in msg.poses])
    return positions.reshape(-1, 2), yaws


def vector_problem(msg: Any, limit: float = MAX_SPEED) -> str | None:
    """Why a ``geometry_msgs/Vector3Stamped`` push [m/s] is unusable, or ``None``."""
    v = msg.vector
    return _vector_problem('push', (v.x, v.y, v.z), limit, 'm/s')


# --------------------------------------------------------------------------------------------
# serialized nav_msgs/Path
# --------------------------------------------------------------------------------------------

class _CdrWriter:
    """Minimal XCDR1 little-endian writer (alignment relative to the data start)."""

    def __init__(self) -> None:
        self.buf = bytearray(_CDR_LE)

    def align(self, size: int) -> None:
        self.buf += b'\x00' * ((-(len(self.buf) - 4)) % size)

    def u32(self, value: int) -> int:
        self.align(4)
        offset = len(self.buf)
        self.buf += struct.pack('<I', value)
        return offset

    def string(self, text: str) -> None:
        data = text.encode() + b'\x00'
        self.u32(len(data))
        self.buf += data

    def doubles(self, values: Sequence[float]) -> int:
        self.align(8)
        offset = len(self.buf)
        self.buf += struct.pack(f'<{len(values)}d', *values)
        return offset


def _path_layout(frame_id: str, pose_frame_id: str, count: int) -> tuple[bytearray, dict]:
    """Serialize an all-zero Path and return the bytes and the offsets of its fields."""
    w = _CdrWriter()
    w.u32(0)
    w.u32(0)
    w.string(frame_id)
    count_offset = w.u32(count)
    stamps, positions = [], []
    for _ in range(count):
        stamps.append(w.u32(0))
        w.u32(0)
        w.string(pose_frame_id)
        positions.append(w.doubles((0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)))
    return w.buf, {'count': count_offset, 'stamps': stamps, 'positions': positions}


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
        buf, offsets = _path_layout(self.frame_id, self.frame_id, capacity)
        self.capacity = capacity
        self._buf = buf
        self._count_offset = offsets['count']
        stamps = offsets['stamps']
        positions = offsets['positions']
        # The first pose may be padded differently: it is written field by field; all
        # later ones share one stride and are written through strided numpy views.
        self._stride = stamps[2] - stamps[1]
        self._size_head = stamps[1]
        self._stamp0, self._pose0 = stamps[0], positions[0]
        n = capacity - 1
        s = self._stride
        self._sec = np.ndarray((n,), '<i4', buf, stamps[1], (s,))
        self._nsec = np.ndarray((n,), '<u4', buf, stamps[1] + 4, (s,))
        self._pose = np.ndarray((n, 7), '<f8', buf, positions[1], (s, 8))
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
        struct.pack_into('<iI', buf, 4, *divmod(int(stamp_ns), _NS))
        struct.pack_into('<I', buf, self._count_offset, count)
        self.count = count
        if count == 0:
            return
        xy = np.asarray(xy, dtype=float)
        if xy.shape[1] == 3:
            xy, z = xy[:, :2], xy[:, 2]
        scalar_z = isinstance(z, (int, float)) or getattr(z, 'ndim', 1) == 0
        x0, y0 = xy[0].tolist()
        z0 = float(z) if scalar_z else float(z[0])
        qz0, qw0 = (0.0, 1.0) if yaw is None else (math.sin(0.5 * float(yaw[0])),
                                                  math.cos(0.5 * float(yaw[0])))
        struct.pack_into('<iI', buf, self._stamp0, *divmod(int(pose_ns[0]), _NS))
        struct.pack_into('<7d', buf, self._pose0, x0, y0, z0, 0.0, 0.0, qz0, qw0)
        n = count - 1
        if n == 0:
            return
        sec, nsec = np.divmod(np.asarray(pose_ns[1:], dtype=np.int64), _NS)
        self._sec[:n] = sec
        self._nsec[:n] = nsec
        rest = self._pose[:n]
        rest[:, 0:2] = xy[1:]
        rest[:, 2] = z if scalar_z else np.asarray(z, dtype=float)[1:]
        if yaw is not None:
            half = 0.5 * np.asarray(yaw[1:], dtype=float)
            rest[:, 5] = np.sin(half)
            rest[:, 6] = np.cos(half)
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
        return self.times_ns / _NS

    @property
    def yaws(self) -> np.ndarray:
        """(N,) headings of the poses [rad]."""
        x, y, z, w = self.orientations.T
        return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def header_stamp_ns(data: bytes) -> int:
    """Header stamp [ns] of any serialized message that starts with a ``std_msgs/Header``."""
    if data[:2] == b'\x00\x00':
        sec, nsec = struct.unpack_from('>iI', data, 4)
    else:
        sec, nsec = struct.unpack_from('<iI', data, 4)
    return sec * _NS + nsec


def _read_string(data: bytes, offset: int) -> tuple[str, int]:
    offset += (-(offset - 4)) % 4
    (length,) = struct.unpack_from('<I', data, offset)
    start = offset + 4
    return data[start:start + length - 1].decode(), start + length


def _walk_pose(data: bytes, offset: int, stamp_offsets: list, pose_offsets: list) -> int:
    """Record where a serialized PoseStamped's stamp and pose start; return its end."""
    offset += (-(offset - 4)) % 4
    stamp_offsets.append(offset)
    (length,) = struct.unpack_from('<I', data, offset + 8)
    offset += 12 + length
    offset += (-(offset - 4)) % 8
    pose_offsets.append(offset)
    return offset + 56


def read_path(data: bytes) -> PathArrays:
    """Read serialized ``nav_msgs/Path`` bytes (a ``raw=True`` subscription's message).

    Reading the numbers straight from the CDR costs tens of microseconds where
    ``deserialize_message`` costs milliseconds. Other encodings than XCDR1 little endian
    fall back to ``deserialize_message``.
    """
    if data[:2] != _CDR_LE[:2]:
        return _read_path_slow(data)
    stamp_ns = header_stamp_ns(data)
    frame_id, offset = _read_string(data, 12)
    offset += (-(offset - 4)) % 4
    (count,) = struct.unpack_from('<I', data, offset)
    offset += 4
    times = np.empty(count, dtype=np.int64)
    poses = np.empty((count, 7))
    # Walk the first two poses; if every later pose has the same frame_id length (always,
    # for a publisher with one frame), they share one stride and are read as strided views.
    stamp_offsets, pose_offsets = [], []
    for _ in range(min(count, 2)):
        offset = _walk_pose(data, offset, stamp_offsets, pose_offsets)
    first = min(count, 2)
    if count > 2:
        s = (pose_offsets[1] - stamp_offsets[1]) + 56
        (length,) = struct.unpack_from('<I', data, stamp_offsets[1] + 8)
        if stamp_offsets[1] + (count - 1) * s <= len(data):
            lengths = np.ndarray((count - 1,), '<u4', data, stamp_offsets[1] + 8, (s,))
            if np.all(lengths == length):
                poses[1:] = np.ndarray((count - 1, 7), '<f8', data, pose_offsets[1], (s, 8))
                sec = np.ndarray((count - 1,), '<i4', data, stamp_offsets[1], (s,))
                nsec = np.ndarray((count - 1,), '<u4', data, stamp_offsets[1] + 4, (s,))
                times[1:] = sec.astype(np.int64) * _NS + nsec
                first = 1
        if first != 1:
            for _ in range(count - 2):
                offset = _walk_pose(data, offset, stamp_offsets, pose_offsets)
            first = count
    for i in range(first):
        poses[i] = np.frombuffer(data, '<f8', 7, pose_offsets[i])
        sec, nsec = struct.unpack_from('<iI', data, stamp_offsets[i])
        times[i] = sec * _NS + nsec
    return PathArrays(stamp_ns, frame_id, times, poses[:, :3], poses[:, 3:])


def _read_path_slow(data: bytes) -> PathArrays:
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

#: Largest number of poses per reference path (a guard against a tiny sample_period with a
#: long horizon producing megabyte messages at the state rate).
MAX_POSES = 20000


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

    foot_times_finite: bool = True  # the touchdown times were (before the conversion)

    def is_finite(self) -> bool:
        """True when no number of the sampled plan is NaN or infinite (one sum per array:
        it is finite if and only if they all are, as these numbers are far below 1e300)."""
        return self.foot_times_finite and math.isfinite(
            self.zmp.sum() + self.com.sum() + self.dcm.sum() + self.foot_xy.sum()
            + self.foot_yaw.sum())


@functools.lru_cache(maxsize=8)
def _sample_offsets(count: int, sample_period: float) -> tuple[np.ndarray, np.ndarray]:
    """Pose times relative to t0 of ``count`` samples: integer [ns] and float [s] (read
    only: shared by every plan with that count)."""
    offsets_ns = np.rint(np.arange(count) * (sample_period * _NS)).astype(np.int64)
    offsets = offsets_ns / _NS
    offsets_ns.setflags(write=False)
    offsets.setflags(write=False)
    return offsets_ns, offsets


def sample_plan(plan: Any, sample_period: float) -> ReferenceArrays:
    """Evaluate a :class:`~bipedplan_ros.online.plan.Plan` every ``sample_period`` [s] of its horizon."""
    # The horizon's length comes from the plan; the pose times are counted in integer
    # nanoseconds from t0 so that the stamps are spaced by exactly sample_period (absolute
    # float seconds carry ~0.2 us of rounding).
    count = min(plan.sample_count(sample_period), MAX_POSES)
    offsets_ns, offsets = _sample_offsets(count, sample_period)
    times = plan.t0 + offsets
    foot_xy, foot_yaw, foot_times = plan.footstep_arrays()
    out = plan.evaluate(times)
    foot_offsets = (foot_times - plan.t0) * _NS
    finite = math.isfinite(foot_offsets.sum())
    return ReferenceArrays(
        offsets_ns=offsets_ns,
        zmp=np.asarray(out['zmp'], dtype=float).reshape(-1, 2),
        com=np.asarray(out['com'], dtype=float).reshape(-1, 2),
        dcm=np.asarray(out['dcm'], dtype=float).reshape(-1, 2),
        foot_offsets_ns=(np.rint(foot_offsets).astype(np.int64) if finite
                         else np.zeros(len(foot_offsets), np.int64)),
        foot_xy=foot_xy,
        foot_yaw=foot_yaw,
        foot_times_finite=finite,
    )


class ReferenceMessages:
    """The four reference paths of ``planner_node`` as reusable serialized buffers."""

    def __init__(self, frame_id: str) -> None:
        self.frame_id = frame_id
        self.zmp = CdrPath(frame_id)
        self.com = CdrPath(frame_id)
        self.dcm = CdrPath(frame_id)
        self.footsteps = CdrPath(frame_id, capacity=16)

    def write(self, stamp_ns: int, refs: ReferenceArrays, com_height: float) -> None:
        """Stamp every message with ``stamp_ns`` and each pose with its absolute time.

        ZMP and capture point lie on the ground (z = 0), the CoM at ``com_height``;
        footholds are stamped with their touchdown time and oriented by their yaw.
        """
        times = refs.offsets_ns + stamp_ns
        self.zmp.write(stamp_ns, times, refs.zmp, 0.0)
        self.com.write(stamp_ns, times, refs.com, com_height)
        self.dcm.write(stamp_ns, times, refs.dcm, 0.0)
        self.footsteps.write(stamp_ns, refs.foot_offsets_ns + stamp_ns, refs.foot_xy, 0.0,
                             refs.foot_yaw)


# --------------------------------------------------------------------------------------------
# markers
# --------------------------------------------------------------------------------------------

#: Marker colours (r, g, b, a).
LEFT_COLOUR = (0.2, 0.45, 1.0, 0.8)
RIGHT_COLOUR = (1.0, 0.55, 0.1, 0.8)
ZMP_COLOUR = (0.1, 0.8, 0.2, 1.0)
COM_COLOUR = (0.9, 0.9, 0.9, 1.0)
OK_COLOUR = (0.2, 0.9, 0.3, 1.0)
ERROR_COLOUR = (1.0, 0.1, 0.1, 1.0)
#: Footprint size: length, width, thickness [m].
FOOT_SIZE = (0.22, 0.10, 0.02)
#: Largest number of points of a marker line strip (they are for eyes).
MARKER_POINTS = 50


# Marker types and actions (visualization_msgs/Marker constants).
CUBE, SPHERE, LINE_STRIP, TEXT_VIEW_FACING, DELETEALL = 1, 2, 4, 9, 3
_NO_POSE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
_STRIP_VALUES = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.015, 0.0, 0.0)


class MarkerBuilder:
    """Builds the ``visualization_msgs/MarkerArray`` of a plan, as its serialized bytes.

    Namespaces and ids are stable: ``footsteps`` (one CUBE per foot, stance first, then the
    planned footholds, coloured by side), ``zmp`` and ``com`` (LINE_STRIPs), ``capture_point``
    (SPHERE) and ``status`` (TEXT_VIEW_FACING), both red when the plan is not capturable.
    When the number of markers shrinks, a DELETEALL marker comes first so no stale
    footprint is left in the viewer.

    The CDR bytes are written directly (``Publisher.publish`` takes them): building and
    serialising ~100 Marker objects through rclpy took ~4 ms, long enough for the node to
    miss states at 500 Hz. :func:`rclpy.serialization.deserialize_message` reads them.
    """

    def __init__(self, frame_id: str) -> None:
        self.frame_id = frame_id
        self._count = 0
        self._chunks: dict[tuple, bytes] = {}

    def _const(self, w: _CdrWriter, key: tuple, write: Callable[[_CdrWriter], Any]) -> None:
        """Append fields that many markers share, cached per alignment: ``write`` may only
        write fields aligned to at most 4 (their bytes then depend on the offset mod 4)."""
        phase = (len(w.buf) - 4) % 4
        data = self._chunks.get(key + (phase,))
        if data is None:
            scratch = _CdrWriter()
            scratch.buf += b'\x00' * phase
            write(scratch)
            data = self._chunks[key + (phase,)] = bytes(scratch.buf[4 + phase:])
        w.buf += data

    def _marker(self, w: _CdrWriter, stamp: tuple[int, int], ns: str, marker_id: int,
                kind: int, action: int = 0, values: Sequence[float] = _NO_POSE,
                colour: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
                points: np.ndarray | None = None, text: str = '') -> tuple[int, int]:
        """Append one Marker: ``values`` = pose (x, y, z, qx, qy, qz, qw) then scale
        (x, y, z); ``points`` (N, 3); no lifetime, frame not locked, nothing else. Returns
        the offsets in ``w.buf`` of its id and its pose."""
        w.align(4)
        w.buf += struct.pack('<iI', *stamp)
        self._const(w, ('head', ns), lambda c: (c.string(self.frame_id), c.string(ns)))
        w.align(4)
        id_offset = len(w.buf)
        w.buf += struct.pack('<3i', marker_id, kind, action)
        w.align(8)
        pose_offset = len(w.buf)
        w.buf += struct.pack('<10d4f2IB', *values, *colour, 0, 0, 0)   # lifetime, locked
        w.align(4)
        n = 0 if points is None else len(points)
        w.buf += struct.pack('<I', n)
        if n:
            w.align(8)
            w.buf += np.ascontiguousarray(points, dtype='<f8').tobytes()
        self._const(w, ('middle',), _empty_marker_middle)
        w.string(text)
        self._const(w, ('tail',), _empty_marker_tail)
        return id_offset, pose_offset

    def _footprints(self, w: _CdrWriter, stamp: tuple[int, int], feet: list[tuple]) -> None:
        """Append the footprint CUBEs, ``feet`` = (x, y, yaw, colour) in id order: each is
        a template's bytes (one per alignment and colour, written by :meth:`_marker`) with
        its id and pose packed in (what ~100 markers need, at ~2 us each)."""
        templates: dict[tuple, tuple[bytes, bytes, bytes]] = {}
        z = FOOT_SIZE[2] / 2
        for marker_id, (x, y, yaw, colour) in enumerate(feet):
            w.align(4)
            phase = (len(w.buf) - 4) % 8
            parts = templates.get((phase, colour))
            if parts is None:
                scratch = _CdrWriter()
                scratch.buf += b'\x00' * phase
                at_id, at_pose = self._marker(scratch, stamp, 'footsteps', 0, CUBE, 0,
                                              _NO_POSE[:7] + FOOT_SIZE, colour)
                data = bytes(scratch.buf[4 + phase:])
                at_id -= 4 + phase
                at_pose -= 4 + phase
                parts = templates[(phase, colour)] = (data[:at_id], data[at_id + 4:at_pose],
                                                      data[at_pose + 56:])
            head, middle, tail = parts
            w.buf += head
            w.buf += struct.pack('<i', marker_id)
            w.buf += middle
            w.buf += struct.pack('<7d', x, y, z, 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
            w.buf += tail

    def build(self, plan: Any, refs: ReferenceArrays, stamp: Any, com_height: float) -> bytes:
        """Return the serialized MarkerArray of ``plan``, sampled as ``refs`` (see
        :func:`sample_plan`).

        ``stamp`` is a ``builtin_interfaces/Time``; the line strips reuse the samples of the
        published references (at most ``MARKER_POINTS`` points each), nothing is re-evaluated.
        """
        stamp = (int(stamp.sec), int(stamp.nanosec))
        xy, yaws, _ = plan.footstep_arrays()
        stance = plan.stance
        count = len(stance) + len(xy) + 4             # footprints, 2 strips, sphere, text
        w = _CdrWriter()
        w.u32(count + (1 if count < self._count else 0))
        if count < self._count:
            self._marker(w, stamp, '', 0, 0, DELETEALL)
        sides = [f.side for f in stance] + list(plan.footstep_sides())
        positions = [f.position[:2].tolist() for f in stance] + xy.tolist()
        headings = [f.yaw for f in stance] + yaws.tolist()
        feet = []
        for i, (side, (x, y), yaw) in enumerate(zip(sides, positions, headings)):
            colour = LEFT_COLOUR if side == 'left' else RIGHT_COLOUR
            if i < len(stance):
                colour = colour[:3] + (1.0,)
            feet.append((x, y, yaw, colour))
        self._footprints(w, stamp, feet)
        for ns, samples, z, colour in (('zmp', refs.zmp, 0.005, ZMP_COLOUR),
                                       ('com', refs.com, com_height, COM_COLOUR)):
            kept = samples[::max(1, -(-len(samples) // MARKER_POINTS))]
            points = np.empty((len(kept), 3))
            points[:, :2] = kept
            points[:, 2] = z
            self._marker(w, stamp, ns, 0, LINE_STRIP, 0, _STRIP_VALUES, colour, points)
        state_colour = OK_COLOUR if plan.capturable else ERROR_COLOUR
        dcm = refs.dcm[0].tolist()
        self._marker(w, stamp, 'capture_point', 0, SPHERE, 0,
                     (dcm[0], dcm[1], 0.03, 0.0, 0.0, 0.0, 1.0, 0.06, 0.06, 0.06),
                     state_colour)
        com = refs.com[0].tolist()
        self._marker(w, stamp, 'status', 0, TEXT_VIEW_FACING, 0,
                     (com[0], com[1], com_height + 0.25, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.08),
                     COM_COLOUR if plan.capturable else ERROR_COLOUR,
                     text=plan.message if plan.capturable else
                     f'not capturable: {plan.message}')
        self._count = count
        return bytes(w.buf)



def _empty_marker_middle(w: _CdrWriter) -> None:
    """A Marker's fields from ``colors`` to before ``text``, all empty."""
    w.u32(0)                    # colors
    w.string('')                # texture_resource
    w.u32(0)                    # texture: header stamp, frame_id, format, data
    w.u32(0)
    w.string('')
    w.string('')
    w.u32(0)
    w.u32(0)                    # uv_coordinates


def _empty_marker_tail(w: _CdrWriter) -> None:
    """A Marker's fields after ``text``, all empty."""
    w.string('')                # mesh_resource
    w.string('')                # mesh_file: filename, data
    w.u32(0)
    w.buf += b'\x00'            # mesh_use_embedded_materials


# --------------------------------------------------------------------------------------------
# diagnostics
# --------------------------------------------------------------------------------------------

#: Diagnostic levels by name (``diagnostic_msgs/DiagnosticStatus`` bytes).
LEVELS = {'OK': b'\x00', 'WARN': b'\x01', 'ERROR': b'\x02', 'STALE': b'\x03'}


def diagnostic_array(stamp_ns: int, name: str, level: str, message: str,
                     values: dict[str, str], hardware_id: str = 'bipedplan') -> Any:
    """A ``diagnostic_msgs/DiagnosticArray`` holding one status.

    Args:
        stamp_ns: Header stamp [ns].
        name: Status name, e.g. ``'planner_node: planner'``.
        level: ``'OK'``, ``'WARN'``, ``'ERROR'`` or ``'STALE'``.
        message: Short summary.
        values: Key/value pairs (already formatted as strings).
        hardware_id: Hardware id of the status.
    """
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    array = DiagnosticArray()
    set_stamp(array.header.stamp, stamp_ns)
    status = DiagnosticStatus(level=LEVELS[level], name=name, message=message,
                              hardware_id=hardware_id)
    status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    array.status = [status]
    return array
