# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Hypothesis fuzz of :class:`bipedplan_ros.Planner`: random sequences of operations.

Each example builds a planner, plans once from a standing state, then applies a few random
operations — ``replan`` from finite, extreme, absurd or non-finite states, ``set_goal``,
``set_footsteps`` (empty, non-finite, huge, crossing, beyond the limits), ``set_params``
(valid and invalid mappings) and ``reset`` — and checks:

- nothing raises but the project's own errors (:class:`BipedplanError` subclasses);
- a replan from a finite, sane state (|position| <= 100 m, |velocity| <= 20 m/s) raises
  nothing and gives a plan whose sampled ZMP, CoM, CoM velocity and capture point,
  footholds and margin are all finite, and that passes the physics checks of
  ``physics.py`` (touchdowns min_step_duration apart, footholds within the step limits;
  for a capturable plan the ZMP inside the soles on the ground and, with swing
  compensation, the two-mass ZMP (21));
- after any of that, a replan from a good state still returns such a plan.

CI runs 2,000 examples in all (derandomized, so a red CI is reproducible);
``BIPEDPLAN_FUZZ_EXAMPLES=N`` runs N random ones instead (the long profile), e.g.
``BIPEDPLAN_FUZZ_EXAMPLES=50000 .venv/bin/python -m pytest -q test/test_fuzz.py``.
The bugs the fuzz found (A-E, fixed in e26cb14) stay below as regression tests with their
smallest reproducers; F and G were found by its physics checks (a plan's ZMP outside the
support of staggered feet): G (the standing and first-move region, double_support) is fixed,
F (the end-of-walk region of free final footholds) is open, as a strict expected failure.
"""

from __future__ import annotations

import math
import os

from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import physics
import pytest

from bipedplan_ros import BipedplanError, InvalidInput, Plan, Planner, PlannerParams
from bipedplan_ros.online.params import PARAMETER_INFO

LONG = 'BIPEDPLAN_FUZZ_EXAMPLES' in os.environ
#: Examples of the whole fuzz: 85 % random operation sequences, 15 % extreme states (these
#: cost ~3x more: pushes no step absorbs take the planner's slowest paths).
EXAMPLES = int(os.environ.get('BIPEDPLAN_FUZZ_EXAMPLES', '2000'))


def fuzz_settings(share: float) -> settings:
    """CI: derandomized (a red CI reproduces); the long profile: random, with a database."""
    return settings(max_examples=max(1, round(share * EXAMPLES)), deadline=None,
                    derandomize=not LONG, database=settings.default.database if LONG else None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


SANE_POSITION = 100.0   # [m] a state farther than this is absurd
SANE_SPEED = 20.0       # [m/s]
MAX_SAMPLES = 4000      # samples of a plan checked (evenly spread, both ends included)
NON_FINITE = (math.nan, math.inf, -math.inf)
DEFAULTS = PlannerParams()

# ------------------------------------------------------------------------- strategies
non_finite = st.sampled_from(NON_FINITE)
absurd = st.sampled_from((1e6, -1e9, 1e300, -1e300, 5e-324))
near = st.floats(-1.0, 1.0)
far = st.floats(-SANE_POSITION, SANE_POSITION)
number = st.one_of(near, near, far, absurd, non_finite)
speed = st.one_of(st.floats(-1.0, 1.0), st.floats(-SANE_SPEED, SANE_SPEED), absurd,
                  non_finite)


@st.composite
def replans(draw):
    """('replan', dt [s], position, velocity): a state some time after the last one."""
    dt = draw(st.one_of(st.just(0.0), st.floats(0.0, 0.05), st.floats(0.0, 2.0),
                        st.sampled_from((10.0, 1e4))))
    position = (draw(number), draw(number))
    velocity = (draw(speed), draw(speed))
    return ('replan', dt, position, velocity)


goals = st.tuples(st.just('goal'), number, number,
                  st.one_of(st.floats(-10.0, 10.0), st.sampled_from((1e9,) + NON_FINITE)))


headings = st.one_of(st.floats(-4.0, 4.0), non_finite)


@st.composite
def footstep_lists(draw):
    """('steps', positions, yaws): plausible, crossing, beyond the limits, odd shapes."""
    kind = draw(st.sampled_from(('random', 'walk', 'crossing', 'long_steps', 'empty',
                                 'too_many', 'bad_shape', 'bad_yaws')))
    n = draw(st.integers(1, 6))
    if kind == 'random':
        positions = [(draw(number), draw(number)) for _ in range(n)]
    elif kind in ('walk', 'crossing', 'long_steps'):
        length = draw(st.floats(0.0, 0.3)) if kind != 'long_steps' else draw(
            st.floats(0.5, 20.0))
        width = 0.2 if kind != 'crossing' else -draw(st.floats(0.0, 0.5))
        first = draw(st.sampled_from((1.0, -1.0)))
        positions = [((k + 1) * length, first * (-1) ** k * 0.5 * width) for k in range(n)]
    elif kind == 'empty':
        positions = []
    elif kind == 'too_many':
        positions = [(0.1 * k, 0.1 * (-1) ** k) for k in range(201)]
    else:
        positions = [(0.1, 0.1)] * n
    if kind == 'bad_shape':
        positions = draw(st.sampled_from(([1.0, 2.0, 3.0], [[1.0, 2.0, 3.0]], 'left',
                                          [[None, 1.0]], [[]])))
    yaws = None
    if kind == 'bad_yaws':
        yaws = draw(st.sampled_from(([0.0], [math.nan] * n, [0.0] * (n + 1))))
    elif kind != 'too_many' and draw(st.booleans()) and isinstance(positions, list):
        yaws = draw(st.lists(headings, min_size=len(positions), max_size=len(positions)))
    return ('steps', positions, yaws)


def _parameter_value(name: str):
    """Values of one parameter: in range, at and beyond its bounds, non-finite, wrong type."""
    default = getattr(DEFAULTS, name)
    lo, hi = PARAMETER_INFO[name].get('range', (None, None))
    wrong = st.sampled_from(('fast', None, [1.0], True))
    if isinstance(default, bool):
        return st.one_of(st.booleans(), st.sampled_from((0, 1.0, 'true')))
    if isinstance(default, str):
        return st.one_of(st.sampled_from(('step', 'cubic', 'quintic', '', 'world', 'map')),
                         st.sampled_from((1, None)))
    if isinstance(default, int):
        return st.one_of(st.integers(lo, hi), st.sampled_from((lo, hi, lo - 1, hi + 1, 0,
                                                               -5, 2.5)), wrong)
    inside = st.floats(lo, hi)
    if name == 'double_support_ratio':
        inside = st.one_of(inside, st.floats(0.0, 1e-6))  # vanishing windows (bugs C, D)
    edges = st.sampled_from((lo, hi, -lo - 1.0, hi * 2.0 + 1.0, 0.0, -0.0, -1.0) + NON_FINITE)
    return st.one_of(inside, inside, edges, wrong, st.integers(-2, 3))


parameter_names = sorted(PARAMETER_INFO)
parameter_values = {name: _parameter_value(name) for name in parameter_names}
parameter_values['unknown_parameter'] = st.floats(0.0, 1.0)
param_changes = st.lists(st.sampled_from(parameter_names + ['unknown_parameter']),
                         min_size=1, max_size=4, unique=True).flatmap(
    lambda names: st.fixed_dictionaries({name: parameter_values[name] for name in names})
).map(lambda changes: ('params', changes))
operations = st.one_of(replans(), replans(), goals, footstep_lists(), param_changes,
                       st.just(('reset',)))


# --------------------------------------------------------------------------- checks
def sane(position, velocity) -> bool:
    """Finite and within the magnitudes a real CoM state can have."""
    values = np.array([*position, *velocity], dtype=float)
    return bool(np.isfinite(values).all()
                and np.abs(values[:2]).max() <= SANE_POSITION
                and np.abs(values[2:]).max() <= SANE_SPEED)


def check_plan(plan: Plan, params: PlannerParams) -> None:
    """Every number of the plan is finite, and the plan is physical.

    Samples of all four signals, footholds, margin; :func:`check_physics`.
    """
    assert isinstance(plan, Plan)
    times = plan.sample_times(params.sample_period)
    assert times.size >= 1 and np.isfinite(times).all()
    if times.size > MAX_SAMPLES:
        times = times[np.unique(np.linspace(0, times.size - 1, MAX_SAMPLES).astype(int))]
    out = plan.evaluate(times)
    for key in ('zmp', 'com', 'com_velocity', 'dcm'):
        assert out[key].shape == (times.size, 2), key
        assert np.isfinite(out[key]).all(), (
            f'non-finite {key} at t - t0 = {(times - plan.t0)[~np.isfinite(out[key]).all(1)]}')
    for step in plan.footsteps + plan.stance:
        assert np.isfinite(step.position).all() and math.isfinite(step.yaw), step
    for step in plan.footsteps:
        assert math.isfinite(step.touchdown_time), step
    assert math.isfinite(plan.margin)
    assert np.isfinite(plan.step_lengths).all()
    check_physics(plan, params)


def check_physics(plan: Plan, params: PlannerParams) -> None:
    """Touchdowns, step limits and, for capturable plans, the ZMP in the support.

    The support sampled at most ~400 times; with swing compensation the two-mass total ZMP (21)
    of a capturable plan near t = 0 (physics.py; its differences need time steps of 1e-5 s and
    an unbounded CoM runs to kilometres, where they lose the 1e-6 m).
    """
    problems = (physics.touchdown_problems(plan, params)
                + physics.step_limit_problems(plan, params))
    assert not problems, problems
    span = plan.horizon_end + 0.5 - plan.t0
    if plan.capturable:       # (a best try's ZMP may leave the support: test_bug_f, _g)
        outside, when = physics.support_violation(plan, params, period=max(0.005, span / 400))
        assert outside <= physics.SUPPORT_TOL, f'the ZMP is {outside:.3g} m outside at {when}'
    if params.swing_compensation and plan.capturable and span < 30.0 and abs(plan.t0) < 1e4:
        error = physics.compensation_error(plan, params, period=max(0.005, span / 400))
        assert error < physics.COMPENSATION_TOL, f'the two-mass ZMP is {error:.3g} m off'


def apply(planner: Planner, op: tuple, t: float) -> float:
    """Apply one operation; return the new time. Only BipedplanError may escape."""
    kind = op[0]
    if kind == 'replan':
        _, dt, position, velocity = op
        t = t + dt
        if not sane(position, velocity):
            planner.replan(t, position, velocity)
            return t
        # Replan documents InvalidInput for non-finite or malformed input only: from a
        # sane state it must plan.
        try:
            plan = planner.replan(t, position, velocity)
        except InvalidInput as error:
            raise AssertionError(f'a sane state was refused: {error}') from error
        check_plan(plan, planner.params)
    elif kind == 'goal':
        planner.set_goal(*op[1:])
    elif kind == 'steps':
        planner.set_footsteps(op[1], op[2])
    elif kind == 'params':
        planner.set_params(op[1])
    else:
        planner.reset()
    return t


def good_state(planner: Planner) -> tuple[np.ndarray, np.ndarray]:
    """A standing CoM between the feet on the ground (or at the origin before any)."""
    feet = planner.feet
    if feet is None:
        return np.zeros(2), np.zeros(2)
    mid = 0.5 * (feet['left'].position + feet['right'].position)
    return mid, np.zeros(2)


def run_sequence(t0: float, ops: list[tuple]) -> None:
    """The fuzz body: plan, apply ``ops``, then prove the planner still plans."""
    planner = Planner()
    check_plan(planner.replan(t0, (0.0, 0.0), (0.0, 0.0)), planner.params)
    t = t0
    for op in ops:
        before = planner.params
        try:
            t = apply(planner, op, t)
        except BipedplanError:
            if op[0] == 'params':
                assert planner.params == before, 'a refused parameter change applied'
            if op[0] == 'replan':
                t += op[1]
    position, velocity = good_state(planner)
    plan = planner.replan(t + 0.01, position, velocity)
    check_plan(plan, planner.params)


start_times = st.sampled_from((0.0, 1.797e9))


@fuzz_settings(0.85)
@given(t0=start_times, ops=st.lists(operations, min_size=1, max_size=4))
def test_random_operation_sequences_raise_only_own_errors_and_plan_finite(t0, ops):
    """Any few operations raise nothing but BipedplanError, every sane replan is finite.

    Also a good replan afterwards returns a finite plan.
    """
    run_sequence(t0, ops)


@fuzz_settings(0.15)
@given(t0=start_times, states=st.lists(
    st.tuples(st.floats(0.0, 0.05), st.tuples(far, far), st.tuples(
        st.floats(-SANE_SPEED, SANE_SPEED), st.floats(-SANE_SPEED, SANE_SPEED))),
    min_size=1, max_size=2))
def test_extreme_but_finite_states_give_finite_plans(t0, states):
    """States anywhere within 100 m and 20 m/s always give a finite plan.

    Even pushes no step can absorb: capturable or not, with a finite margin.
    """
    ops = [('replan', dt, position, velocity) for dt, position, velocity in states]
    run_sequence(t0, ops)


# ------------------------------------------------------------ bugs the fuzz found
# The smallest reproducer of each (fixed in e26cb14), kept as a regression test.
def test_bug_a_footstep_yaws_that_are_not_numbers_are_refused_as_invalid_input():
    """Headings that are not numbers are refused with the project's InvalidInput."""
    planner = Planner()
    planner.replan(0.0, (0.0, 0.0), (0.0, 0.0))
    with pytest.raises(InvalidInput, match='yaws'):
        planner.set_footsteps([(0.1, 0.1)], 'x')


