# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The memory measure's load: a CoM state stream and one far goal for ``planner_node``.

Usage::

    python -m bipedplan_ros.tools.bench.state_publisher RATE SECONDS NAMESPACE

publishes ``NAMESPACE/com_state`` at RATE [Hz] for SECONDS: a CoM swaying over the feet
and moving on at 0.3 m/s once walking (after 1 s), and after 0.5 s one ``goal_pose`` 50 m
ahead, so the node plans a long walk from every state. Prints the number of states sent.
It runs as its own process so that its load is not counted in the node's memory.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any, Sequence

GOAL_X = 50.0       # [m] far enough to keep walking for the whole run
WALK_SPEED = 0.3    # [m/s] forward speed of the CoM once walking
WALK_START = 1.0    # [s] when the CoM starts moving on
GOAL_TIME = 0.5     # [s] when the goal is sent


def sway(msg: Any, t: float) -> None:
    """Set the state ``msg`` (Odometry) to the CoM ``t`` [s] after the start."""
    speed = WALK_SPEED if t > WALK_START else 0.0
    msg.pose.pose.position.x = speed * (t - WALK_START) if t > WALK_START else 0.0
    msg.pose.pose.position.y = 0.03 * math.sin(2.0 * math.pi * t)
    msg.twist.twist.linear.x = speed
    msg.twist.twist.linear.y = 0.06 * math.pi * math.cos(2.0 * math.pi * t)


def _messages() -> tuple[Any, Any]:
    """The state (Odometry) and the goal (PoseStamped) sent, but for stamps and motion."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Odometry

    msg = Odometry()
    msg.header.frame_id = 'world'
    msg.child_frame_id = 'base_link'
    msg.pose.pose.orientation.w = 1.0
    msg.pose.pose.position.z = 0.8
    goal = PoseStamped()
    goal.header.frame_id = 'world'
    goal.pose.position.x = GOAL_X
    goal.pose.orientation.w = 1.0
    return msg, goal


def publish(node: Any, rate: float, seconds: float) -> int:
    """Publish the states at ``rate`` [Hz] for ``seconds`` from ``node``; how many were sent."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    pub = node.create_publisher(Odometry, 'com_state',
                                QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    goal_pub = node.create_publisher(PoseStamped, 'goal_pose', 10)
    msg, goal = _messages()
    period = 1.0 / rate
    start = time.monotonic()
    next_t = start
    sent = 0
    goal_sent = False
    while (now := time.monotonic()) - start < seconds:
        if now < next_t:
            time.sleep(min(next_t - now, 0.001))
            continue
        t = now - start
        stamp = node.get_clock().now().to_msg()
        msg.header.stamp = stamp
        sway(msg, t)
        pub.publish(msg)
        sent += 1
        if not goal_sent and t > GOAL_TIME:
            goal.header.stamp = stamp
            goal_pub.publish(goal)
            goal_sent = True
        # Late ticks are not made up by a burst: at most one period is caught up.
        next_t = max(next_t + period, now - period)
    return sent


def main(argv: Sequence[str] | None = None) -> int:
    """Publish for the given RATE [Hz], SECONDS and NAMESPACE; print the states sent."""
    import rclpy

    args = list(sys.argv[1:] if argv is None else argv)
    rate, seconds, namespace = float(args[0]), float(args[1]), args[2]
    rclpy.init()
    node = rclpy.create_node('bench_state_publisher', namespace=namespace)
    try:
        sent = publish(node, rate, seconds)
        print(sent, flush=True)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    return 0


if __name__ == '__main__':  # pragma: no cover
    sys.exit(main())
