# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The physics checks of ``physics.py``.

They hold where the physics holds and fail where it does not (checks of the checks, on hand-made
data and on planner plans made wrong).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import physics
import pytest

from bipedplan_ros import Footstep, Planner, PlannerParams, total_zmp, TwoMassModel

G = 9.81


def rng_values(seed: int, n: int = 50) -> dict[str, np.ndarray]:
    """Random body and swing-foot states (positions, accelerations, heights)."""
    rng = np.random.default_rng(seed)
    return {'body': rng.normal(0, 0.3, (n, 2)), 'body_acc': rng.normal(0, 2.0, (n, 2)),
            'foot': rng.normal(0, 0.3, (n, 2)), 'foot_acc': rng.normal(0, 5.0, (n, 2)),
            'z': rng.uniform(0, 0.1, n), 'z_acc': rng.normal(0, 3.0, n)}


@pytest.mark.parametrize('seed', range(3))
def test_two_mass_zmp_satisfies_the_moment_balance_21(seed: int) -> None:
    """The total ZMP p makes the residual of (21) vanish.

    With m = 0 it is the LIP's x - z_c x''/g, and a body and foot at rest put it at their
    mass-weighted mean.
    """
    v = rng_values(seed)
    big_m, m, zc = 54.0, 6.0, 0.8
    p = physics.two_mass_zmp(v['body'], v['body_acc'], v['foot'], v['foot_acc'], v['z'],
                             v['z_acc'], big_m, np.full(50, m), G, zc)
    z, za = v['z'][:, None], v['z_acc'][:, None]
    residual = (big_m * zc * v['body_acc'] + m * z * v['foot_acc']
                - big_m * G * (v['body'] - p) - m * G * (v['foot'] - p)
                + m * (p - v['foot']) * za)
    assert np.abs(residual).max() < 1e-10
    alone = physics.two_mass_zmp(v['body'], v['body_acc'], v['foot'], v['foot_acc'], v['z'],
                                 v['z_acc'], big_m, np.zeros(50), G, zc)
    np.testing.assert_allclose(alone, v['body'] - zc * v['body_acc'] / G, atol=1e-14)
    zero = np.zeros((50, 2))
    still = physics.two_mass_zmp(v['body'], zero, v['foot'], zero, np.zeros(50),
                                 np.zeros(50), big_m, np.full(50, m), G, zc)
    np.testing.assert_allclose(still, (big_m * v['body'] + m * v['foot']) / (big_m + m),
                               atol=1e-14)


def test_two_mass_zmp_equals_the_cores_total_zmp() -> None:
    """The test's (21) and core.swing.total_zmp (two implementations) agree."""
    v = rng_values(7)
    model = TwoMassModel(54.0, 6.0, G)
    ours = physics.two_mass_zmp(v['body'], v['body_acc'], v['foot'], v['foot_acc'], v['z'],
                                v['z_acc'], 54.0, np.full(50, 6.0), G, 0.8)
    for axis in range(2):
        core = total_zmp(v['body'][:, axis], v['body_acc'][:, axis], v['foot'][:, axis],
                         v['foot_acc'][:, axis], v['z'], v['z_acc'], model, 0.8)
        np.testing.assert_allclose(ours[:, axis], core, atol=1e-12)


def test_a_body_driven_by_the_equivalent_zmp_23_has_the_desired_total_zmp() -> None:
    """With x_c'' = w^2 (x_c - p_eq), p_eq from (23).

    The total ZMP (21) is the desired p during swings; the body alone has it where no foot swings.
    """
    v = rng_values(3)
    zc, big_m, m = 0.8, 54.0, 6.0
    p = np.random.default_rng(4).normal(0, 0.2, (50, 2))
    state = {'air': np.arange(50) % 3 != 0, 'x': v['foot'], 'x_acc': v['foot_acc'],
             'z': v['z'], 'z_acc': v['z_acc']}
    p_eq = physics.equivalent_zmp(p, state, m / big_m, G)
    body_acc = G / zc * (v['body'] - p_eq)
    total = physics.two_mass_zmp(v['body'], body_acc, v['foot'], v['foot_acc'], v['z'],
                                 v['z_acc'], big_m, np.where(state['air'], m, 0.0), G, zc)
    np.testing.assert_allclose(total, p, atol=1e-12)
    np.testing.assert_array_equal(p_eq[~state['air']], p[~state['air']])


