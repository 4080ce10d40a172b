# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Closed-loop tests of the online planner on an ideal LIP robot (no ROS)."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
from lip_robot import propagate, run_closed_loop
import numpy as np
import physics
import pytest

from bipedplan_ros import Footstep, InvalidInput, ParameterError, Planner, PlannerParams

PARAMS = PlannerParams()
OMEGA = PARAMS.omega


def at_rest(run, tol=1e-3):
    return float(np.linalg.norm(run.final_velocity)) < tol


@pytest.mark.parametrize('goal, duration', [((2.0, 0.0, 0.0), 9.0),
                                            ((0.0, 1.0, 0.0), 12.0),
                                            ((1.0, 1.0, math.pi / 2), 12.0)])
def test_walks_to_the_goal_and_stops_at_rest(goal, duration):
    """Goals ahead, sideways and with a 90 degree turn are reached, at rest, within 2 cm.

    By plans that pass the physics checks (physics.run_problems).
    """
    run = run_closed_loop(goal=goal, duration=duration, period=0.004, keep_plans=True)
    assert physics.run_problems(run.plans, PARAMS, every=40, converge_every=400) == []
    assert run.plans_not_capturable == 0
    assert np.linalg.norm(run.final_position - goal[:2]) < 0.02
    assert at_rest(run)
    feet = run.planner.feet
    yaw_error = [abs((f.yaw - goal[2] + math.pi) % (2 * math.pi) - math.pi)
                 for f in feet.values()]
    assert max(yaw_error) < 1e-6


@pytest.mark.parametrize('push_time, push', [
    (1.3, (0.3, 0.0)),     # forward, early single support
    (2.05, (0.3, 0.0)),    # forward, late in a step
    (1.3, (-0.3, 0.0)),    # backward
    (1.6, (0.0, -0.2)),    # lateral, towards the stance foot
    (1.4, (0.0, 0.25)),    # lateral, towards the swing foot
    (1.45, (0.2, 0.2)),    # diagonal
    (1.9, (-0.15, -0.15)),  # diagonal backward
])
def test_recovers_pushes_while_walking_and_ends_at_rest(push_time, push):
    """Impulsive pushes at several gait phases are absorbed by physical plans.

    The plans pass the physics checks (ZMP in the support, step limits and timing, bounded
    CoM); the walk ends at rest at the goal, while the same push without replanning diverges.
    """
    goal = (2.0, 0.0, 0.0)
    run = run_closed_loop(goal=goal, pushes=[(push_time, push)], duration=16.0,
                          keep_plans=True)
    assert np.all(np.isfinite(run.positions))
    assert physics.run_problems(run.plans, PARAMS, every=25, converge_every=250) == []
    assert at_rest(run)
    assert np.linalg.norm(run.final_position - goal[:2]) < 0.02
    open_loop = run_closed_loop(goal=goal, pushes=[(push_time, push)], duration=5.0,
                                replan=False)
    assert np.abs(open_loop.final_position - goal[:2]).max() > 1.0


@pytest.mark.parametrize('push', [(0.4, 0.0), (-0.4, 0.0), (-0.38, -0.25)])
def test_recovers_pushes_while_standing(push):
    """A push while standing that the ankles cannot hold makes the robot step, and rest.

    By plans that pass the physics checks; without replanning it falls.

    Forward and backward the capture point is beyond the soles (0.1 m, 0.35 m/s); stepping
    catches up to ~0.44 m/s. (Sideways, beyond the outer edge of the loaded foot no step can
    catch it: that foot would have to step out while it carries the weight.)
    """
    run = run_closed_loop(pushes=[(0.5, push)], duration=9.0, keep_plans=True)
    assert physics.run_problems(run.plans, PARAMS) == []
    assert run.plans_not_capturable == 0
    assert max(len(plan.footsteps) for plan in run.plans) > 0
    # Standing again, the ankles bring the CoM back between the feet (slowly).
    assert not run.plans[-1].walking
    assert at_rest(run, tol=3e-3)
    open_loop = run_closed_loop(pushes=[(0.5, push)], duration=5.0, replan=False)
    assert np.abs(open_loop.final_position).max() > 1.0


