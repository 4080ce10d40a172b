# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Test helper process: publish planner-like topics with known content for the recorder.

Run as ``python bag_publisher.py --log FILE [--rounds N] [--rate HZ] [--ros-args ...]``.
It publishes one latched plan (transient-local references and footsteps) at once and
prints ``READY``; then it waits until every publisher (or those of ``--wait-topics``) has
a subscriber, prints ``STREAMING``, publishes ``--rounds`` rounds at ``--rate`` Hz (all
topics each round: references, footsteps, markers, best-effort ``com_state``, ``push``
every 10th round, ``/diagnostics`` with a "not capturable" ERROR in a few rounds),
prints ``DONE`` and lingers until killed or ``--linger`` seconds have passed. Every
published message is logged to ``--log`` as a JSON line ``{"topic", "type", "cdr"}``
(base64 of the serialised bytes, which are what is published), flushed at once, so a
test knows exactly what was sent.
"""

import argparse
import base64
import json
import math
import sys
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
import rclpy.utilities
from visualization_msgs.msg import Marker, MarkerArray

from bipedplan_ros.core.constants import FOOT_LENGTH, FOOT_WIDTH, GRAVITY, NS_PER_S

COM_HEIGHT = 0.8    # [m]
OMEGA = math.sqrt(GRAVITY / COM_HEIGHT)   # [1/s]
STEP_DURATION = 0.5  # [s]
STEP_LENGTH = 0.15   # [m]
STEP_WIDTH = 0.2     # [m]


def stamp(t) -> Time:
    """Return a builtin_interfaces/Time of ``t`` [s]."""
    sec = math.floor(t)
    return Time(sec=int(sec), nanosec=int(round((t - sec) * NS_PER_S)) % NS_PER_S)


def com_at(t, t0) -> tuple[float, float]:
    """Return a smooth walking-like CoM position (x, y) [m] at time ``t`` [s]."""
    s = t - t0
    return (STEP_LENGTH / STEP_DURATION * s,
            0.04 * math.sin(math.pi * s / STEP_DURATION))


def zmp_at(t, t0) -> tuple[float, float]:
    """Return a stepping ZMP (x, y) [m] at ``t`` [s]: on the stance foot of each step."""
    k = math.floor((t - t0) / STEP_DURATION)
    return (STEP_LENGTH * k, STEP_WIDTH / 2 * (1 if k % 2 == 0 else -1))


def path(frame, poses_xy, times, z, header_t) -> Path:
    """Return a nav_msgs/Path with one stamped pose per (x, y) at ``times``."""
    msg = Path()
    msg.header.frame_id = frame
    msg.header.stamp = stamp(header_t)
    for (x, y), t in zip(poses_xy, times):
        pose = PoseStamped()
        pose.header.frame_id = frame
        pose.header.stamp = stamp(t)
        pose.pose.position.x = float(x)
        pose.pose.position.y = float(y)
        pose.pose.position.z = float(z)
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def plan_messages(t, t0, horizon=1.5, sample=0.02) -> dict:
    """Return the reference Paths and footsteps planned at time ``t`` [s]."""
    times = [t + i * sample for i in range(int(horizon / sample))]
    com = [com_at(s, t0) for s in times]
    zmp = [zmp_at(s, t0) for s in times]
    dcm = [(c[0] + STEP_LENGTH / STEP_DURATION / OMEGA, c[1]) for c in com]
    k = math.floor((t - t0) / STEP_DURATION)
    steps = list(range(k, k + 4))
    feet = [(STEP_LENGTH * j, STEP_WIDTH / 2 * (1 if j % 2 == 0 else -1)) for j in steps]
    touchdown = [t0 + STEP_DURATION * j for j in steps]
    return {
        'zmp_reference': path('world', zmp, times, 0.0, t),
        'com_reference': path('world', com, times, COM_HEIGHT, t),
        'dcm_reference': path('world', dcm, times, 0.0, t),
        'footsteps': path('world', feet, touchdown, 0.0, t),
    }


def markers(t, t0) -> MarkerArray:
    """Return a MarkerArray with two footprints and a CoM line strip."""
    msg = MarkerArray()
    k = math.floor((t - t0) / STEP_DURATION)
    for i, j in enumerate((k, k + 1)):
        marker = Marker()
        marker.header.frame_id = 'world'
        marker.header.stamp = stamp(t)
        marker.ns = 'footsteps'
        marker.id = i
        marker.type = Marker.CUBE
        marker.pose.position.x = STEP_LENGTH * j
        marker.pose.position.y = STEP_WIDTH / 2 * (1 if j % 2 == 0 else -1)
        marker.pose.orientation.w = 1.0
        marker.scale.x, marker.scale.y, marker.scale.z = FOOT_LENGTH, FOOT_WIDTH, 0.01
        left = j % 2 == 0
        marker.color.r, marker.color.g, marker.color.b = (0.2, 0.45, 1.0) if left else (
            1.0, 0.55, 0.1)
        marker.color.a = 0.8
        msg.markers.append(marker)
    strip = Marker()
    strip.header.frame_id = 'world'
    strip.ns = 'com'
    strip.type = Marker.LINE_STRIP
    strip.scale.x = 0.01
    strip.color.b, strip.color.a = 1.0, 1.0
    strip.points = [PoseStamped().pose.position for _ in range(3)]
    msg.markers.append(strip)
    return msg


def odometry(t, t0) -> Odometry:
    """Return the measured CoM state at ``t`` [s] as nav_msgs/Odometry."""
    msg = Odometry()
    msg.header.frame_id = 'world'
    msg.header.stamp = stamp(t)
    msg.child_frame_id = 'com'
    x, y = com_at(t, t0)
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.position.z = COM_HEIGHT
    msg.pose.pose.orientation.w = 1.0
    msg.twist.twist.linear.x = STEP_LENGTH / STEP_DURATION
    return msg


def diagnostics(t, capturable) -> DiagnosticArray:
    """Return a bipedplan-like DiagnosticArray."""
    msg = DiagnosticArray()
    msg.header.stamp = stamp(t)
    status = DiagnosticStatus()
    status.name = 'planner_node: plan'
    status.hardware_id = 'bipedplan'
    status.level = DiagnosticStatus.OK if capturable else DiagnosticStatus.ERROR
    status.message = 'ok' if capturable else 'not capturable'
    status.values = [KeyValue(key='solve_time_ms', value='0.8'),
                     KeyValue(key='capturability_margin_m',
                              value='0.05' if capturable else '-0.02'),
                     KeyValue(key='capturable', value=str(capturable).lower()),
                     KeyValue(key='state_age_s', value='0.001'),
                     KeyValue(key='last_error', value='')]
    msg.status = [status]
    return msg


def main() -> int:
    """Publish as described in the module docstring."""
    parser = argparse.ArgumentParser()
    parser.add_argument('--log', required=True)
    parser.add_argument('--rounds', type=int, default=40)
    parser.add_argument('--rate', type=float, default=20.0)
    parser.add_argument('--linger', type=float, default=60.0)
    parser.add_argument('--wait-topics', default='',
                        help='comma-separated topics whose subscribers to wait for (all)')
    args = parser.parse_args(rclpy.utilities.remove_ros_args(sys.argv)[1:])

    rclpy.init(args=sys.argv)
    node = rclpy.create_node('bag_publisher')
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    best_effort = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    publishers = {name: node.create_publisher(Path, name, latched)
                  for name in ('zmp_reference', 'com_reference', 'dcm_reference', 'footsteps')}
    publishers['plan_markers'] = node.create_publisher(MarkerArray, 'plan_markers', 10)
    publishers['com_state'] = node.create_publisher(Odometry, 'com_state', best_effort)
    publishers['push'] = node.create_publisher(Vector3Stamped, 'push', 10)
    publishers['/diagnostics'] = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
    log = open(args.log, 'w', encoding='utf-8')

    def publish(topic, msg) -> None:
        """Serialise ``msg``, publish the bytes and log them."""
        # Publish the very bytes that are logged (CDR padding bytes are not defined, so
        # serialising twice need not give equal bytes): a test can compare bytes.
        data = serialize_message(msg)
        publishers[topic].publish(data)
        log.write(json.dumps({'topic': topic, 'type': type(msg).__module__.split('.')[0]
                              + '/msg/' + type(msg).__name__,
                              'cdr': base64.b64encode(data).decode()}) + '\n')
        log.flush()

    t0 = time.time()
    for topic, msg in plan_messages(t0 - 0.5, t0 - 0.5).items():
        publish(topic, msg)
    print('READY', flush=True)

    waited = [publishers[t] for t in args.wait_topics.split(',') if t] or list(
        publishers.values())
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and not all(
            p.get_subscription_count() > 0 for p in waited):
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.3)  # let the subscriber's side of the match settle
    print('STREAMING', flush=True)

    period = 1.0 / args.rate
    start = time.monotonic()
    for k in range(args.rounds):
        t = time.time()
        for topic, msg in plan_messages(t, t0).items():
            publish(topic, msg)
        publish('plan_markers', markers(t, t0))
        publish('com_state', odometry(t, t0))
        publish('/diagnostics', diagnostics(t, capturable=not 10 <= k % 40 < 14))
        if k % 10 == 5:
            push = Vector3Stamped()
            push.header.frame_id = 'world'
            push.header.stamp = stamp(t)
            push.vector.y = 0.3
            publish('push', push)
        time.sleep(max(0.0, start + (k + 1) * period - time.monotonic()))
    print('DONE', flush=True)
    end = time.monotonic() + args.linger
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    log.close()
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
