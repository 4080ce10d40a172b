# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The planner on a LIP robot that is not its model.

Plans that act late (control_delay), a wrong natural frequency, the robot of
bipedplan_ros.tools.robot itself.
"""

from __future__ import annotations

import numpy as np
import pytest

from bipedplan_ros import Planner, PlannerParams
from bipedplan_ros.tools.robot import Imperfections, LipRobot, walk

GOAL = (2.0, 0.0, 0.0)


def test_control_delay_keeps_the_committed_zmp_and_starts_at_the_measured_state():
    """With control_delay d, every plan starts at the measured state.

    Its ZMP until t + d is the one the previous plan committed, and it is bounded from the state
    predicted at t + d.
    """
    delay = 0.05
    planner = Planner(PlannerParams(control_delay=delay))
    x, v, t = np.zeros(2), np.zeros(2), 0.0
    planner.replan(t, x, v)
    planner.set_goal(*GOAL)
    previous = None
    checked = 0
    for step in range(300):
        if step == 120:
            v = v + [0.15, 0.05]
        plan = planner.replan(t, x, v)
        assert plan.t0 == t
        np.testing.assert_array_equal(plan.position, x)
        if previous is not None and step > 1:
            window = t + np.linspace(0.0, delay, 11)
            np.testing.assert_allclose(plan.evaluate(window)['zmp'],
                                       previous.evaluate(window)['zmp'], atol=1e-9)
            checked += 1
        predicted = plan.propagate(t, x, v, t + delay)
        state = plan.evaluate(np.array([t + delay]))
        np.testing.assert_allclose(state['com'][0], predicted[0], atol=1e-9)
        assert np.all(np.abs(plan.boundedness_error) < 1e-6)
        previous = plan
        x, v = plan.propagate(t, x, v, t + 0.01)
        t += 0.01
    assert checked > 200


@pytest.mark.parametrize('delay', [0.05, 0.1])
def test_with_the_estimator_too_a_late_plan_keeps_the_zmp_committed_before_it(delay):
    """control_delay with the estimator on: the ZMP until t + d is still the previous plan's.

    With an estimator the first ZMP move of a walk from standing stays free until the weight
    shift begins; a plan acting d late has committed its ZMP up to t + d, so that move is no
    longer free once it has begun by then (it was: in the weight shift the plans rewrote
    0.4 mm of it here at d = 0.1 s, and up to 0.2 m in the bench's closed loop with the
    delayed robot, where the predicted states then went wrong).
    """
    planner = Planner(PlannerParams(control_delay=delay, **ROBUST))
    x, v, t = np.zeros(2), np.zeros(2), 0.0
    planner.replan(t, x, v)
    planner.set_goal(*GOAL)
    previous, worst = None, 0.0
    for _ in range(400):
        plan = planner.replan(t, x, v)
        if previous is not None:
            window = t + np.linspace(0.0, delay, 11)
            worst = max(worst, float(np.abs(plan.evaluate(window)['zmp']
                                            - previous.evaluate(window)['zmp']).max()))
        previous = plan
        x, v = plan.propagate(t, x, v, t + 0.005)
        t += 0.005
    assert plan.walking and worst < 1e-9, worst


@pytest.mark.parametrize('delay', [0.02, 0.06, 0.1])
def test_plans_acting_late_with_control_delay_walk_to_the_goal_through_a_push(delay):
    """A robot on which every plan acts ``delay`` after its state.

    Planned for with control_delay = delay, is pushed and still ends at rest within 3 cm of its
    goal.
    """
    params = PlannerParams(control_delay=delay)
    robot = LipRobot(params.omega, 0.002, Imperfections(delay=delay))
    result = walk(Planner(params), robot, GOAL, 8.0, pushes=[(1.3, (0.1, 0.05))])
    assert not result.diverged
    assert np.linalg.norm(result.final_position - GOAL[:2]) < 0.03
    assert result.final_speed < 0.01


@pytest.mark.parametrize('ratio', [1.05, 1.1])
def test_a_wrong_natural_frequency_still_ends_at_rest_on_the_goal(ratio):
    """A robot whose omega is 5-10 % above the planner's walks to the goal and rests.

    Its CoM is 10-20 % lower than modelled; it ends at rest within 3 cm, without extra steps at the
    end.
    """
    params = PlannerParams()
    robot = LipRobot(params.omega, 0.002, Imperfections(omega_ratio=ratio))
    planner = Planner(params)
    result = walk(planner, robot, GOAL, 9.0)
    assert not result.diverged and result.not_capturable == 0
    assert np.linalg.norm(result.final_position - GOAL[:2]) < 0.03
    assert result.final_speed < 0.01
    assert not planner.last_plan.footsteps


def test_the_robot_is_an_exact_lip_and_its_imperfections_do_what_they_say():
    """LipRobot: with a constant ZMP it follows the closed form of the LIP with its own omega.

    Noise is seeded; a delayed robot applies the plan made that long before.
    """
    omega = 3.5

    class Constant:
        def __init__(self, value):
            self.value = np.asarray(value, float)

        def evaluate(self, t):
            return {'zmp': np.tile(self.value, (len(t), 1))}

    robot = LipRobot(omega, 0.002, Imperfections(omega_ratio=1.2))
    robot.position, robot.velocity = np.array([0.01, 0.0]), np.array([0.0, 0.02])
    for _ in range(100):
        robot.step(Constant([0.0, 0.0]))
    w, t = 1.2 * omega, 0.2
    want_x = 0.01 * np.cosh(w * t)
    want_y = 0.02 / w * np.sinh(w * t)
    np.testing.assert_allclose(robot.position, [want_x, want_y], rtol=1e-9)
    a, b = (LipRobot(omega, 0.002, Imperfections(position_noise=0.01, seed=7)).measure()
            for _ in range(2))
    np.testing.assert_array_equal(a[1], b[1])
    late = LipRobot(omega, 0.002, Imperfections(delay=0.004))
    for value in ([1.0, 0.0], [2.0, 0.0], [3.0, 0.0]):
        late.step(Constant(value))
    np.testing.assert_array_equal(late.applied_zmp, [1.0, 0.0])


@pytest.mark.parametrize('push', [(0.2, 0.1), (0.3, 0.0), (-0.2, 0.0), (0.0, 0.2)])
def test_a_push_that_needs_the_whole_step_range_still_stops_at_the_goal(push):
    """After a push that puts the next step at its limit the walk slows down.

    The push puts the next step at its length or width limit; earlier touchdowns keep a reserve of
    the step range instead of running on at the limit past the goal: it ends at rest within 3 cm of
    it, never farther than 5 cm ahead.
    """
    params = PlannerParams()
    robot = LipRobot(params.omega, 0.002, Imperfections())
    result = walk(Planner(params), robot, GOAL, 8.0, pushes=[(1.3, push)])
    assert not result.diverged
    assert np.linalg.norm(result.final_position - GOAL[:2]) < 0.03
    assert result.final_speed < 0.01
    assert result.positions[:, 0].max() < GOAL[0] + 0.05


# ------------------------------------------------------------------ the estimator (issue 13)
ROBUST = {'state_filter_time': 0.03, 'omega_estimation_time': 1.0}
PUSH = [(1.3, (0.1, 0.05))]


def _walk(imperfections, duration=10.0, pushes=PUSH, **params):
    params = PlannerParams(**params)
    robot = LipRobot(params.omega, 0.002, imperfections)
    planner = Planner(params)
    return walk(planner, robot, GOAL, duration, pushes=pushes), planner


def _ends_on_the_goal(result, tol=0.03):
    return (not result.diverged and np.linalg.norm(result.final_position - GOAL[:2]) < tol
            and result.final_speed < 0.02)


def test_the_estimator_is_off_by_default_and_follows_its_parameters():
    """No estimator by default (plans from the state as measured); set_params makes or drops it.

    The three parameters are validated like the others and are in config/planner.yaml at their
    defaults.
    """
    from pathlib import Path

    from bipedplan_ros import ParameterError
    from bipedplan_ros.online.params import params_file_values

    planner = Planner()
    assert planner.estimator is None
    planner.set_params({'state_filter_time': 0.03})
    assert planner.estimator is not None and planner.estimator.filter_time == 0.03
    planner.set_params({'state_filter_time': 0.0})
    assert planner.estimator is None
    for name in ('zmp_lag', 'state_filter_time', 'omega_estimation_time'):
        with pytest.raises(ParameterError):
            PlannerParams(**{name: -0.01})
    config = params_file_values(Path(__file__).parents[1] / 'config' / 'planner.yaml')
    assert {k: config[k] for k in ('zmp_lag', 'state_filter_time', 'omega_estimation_time')} \
        == {'zmp_lag': 0.0, 'state_filter_time': 0.0, 'omega_estimation_time': 0.0}


@pytest.mark.parametrize('basis', ['cubic', 'step'])
def test_committed_zmp_is_the_plans_zmp_at_its_start(basis):
    """The estimator's ZMP of a plan at its t0 (on floats) is what the plan evaluates there."""
    from bipedplan_ros.online.estimator import committed_zmp

    params = PlannerParams(zmp_basis=basis)
    robot = LipRobot(params.omega, 0.002, Imperfections())
    planner = Planner(params)
    planner.replan(*robot.measure())
    planner.set_goal(*GOAL)
    for step in range(1500):
        plan = planner.replan(*robot.measure())
        if step % 7 == 0:
            want = plan.evaluate(np.array([plan.t0]))['zmp'][0]
            np.testing.assert_allclose(committed_zmp(plan), want, atol=1e-12)
        robot.step(plan)