def test_small_push_while_standing_uses_the_ankles_only():
    """A push whose capture point stays inside the support moves the ZMP, not the feet.

    And the CoM comes back between the feet.
    """
    run = run_closed_loop(pushes=[(0.5, (0.15, 0.0))], duration=8.0)
    assert at_rest(run, tol=5e-3)
    assert abs(run.final_position[0]) < 0.01
    assert not run.planner.last_plan.footsteps
    feet = run.planner.feet
    assert abs(feet['left'].position[0]) < 1e-12 and abs(feet['right'].position[0]) < 1e-12


# --------------------------------------------------------------- capturability bound
IN_PLACE = PlannerParams(zmp_basis='step', min_step_duration=0.5, horizon_steps=8)
PUSH_TIME = 1.6   # [s] during a single support of the in-place stepping below


def _stepping_in_place(count=16):
    positions = np.array([[0.0, 0.1 if k % 2 == 0 else -0.1] for k in range(count)])
    return positions, np.zeros(count)


def _recovers(params, dv):
    run = run_closed_loop(params, footsteps=_stepping_in_place(),
                          pushes=[(PUSH_TIME, (dv, 0.0))], duration=PUSH_TIME + 2.0)
    return (np.all(np.isfinite(run.positions)) and run.plans_not_capturable == 0
            and float(np.abs(run.final_velocity).max()) < 3.0), run


def _next_touchdown(params):
    run = run_closed_loop(params, footsteps=_stepping_in_place(), duration=PUSH_TIME,
                          keep_plans=True)
    return min(f.touchdown_time for f in run.plans[-1].footsteps if f.touchdown_time > PUSH_TIME)


def _largest_push(params, lo=0.0, hi=2.0, iterations=8):
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if _recovers(params, mid)[0]:
            lo = mid
        else:
            hi = mid
    return lo


def test_largest_recoverable_push_reaches_the_analytic_bound():
    """The largest recoverable forward push reaches the N-step capturability bound.

    Bisection on the push: within 2% of l_max e^(-w t1) / (1 - e^(-w T)) with fixed timing, and
    beyond it when the timing may adapt; a push above it is reported not capturable with a
    finite plan.
    """
    t1 = _next_touchdown(IN_PLACE) - PUSH_TIME
    big_t = IN_PLACE.step_duration
    bound_xu = IN_PLACE.max_step_length * math.exp(-OMEGA * t1) / (1 - math.exp(-OMEGA * big_t))
    bound_dv = OMEGA * bound_xu
    fixed = _largest_push(IN_PLACE, lo=0.9 * bound_dv, hi=1.2 * bound_dv)
    adaptive_params = IN_PLACE.replace(min_step_duration=0.3)
    adaptive = _largest_push(adaptive_params, lo=bound_dv, hi=2.5 * bound_dv, iterations=6)
    print(f'\nnext touchdown in {t1:.3f} s; analytic bound dv = {bound_dv:.4f} m/s; '
          f'fixed timing {fixed:.4f} m/s ({fixed / bound_dv:.1%}); '
          f'with timing adaptation {adaptive:.4f} m/s ({adaptive / bound_dv:.1%})')
    assert fixed >= 0.98 * bound_dv
    assert adaptive > 1.05 * bound_dv
    assert _recovers(IN_PLACE, 0.9 * bound_dv)[0]
    assert not _recovers(IN_PLACE, 1.1 * bound_dv)[0]


