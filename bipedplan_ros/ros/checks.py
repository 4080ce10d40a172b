# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Checks of incoming messages and their numbers, for the nodes; no rclpy needed.

Each input has a ``*_problem`` function that returns why a message is unusable (or
``None``), so a node can ignore, count and report bad input instead of raising, and a
converter for the messages that passed: ``nav_msgs/Odometry`` -> :class:`StateSample`,
``geometry_msgs/PoseStamped`` -> goal ``(x, y, yaw)``, ``nav_msgs/Path`` -> footholds.
Beside them the stamp and quaternion helpers every layer uses (the nodes, the plots).

The functions read attributes only, so they take rclpy messages and rosbags' alike.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import struct
from typing import Any, Sequence

import numpy as np

from ..core.constants import MAX_POSITION, MAX_SPEED, NS_PER_S

__all__ = [
    'MAX_POSITION', 'MAX_SPEED', 'QUATERNION_TOLERANCE', 'StateSample', 'footholds_from_path',
    'footholds_problem', 'goal_from_pose', 'goal_problem', 'header_stamp_ns', 'ns_to_seconds',
    'odometry_problem', 'quaternion_problem', 'rotate_vector', 'set_stamp', 'stamp_problem',
    'stamp_to_ns', 'stamp_to_seconds', 'state_from_odometry', 'time_of', 'vector_problem',
    'yaw_from_quaternion',
]

#: A quaternion whose norm is this far from 1 is garbage rather than rounding noise.
QUATERNION_TOLERANCE = 0.1


# --------------------------------------------------------------------------------------------
# time stamps and quaternions
# --------------------------------------------------------------------------------------------

def stamp_to_ns(stamp: Any) -> int:
    """Integer nanoseconds of a ``builtin_interfaces/Time``."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_seconds(ns: int) -> float:
    """Seconds [s] of an integer nanosecond time."""
    return ns / NS_PER_S


def stamp_to_seconds(stamp: Any) -> float:
    """Seconds [s] of a ``builtin_interfaces/Time``."""
    return stamp_to_ns(stamp) / NS_PER_S


def set_stamp(stamp: Any, ns: int) -> None:
    """Write integer nanoseconds into a ``builtin_interfaces/Time`` in place."""
    stamp.sec, stamp.nanosec = divmod(int(ns), NS_PER_S)


def time_of(ns: int) -> Any:
    """A new ``builtin_interfaces/Time`` of integer nanoseconds."""
    from builtin_interfaces.msg import Time

    stamp = Time()
    set_stamp(stamp, ns)
    return stamp


def header_stamp_ns(data: bytes) -> int:
    """Header stamp [ns] of any serialized message that starts with a ``std_msgs/Header``.

    The stamp is the first field after the 4-byte encapsulation; its first two bytes say
    the byte order (``00 00`` big endian, ``00 01`` little endian).
    """
    order = '>' if data[:2] == b'\x00\x00' else '<'
    sec, nsec = struct.unpack_from(order + 'iI', data, 4)
    return sec * NS_PER_S + nsec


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
    """Why ``frame_id`` is not the world frame, or ``None``."""
    if frame_id != world_frame:
        return f"{what} frame '{frame_id}' is not world_frame '{world_frame}'"
    return None


def _vector_problem(what: str, values: Sequence[float], limit: float, unit: str) -> str | None:
    """Why a vector is non-finite or longer than ``limit``, or ``None``."""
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
    return StateSample(stamp_ns, stamp_ns / NS_PER_S, np.array([p.x, p.y]), velocity,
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
        return f'state stamp {(stamp_ns - last_ns) / NS_PER_S:.3f} s older than the last one'
    age = (now_ns - stamp_ns) / NS_PER_S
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