def test_the_filter_averages_the_noise_and_keeps_the_motion():
    """Measured with 5 mm / 5 cm/s of noise, the state planned from is within ~1/4 of it.

    The estimate (predicted on the LIP under the ZMP applied) is compared with the true state
    of the robot over a walk with a push.
    """
    imp = Imperfections(position_noise=0.005, velocity_noise=0.05, seed=4)
    params = PlannerParams(**ROBUST)
    robot = LipRobot(params.omega, 0.002, imp)
    planner = Planner(params)
    planner.replan(*robot.measure())
    planner.set_goal(*GOAL)
    errors = []
    for step in range(3000):
        if step == 650:
            robot.push(np.array([0.1, 0.05]))
        truth = robot.position.copy(), robot.velocity.copy()
        plan = planner.replan(*robot.measure())
        if step > 100:
            errors.append((np.linalg.norm(plan.position - truth[0]),
                           np.linalg.norm(plan.dcm(np.array([plan.t0]))[0] - truth[0]
                                          - truth[1] / (params.omega * planner.estimator.ratio))))
        robot.step(plan)
    position, capture = np.sqrt(np.mean(np.square(errors), axis=0))
    assert position < 0.25 * 0.005 * np.sqrt(2)
    assert capture < 0.25 * np.hypot(0.005, 0.05 / params.omega) * np.sqrt(2)