def test_bug_b_a_huge_finite_velocity_is_refused_as_absurd():
    """A velocity of 1e300 m/s (low gravity) is refused with InvalidInput naming it absurd.

    It leaves no plan behind, and the planner then plans from a good state.
    """
    planner = Planner({'gravity': 0.125})
    with pytest.raises(InvalidInput, match=r'CoM velocity \[0\.0, 1e\+300\] is absurd'):
        planner.replan(0.0, (0.0, 0.0), (0.0, 1e300))
    assert planner.last_plan is None
    check_plan(planner.replan(0.0, (0.0, 0.0), (0.0, 0.0)), planner.params)


def test_bug_c_a_tiny_double_support_ratio_plans_a_walk():
    """With double_support_ratio 1e-10 (inside its range) a goal is planned without error."""
    planner = Planner({'double_support_ratio': 1e-10})
    planner.replan(0.0, (0.0, 0.0), (0.0, 0.0))
    planner.set_goal(1.0, 0.0)
    check_plan(planner.replan(0.01, (0.0, 0.0), (0.0, 0.0)), planner.params)


def test_bug_d_a_subnormal_double_support_ratio_plans():
    """With double_support_ratio 1e-200 (inside its range) the planner plans."""
    planner = Planner({'double_support_ratio': 1e-200})
    check_plan(planner.replan(0.0, (0.0, 0.0), (0.3, 0.0)), planner.params)


