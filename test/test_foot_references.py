# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""planner_node publishes each sole's planned pose (left/right_foot_reference) beside the ZMP.

With its timing and stamps, and they agree with the plan in the Python API.
"""

from __future__ import annotations

from typing import Any, Iterator

from nav_msgs.msg import Path
from node_helpers import Latest, planner_process, PlannerSession, reference_qos
import numpy as np
import pytest

from bipedplan_ros.online.params import PlannerParams
from bipedplan_ros.online.planner import Planner

NAMESPACE = '/feet_test'
NODE = 'planner_ft'
DEFAULTS = PlannerParams()


@pytest.fixture(scope='module')
def session(tmp_path_factory) -> Iterator[Any]:
    """A planner process, a probe, and the two foot references' subscriptions."""
    s = PlannerSession(planner_process(tmp_path_factory.mktemp('feet'), '-r',
                                       f'__ns:={NAMESPACE}', '-r', f'__node:={NODE}'),
                       NAMESPACE, NODE, 'feet_test_probe')
    s.wait_connected(20.0)
    s.feet = {side: Latest(s.probe, Path, f'{side}_foot_reference', reference_qos())
              for side in ('left', 'right')}
    yield s
    assert s.close() == 0, s.planner.output()


def test_foot_references_have_the_zmp_timing_and_stand_on_the_feet(session) -> None:
    """Both soles are published stamped with the state, one pose per ZMP pose at the same times.

    Standing, each stays on the ground where it is, the left one left of the right.
    """
    session.probe.trigger('reset')
    stamp = session.plan_from_state((0.0, 0.0))
    assert session.probe.spin_until(
        lambda: all(stamp in session.feet[s].stamps for s in ('left', 'right')), 10.0)
    zmp = session.refs['zmp_reference'].path(stamp)
    soles = {}
    for side in ('left', 'right'):
        path = session.feet[side].path(stamp)
        assert path.stamp_ns == stamp and path.frame_id == 'world'
        np.testing.assert_array_equal(path.times_ns, zmp.times_ns)
        np.testing.assert_array_equal(path.positions,
                                      np.tile(path.positions[0], (len(path.positions), 1)))
        assert np.all(path.positions[:, 2] == 0.0)
        soles[side] = path.positions[0]
    assert soles['left'][1] > soles['right'][1]


def test_walking_lifts_one_sole_at_a_time_to_the_swing_height(session) -> None:
    """After a goal, the references show one sole at a time in the air.

    No higher than swing_height, and each sole moves forward towards the goal.
    """
    from geometry_msgs.msg import PoseStamped

    goal = PoseStamped()
    goal.header.frame_id = 'world'
    goal.pose.position.x = 1.0
    goal.pose.orientation.w = 1.0
    session.goal_pub.publish(goal)
    walking = []

    def planned_walk() -> bool:          # (the goal arrives asynchronously: until a plan walks)
        stamp = session.plan_from_state((0.0, 0.0))
        if len(session.refs['footsteps'].path(stamp).times_ns) > 0:
            walking.append(stamp)
        return bool(walking)

    assert session.probe.spin_until(planned_walk, 15.0)
    stamp = walking[0]
    assert session.probe.spin_until(
        lambda: all(stamp in session.feet[s].stamps for s in ('left', 'right')), 10.0)
    left, right = (session.feet[s].path(stamp).positions for s in ('left', 'right'))
    assert not np.any((left[:, 2] > 0.0) & (right[:, 2] > 0.0))
    assert max(left[:, 2].max(), right[:, 2].max()) <= DEFAULTS.swing_height + 1e-12
    assert max(left[:, 2].max(), right[:, 2].max()) > 0.5 * DEFAULTS.swing_height
    assert left[-1, 0] > 0.5 and right[-1, 0] > 0.5


def test_soles_need_only_the_swings_up_to_the_last_time() -> None:
    """A plan of a long walk makes the soles of the steps up to the times asked for.

    Poses at times near t0 and then far ahead equal those of the schedule of every footstep
    of the walk (what the soles are without the shortcut).
    """
    from bipedplan_ros.online.feet import foot_references, schedules

    planner = Planner(PlannerParams())
    planner.replan(0.0, [0.0, 0.0], [0.0, 0.0])
    planner.set_goal(10.0, 1.0, 0.5)
    plan = planner.replan(0.01, [0.0, 0.0], [0.0, 0.0])
    xy, yaws, touchdowns = plan.footstep_arrays()
    assert len(touchdowns) > 20
    full = schedules(plan.ground, xy, yaws, touchdowns, plan.footstep_sides(), plan.first_lift,
                     plan.unit.d)
    for span in (1.5, 30.0):                     # a horizon's samples, then beyond the walk
        t = plan.t0 + np.linspace(0.0, span, 301)
        got = plan.feet(t)
        want = foot_references(full, t, plan.swing_height)
        for key in want:
            np.testing.assert_array_equal(got[key], want[key])


def test_sole_schedules_reuse_their_arrays_only_for_the_same_objects() -> None:
    """side_signs and sole_starts give fresh numbers for new sides or soles, the same array else.

    (Every plan of a horizon has the same sides tuple, and the soles on the ground change at
    touchdowns only: made once, not per plan.)
    """
    from bipedplan_ros.core.footsteps import Footstep, LEFT, RIGHT
    from bipedplan_ros.online.feet import side_signs, sole_starts

    sides = (LEFT, RIGHT, LEFT)
    signs = side_signs(sides)
    np.testing.assert_array_equal(signs, [1.0, -1.0, 1.0])
    assert side_signs(sides) is signs
    other = side_signs((RIGHT,) + sides[1:])          # (an equal-length tuple, other sides)
    np.testing.assert_array_equal(other, [-1.0, -1.0, 1.0])
    left = Footstep(np.array([0.1, 0.2]), 0.3, LEFT, 0.0)
    right = Footstep(np.array([0.1, -0.2]), -0.1, RIGHT, 0.0)
    starts = sole_starts(left, right)
    np.testing.assert_array_equal(starts, [[0.1, 0.2, 0.3], [0.1, -0.2, -0.1]])
    assert sole_starts(left, right) is starts
    moved = left.moved(position=np.array([0.5, 0.2]))
    np.testing.assert_array_equal(sole_starts(moved, right)[0], [0.5, 0.2, 0.3])
