# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Plan.evaluate (per-piece closed form) against two other formulations.

The superposition over all transitions (``Plan._superposition``) and the general core
(``Plan._general``: piecewise polynomials and LipTrajectory), on random plans built directly and by
the Planner.

Tolerances are 1e-9 relative to the magnitudes involved, plus the one error no formulation
avoids: a rounding of the capture point at t0 (~1e-16 of the values) grows as
e^{omega (t - t0)} in the unstable mode.
"""

import math

import numpy as np
import pytest

from bipedplan_ros import LipTrajectory, Planner, PlannerParams
from bipedplan_ros.fast.unit import UnitTransition
from bipedplan_ros.online.plan import Plan

KEYS = ('zmp', 'com', 'com_velocity', 'dcm')


def make_plan(t0, omega, position, velocity, times, values, window) -> Plan:
    return Plan(t0=t0, omega=omega, position=np.asarray(position, float),
                velocity=np.asarray(velocity, float), zmp_x=None, zmp_y=None, footsteps=[],
                stance=[], capturable=True, margin=0.0, message='', step_lengths=np.zeros((0, 2)),
                horizon_end=float(times[-1] + window) if len(times) else t0,
                transition_times=np.asarray(times, float), zmp_values=np.asarray(values, float),
                unit=UnitTransition(window, omega))


def random_plan(rng, window, n, touching=False, overlap=False) -> Plan:
    """``n`` transitions with gaps of at least the window (some exactly: touching).

    The first before, at or after t0 (sometimes long before: transitions in the past).
    """
    omega = rng.uniform(2.0, 10.0)
    t0 = rng.uniform(-5.0, 1000.0)
    gaps = window + rng.uniform(0.0, 0.8, n)
    if touching:
        gaps[rng.random(n) < 0.5] = window
    if overlap and n > 1:
        gaps[rng.integers(1, n)] = rng.uniform(0.0, window) if window > 0 else -0.05
    start = t0 + rng.choice([rng.uniform(-window, 0.0), 0.0, rng.uniform(0.0, 1.0),
                             rng.uniform(-3.0, -1.0)])
    times = []
    for gap in gaps:            # as the planner does: touching means tau_k + d exactly
        times.append(times[-1] + gap if times else start)
    values = rng.uniform(-1.0, 1.0, (n + 1, 2))
    return make_plan(t0, omega, rng.normal(0, 0.3, 2), rng.normal(0, 0.5, 2), times, values,
                     window)


def sample_times(rng, plan: Plan) -> np.ndarray:
    """Before the first transition and t0, inside the windows, exactly at every break, between.

    Also long after the end.
    """
    times = plan.transition_times
    d = plan.unit.d
    t0 = plan.t0
    lo = min([t0, *times]) - 0.5
    hi = max([t0, *(times + d)]) + 1.0
    parts = [np.linspace(lo, hi, 97), [t0, t0 + 1e-12, hi + 4.0, hi + 15.0]]
    if len(times):
        parts += [times, times + d, times + d * rng.random(len(times)), times - 1e-9]
    return np.concatenate(parts)


def tolerance(plan: Plan, t: np.ndarray, reference: np.ndarray, grows: bool) -> np.ndarray:
    w = plan.omega
    scale = (1.0 + np.abs(plan.zmp_values).max() + np.abs(plan.position).max()
             + np.abs(plan.velocity).max() / w)
    tol = 1e-9 * (scale + np.abs(reference))
    if grows:
        tol = tol + 1e-13 * scale * np.exp(np.minimum(w * (t - plan.t0), 700.0))[:, None]
    return tol


def assert_close(plan, t, new, reference, what=''):
    for key in KEYS:
        ref = np.asarray(reference[key])
        err = np.abs(np.asarray(new[key]) - ref)
        tol = tolerance(plan, t, ref, key != 'zmp')
        bad = err > tol
        assert not bad.any(), (
            f'{what} {key}: max error {err.max():.3g} at t - t0 = '
            f'{(t[bad.any(1)] - plan.t0)[:3]}, tolerance {tol[bad].min():.3g}')


def general(plan: Plan, t: np.ndarray) -> dict:
    return {key: plan._general(key, t) for key in KEYS}


@pytest.mark.parametrize('window', [0.0, 0.1, 'random'])
@pytest.mark.parametrize('touching', [False, True])
def test_random_plans_match_the_reference_and_the_general_core(window, touching):
    """Both bases, 0..10 transitions, random windows, frequencies, times and values."""
    rng = np.random.default_rng([int(touching), 0 if window == 'random' else 1 + int(window * 10)])
    for trial in range(60):
        d = rng.uniform(0.02, 0.5) if window == 'random' else window
        plan = random_plan(rng, d, int(rng.integers(0, 11)), touching=touching)
        t = sample_times(rng, plan)
        new = plan._closed_form(t)        # (samples before t0 too: the closed form extends)
        assert plan._pieces is not False, 'non-overlapping transitions take the fast path'
        assert_close(plan, t, new, plan._superposition(t), f'trial {trial} ref')
        later = t[t >= plan.t0]
        for key, value in plan.evaluate(later).items():
            np.testing.assert_array_equal(value, new[key][t >= plan.t0])
        later = np.sort(t[t >= plan.t0])
        assert_close(plan, later, plan._closed_form(later), general(plan, later),
                     f'trial {trial} core')
        for key in KEYS:
            assert new[key].shape == (len(t), 2)


@pytest.mark.parametrize('window', [0.0, 0.15])
def test_overlapping_transitions_fall_back_to_the_superposition(window):
    """Overlapping windows (or out-of-order steps) use the (N, K) form, still exact."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        plan = random_plan(rng, window, int(rng.integers(2, 9)), overlap=True)
        t = sample_times(rng, plan)
        later = np.sort(t[t >= plan.t0])
        new = plan.evaluate(later)
        assert plan._pieces is False
        assert_close(plan, later, new, general(plan, later), 'core')