@pytest.mark.parametrize('ratio', [0.85, 1.15, 1.2])
def test_the_robots_natural_frequency_is_identified_and_the_walk_ends_on_the_goal(ratio):
    """A CoM height 30 % off (omega ratio 0.85-1.2): identified within 1 % in 2 s, planned with.

    Pushed, the walk ends at rest within 1.5 cm of its goal; without the estimator the same walk
    ends farther than 3 cm (or diverges).
    """
    result, planner = _walk(Imperfections(omega_ratio=ratio), **ROBUST)
    assert planner.estimator.ratio == pytest.approx(ratio, rel=0.01)
    assert planner.last_plan.omega == pytest.approx(ratio * planner.params.omega, rel=0.03)
    assert _ends_on_the_goal(result, 0.015)
    default, _ = _walk(Imperfections(omega_ratio=ratio))
    assert not _ends_on_the_goal(default)


@pytest.mark.parametrize('lag', [0.05, 0.1])
def test_a_known_zmp_lag_is_compensated(lag):
    """A ZMP that follows its reference through a 50-100 ms first-order lag: with zmp_lag set.

    The pushed walk ends at rest on the goal; with zmp_lag 0 it diverges.
    """
    result, planner = _walk(Imperfections(lag=lag), zmp_lag=lag, **ROBUST)
    assert _ends_on_the_goal(result, 0.01)
    assert planner.estimator.applied_zmp is not None
    assert _walk(Imperfections(lag=lag))[0].diverged