def test_bug_e_swing_compensation_with_a_long_double_support_plans_a_walk():
    """With swing compensation and double_support_ratio 0.5 (both valid) a goal is planned."""
    planner = Planner({'swing_compensation': True, 'double_support_ratio': 0.5})
    planner.replan(0.0, (0.0, 0.0), (0.0, 0.0))
    planner.set_goal(1.0, 0.0)
    check_plan(planner.replan(0.01, (0.0, 0.0), (0.0, 0.0)), planner.params)


def test_bug_e_swing_compensation_with_timing_adaptation_plans():
    """With swing compensation and a short min_step_duration (both valid).

    A sideways push during a walk is planned from.
    """
    planner = Planner()
    planner.set_goal(0.0, 0.0)
    planner.replan(0.0, (0.0, 0.0), (0.0, 1.0))
    planner.set_params({'swing_compensation': True, 'min_step_duration': 0.0625})
    check_plan(planner.replan(0.01, (0.0, 0.0), (0.0, 0.0)), planner.params)


# The physics checks found two more (open: the support regions are rectangles that fit
# feet side by side, not staggered ones); strict, so that a fix makes them fail.
SUPPORT_REGIONS = ("open bug: the planner's resting-ZMP regions (online/horizon.py "
                   'double_support, final_support) stick out of the support of staggered feet')


