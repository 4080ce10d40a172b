# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""A plan's samples, soles and general evaluation where the fifth mutation run found them untested.

Each test checks against numbers made here by hand (sample times of a period, footholds and
headings of the footsteps, the ZMP of coincident steps) or by an independent integrator
(scipy's DOP853 for the LIP from another state), in the cases the fifth run of
test/RESULTS-mutation.md showed no selected test reached: a plan made from Footstep records
(not the planner's arrays), its soles at integer and 2-D times, a plan without a unit
transition, its sample times, evaluation off the closed form, and the polynomial algebra's
derivative of order 0 and final value.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bipedplan_ros.core.basis import PiecewisePolynomial
from bipedplan_ros.core.footsteps import Footstep
from bipedplan_ros.exceptions import InvalidInput
from bipedplan_ros.fast.unit import UnitTransition
from bipedplan_ros.online.plan import Plan, zmp_polynomial

W = 3.5            # [1/s] omega of the tests

LEFT0 = Footstep(np.array([0.0, 0.1]), 0.0, 'left', -math.inf)
RIGHT0 = Footstep(np.array([0.0, -0.1]), 0.0, 'right', -math.inf)
STEPS = [Footstep(np.array([0.3, -0.1]), 0.2, 'right', 0.75),
         Footstep(np.array([0.6, 0.12]), 0.3, 'left', 1.25)]


def records_plan(unit: UnitTransition | None, **fields) -> Plan:
    """A plan made with its constructor from Footstep records (as a user or a copy makes one)."""
    values = {'t0': 0.5, 'omega': W, 'position': np.zeros(2), 'velocity': np.zeros(2),
              'zmp_x': PiecewisePolynomial.constant(0.0),
              'zmp_y': PiecewisePolynomial.constant(0.1), 'footsteps': list(STEPS),
              'stance': [LEFT0], 'capturable': True, 'step_lengths': np.zeros((2, 2)),
              'horizon_end': 1.35, 'unit': unit, 'first_lift': 0.35, 'swing_height': 0.04,
              'ground': {'left': LEFT0, 'right': RIGHT0},
              'transition_times': np.array([]), 'zmp_values': np.array([[0.0, 0.1]])}
    values.update(fields)
    return Plan(**values)


def test_soles_of_a_plan_of_footstep_records_are_on_the_footholds_by_hand() -> None:
    """The soles of a plan made from records: on the ground, swinging, on the footholds.

    The left foot at (0, 0.1) holds the stance; the right lifted off at 0.35 s and lands at
    0.75 s on (0.3, -0.1) turned 0.2 rad; the left lifts off a 0.1 s window after that and
    lands at 1.25 s on (0.6, 0.12) turned 0.3 rad. Times as integers or 2-D give the same
    soles. Without a unit transition (window 0) the left lifts off at the right's landing.
    """
    plan = records_plan(UnitTransition(0.1, W))
    assert plan.footstep_sides() == ('right', 'left')
    xy, yaws, touchdowns = plan.footstep_arrays()
    np.testing.assert_array_equal(xy, [[0.3, -0.1], [0.6, 0.12]])
    np.testing.assert_array_equal(yaws, [0.2, 0.3])
    np.testing.assert_array_equal(touchdowns, [0.75, 1.25])
    soles = plan.feet(np.array([0.5, 0.8, 0.86, 1.3]))
    np.testing.assert_array_equal(soles['right_support'], [False, True, True, True])
    np.testing.assert_array_equal(soles['left_support'], [True, True, False, True])
    np.testing.assert_allclose(soles['right_foot'][1:], [[0.3, -0.1, 0.0]] * 3, atol=1e-15)
    np.testing.assert_allclose(soles['right_foot_yaw'][1:], [0.2] * 3, atol=1e-15)
    np.testing.assert_allclose(soles['left_foot'][[0, 1, 3]],
                               [[0.0, 0.1, 0.0], [0.0, 0.1, 0.0], [0.6, 0.12, 0.0]], atol=1e-15)
    np.testing.assert_allclose(soles['left_foot_yaw'][[0, 1, 3]], [0.0, 0.0, 0.3], atol=1e-15)
    assert soles['right_foot'][0, 2] > 0.0 and soles['left_foot'][2, 2] > 0.0
    at_ints = records_plan(UnitTransition(0.1, W)).feet([2, 3])
    np.testing.assert_allclose(at_ints['left_foot'], [[0.6, 0.12, 0.0]] * 2, atol=1e-15)
    np.testing.assert_allclose(at_ints['right_foot'], [[0.3, -0.1, 0.0]] * 2, atol=1e-15)
    for _ in range(2):       # (the soles made when read; the second time from the tables)
        sampled = plan.evaluate(np.array([0.5, 0.8, 0.86, 1.3]))
        for key in ('left_foot', 'right_foot_yaw', 'right_support'):
            np.testing.assert_array_equal(sampled[key], soles[key])
    grid = plan.feet(np.array([[0.8, 1.3], [0.5, 0.86]]))
    assert grid['left_foot'].shape == (2, 2, 3) and grid['left_support'].shape == (2, 2)
    for key, flat in soles.items():
        np.testing.assert_array_equal(grid[key].reshape((4,) + flat.shape[1:]),
                                      flat[[1, 3, 0, 2]])
    no_window = records_plan(None).feet(np.array([0.76, 1.0]))
    np.testing.assert_array_equal(no_window['left_support'], [False, False])
    assert 0.0 < no_window['left_foot'][0, 2] < no_window['left_foot'][1, 2]
    # Made during the right foot's swing without `ground`: the right sole's start is unknown.
    with pytest.raises(ValueError, match='right sole'):
        records_plan(UnitTransition(0.1, W), ground=None).feet(np.array([0.8]))


def test_sample_times_run_a_period_apart_to_the_settle_time_after_the_horizon() -> None:
    """From t0 = 0.5 s every period to settle after the horizon's end (1.35 s), or t0 + period.

    0.05 s: (1.35 + 0.5 - 0.5) / 0.05 = 27 periods, 28 samples from 0.5 to 1.85 s (the 1e-9
    guard keeps the last); settle 0 s: to 1.35 s; integer period and settle accepted (1 s to
    2.35 s: two samples); a plan whose horizon ended long ago still samples t0 and
    t0 + period. Bad values are refused.
    """
    plan = records_plan(UnitTransition(0.1, W))
    np.testing.assert_allclose(plan.sample_times(0.05), 0.5 + 0.05 * np.arange(28), atol=1e-12)
    assert plan.sample_count(0.05) == 28
    np.testing.assert_allclose(plan.sample_times(0.05, 0.0), 0.5 + 0.05 * np.arange(18),
                               atol=1e-12)
    np.testing.assert_allclose(plan.sample_times(1, 1), [0.5, 1.5], atol=1e-15)  # to 2.35
    old = records_plan(UnitTransition(0.1, W), t0=9.0, horizon_end=1.35)
    np.testing.assert_allclose(old.sample_times(0.25), [9.0, 9.25], atol=1e-15)
    for period, settle in ((0.0, 0.5), (-0.1, 0.5), (math.inf, 0.5), (math.nan, 0.5),
                           ('0.1', 0.5), (0.1, -0.1), (0.1, math.inf), (0.1, '0.5')):
        with pytest.raises(ValueError):
            plan.sample_times(period, settle)


def lip_state_from(zmp, t0: float, x0, v0, t: float) -> np.ndarray:
    """(x, y, vx, vy) at ``t`` of x'' = omega^2 (x - zmp(t)) from (x0, v0) at t0 (DOP853)."""
    def rhs(s, y):
        p = zmp(s)
        return [y[2], y[3], W**2 * (y[0] - p[0]), W**2 * (y[1] - p[1])]
    sol = solve_ivp(rhs, (t0, t), [*x0, *v0], method='DOP853', rtol=1e-12, atol=1e-13)
    return sol.y[:, -1]


def lip_from(zmp, t0: float, x0, v0, t: float) -> np.ndarray:
    """CoM (x, y) at ``t`` of :func:`lip_state_from`."""
    return lip_state_from(zmp, t0, x0, v0, t)[:2]


def test_plan_off_the_closed_form_from_another_state_follows_the_integrated_lip() -> None:
    """A plan without a unit transition (the general core) at scalar times, and from_state.

    ZMP x 0 then 0.2 m from 1 s (a step), y 0.1 m. Its CoM (and velocity, the soles of its
    evaluation, the state propagate gives from another) from (0.05, 0.1) m at rest at
    0.5 s, at a scalar time and at the same array of times before and after from_state
    moved it to (-0.02, 0.1) m, 0.1 m/s in x, and from the origin at rest at 1 s given as
    integers (a plan with a unit transition): against DOP853. A plan made without a
    summary has no margin (nan) and an empty message.
    """
    zx = PiecewisePolynomial([1.0], [[0.2]], before=0.0)
    plan = records_plan(None, zmp_x=zx, position=np.array([0.05, 0.1]))

    def zmp(s):
        return (0.2 if s >= 1.0 else 0.0, 0.1)

    t = np.array([0.7, 1.2])
    scalar = plan.evaluate(1.2)
    assert scalar['com'].shape == (2,) and scalar['zmp'].shape == (2,)
    np.testing.assert_allclose(scalar['com'], lip_from(zmp, 0.5, [0.05, 0.1], [0, 0], 1.2),
                               atol=1e-9)
    np.testing.assert_allclose(scalar['zmp'], [0.2, 0.1], atol=1e-15)
    before = plan.evaluate(t)                 # (kept: the plan's cached evaluation of t)
    np.testing.assert_allclose(before['com'][1], lip_from(zmp, 0.5, [0.05, 0.1], [0, 0], 1.2),
                               atol=1e-9)
    want = lip_state_from(zmp, 0.5, [0.05, 0.1], [0, 0], 1.2)
    np.testing.assert_allclose(plan.com_velocity(t)[1], want[2:], atol=1e-9)
    # propagate: the exact LIP state from any state under the plan's ZMP (the general core).
    pos, vel = plan.propagate(0.6, [-0.02, 0.1], [0.1, 0.0], 1.2)
    want = lip_state_from(zmp, 0.6, [-0.02, 0.1], [0.1, 0.0], 1.2)
    np.testing.assert_allclose(pos, want[:2], atol=1e-9)
    np.testing.assert_allclose(vel, want[2:], atol=1e-9)
    np.testing.assert_allclose(before['left_foot'], plan.feet(t)['left_foot'], atol=0.0)
    moved = plan.from_state(0.6, np.array([-0.02, 0.1]), np.array([0.1, 0.0]))
    after = moved.com(t)
    for k, tk in enumerate(t):
        np.testing.assert_allclose(after[k], lip_from(zmp, 0.6, [-0.02, 0.1], [0.1, 0.0], tk),
                                   atol=1e-9)
    # The same from a state given as integers (the closed form of a plan with a unit).
    fast = records_plan(UnitTransition(0.0, W), zmp_x=None, zmp_y=None,
                        transition_times=np.array([1.0]),
                        zmp_values=np.array([[0.0, 0.1], [0.2, 0.1]]), footsteps=[])
    at_rest = fast.from_state(1, [0, 0], [0, 0]).com(t[1:])
    np.testing.assert_allclose(at_rest[0], lip_from(zmp, 1.0, [0.0, 0.0], [0.0, 0.0], 1.2),
                               atol=1e-9)
    assert math.isnan(plan.margin) and plan.message == ''


def test_coincident_steps_of_the_zmp_add_up() -> None:
    """Two Heaviside moves at the same time (1 s) from 0: to 0.1 then 0.3, so 0.3 from 1 s."""
    p = zmp_polynomial(0.0, np.array([1.0, 1.0]), np.array([0.1, 0.3]), 0.0)
    np.testing.assert_allclose(p(np.array([0.5, 0.999, 1.0, 2.0])), [0.0, 0.0, 0.3, 0.3],
                               atol=1e-15)


def test_derivative_of_order_zero_and_the_final_value_of_a_constant_last_piece() -> None:
    """p = 2 before 0, 1 + t on [0, 1), 3 after: order 0 is p itself, order 1 by default.

    The final value needs a constant last piece: 3 here; a last piece 3 + t has none.
    """
    p = PiecewisePolynomial([0.0, 1.0], [[1.0, 1.0], [3.0, 0.0]], before=2.0)
    same = p.derivative(0)
    np.testing.assert_allclose(same(np.array([-1.0, 0.5, 2.0])), [2.0, 1.5, 3.0], atol=1e-15)
    np.testing.assert_allclose(p.derivative()(np.array([-1.0, 0.5, 2.0])), [0.0, 1.0, 0.0],
                               atol=1e-15)
    assert p.final_value == 3.0
    with pytest.raises(InvalidInput):
        _ = PiecewisePolynomial([0.0], [[3.0, 1.0]]).final_value


def test_plan_long_after_its_state_on_the_stable_part_of_the_lip_settles() -> None:
    """A CoM on the LIP's stable part: x = 0.25 e^(-4 t) over a ZMP at 0 (omega = 4 /s).

    From x = 0.25 m, v = -1 m/s (capture point 0.25 - 1/4 = 0, exactly) at t0 = 0: the CoM,
    its velocity and the capture point at 0.5 s and 300 s, where omega t = 1200 is beyond the
    exponent cap of the kernels (700): there the CoM is 0 (to 1e-12), not the capped e^700.
    """
    unit = UnitTransition(0.1, 4.0)
    plan = records_plan(unit, t0=0.0, omega=4.0, position=np.array([0.25, 0.0]),
                        velocity=np.array([-1.0, 0.0]), zmp_x=None, zmp_y=None,
                        transition_times=np.array([]), zmp_values=np.zeros((1, 2)),
                        footsteps=[], horizon_end=0.0)
    out = plan.evaluate(np.array([0.5, 300.0]))
    np.testing.assert_allclose(out['com'][:, 0], [0.25 * math.exp(-2.0), 0.0], atol=1e-12)
    np.testing.assert_allclose(out['com_velocity'][:, 0], [-math.exp(-2.0), 0.0], atol=1e-12)
    np.testing.assert_allclose(out['dcm'], 0.0, atol=1e-12)
    np.testing.assert_allclose(out['zmp'], 0.0, atol=0.0)


@pytest.mark.parametrize('window', [0.0, 0.2])
def test_plan_with_a_transition_at_its_own_time_follows_the_integrated_lip(window) -> None:
    """The ZMP moves from 0 to 0.1 m (x) at the plan's t0 = 1 s, a step or the 0.2 s cubic.

    CoM from (0.02, 0.0) m, 0.05 m/s in x, against DOP853 under the ZMP written out.
    """
    unit = UnitTransition(window, W)
    plan = records_plan(unit, t0=1.0, position=np.array([0.02, 0.0]),
                        velocity=np.array([0.05, 0.0]), zmp_x=None, zmp_y=None,
                        transition_times=np.array([1.0]),
                        zmp_values=np.array([[0.0, 0.0], [0.1, 0.0]]), footsteps=[],
                        horizon_end=1.0 + window)

    def zmp(s):
        u = 1.0 if window == 0.0 else min(max((s - 1.0) / window, 0.0), 1.0)
        return (0.1 * (3 * u**2 - 2 * u**3) if window else 0.1 * u, 0.0)

    t = np.array([1.0, 1.1, 1.3])
    com = plan.com(t)
    for k, tk in enumerate(t):
        np.testing.assert_allclose(com[k], lip_from(zmp, 1.0, [0.02, 0.0], [0.05, 0.0], tk),
                                   atol=1e-9)


def test_capture_point_equivalent_zmp_and_boundedness_error_of_a_plan_by_hand() -> None:
    """ZMP (0, 0.1) m constant, CoM (0.3, 0.1) m at 0.7 m/s in x from t0 = 0.5 s (omega 3.5).

    The capture point x + v/omega = 0.5 m at t0, its divergence 0.5 e^(omega (t - t0)) the
    boundedness error (x_u - x_u* = 0.5 - 0, 0.1 - 0.1); the CoM's capture point at later
    times from DOP853. Without swing terms the equivalent ZMP is the ZMP; with them, theirs.
    The ZMP polynomial 1 - p is 1 minus its values.
    """
    plan = records_plan(None, position=np.array([0.3, 0.1]), velocity=np.array([0.7, 0.0]))
    np.testing.assert_allclose(plan.boundedness_error, [0.5, 0.0], atol=1e-15)
    t = np.array([0.5, 0.9])
    np.testing.assert_allclose(plan.dcm(t)[:, 0], 0.5 * np.exp(W * (t - 0.5)), rtol=1e-12)
    np.testing.assert_allclose(plan.dcm(t)[:, 1], 0.1, atol=1e-12)
    end = lip_from(lambda s: (0.0, 0.1), 0.5, [0.3, 0.1], [0.7, 0.0], 0.9)
    np.testing.assert_allclose(plan.com(t)[1], end, rtol=1e-9)
    np.testing.assert_allclose(plan.equivalent_zmp(t), [[0.0, 0.1]] * 2, atol=0.0)
    swung = records_plan(None, equivalent_zmp_x=PiecewisePolynomial([0.7], [[0.2]], before=0.0),
                         equivalent_zmp_y=PiecewisePolynomial.constant(-0.1))
    np.testing.assert_allclose(swung.equivalent_zmp(t), [[0.0, -0.1], [0.2, -0.1]], atol=0.0)
    np.testing.assert_allclose(swung.equivalent_zmp(0.9), [0.2, -0.1], atol=0.0)
    p = PiecewisePolynomial([0.0], [[0.25, 2.0]], before=0.5)
    np.testing.assert_allclose((1.0 - p)(np.array([-1.0, 0.5])), [0.5, -0.25], atol=1e-15)


def test_polynomial_sums_before_their_breaks_and_of_unequal_degrees() -> None:
    """(1 + t on [0, inf), 2 before) + (t^2 on [0.5, inf), 0.5 before): values by hand.

    Before 0: 2.5; at 0.25: 1.25 + 0.5; from 0.5 on: 1 + t + t^2; degrees 1, 2 and 2.
    """
    p = PiecewisePolynomial([0.0], [[1.0, 1.0]], before=2.0)
    q = PiecewisePolynomial([0.5], [[0.25, 1.0, 1.0]], before=0.5)  # t^2 about 0.5
    total = p + q
    assert (p.degree, q.degree, total.degree) == (1, 2, 2)
    t = np.array([-1.0, 0.25, 0.5, 2.0])
    np.testing.assert_allclose(total(t), [2.5, 1.75, 1.75, 7.0], atol=1e-15)


@pytest.mark.parametrize('start', [1.0, 0.7])
def test_lip_off_the_closed_form_from_a_break_follows_the_integrated_lip(start) -> None:
    """The general core's CoM (the stable convolution of (4)'s counterpart) from a ZMP break.

    ZMP x 0, then 0.2 m from 1 s, then 0.1 m from 1.3 s; the state at ``start`` (1 s: on the
    first break) (0.05, 0.1) m, 0.1 m/s in x; the CoM at both breaks and after, against DOP853.
    """
    zx = PiecewisePolynomial([1.0, 1.3], [[0.2], [0.1]], before=0.0)
    plan = records_plan(None, zmp_x=zx, t0=start, position=np.array([0.05, 0.1]),
                        velocity=np.array([0.1, 0.0]))

    def zmp(s):
        return (0.0 if s < 1.0 else 0.2 if s < 1.3 else 0.1, 0.1)

    t = np.array([1.0, 1.3, 1.6])
    com = plan.com(t)
    for k, tk in enumerate(t):
        np.testing.assert_allclose(com[k], lip_from(zmp, start, [0.05, 0.1], [0.1, 0.0], tk),
                                   atol=1e-9)
    with pytest.raises(ValueError):
        plan.com(np.array([start - 1e-6]))
    with pytest.raises(InvalidInput, match='stable_convolution needs t >= t0'):
        zx.stable_convolution(start, np.array([start - 1e-6]), W)
    zx.stable_convolution(start, np.array([start - 1e-13]), W)   # (within its 1e-12)


def test_piecewise_polynomials_refuse_what_is_not_one() -> None:
    """Breaks non-empty, 1-D, finite, strictly increasing; coeffs one row per break, finite.

    A vector of coefficients is one constant per piece.
    """
    steps = PiecewisePolynomial([0.0, 1.0], [0.5, 2.0], before=-1.0)
    np.testing.assert_array_equal(steps(np.array([-1.0, 0.5, 1.5])), [-1.0, 0.5, 2.0])
    for breaks, coeffs, before, what in (
            ([], np.zeros((0, 1)), 0.0, 'breaks must be a non-empty 1-D array'),
            ([[0.0, 1.0]], [[1.0], [2.0]], 0.0, 'breaks must be a non-empty 1-D array'),
            ([0.0, 1.0], [[1.0]], 0.0, r'coeffs must have shape \(2, degree\+1\)'),
            ([0.0, math.nan], [[1.0], [2.0]], 0.0, 'breaks must be finite'),
            ([0.0, 0.0], [[1.0], [2.0]], 0.0, 'breaks must be strictly increasing'),
            ([1.0, 0.0], [[1.0], [2.0]], 0.0, 'breaks must be strictly increasing'),
            ([0.0, 1.0], [[1.0], [math.inf]], 0.0, 'coeffs must be finite'),
            ([0.0, 1.0], [[1.0], [2.0]], math.nan, 'before must be finite')):
        with pytest.raises(InvalidInput, match=what):
            PiecewisePolynomial(breaks, coeffs, before=before)
