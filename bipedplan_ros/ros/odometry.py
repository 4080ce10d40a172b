# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``nav_msgs/Odometry`` read from its serialized bytes (a ``raw=True`` subscription's message).

rclpy's ``deserialize_message`` of an Odometry takes ~36 us (its two 36-number covariances become
Python objects), at every state of a 500 Hz robot, before the callback runs. :func:`read_odometry`
takes the fields ``planner_node`` reads (stamp, frame, position, orientation, linear velocity)
straight from the CDR bytes, as named tuples with the message's attribute names, so the checks
of :mod:`.checks` take them as they take a message. :func:`check_odometry_reader` compares it
with rclpy's serialization at node start (:func:`~.table_check.verify_tables`).
"""

from __future__ import annotations

import struct
from typing import Any, NamedTuple

from .cdr import ENCAPSULATION, HEAD, packed_format, read_u32
from .tables import POSE, TIME, VECTOR3

__all__ = ['check_odometry_reader', 'read_odometry', 'OdometryFields']

_STAMP = struct.Struct(packed_format(TIME))          # sec, nanosec
_POSE = struct.Struct(packed_format(POSE))           # position x y z, orientation x y z w
_VECTOR = struct.Struct(packed_format(VECTOR3))
_COVARIANCE = 36 * 8                 # float64[36] [bytes]


class Time(NamedTuple):
    """``builtin_interfaces/Time``."""

    sec: int
    nanosec: int


class Header(NamedTuple):
    """``std_msgs/Header``."""

    stamp: Time
    frame_id: str


class Vector(NamedTuple):
    """``geometry_msgs/Point`` or ``Vector3``."""

    x: float
    y: float
    z: float


class Quaternion(NamedTuple):
    """``geometry_msgs/Quaternion``."""

    x: float
    y: float
    z: float
    w: float


class Pose(NamedTuple):
    """``geometry_msgs/Pose``."""

    position: Vector
    orientation: Quaternion


class PoseWithCovariance(NamedTuple):
    """``geometry_msgs/PoseWithCovariance`` without its covariance."""

    pose: Pose


class Twist(NamedTuple):
    """``geometry_msgs/Twist``, its linear part."""

    linear: Vector


class TwistWithCovariance(NamedTuple):
    """``geometry_msgs/TwistWithCovariance`` without its covariance."""

    twist: Twist


class OdometryFields(NamedTuple):
    """What :func:`read_odometry` reads of a ``nav_msgs/Odometry``, by the message's names."""

    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


def _string(data: bytes, offset: int) -> tuple[str, int]:
    """The CDR string at ``offset`` (aligned to 4 first) and the offset after it."""
    size, start = read_u32(data, offset)
    end = start + size
    if size == 0 or end > len(data) or data[end - 1] != 0:
        raise ValueError('nav_msgs/Odometry: a malformed string')
    return data[start:end - 1].decode(), end


def read_odometry(data: bytes) -> OdometryFields:
    """The stamp, frames, pose and linear velocity of serialized ``nav_msgs/Odometry`` bytes.

    Little-endian CDR (what rclpy writes on this hardware). Raises ValueError for bytes that are
    not one (another encapsulation, truncated, a malformed string); a caller then has rclpy read
    them.
    """
    if data[:2] != ENCAPSULATION[:2]:                  # (the representation: CDR_LE)
        raise ValueError('nav_msgs/Odometry: not little-endian CDR')
    try:
        sec, nanosec = _STAMP.unpack_from(data, HEAD)
        frame_id, offset = _string(data, HEAD + 8)
        child, offset = _string(data, offset)
        offset += -(offset - HEAD) % 8
        px, py, pz, qx, qy, qz, qw = _POSE.unpack_from(data, offset)
        offset += _POSE.size + _COVARIANCE
        vx, vy, vz = _VECTOR.unpack_from(data, offset)
    except (struct.error, UnicodeDecodeError) as error:
        raise ValueError(f'nav_msgs/Odometry: {error}') from None
    if len(data) < offset + 2 * _VECTOR.size + _COVARIANCE:
        raise ValueError('nav_msgs/Odometry: truncated')
    pose = Pose(Vector(px, py, pz), Quaternion(qx, qy, qz, qw))
    return OdometryFields(Header(Time(sec, nanosec), frame_id), child,
                          PoseWithCovariance(pose),
                          TwistWithCovariance(Twist(Vector(vx, vy, vz))))


def _fields(msg: Any) -> tuple:
    """The numbers :func:`read_odometry` reads, of a message or of its result."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    v = msg.twist.twist.linear
    return (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id,
            msg.child_frame_id, p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z)


def check_odometry_reader() -> None:
    """RuntimeError unless :func:`read_odometry` reads rclpy's bytes of sample Odometries."""
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message

    for k, frames in enumerate((('world', 'base'), ('w', ''), ('odom_frame', 'base_link_x'))):
        msg = Odometry()
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1_797_000_000 + k, 123_456_789
        msg.header.frame_id, msg.child_frame_id = frames
        numbers = [0.5 + i + 0.25 * k for i in range(13)]
        p, q, v = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
        p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z = numbers[:10]
        msg.twist.twist.angular.x = numbers[10]
        msg.pose.covariance[0] = msg.twist.covariance[35] = numbers[11]
        read = read_odometry(serialize_message(msg))
        if _fields(read) != _fields(msg):
            raise RuntimeError('nav_msgs/Odometry: read_odometry does not read what rclpy '
                               f'serializes ({_fields(read)} != {_fields(msg)}): the message '
                               'layout changed, update ros/odometry.py')