@pytest.mark.parametrize('seed', [1, 2])
def test_state_noise_of_5_mm_and_5_cm_s_still_ends_at_rest_on_the_goal(seed):
    """White noise of 5 mm / 5 cm/s on every state: the filtered walk ends within 3 cm, at rest.

    Without the estimator the same walk does not (it diverges or ends far off).
    """
    imp = Imperfections(position_noise=0.005, velocity_noise=0.05, seed=seed)
    result, _ = _walk(imp, duration=12.0, **ROBUST)
    assert _ends_on_the_goal(result)
    assert not _ends_on_the_goal(_walk(imp, duration=12.0)[0])


def test_everything_at_once_with_the_delay_and_lag_told():
    """omega 8 % off, a 40 ms delay, a 40 ms lag and 2 mm / 2 cm/s of noise, all at once.

    With control_delay and zmp_lag set to the robot's and the estimator on, the pushed walk ends
    at rest within 3 cm of the goal.
    """
    imp = Imperfections(omega_ratio=1.08, delay=0.04, lag=0.04, position_noise=0.002,
                        velocity_noise=0.02, seed=2)
    result, _ = _walk(imp, duration=12.0, control_delay=0.04, zmp_lag=0.04, **ROBUST)
    assert _ends_on_the_goal(result)


def test_the_estimator_does_not_cost_the_ideal_robot_its_push_recovery():
    """On the ideal robot the estimator changes nothing that matters: a 0.5 m/s push is caught.

    The walk ends at rest on the goal, and the natural frequency stays the model's.
    """
    result, planner = _walk(Imperfections(), pushes=[(1.3, (0.5, 0.25))], **ROBUST)
    assert _ends_on_the_goal(result, 0.02)
    assert planner.estimator.ratio == pytest.approx(1.0, abs=0.01)


def test_the_same_state_twice_gives_the_same_estimate():
    """A replan of the state just planned from (a goal's replan) starts where the first did."""
    planner = Planner(PlannerParams(**ROBUST))
    planner.replan(0.0, np.zeros(2), np.zeros(2))
    planner.set_goal(*GOAL)
    first = planner.replan(0.002, np.array([0.001, 0.0]), np.array([0.01, 0.0]))
    again = planner.replan(0.002, np.array([0.001, 0.0]), np.array([0.01, 0.0]))
    np.testing.assert_array_equal(first.position, again.position)
    np.testing.assert_array_equal(first.velocity, again.velocity)


def test_a_standing_robot_steps_only_when_clearly_beyond_its_support():
    """A capture point 3 mm beyond the front of the soles: the ankles for 50 ms, then a step.

    One 10 mm beyond steps at once (the clear margin is 5 mm).
    """
    from bipedplan_ros.core.constants import FOOT_LENGTH
    from bipedplan_ros.online.policy import STEP_MARGIN, STEP_PERSIST

    for beyond, first_step in ((0.003, STEP_PERSIST), (0.010, 0.0)):
        planner = Planner()
        planner.replan(0.0, np.zeros(2), np.zeros(2))
        speed = planner.omega * (0.5 * FOOT_LENGTH + beyond)
        stepped = None
        for k in range(1, 60):
            t = 0.002 * k
            plan = planner.replan(t, np.zeros(2), np.array([speed, 0.0]))
            if plan.footsteps:
                stepped = t - 0.002
                break
            assert not plan.capturable and -plan.margin <= STEP_MARGIN
        assert stepped == pytest.approx(first_step, abs=0.0021)