def test_far_transitions_fall_back():
    """Transitions so far from t0 that e^{omega |tau - t0|} would overflow the tables."""
    plan = make_plan(0.0, 10.0, [0.0, 0.0], [0.1, 0.0], [1.0, 90.0], [[0, 0], [0.1, 0], [0.2, 0]],
                     0.1)
    t = np.linspace(0.0, 3.0, 31)
    new = plan.evaluate(t)
    assert plan._pieces is False
    assert_close(plan, t, new, general(plan, t))


def test_empty_sample_arrays():
    for window in (0.0, 0.1):
        out = random_plan(np.random.default_rng(2), window, 4).evaluate(np.zeros(0))
        assert all(out[key].shape == (0, 2) for key in KEYS)


def test_the_plan_starts_at_its_state_and_scalars_work():
    rng = np.random.default_rng(11)
    for window in (0.0, 0.2):
        for _ in range(20):
            plan = random_plan(rng, window, int(rng.integers(0, 6)))
            out = plan.evaluate(plan.t0)
            assert out['com'].shape == (2,)
            np.testing.assert_allclose(out['com'], plan.position, atol=1e-12)
            np.testing.assert_allclose(out['com_velocity'], plan.velocity, atol=1e-11)
            t = plan.t0 + 0.37
            ref = plan._superposition(np.array([t]))
            for key in KEYS:
                np.testing.assert_allclose(plan.evaluate(t)[key], ref[key][0], atol=1e-9)


def test_propagate_from_other_states_matches_the_reference_and_the_core():
    """propagate() from arbitrary times and states, before, inside and after windows."""
    rng = np.random.default_rng(5)
    for window in (0.0, 0.1, 0.3):
        for _ in range(30):
            plan = random_plan(rng, window, int(rng.integers(0, 8)))
            plan.evaluate(np.array([plan.t0]))          # the plan's own tables first
            times = plan.transition_times
            choices = [plan.t0 + rng.uniform(-1.0, 3.0)]
            if len(times):
                choices += [times[0], times[-1] + window, times[0] + window * rng.random()]
            t0 = float(rng.choice(choices))
            t1 = t0 + rng.uniform(0.0, 2.0)
            x0, v0 = rng.normal(0, 0.2, 2), rng.normal(0, 0.4, 2)
            pos, vel = plan.propagate(t0, x0, v0, t1)
            ref = plan._superposition(np.array([t1]), t0, x0, v0)
            zx, zy = plan.zmp_polynomials()
            core = [LipTrajectory(plan.omega, z, t0, x0[i], v0[i]) for i, z in enumerate((zx, zy))]
            core_pos = np.array([float(c.com(t1)) for c in core])
            core_vel = np.array([float(c.com_velocity(t1)) for c in core])
            scale = 1e-9 * (1.0 + np.abs(ref['com_velocity'][0]).max()
                            + math.exp(plan.omega * (t1 - t0)))
            np.testing.assert_allclose(pos, ref['com'][0], rtol=0, atol=scale)
            np.testing.assert_allclose(vel, ref['com_velocity'][0], rtol=0, atol=scale)
            np.testing.assert_allclose(pos, core_pos, rtol=0, atol=scale)
            np.testing.assert_allclose(vel, core_vel, rtol=0, atol=scale)


