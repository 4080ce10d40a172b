# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``foothold_freeze_time`` (issue 13, item 3): the next foothold stops moving before it lands.

A real swing foot cannot follow a foothold that jumps in its last tens of milliseconds: with
the freeze, the next foothold's position and touchdown time stay what they were when the
window began, the steps after it absorb the rest, and the footstep list, the soles and the
support of the ZMP stay those of a walk whose next foot is on its way to that foothold.
"""

import math

import numpy as np
import physics
import pytest

from bipedplan_ros import Planner, PlannerParams

FREEZE = 0.08     # [s]
PERIOD = 0.002    # [s]
ESTIMATOR = {'state_filter_time': 0.03, 'omega_estimation_time': 1.0}


def noisy_walk(params, seconds, noise=0.003, seed=5, goal=(2.0, 0.3, 0.3)):
    """Plans of a walk to ``goal`` from states with white noise, the robot an exact LIP."""
    planner = Planner(params)
    rng = np.random.default_rng(seed)
    x, v, t = np.zeros(2), np.zeros(2), 0.0
    planner.replan(t, x, v)
    planner.set_goal(*goal)
    for _ in range(int(round(seconds / PERIOD))):
        plan = planner.replan(t, x + rng.normal(0.0, noise, 2), v + rng.normal(0.0, 10 * noise, 2))
        yield t, plan
        x, v = plan.propagate(t, x, v, t + PERIOD)
        t += PERIOD


def test_the_next_foothold_stays_put_in_its_last_window():
    """Under 3 mm / 3 cm/s noise it moves between states, but never within FREEZE of landing.

    Position and touchdown time both; each frozen foothold lands where it was frozen, and the
    walk still ends at rest near its goal.
    """
    params = PlannerParams(foothold_freeze_time=FREEZE, **ESTIMATOR)
    frozen_at: dict[float, np.ndarray] = {}
    moved_before = windows = 0
    last = None
    for t, plan in noisy_walk(params, 9.0):
        if not plan.footsteps:
            continue
        step = plan.footsteps[0]
        if last is not None and last.side == step.side and \
                abs(last.touchdown_time - step.touchdown_time) < 0.2:
            if step.touchdown_time - t > FREEZE + PERIOD:
                moved_before += np.linalg.norm(step.position - last.position) > 1e-6
            elif step.touchdown_time - t < FREEZE - PERIOD:
                key = round(step.touchdown_time, 9)
                if key not in frozen_at:
                    frozen_at[key] = step.position.copy()
                    windows += 1
                assert step.touchdown_time == last.touchdown_time
                np.testing.assert_array_equal(step.position, frozen_at[key])
        last = step
    assert windows >= 6 and moved_before > 50, (windows, moved_before)
    assert np.linalg.norm(plan.position - [2.0, 0.3]) < 0.05
    landed = {round(f.touchdown_time, 9): f.position for f in plan.ground.values()}
    for key, where in frozen_at.items():
        if key in landed:
            np.testing.assert_array_equal(landed[key], where)


def test_a_frozen_step_is_still_a_footstep_on_its_way():
    """Within the window the frozen foothold is the first footstep, its foot swinging to it.

    The sole reaches it at its touchdown; the ZMP stays inside the soles on the ground and the
    touchdowns keep their spacing (the physics checks of test/physics.py).
    """
    params = PlannerParams(foothold_freeze_time=FREEZE, **ESTIMATOR)
    checked = 0
    for t, plan in noisy_walk(params, 4.0):
        if not plan.footsteps or not plan.capturable:
            continue
        step = plan.footsteps[0]
        if not 0.01 < step.touchdown_time - t < FREEZE - 0.01:
            continue
        soles = plan.feet(np.array([t, step.touchdown_time]))
        side = step.side
        assert not soles[f'{side}_support'][0], 'the frozen foot is in the air'
        np.testing.assert_allclose(soles[f'{side}_foot'][1, :2], step.position, atol=1e-9)
        assert physics.support_violation(plan, params)[0] <= 1e-9
        assert physics.touchdown_problems(plan, params) == []
        checked += 1
    assert checked > 50


def test_the_freeze_changes_nothing_before_its_first_window():
    """A freeze plans what no freeze plans until a foothold first freezes; off by default.

    From the same noisy states, a planner with foothold_freeze_time 0 (the default: the foot
    retargeted until it lands) and one with 0.05 s give the same plans until the first window
    begins (then the frozen one keeps its foothold: they part).
    """
    assert PlannerParams().foothold_freeze_time == 0.0
    free = noisy_walk(PlannerParams(), 2.0)
    held = noisy_walk(PlannerParams(foothold_freeze_time=0.05), 2.0)
    parted = None
    for (t, pa), (_, pb) in zip(free, held):
        first = pa.footsteps[0].touchdown_time if pa.footsteps else math.inf
        if t < first - 0.05 - 1e-9 and parted is None:
            np.testing.assert_array_equal(pa.zmp_values, pb.zmp_values)
            np.testing.assert_array_equal(pa.transition_times, pb.transition_times)
        elif parted is None and not np.array_equal(pa.zmp_values, pb.zmp_values):
            parted = t
    assert parted is not None


@pytest.mark.parametrize('freeze', [0.05, FREEZE, 0.1])
def test_a_reusing_planner_freezes_as_a_fresh_one(freeze):
    """The horizon kept between changes and the one prepared ahead give the fresh planner's plans.

    Planner(reuse=False) builds every horizon from scratch; the other keeps them and prepares
    the next change (a freeze or a touchdown) after each replan.
    """
    params = PlannerParams(foothold_freeze_time=freeze)
    hot, cold = Planner(params), Planner(params, reuse=False)
    x, v, t = np.zeros(2), np.zeros(2), 0.0
    for planner in (hot, cold):
        planner.replan(t, x, v)
        planner.set_goal(1.5, -0.2, -0.3)
    worst = 0.0
    for k in range(int(3.5 / 0.005)):
        if k == 260:
            v = v + np.array([0.2, -0.1])                     # a push while walking
        a, b = hot.replan(t, x, v), cold.replan(t, x, v)
        hot.prepare(0.0075)
        assert len(a.footsteps) == len(b.footsteps)
        worst = max(worst, float(np.abs(a.zmp_values - b.zmp_values).max()))
        for fa, fb in zip(a.footsteps, b.footsteps):
            worst = max(worst, float(np.abs(fa.position - fb.position).max()))
            assert math.isclose(fa.touchdown_time, fb.touchdown_time, abs_tol=1e-9)
        x, v = a.propagate(t, x, v, t + 0.005)
        t += 0.005
    assert worst < 1e-6
    assert hot.stats.prepared_used > 0 and cold.stats.fast_solves == 0


REACH = 30.0      # [m/s^2] swing_foot_acceleration of the tests below


def pushed_walk(accel, push=(0.0, 0.3), lead=0.2, seed=3, seconds=7.0, noise=0.001):
    """A walk pushed once while a foot swings, ``lead`` before its touchdown.

    States with white noise (``noise`` m, 10 times that in m/s). Yields each state's time,
    its plan, whether the first footstep's foot is in the air and the planner.
    """
    params = PlannerParams(foothold_freeze_time=0.05, swing_foot_acceleration=accel)
    planner = Planner(params)
    rng = np.random.default_rng(seed)
    x, v, t, pushed = np.zeros(2), np.zeros(2), 0.0, False
    planner.replan(t, x, v)
    planner.set_goal(2.0, 0.3, 0.3)
    for _ in range(int(round(seconds / PERIOD))):
        plan = planner.replan(t, x + rng.normal(0.0, noise, 2), v + rng.normal(0.0, 10 * noise, 2))
        swinging = bool(plan.footsteps) and \
            not plan.feet(np.array([t]))[f'{plan.footsteps[0].side}_support'][0]
        if not pushed and t > 1.0 and swinging and plan.footsteps[0].touchdown_time - t < lead:
            v, pushed = v + np.asarray(push), True
        yield t, plan, swinging, planner
        x, v = plan.propagate(t, x, v, t + PERIOD)
        t += PERIOD


def swing_jumps(accel, **kwargs):
    """The largest move of a swinging foot's next foothold between states / what it can follow.

    What it can follow: REACH times the time left to its touchdown squared times sqrt(3) / 10
    (a minimum-jerk swing retargeted by d needs 10 / sqrt(3) d / T^2 more peak acceleration),
    along each axis of the step's frame (the heading of its foothold).
    """
    worst, last = 0.0, None
    for t, plan, swinging, planner in pushed_walk(accel, **kwargs):
        step = plan.footsteps[0] if plan.footsteps else None
        if step is not None and last is not None and swinging and last.side == step.side \
                and abs(last.touchdown_time - step.touchdown_time) < 0.2:
            left = max(last.touchdown_time, step.touchdown_time) - t
            reach = REACH * left * left * math.sqrt(3.0) / 10.0
            c, s = math.cos(step.yaw), math.sin(step.yaw)
            dx, dy = step.position - last.position
            move = max(abs(c * dx + s * dy), abs(c * dy - s * dx))
            worst = max(worst, move / reach)
        last = step
    return worst, plan, planner


@pytest.mark.parametrize('push, lead', [((0.0, -0.3), 0.2), ((0.0, 0.2), 0.12),
                                        ((0.5, 0.0), 0.3), ((-0.3, 0.0), 0.2)])
def test_a_swinging_foothold_moves_no_faster_than_its_foot_can_follow(push, lead):
    """With swing_foot_acceleration the push's retarget is spread over the rest of the swing.

    The same pushed walk without it moves the foothold by more than what the foot could follow
    in one state (so the check can fail); with it, never more than that, the limit held some
    solves, and the walk does not fail: 7 s on, it is within 10 cm of its goal (from raw noisy
    states: no estimator) and slow. Pushes of 0.2-0.5 m/s, 0.12-0.3 s before the
    touchdown.
    """
    free, _, _ = swing_jumps(0.0, push=push, lead=lead)
    assert free > 1.2, free
    held, plan, planner = swing_jumps(REACH, push=push, lead=lead)
    assert held <= 1.0 + 1e-9, held
    assert planner.stats.jump_limited > 0
    assert np.linalg.norm(plan.position - [2.0, 0.3]) < 0.1
    assert np.linalg.norm(plan.velocity) < 0.15


@pytest.mark.parametrize('push, lead', [((0.0, 0.3), 0.12), ((0.0, 0.2), 0.3),
                                        ((0.5, 0.0), 0.2), ((0.3, 0.2), 0.2)])
def test_no_touchdown_is_moved_into_the_freeze_window(push, lead):
    """A timing change never brings the next touchdown within foothold_freeze_time of now.

    A touchdown moved earlier to recover a push lands at least the freeze ahead of the state
    that moved it: the swing foot gets at least that long to a foothold that no longer moves.
    Pushes that move a touchdown (lateral ones outward, forward ones), ``lead`` before it.
    """
    last, moved = None, 0
    for t, plan, _, _ in pushed_walk(REACH, push=push, lead=lead, seconds=3.0):
        step = plan.footsteps[0] if plan.footsteps else None
        if step is not None and last is not None and last.side == step.side \
                and abs(last.touchdown_time - step.touchdown_time) > 1e-9:
            assert step.touchdown_time - t >= 0.05 - 1e-9, (t, step.touchdown_time)
            moved += abs(last.touchdown_time - step.touchdown_time) < 0.2
        last = step
    assert moved > 0


@pytest.mark.parametrize('push, lead', [((0.0, 0.3), 0.12), ((0.0, 0.3), 0.2),
                                        ((0.0, 0.2), 0.3), ((0.3, 0.2), 0.3)])
def test_a_touchdown_moved_to_the_edge_of_the_freeze_lands_where_its_new_timing_needs(push, lead):
    """Lateral pushes late in a swing: the touchdown comes earlier and its foothold moves with it.

    The moved touchdown lands just beyond the freeze, so the solve after the move still places
    its foothold for the new timing, and that is what freezes. (Frozen at the edge, the foothold
    of the old timing was kept and each of these walks fell, ~2 s after the push.) An exact
    LIP, exact states: the walk ends at rest on its goal.
    """
    pushes = 0
    for t, plan, swinging, _ in pushed_walk(0.0, push, lead, noise=0.0):
        pushes += swinging and t > 1.0 and plan.footsteps[0].touchdown_time - t < lead
    assert pushes > 0                                    # (the walk was pushed)
    assert np.linalg.norm(plan.position - [2.0, 0.3]) < 0.01
    assert np.linalg.norm(plan.velocity) < 0.01