def test_push_beyond_capacity_reports_not_capturable_never_nan():
    """Far beyond the bound the plan says not capturable, with a finite best plan.

    And a negative margin.
    """
    planner = Planner(IN_PLACE)
    planner.replan(0.0, [0, 0], [0, 0])
    planner.set_footsteps(*_stepping_in_place())
    planner.replan(0.0, [0, 0], [0, 0])
    plan = planner.replan(0.1, [0.0, 0.0], [3.0, 0.0])
    assert not plan.capturable
    assert plan.margin < 0
    assert 'not capturable' in plan.message
    times = plan.sample_times(0.02)
    for key, value in plan.evaluate(times).items():
        assert np.all(np.isfinite(value)), key


# ----------------------------------------------------------------- plan properties
@pytest.mark.parametrize('basis', ['step', 'cubic'])
def test_every_plan_solves_the_lip_and_starts_at_the_measured_state(basis):
    """Each plan of a pushed walk satisfies x'' = w^2 (x - zmp) from its measured state.

    By finite differences; it starts exactly at the state it was planned from.
    """
    params = PARAMS.replace(zmp_basis=basis)
    run = run_closed_loop(params, goal=(1.5, 0.3, 0.3), pushes=[(1.4, (0.2, 0.1))],
                          duration=4.0, period=0.01, keep_plans=True)
    h = 1e-4
    for plan in run.plans[::7]:
        ev = plan.evaluate(np.array([plan.t0]))
        np.testing.assert_allclose(ev['com'][0], plan.position, atol=1e-12)
        np.testing.assert_allclose(ev['com_velocity'][0], plan.velocity, atol=1e-12)
        t = plan.t0 + h + np.linspace(0.0, 2.0, 41)
        t = t[np.all(np.abs(t[:, None] - plan.transition_times[None, :]) > 2 * h, axis=1)]
        acc = (plan.com(t + h) - 2 * plan.com(t) + plan.com(t - h)) / h**2
        rhs = OMEGA**2 * (plan.com(t) - plan.zmp(t))
        scale = 1.0 + np.abs(rhs).max()
        assert np.abs(acc - rhs).max() < 2e-4 * scale
        if plan.capturable:
            assert np.abs(plan.boundedness_error).max() < 1e-8


def test_closed_form_evaluation_matches_the_general_core():
    """Plan.evaluate (closed form on the transitions) equals the piecewise-polynomial core."""
    run = run_closed_loop(goal=(1.0, -0.4, -0.5), pushes=[(1.2, (0.1, -0.1))],
                          duration=3.0, period=0.01, keep_plans=True)
    for plan in run.plans[::25]:
        t = plan.sample_times(0.013)
        fast = plan.evaluate(t)
        for key in ('zmp', 'com', 'com_velocity', 'dcm'):
            np.testing.assert_allclose(fast[key], plan._general(key, t), atol=1e-8)


def test_replanning_never_moves_the_present_zmp_of_an_undisturbed_robot():
    """Consecutive plans of an undisturbed walk agree on the ZMP at the replan instant."""
    run = run_closed_loop(goal=(1.2, 0.2, 0.0), duration=5.0, period=0.005, keep_plans=True)
    for before, after in zip(run.plans[:-1], run.plans[1:]):
        t = np.array([after.t0])
        np.testing.assert_allclose(before.zmp(t), after.zmp(t), atol=1e-9)


@pytest.mark.parametrize('basis', ['step', 'cubic'])
def test_replan_rate_does_not_change_an_undisturbed_walk(basis):
    """Replanning at 1 Hz, 10 Hz, 100 Hz or 2 kHz gives the same undisturbed walk.

    When the walk fits the horizon (stance switches happen at the touchdown times, not at
    replans).
    """
    params = PARAMS.replace(zmp_basis=basis, horizon_steps=12)
    checkpoints = np.array([1.0, 2.0, 3.0])
    results = []
    for period, duration in ((1.0, 3.0), (0.1, 3.0), (0.01, 3.0), (0.0005, 1.0)):
        run = run_closed_loop(params, goal=(1.0, 0.0, 0.0), duration=duration, period=period)
        keep = checkpoints[checkpoints <= duration + 1e-9]
        idx = [int(round(c / period)) for c in keep]
        results.append(run.positions[idx])
    reference = results[0]
    for other in results[1:]:
        np.testing.assert_allclose(other, reference[:len(other)], atol=1e-8)