def test_support_hull_and_distances() -> None:
    """A sole's corners, the hull of two staggered soles and signed distances to it.

    The corner of their bounding rectangle is outside, a point between the soles inside.
    """
    corners = physics.sole_corners(np.array([1.0, 2.0]), math.pi / 2)
    np.testing.assert_allclose(np.sort(corners[:, 0]), [0.95, 0.95, 1.05, 1.05], atol=1e-15)
    np.testing.assert_allclose(np.sort(corners[:, 1]), [1.9, 1.9, 2.1, 2.1], atol=1e-15)
    hull = physics.convex_hull(np.vstack([physics.sole_corners(np.array([0.2, 0.1]), 0.0),
                                          physics.sole_corners(np.array([-0.2, -0.1]), 0.0)]))
    assert len(hull) == 6
    # The edge from (-0.1, -0.15) to (0.3, 0.05) leaves (0.3, -0.15) 0.4 / sqrt(5) out.
    d = physics.distance_outside(hull, np.array([[0.3, -0.15], [0.0, 0.0], [0.2, 0.15],
                                                 [0.2, 0.16]]))
    np.testing.assert_allclose(d, [0.4 / math.sqrt(5), -0.2 / math.sqrt(5), 0.0, 0.01],
                               atol=1e-12)


def fake_plan(**fields: object) -> SimpleNamespace:
    """A plan-like record with the fields the checks read."""
    feet = {'left': Footstep(np.array([0.0, 0.1]), 0.0, 'left', 0.75),
            'right': Footstep(np.array([-0.2, -0.1]), 0.0, 'right', 0.25)}
    base = {'t0': 1.0, 'timing_adapted': False, 'capturable': True, 'ground': feet,
            'transition_times': np.array([0.75, 1.25, 1.75]),
            'footsteps': [Footstep(np.array([0.2, -0.1]), 0.0, 'right', 1.25),
                          Footstep(np.array([0.4, 0.1]), 0.0, 'left', 1.75),
                          Footstep(np.array([0.6, -0.1]), 0.0, 'right', 2.25)]}
    base.update(fields)
    return SimpleNamespace(**base)


def test_swings_follow_the_documented_schedule() -> None:
    """A swing lifts off at the transition before its touchdown plus the double-support window.

    Lands at its touchdown, from where its foot was; steps beyond the horizon (not ZMP transitions)
    do not swing; the foot in the air is off the support.
    """
    params = PlannerParams()                       # window 0.1 s
    plan = fake_plan()
    right, left = physics.swings(plan, params)
    assert (right.side, right.lift, right.land) == ('right', 0.85, 1.25)
    assert (left.side, left.lift, left.land) == ('left', 1.35, 1.75)
    np.testing.assert_array_equal(right.start, [-0.2, -0.1])
    np.testing.assert_array_equal(left.start, [0.0, 0.1])
    t = np.array([0.85, 1.05, 1.25, 1.55])
    state = physics.swing_state([right, left], 0.05, t)
    np.testing.assert_array_equal(state['air'], [False, True, False, True])
    np.testing.assert_allclose(state['x'][1], [0.0, -0.1], atol=1e-15)      # mid-swing
    np.testing.assert_allclose(state['z'][1], 0.05, atol=1e-15)             # the apex
    on = physics.soles_on_ground([right, left], plan.ground, 1.05)
    assert len(on) == 1 and np.allclose(on[0].mean(axis=0), [0.0, 0.1])


def test_touchdown_and_step_limit_checks_name_what_is_wrong() -> None:
    """Touchdowns too close or in the past, steps too long.

    Crossing feet and two steps of one side are each reported; a good list is not.
    """
    params = PlannerParams()
    assert physics.touchdown_problems(fake_plan(), params) == []
    assert physics.step_limit_problems(fake_plan(), params) == []
    close = fake_plan(footsteps=[Footstep(np.array([0.2, -0.1]), 0.0, 'right', 0.95)])
    assert 'below min_step_duration' in ' '.join(physics.touchdown_problems(close, params))
    assert 'not after t0' in ' '.join(physics.touchdown_problems(close, params))
    bad = fake_plan(footsteps=[Footstep(np.array([0.6, -0.1]), 0.0, 'right', 1.25),
                               Footstep(np.array([0.6, -0.2]), 0.0, 'left', 1.75),
                               Footstep(np.array([0.6, 0.1]), 0.0, 'left', 2.25)])
    problems = ' '.join(physics.step_limit_problems(bad, params))
    assert 'footstep 0 is 0.6000 m long' in problems
    assert 'footstep 1 is -0.1000 m wide' in problems       # the left foot right of the right
    assert 'second left step in a row' in problems


