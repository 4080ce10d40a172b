# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Two robots side by side: planner + simulated robot in each of two namespaces."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from node_helpers import (diagnostics_values, Latest, planner_process, Probe, reference_qos,
                          sim_process)

from bipedplan_ros.ros.checks import set_stamp

ROBOTS = ('/two_r1', '/two_r2')
#: The second robot's diagnostics carry this hardware_id (the first: its node's name).
HARDWARE_ID = 'biped_two'


def test_two_namespaced_robots_keep_their_topics_and_diagnostics_apart(tmp_path) -> None:
    """Two planners of the same node name in two namespaces, each beside its robot.

    Each status on the shared /diagnostics is named after its node's fully qualified name with its
    own hardware_id and counts its own states, and a goal sent to one robot moves only that one's
    footholds.
    """
    planners = [planner_process(tmp_path, '-r', f'__ns:={ROBOTS[0]}', name='planner_r1'),
                planner_process(tmp_path, '-r', f'__ns:={ROBOTS[1]}', '-p',
                                f'hardware_id:={HARDWARE_ID}', name='planner_r2')]
    sims = [sim_process(tmp_path, '-r', f'__ns:={ns}', '-p', 'rate:=50.0', name=f'sim{i}')
            for i, ns in enumerate(ROBOTS)]
    probe = Probe('two_robots_probe')
    statuses: dict[str, object] = {}

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in msg.status:
            statuses[status.name] = status

    probe.node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 50)
    footsteps = [Latest(probe, Path, f'{ns}/footsteps', reference_qos()) for ns in ROBOTS]
    goal_pub = probe.node.create_publisher(PoseStamped, f'{ROBOTS[0]}/goal_pose', 10)
    names = [f'{ns}/planner_node: planner' for ns in ROBOTS]

    def counted(name: str) -> int:
        status = statuses.get(name)
        return int(diagnostics_values(status)['states_received']) if status else 0

    output = lambda: ''.join(p.output() for p in planners + sims)   # noqa: E731
    try:
        assert probe.spin_until(lambda: all(counted(n) > 0 for n in names)
                                and all(f.count for f in footsteps)
                                and goal_pub.get_subscription_count(), 60.0), output()
        assert statuses[names[0]].hardware_id == f'{ROBOTS[0]}/planner_node'
        assert statuses[names[1]].hardware_id == HARDWARE_ID
        goal = PoseStamped()
        goal.header.frame_id = 'world'
        set_stamp(goal.header.stamp, probe.now_ns())
        goal.pose.position.x, goal.pose.orientation.w = 1.0, 1.0
        goal_pub.publish(goal)
        assert probe.spin_until(lambda: len(footsteps[0].path().times_ns) > 0, 10.0), output()
        seen = footsteps[1].count
        # The other robot keeps answering its own states, still with nothing to walk to.
        assert probe.spin_until(lambda: footsteps[1].count > seen + 10, 10.0), output()
        assert len(footsteps[1].path().times_ns) == 0
        assert probe.spin_until(lambda: all(counted(n) > 20 for n in names), 5.0)
    finally:
        probe.close()
        codes = [p.stop() for p in planners + sims]
    assert codes == [0, 0, 0, 0], output()
