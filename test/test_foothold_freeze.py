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


def test_without_a_freeze_plans_are_as_before():
    """foothold_freeze_time 0 (the default) plans exactly what the planner planned before it."""
    assert PlannerParams().foothold_freeze_time == 0.0
    a = list(noisy_walk(PlannerParams(), 2.0))
    b = list(noisy_walk(PlannerParams(foothold_freeze_time=0.0), 2.0))
    for (_, pa), (_, pb) in zip(a, b):
        np.testing.assert_array_equal(pa.zmp_values, pb.zmp_values)
        np.testing.assert_array_equal(pa.transition_times, pb.transition_times)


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