@pytest.mark.parametrize('basis', ['cubic', 'step'])
def test_planner_plans_match_the_reference_and_the_core(basis):
    """Plans of a walk with a push.

    As the Planner makes them (the state not always on the plan: the robot is pushed between
    replans).
    """
    planner = Planner(PlannerParams(zmp_basis=basis))
    planner.replan(0.0, [0, 0], [0, 0])
    planner.set_goal(2.0, 0.3, 0.2)
    x, v = np.zeros(2), np.zeros(2)
    rng = np.random.default_rng(3)
    for step in range(120):
        t = 0.013 * step
        if step == 60:
            v = v + np.array([0.25, -0.1])
        plan = planner.replan(t, x, v)
        samples = np.concatenate([plan.t0 + np.linspace(0.0, 2.0, 100),
                                  plan.transition_times, plan.transition_times + plan.unit.d,
                                  [plan.horizon_end + 1.5]])
        samples = np.sort(samples[samples >= plan.t0])
        new = plan.evaluate(samples)
        assert plan._pieces is not False
        if step % 3 == 0:
            assert_close(plan, samples, new, plan._superposition(samples), 'ref')
            assert_close(plan, samples, new, general(plan, samples), 'core')
        x, v = plan.propagate(t, x, v, t + 0.013)
        nudge = rng.normal(0, 1e-4, 2)
        x = x + nudge


def test_evaluation_refuses_times_before_t0_and_nan_with_value_errors():
    """evaluate() and sample_times() say what is wrong with a time or a period.

    Instead of extrapolating, returning NaN, dividing by zero or broadcasting times of more
    than one dimension into the wrong shape.
    """
    plan = random_plan(np.random.default_rng(4), 0.1, 3)
    for bad in ([plan.t0 - 0.5], [plan.t0, math.nan]):
        with pytest.raises(ValueError, match='before the plan|not a number'):
            plan.evaluate(np.asarray(bad, dtype=float))
    for shape in ((2, 2), (1, 1)):       # (a (2, 2) array of good times came back (2, 1, 2))
        with pytest.raises(ValueError, match='a number or a 1-D array, got shape'):
            plan.evaluate(np.full(shape, plan.t0 + 0.1))
    with pytest.raises(ValueError, match='before the plan'):
        plan.evaluate(plan.t0 - 1e-3)
    assert plan.evaluate(np.array([plan.t0]))['zmp'].shape == (1, 2)
    for period in (0, 0.0, -0.04, math.nan, math.inf, '0.04'):
        with pytest.raises(ValueError, match='sample period'):
            plan.sample_times(period)
    with pytest.raises(ValueError, match='settle'):
        plan.sample_times(0.04, settle=-1.0)


def test_a_plan_from_another_state_keeps_its_zmp_and_summary():
    """Plan.from_state: the same ZMP, margin, message and footsteps; the CoM from the new state.

    As control_delay uses it: the new state later than the plan's own. The original plan is
    untouched (its caches are not shared with the copy).
    """
    planner = Planner(PlannerParams())
    planner.replan(0.0, [0.0, 0.0], [0.0, 0.0])
    planner.set_goal(1.0, 0.2, 0.0)
    plan = planner.replan(0.3, [0.01, 0.0], [0.1, 0.05])
    t = plan.t0 + 0.02 + np.linspace(0.0, 1.5, 40)
    before = {k: v.copy() for k, v in plan.evaluate(t).items()}
    position, velocity = np.array([0.02, -0.01]), np.array([0.15, 0.0])
    other = plan.from_state(plan.t0 + 0.02, position, velocity)
    out = other.evaluate(t)
    np.testing.assert_allclose(out['zmp'], before['zmp'], atol=1e-12)
    expected = np.array([plan.propagate(other.t0, position, velocity, ti)[0] for ti in t])
    np.testing.assert_allclose(out['com'], expected, atol=1e-9)
    assert np.abs(out['com'] - before['com']).max() > 1e-3      # another state, another CoM
    assert (other.margin, other.message) == (plan.margin, plan.message)
    assert [(s.side, s.touchdown_time) for s in other.footsteps] == \
        [(s.side, s.touchdown_time) for s in plan.footsteps]
    assert other.t0 == plan.t0 + 0.02 and np.array_equal(other.position, position)
    again = plan.evaluate(t.copy())
    for key in before:
        np.testing.assert_array_equal(again[key], before[key])