def test_the_integrator_follows_the_closed_form_lip() -> None:
    """integrate_com equals the LIP's closed form under a ZMP that steps at 0.3 s.

    From a state, cosh/sinh about each constant ZMP.
    """
    w = 3.5

    def zmp(t: np.ndarray) -> np.ndarray:
        return np.where((t >= 0.3)[:, None], [[0.2, -0.1]], [[0.0, 0.05]])

    t = np.linspace(0.0, 1.0, 11)
    com, vel = physics.integrate_com(zmp, w, 0.0, np.array([0.01, 0.0]),
                                     np.array([0.3, -0.2]), np.array([0.3]), t)

    def lip(p: np.ndarray, x: np.ndarray, v: np.ndarray, s: np.ndarray) -> tuple:
        s = s[:, None]
        return (p + (x - p) * np.cosh(w * s) + v / w * np.sinh(w * s),
                (x - p) * w * np.sinh(w * s) + v * np.cosh(w * s))

    p0, p1 = np.array([0.0, 0.05]), np.array([0.2, -0.1])
    x3, v3 = lip(p0, np.array([0.01, 0.0]), np.array([0.3, -0.2]), np.array([0.3]))
    early, late = t <= 0.3, t >= 0.3
    want_early = lip(p0, np.array([0.01, 0.0]), np.array([0.3, -0.2]), t[early])
    want_late = lip(p1, x3[0], v3[0], t[late] - 0.3)
    np.testing.assert_allclose(com[early], want_early[0], atol=1e-10)
    np.testing.assert_allclose(com[late], want_late[0], atol=1e-10)
    np.testing.assert_allclose(vel[late], want_late[1], atol=1e-9)


# ------------------------------------------------------------- on the planner's plans
def walk_plan(params: PlannerParams, t: float = 1.0) -> Planner:
    """A planner walking to (1, 0.2) from rest, replanned every 10 ms until ``t``."""
    planner = Planner(params)
    x, v, now = np.zeros(2), np.zeros(2), 0.0
    planner.replan(now, x, v)
    planner.set_goal(1.0, 0.2, 0.0)
    plan = planner.replan(now, x, v)
    while now < t - 1e-9:
        x, v = plan.propagate(now, x, v, now + 0.01)
        now += 0.01
        plan = planner.replan(now, x, v)
    return planner


class Changed:
    """A plan with some of its methods or fields replaced (the rest delegated)."""

    def __init__(self, plan: object, **changes: object) -> None:
        self._plan, self._changes = plan, changes

    def __getattr__(self, name: str) -> object:
        return self._changes[name] if name in self._changes else getattr(self._plan, name)


@pytest.mark.parametrize('basis', ['cubic', 'step'])
def test_compensated_plans_pass_and_wrong_masses_fail(basis: str) -> None:
    """A compensated walk passes every check.

    The same plans fail the two-mass check when read with the swing mass tripled or without
    compensation, by millimetres or more.
    """
    params = PlannerParams(zmp_basis=basis, swing_compensation=True)
    plan = walk_plan(params).last_plan
    assert physics.plan_problems(plan, params) == []
    heavy = params.replace(swing_leg_mass=3 * params.swing_leg_mass)
    assert physics.compensation_error(plan, heavy) > 2e-3
    plain = walk_plan(params.replace(swing_compensation=False)).last_plan
    assert physics.compensation_error(plain, params) > 1e-2
    assert physics.compensation_error(plain, params, references=False) > 1e-2


def test_a_zmp_outside_the_feet_fails_the_support_check() -> None:
    """A ZMP moved 6 cm sideways in a single support is measured 1 cm outside the sole.

    The plan itself is inside.
    """
    params = PlannerParams()
    plan = walk_plan(params).last_plan
    assert physics.support_violation(plan, params)[0] <= 0.0

    def moved(t: np.ndarray) -> np.ndarray:
        zmp = plan.zmp(t).copy()
        zmp[(t > plan.t0 + 0.4) & (t < plan.t0 + 0.7), 1] += 0.06
        return zmp

    outside, when = physics.support_violation(Changed(plan, zmp=moved), params)
    assert outside == pytest.approx(0.01, abs=1e-9) and plan.t0 + 0.4 < when < plan.t0 + 0.7


def test_an_unbounded_plan_fails_the_convergence_check() -> None:
    """A capturable plan converges under the independent integrator.

    Started from a state 1 cm/s off its own, its capture point ends far from the final ZMP.
    """
    params = PlannerParams()
    plan = walk_plan(params).last_plan
    result = physics.convergence(plan, params)
    assert result['plan'] < 1e-6 and result['boundedness'] < 1e-9
    assert result['offset'] < 0.01
    off = physics.convergence(Changed(plan, velocity=plan.velocity + [0.01, 0.0]), params)
    assert off['divergence'] > 10.0
    assert off['boundedness'] == pytest.approx(0.01 / params.omega, rel=1e-4)