@pytest.mark.xfail(strict=True, reason=SUPPORT_REGIONS)
def test_bug_f_the_zmp_at_the_end_of_a_staggered_walk_stays_in_the_support():
    """A walk that ends on staggered footholds rests its ZMP inside their soles' hull.

    The footholds 0.4 m apart along, 0.1 m across (the end-of-walk region is as wide as both
    feet at their narrowest: 1.9 cm outside).
    """
    planner = Planner()
    planner.replan(0.0, (0.0, 0.0), (0.0, 0.0))
    planner.replan(0.0, (0.0, 0.0), (0.0, -1.0))
    plan = planner.replan(0.0, (0.0, 3.0), (1.0, 0.0))
    last, before = plan.footsteps[-1], plan.footsteps[-2]
    assert abs((last.position - before.position)[0]) == pytest.approx(0.4, abs=1e-6)
    outside, when = physics.support_violation(plan, planner.params)
    assert outside <= physics.SUPPORT_TOL, (outside, when)


def test_bug_g_a_walk_from_staggered_feet_starts_with_the_zmp_on_them():
    """A walk from staggered feet moves the ZMP first inside their soles' hull.

    Standing on feet a walk left 0.4 m apart along (the rectangle bounding both soles: 13 cm
    outside).
    """
    planner = Planner()
    planner.replan(0.0, (0.0, 0.0), (0.0, 0.0))
    planner.replan(0.0, (0.0, 0.0), (1.0, 0.0))
    plan = planner.replan(10.0, (0.0, 0.0), (0.0, 0.0))
    left, right = plan.ground['left'], plan.ground['right']
    assert abs((left.position - right.position)[0]) == pytest.approx(0.4, abs=1e-6)
    outside, when = physics.support_violation(plan, planner.params)
    assert outside <= physics.SUPPORT_TOL, (outside, when)


