# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``bringup --lockstep``: the goal and the pushes in before the paused robot resumes.

The robot starts paused on its own clock. The goal goes to the planner, and is known to be
in once a ``replan`` call made after it is answered (the planner serves both in order);
each push goes to the robot stamped with its time on the robot's clock (the robot applies
it then) and is acknowledged by every reliable subscriber (the robot, the recorder); then
the robot is resumed. From there on what the run does depends on the states and plans
alone.
"""

from __future__ import annotations

import argparse
from typing import Any, Callable

from ...core.constants import NS_PER_S

#: How long the robot and the recorder get to acknowledge the pushes [s].
ACK_TIMEOUT = 10.0


def start_lockstep(node: Any, args: argparse.Namespace, frame: str, start_ns: int,
                   wait: Callable[[Any, str], Any], log: Callable[[str], None]) -> str | None:
    """Send the goal and the pushes of ``args``, resume the robot; None, or what failed.

    :param node: bringup's :class:`~.node.ScenarioNode`.
    :param start_ns: the paused robot's time [ns] (the stamp of the plan for its state).
    :param wait: ``wait(future, what)``: the future's result, or None after a timeout.
    """
    from rclpy.duration import Duration

    if args.goal is not None:
        node.send_goal(*args.goal, frame, args.goal_yaw, stamp_ns=start_ns)
        if wait(node.request_replan(), 'replan') is None:
            return 'the planner did not answer replan after the goal'
        log(f'  0.0 s  goal ({args.goal[0]:.2f}, {args.goal[1]:.2f}) m')
    for vx, vy, t in args.push:
        node.send_push(vx, vy, frame, stamp_ns=start_ns + round(t * NS_PER_S))
        log(f'{t:5.1f} s  push ({vx:+.2f}, {vy:+.2f}) m/s (sent ahead, stamped)')
    if args.push and not node.push_pub.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT)):
        return 'the pushes were not acknowledged'
    answer = wait(node.set_paused(False), 'resume the robot')
    if answer is None or not answer.results[0].successful:
        return f'the robot did not resume: {answer}'
    return None
