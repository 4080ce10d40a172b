# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""A walk planned from an old state, as planner_node's goal callback may plan one (issue 14).

planner_node replans from its latest state when a goal comes (``_replan_latest``), and that state
may be up to ``state_timeout`` old: in the node benchmark (``node_loop``) it is ~0.36 s old, and
the robot's first state after the goal comes ~0.47 s after it. The walk then began in the past:
its first ZMP move (0.25 s) and the weight shift onto the stance foot were over, fixed, before
any state showed the robot following them, and the robot, still standing centred, had the ZMP
under its stance foot at once (its CoM thrown sideways, the first step at the width limit).
Whether it then recovered depended on milliseconds of timing (the runs that diverged).
"""

import numpy as np
import pytest

from bipedplan_ros import Planner
from bipedplan_ros.tools.bench.settings import OMEGA, planner_params
from bipedplan_ros.tools.robot import Imperfections, LipRobot

T0 = 1798151022.4497523      # [s] an epoch-sized time, as the node's stamps
DT = 0.002                   # the node benchmark's 500 Hz
ROBOT = Imperfections(omega_ratio=1.05, position_noise=0.002, velocity_noise=0.02, seed=1)


class Shifted:
    """A plan on the robot's clock, which starts at ``start`` [s] of the planner's."""

    def __init__(self, plan, start: float) -> None:
        self.plan, self.start = plan, start

    def evaluate(self, times):
        return self.plan.evaluate(np.asarray(times) + self.start)


def goal_from_old_state(late: float) -> tuple[Planner, object]:
    """Standing at 20 Hz, the goal planned from the last state, the next state ``late`` s on."""
    planner = Planner(planner_params())
    for k in range(10):
        planner.replan(T0 - 0.45 + 0.05 * k, np.zeros(2), np.zeros(2))
    planner.set_goal(20.0, 0.0, 0.0)
    first = planner.replan(T0, np.zeros(2), np.zeros(2))     # (the goal's callback)
    assert first.capturable and len(first.footsteps) > 10
    return planner, planner.replan(T0 + late, np.zeros(2), np.zeros(2))


def test_a_walk_begun_from_an_old_state_starts_again_from_the_next_one():
    """The walk restarts at the first state after it, still standing centred, at rest.

    So the ZMP at that state is between the feet (not under the stance foot), and the first
    step is of nominal width; once only, not when the state came during the first move, and
    not when the goal's replan was from a new state.
    """
    planner, plan = goal_from_old_state(0.47)
    t = T0 + 0.47
    assert plan.capturable
    zmp = plan.evaluate(np.array([t, t + 0.1]))['zmp']
    assert np.max(np.abs(zmp[0])) < 0.03, zmp              # (before: y = -0.1, the right foot)
    first = plan.footsteps[0]
    assert first.touchdown_time > t + 0.5 and abs(first.position[1]) < 0.15, first
    # A state within the first move (the usual 500 Hz) keeps the walk begun at the goal.
    _, kept = goal_from_old_state(0.1)
    assert abs(kept.footsteps[0].touchdown_time - (T0 + 0.75)) < 0.03, kept.footsteps[0]
    # Nor when the goal's replan was from a new state (a slow state rate: the robot followed).
    fresh = Planner(planner_params())
    fresh.replan(T0 - 0.05, np.zeros(2), np.zeros(2))
    fresh.set_goal(20.0, 0.0, 0.0)
    begun = fresh.replan(T0, np.zeros(2), np.zeros(2)).footsteps[0].touchdown_time
    later = fresh.replan(T0 + 0.47, np.zeros(2), np.zeros(2)).footsteps[0]
    assert abs(begun - (T0 + 0.75)) < 0.03 and later.touchdown_time < T0 + 0.75 + 1e-6, later
    # Once: a late state again (a slow state rate) does not start it over again.
    again = planner.replan(t + 0.47, np.zeros(2), np.zeros(2))
    assert abs(again.footsteps[0].touchdown_time - first.touchdown_time) < 0.05


@pytest.mark.parametrize('late', [0.40, 0.44])
def test_the_robot_walks_when_its_first_state_comes_late(late):
    """node_loop's start in process: the robot starts ``late`` s after the goal's state.

    Its ω 5 % off and noisy states at 500 Hz, one period of latency; it walks on for 3 s.
    Before the restart these starts diverged (the CoM thrown left, then not capturable).
    """
    planner, plan = goal_from_old_state(late)
    start = T0 + late
    robot = LipRobot(OMEGA, DT, ROBOT)
    for _ in range(int(3.0 / DT)):
        robot.step(Shifted(plan, start))
        _, position, velocity = robot.measure()
        plan = planner.replan(start + robot.t, position, velocity)
        planner.prepare(1.5 * DT)
        assert np.linalg.norm(robot.velocity) < 2.0, (robot.t, robot.velocity)
    assert plan.capturable and robot.position[0] > 1.0, robot.position


def test_weight_shifts_and_the_prep_move_are_prepared_like_touchdowns():
    """Planner.prepare builds ahead the horizon of every change, not only of touchdowns.

    The ideal loop's walk: 11 touchdowns, the weight shift onto the stance foot (its first
    transition is then dropped) and the first ZMP move ceasing to be free; each replan at one
    of them uses the horizon prepared after the replan before, and plans what the cold
    planner plans (test_tail_paths' lockstep).
    """
    from test_tail_paths import closed_loop, ROBOT_DT

    hot, _ = closed_loop(LipRobot(OMEGA, ROBOT_DT), 6.5)
    assert hot.stats.prepared_used >= 13, hot.stats


def test_the_changes_of_a_walk_at_epoch_sized_times_are_prepared():
    """At the node's times (~1.8e9 s, a float step of 2.4e-7 s) the prep move's end is prepared.

    Walk.next_touchdown gave ``first.time + 1e-9``, the same float as ``first.time``, where
    the horizon is still the one before: the first replan after a goal built its horizon in
    the state's path. And the first float of a freeze is the first float it holds at.
    """
    import math

    from bipedplan_ros.online.walk import frozen_from

    for t0 in (0.0, T0):
        planner = Planner(planner_params())
        planner.replan(t0 - 0.05, np.zeros(2), np.zeros(2))
        planner.set_goal(20.0, 0.0, 0.0)
        planner.replan(t0, np.zeros(2), np.zeros(2))
        assert planner.prepare(1e-3), t0
        planner.replan(t0 + DT, np.zeros(2), np.zeros(2))
        assert planner.prepared_used == 1, (t0, planner.stats)
    rng = np.random.default_rng(3)
    for time, freeze in zip(T0 + rng.uniform(0.0, 10.0, 200), rng.uniform(0.0, 0.3, 200)):
        t = frozen_from(time, freeze)
        assert t + freeze >= time > math.nextafter(t, -math.inf) + freeze


def test_the_standing_qp_of_the_walks_end_is_prepared():
    """Planner.prepare builds the standing QP of the feet a walk ends on ahead of its end.

    No replan from the goal's on builds one in the state's path, and the plans are a cold
    planner's (the walk to 0.6 m ends at ~2.4 s).
    """
    from test_tail_paths import assert_same_plan

    hot, cold = Planner(planner_params()), Planner(planner_params(), reuse=False)
    robot = LipRobot(OMEGA, DT)
    first = robot.measure()
    for planner in (hot, cold):
        planner.replan(*first)
        planner.set_goal(0.6, 0.0, 0.0)
    standing = hot._solver._standing
    in_path = prepared = 0
    ended = None
    for _ in range(int(3.0 / DT)):
        t, position, velocity = robot.measure()
        memo = standing._memo
        plan = hot.replan(t, position, velocity)
        assert_same_plan(plan, cold.replan(t, position, velocity), t)
        in_path += standing._memo is not memo
        if ended is None and not hot._walk:
            ended = t
        memo = standing._memo
        hot.prepare(1.5 * DT)
        prepared += standing._memo is not memo
        robot.step(plan)
    assert ended is not None and 2.0 < ended - first[0] < 2.9, ended
    assert in_path == 0 and prepared == 1, (in_path, prepared)


def reference_next_touchdown(walk, after, freeze):
    """Walk.next_touchdown as every moment of every entry, the least one after ``after``."""
    import math

    from bipedplan_ros.online.walk import frozen_from

    moments = [m for e in walk.entries
               for m in ((frozen_from(e.time, freeze), e.time) if freeze > 0.0 and not e.shift
                         and not e.prep else (e.time,)) if m > after]
    first = walk.entries[0] if walk.entries else None
    if first is not None and first.prep and not walk.prep_open:
        moments.append(math.nextafter(first.time, math.inf))
    moments = [m for m in moments if m > after]
    return min(moments) if moments else None


@pytest.mark.parametrize('t0', [0.0, T0])
def test_next_touchdown_stops_early_and_finds_what_every_moment_gives(t0):
    """The search that stops at the first entry too late finds the least moment of all.

    Walks to a goal from standing (the prep move, the weight shifts, a touchdown moved
    earlier), freezes shorter and longer than a step, ``after`` at and around every moment.
    """
    from bipedplan_ros.online.walk import frozen_from

    rng = np.random.default_rng(5)
    for freeze in (0.0, 0.05, 0.3, 0.8):
        planner = Planner(planner_params().replace(foothold_freeze_time=freeze))
        planner.replan(t0 - 0.05, np.zeros(2), np.zeros(2))
        planner.set_goal(2.0, 0.3, 0.2)
        planner.replan(t0, np.zeros(2), np.array([0.0, 0.05]))
        walk = planner._walk
        for prep_open in (False, True):
            walk.prep_open = prep_open
            times = [e.time for e in walk.entries]
            times += [frozen_from(tm, freeze) for tm in times]
            afters = [a + d for a in times for d in (-1e-3, 0.0, 1e-3)]
            afters += list(t0 + rng.uniform(-0.5, 8.0, 100)) + [t0 - 10.0, t0 + 100.0]
            for after in afters:
                assert walk.next_touchdown(after, freeze) == \
                    reference_next_touchdown(walk, after, freeze), (freeze, after)