@pytest.mark.xfail(strict=True, reason=('open bug: a touchdown the timing adaptation moves '
                                        "to the replan's own time is in neither the plan's "
                                        'footsteps nor its ground feet nor its foot '
                                        'references'))
def test_bug_h_a_touchdown_moved_to_now_is_where_the_foot_references_put_the_foot():
    """A touchdown moved to the replan itself is where the sole references put the foot.

    A push the limits cannot absorb, 0.16 s into a step: the next touchdown comes now, onto the
    foothold the ZMP moves to, and the plan's sole references should put that foot there (they
    keep it 0.58 m away, where it lifted off).
    """
    planner = Planner()
    x, v, t = np.zeros(2), np.zeros(2), 0.0
    planner.replan(t, x, v)
    planner.set_goal(1.245407726643562, 0.48351336013866075, 0.44432961628423495)
    for k in range(106):
        if k == 90:
            v = v + [0.26390949941944986, 0.09459132652394592]
        plan = planner.replan(t, x, v)
        x, v = plan.propagate(t, x, v, t + 0.01)
        t += 0.01
    assert plan.timing_adapted and plan.transition_times[1] == pytest.approx(plan.t0)
    assert physics.foot_reference_error(plan, planner.params) <= physics.FOOT_TOL


def test_bug_i_standing_on_feet_a_push_spread_far_apart_keeps_the_zmp_on_them():
    """After a push spread the feet 2.5 m apart, diagonally, standing keeps its ZMP on them.

    The fuzz's reproducer (CI, 7dbd420~3): one foothold asked for, a 1.4 m/s push, the state back
    at rest 10 s later; the rectangle bounding both soles put the standing ZMP 1.3 cm outside
    their hull.
    """
    run_sequence(0.0, [('steps', [(0.0, 0.0)], None), ('replan', 0.0, (0.0, 0.0), (0.0, 0.0)),
                       ('replan', 0.0, (0.0, 0.0), (1.0, 1.0)),
                       ('replan', 10.0, (0.0, 0.0), (0.0, 0.0))])