def test_footsteps_respect_the_limits():
    """After a hard push every published foothold of every replan is within the limits.

    The plan's footsteps, beyond the horizon too: no farther than max_step_length from the one
    before in its own frame, never crossing the feet, the touchdowns min_step_duration apart;
    and the step lengths the plans report are within the limits.
    """
    run = run_closed_loop(goal=(2.0, 0.0, 0.0), pushes=[(1.4, (0.35, 0.15))],
                          duration=6.0, keep_plans=True)
    p = PARAMS
    adapted = 0
    for plan in run.plans:
        problems = (physics.step_limit_problems(plan, p)
                    + physics.touchdown_problems(plan, p))
        assert problems == [], (plan.t0, problems)
        for length in plan.step_lengths:
            assert abs(length[0]) <= p.max_step_length + 1e-9
            assert p.min_step_width - 1e-9 <= abs(length[1]) <= p.max_step_width + 1e-9
        adapted += plan.timing_adapted
    # (The push is hard: the limits are reached and the timing adapts.)
    assert max(np.abs(plan.step_lengths[:, 0]).max(initial=0.0) for plan in run.plans) > (
        p.max_step_length - 1e-6)
    assert adapted > 0


def test_explicit_footsteps_produce_walking():
    """A footstep list is walked: the robot ends between the last two footholds."""
    steps = np.array([[0.2, 0.1], [0.4, -0.1], [0.6, 0.1], [0.6, -0.1]])
    run = run_closed_loop(footsteps=(steps, np.zeros(4)), duration=6.0)
    assert at_rest(run)
    np.testing.assert_allclose(run.final_position, [0.6, 0.0], atol=0.01)


def test_bad_input_raises_the_project_error():
    """Non-finite states, goals and footsteps, and bad parameters raise documented errors."""
    planner = Planner()
    with pytest.raises(InvalidInput, match='finite'):
        planner.replan(0.0, [math.nan, 0.0], [0.0, 0.0])
    with pytest.raises(InvalidInput, match='goal x'):
        planner.set_goal(math.inf, 0.0, 0.0)
    planner.replan(0.0, [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(InvalidInput, match='beyond'):
        planner.set_goal(1e4, 0.0, 0.0)
    with pytest.raises(InvalidInput, match='shape'):
        planner.set_footsteps(np.zeros((0, 2)))
    with pytest.raises(ParameterError, match='com_height'):
        planner.set_params({'com_height': -1.0})
    assert planner.params.com_height == PARAMS.com_height


def test_robot_propagation_matches_the_general_core():
    """Plan.propagate, which moves the test robot, equals the general LIP solution.

    The piecewise-polynomial solution, from arbitrary (unmatched) states.
    """
    planner = Planner()
    planner.replan(0.0, [0, 0], [0, 0])
    planner.set_goal(1.0, 0.3, 0.2)
    plan = planner.replan(0.0, [0, 0], [0, 0])
    rng = np.random.default_rng(3)
    for _ in range(20):
        t0 = rng.uniform(0.0, 2.0)
        t1 = t0 + rng.uniform(0.0, 1.0)
        x0, v0 = rng.normal(0, 0.1, 2), rng.normal(0, 0.3, 2)
        fast = plan.propagate(t0, x0, v0, t1)
        core = propagate(plan, t0, x0, v0, t1)
        np.testing.assert_allclose(fast[0], core[0], atol=1e-9)
        np.testing.assert_allclose(fast[1], core[1], atol=1e-8)


def test_swing_compensation_bounds_the_body_under_the_equivalent_zmp():
    """With swing compensation the body CoM is bounded under the equivalent ZMP (23).

    It differs from the desired total ZMP only during swings, and the walk still ends at rest
    at the goal, by plans that pass the physics checks.
    """
    params = PARAMS.replace(swing_compensation=True)
    planner = Planner(params)
    planner.replan(0.0, [0, 0], [0, 0])
    planner.set_goal(1.0, 0.0, 0.0)
    plan = planner.replan(0.0, [0, 0], [0, 0])
    assert plan.capturable
    assert np.abs(plan.boundedness_error).max() < 1e-9
    t = plan.sample_times(0.01)
    diff = np.abs(plan.equivalent_zmp(t) - plan.zmp(t)).max(axis=1)
    assert diff.max() > 0.01
    standing = t < plan.transition_times[1] + 0.5 * params.double_support_ratio
    assert diff[standing].max() < 1e-12
    run = run_closed_loop(params, goal=(1.0, 0.0, 0.0), duration=8.0, keep_plans=True)
    assert run.plans_not_capturable == 0
    assert np.linalg.norm(run.final_position - [1.0, 0.0]) < 0.02
    assert at_rest(run)
    assert physics.run_problems(run.plans, params, every=40, converge_every=400) == []


@pytest.mark.parametrize('basis', ['cubic', 'step'])
def test_compensated_total_zmp_is_the_desired_zmp_through_a_push(basis):
    """With swing compensation the two-mass total ZMP (21) is the desired ZMP.

    Through a push and the timing adaptation, for each plan's body CoM and swing foot (its own
    references and the one derived from its footsteps), to 1e-6 m; and every plan passes the
    other physics checks.
    """
    params = PARAMS.replace(swing_compensation=True, zmp_basis=basis)
    run = run_closed_loop(params, goal=(1.5, 0.3, 0.3), pushes=[(1.4, (0.2, 0.1))],
                          duration=4.0, period=0.01, keep_plans=True)
    assert run.plans_not_capturable == 0
    assert any(plan.timing_adapted for plan in run.plans)
    worst = max(physics.compensation_error(plan, params) for plan in run.plans[::40])
    assert worst < physics.COMPENSATION_TOL
    assert physics.run_problems(run.plans, params, every=20, converge_every=200) == []


def test_states_out_of_time_order_are_refused_naming_both_times():
    """replan(2.0) then replan(0.5) raises InvalidInput naming both times.

    It changes nothing; the same time again is fine.
    """
    planner = Planner()
    planner.replan(0.0, [0.0, 0.0], [0.0, 0.0])
    planner.set_goal(1.0, 0.0, 0.0)
    plan = planner.replan(2.0, [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(InvalidInput, match=r't=0\.5 s is older than the last one, t=2\.0'):
        planner.replan(0.5, [0.0, 0.0], [0.0, 0.0])
    assert planner.last_plan is plan
    assert planner.replan(2.0, [0.0, 0.0], [0.0, 0.0]).t0 == 2.0


@pytest.mark.parametrize('changes, match', [
    ({'horizon_steps': 2.5}, 'horizon_steps must be an integer'),
    ({'horizon_steps': True}, 'horizon_steps must be an integer'),
    ({'step_duration': -1.0}, r'step_duration=-1\.0 is outside'),
    ({'com_height': 'high'}, 'com_height must be a number'),
    ({'min_step_duration': 0.9}, 'min_step_duration=0.9 exceeds step_duration'),
])
def test_parameters_are_checked_where_they_are_made(changes, match):
    """PlannerParams(...) itself refuses a bad value with the parameter's name.

    Not the next replan or Planner().
    """
    with pytest.raises(ParameterError, match=match):
        PlannerParams(**changes)
    with pytest.raises(ParameterError, match=match):
        PlannerParams().replace(**changes)


def _footstep_problems(planner, plan):
    """What is wrong with a plan's footstep list, as sentences.

    An increment outside the step limits (in its step frame, from the foot of the other side)
    or a foothold the ZMP does not move onto at its touchdown.
    """
    p = planner.params
    problems = []
    steps = plan.footsteps
    if not steps:
        return problems
    prev = planner.feet['left' if steps[0].side == 'right' else 'right'].position
    first = np.flatnonzero(np.abs(plan.transition_times - steps[0].touchdown_time) < 1e-9)
    if first.size and first[0] > 0:      # (the foothold the ZMP is on before it: a step
        prev = plan.zmp_values[first[0]]  # timing adaptation may just have put down)
    for k, step in enumerate(steps):
        c, s = math.cos(step.yaw), math.sin(step.yaw)
        d = step.position - prev
        along, lateral = c * d[0] + s * d[1], -s * d[0] + c * d[1]
        lateral *= 1.0 if step.side == 'left' else -1.0
        if abs(along) > p.max_step_length + 1e-6:
            problems.append(f'step {k} is {along:.3f} m long')
        if not p.min_step_width - 1e-6 <= lateral <= p.max_step_width + 1e-6:
            problems.append(f'step {k} is {lateral:.3f} m wide')
        prev = step.position
    times = plan.transition_times
    for step in steps[:-1]:
        hit = np.flatnonzero(np.abs(times[:-1] - step.touchdown_time) < 1e-9)
        for k in hit:
            if np.abs(plan.zmp_values[k + 1] - step.position).max() > 1e-9:
                problems.append(f'the ZMP moves to {plan.zmp_values[k + 1]} at the touchdown '
                                f'on {step.position}')
    return problems


@settings(max_examples=12, deadline=None)
@given(goal_x=st.floats(0.5, 4.0), goal_y=st.floats(-1.0, 1.0),
       push_time=st.floats(0.3, 2.5), push_x=st.floats(-0.35, 0.35),
       push_y=st.floats(-0.25, 0.25), basis=st.sampled_from(['cubic', 'step']))
def test_footstep_list_is_within_the_limits_and_on_the_zmp_at_every_replan(
        goal_x, goal_y, push_time, push_x, push_y, basis):
    """After any push every listed footstep is within the limits and on the ZMP.

    Each is a step within the length and width limits of the one before it (beyond the horizon
    too), the ZMP moves onto each at its touchdown, and every 20th plan passes all the physics
    checks.
    """
    planner = Planner(PlannerParams(zmp_basis=basis))
    x, v, t = np.zeros(2), np.zeros(2), 0.0
    planner.replan(t, x, v)
    planner.set_goal(goal_x, goal_y, 0.0)
    pushed = False
    for _ in range(int(4.0 / 0.01)):
        if not pushed and t >= push_time:
            v, pushed = v + [push_x, push_y], True
        plan = planner.replan(t, x, v)
        problems = _footstep_problems(planner, plan)
        assert not problems, (t, problems)
        if round(t / 0.01) % 20 == 0:
            problems = physics.plan_problems(plan, planner.params, converge=plan.capturable
                                             and round(t / 0.01) % 100 == 0)
            assert not problems, problems
        x, v = plan.propagate(t, x, v, t + 0.01)
        t += 0.01
        if np.abs(v).max() > 3.0:
            break            # (fallen: a push beyond what the limits absorb ends the walk)


@pytest.mark.parametrize('basis', ['cubic', 'step'])
def test_requested_footholds_are_kept_on_an_undisturbed_walk(basis):
    """From rest, reachable explicit footholds are kept within 1 mm by every plan.

    Straight, turning, uneven: the walk starts with the ZMP's first move inside the support.
    """
    rng = np.random.default_rng(1)
    for trial in range(3):
        planner = Planner(PlannerParams(zmp_basis=basis))
        planner.replan(0.0, [0.0, 0.0], [0.0, 0.0])
        turn = 0.15 * trial
        centre, requested = np.zeros(2), []
        for k in range(8):
            side = 1.0 if k % 2 == 0 else -1.0
            rot = np.array([[math.cos(turn * k), -math.sin(turn * k)],
                            [math.sin(turn * k), math.cos(turn * k)]])
            centre = centre + rot @ [rng.uniform(0.05, 0.3) if trial else 0.2, 0.0]
            requested.append(centre + rot @ [0.0, side * rng.uniform(0.06, 0.15)])
        requested = np.array(requested)
        assert planner.set_footsteps(requested, turn * np.arange(8)) == []
        x, v, t = np.zeros(2), np.zeros(2), 0.0
        worst = 0.0
        for _ in range(int(6.0 / 0.01)):
            plan = planner.replan(t, x, v)
            for foothold in plan.footstep_arrays()[0]:
                worst = max(worst, float(np.min(np.linalg.norm(requested - foothold, axis=1))))
            x, v = plan.propagate(t, x, v, t + 0.01)
            t += 0.01
        assert worst < 1e-3, f'trial {trial}: a foothold moved {worst * 1e3:.2f} mm'
        assert 'moved from the request' not in plan.message


@pytest.mark.parametrize('basis', ['cubic', 'step'])
def test_soles_are_on_their_footholds_in_support_and_swing_between_them(basis):
    """Plan.evaluate's soles stand on their footholds and swing between them.

    On the ground where the plan says they stand, at most one in the air, lifting off after the
    ZMP left it and landing on the adapted foothold at its touchdown with the swing apex at
    mid-swing; through a push.
    """
    params = PlannerParams(zmp_basis=basis, swing_height=0.06)
    planner = Planner(params)
    x, v, t = np.zeros(2), np.zeros(2), 0.0
    planner.replan(t, x, v)
    planner.set_goal(2.0, 0.4, 0.5)
    apexes = []
    for step in range(400):
        if step == 150:
            v = v + [0.2, -0.15]
        plan = planner.replan(t, x, v)
        times = np.sort(np.concatenate([plan.sample_times(0.01),
                                        [f.touchdown_time for f in plan.footsteps]]))
        out = plan.evaluate(times)
        assert not np.any(~out['left_support'] & ~out['right_support']), 'both feet up'
        for foot in plan.stance:                              # on the ground at t0
            np.testing.assert_allclose(out[f'{foot.side}_foot'][0], [*foot.position, 0.0])
            assert out[f'{foot.side}_support'][0]
        for f in plan.footsteps:                               # landing on the foothold
            i = int(np.searchsorted(times, f.touchdown_time))
            np.testing.assert_allclose(out[f'{f.side}_foot'][i], [*f.position, 0.0],
                                       atol=1e-9)
        for side in ('left', 'right'):
            grounded = out[f'{side}_support']
            assert np.all(out[f'{side}_foot'][grounded, 2] == 0.0)
            if np.any(~grounded):
                apexes.append(out[f'{side}_foot'][~grounded, 2].max())
        x, v = plan.propagate(t, x, v, t + 0.01)
        t += 0.01
    assert max(apexes) == pytest.approx(0.06, abs=2e-3)


def test_standing_on_staggered_feet_holds_the_capture_point_only_on_the_soles():
    """Standing on staggered feet, the ankles hold only a capture point on the soles.

    Feet 0.4 m apart along and 0.2 m across, a capture point 17 cm off their mid-point towards
    a corner their soles do not reach: the ankles must not claim it (with the rectangle bounding
    both soles, the standing plan put its ZMP 7 cm outside them and called itself capturable).
    """
    left = Footstep(np.array([0.2, 0.1]), 0.0, 'left', -math.inf)
    right = Footstep(np.array([-0.2, -0.1]), 0.0, 'right', -math.inf)
    planner = Planner(PARAMS, left, right)
    plan = planner.replan(0.0, [0.0, 0.0], np.array([0.15, -0.08]) * OMEGA)
    outside, when = physics.support_violation(plan, PARAMS)
    assert outside <= physics.SUPPORT_TOL, (outside, when, plan.capturable)
