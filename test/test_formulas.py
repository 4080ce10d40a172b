# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The paper's formulas where the other tests did not reach (the mutation run's survivors).

Each test checks a formula against numbers made here independently (scipy's integrator and
quad, the closed forms written out, a KKT system solved with numpy, intervals and
increments worked out by hand) in the cases the mutation run of test/RESULTS-mutation.md
showed untested: a fixed ZMP part and t0 != 0 in the rows of C alpha = b ((4), the
final-time rows), the integral x_u* of (4) across a unit jump and the capture point of an
unmatched state, (12), (13) and (15) at their edges and tolerances, the null space of
(20) beyond two steps, its cost and its bounds, the swing foot of (24) with the smooth
height and late in time and the total ZMP (21) along it, the online timing adaptation
(13) and its room, the nominal footsteps and the listed ones within the step limits; the
plan's closed form off its piece tables and the LIP's acceleration (1), the standing balance
of (4), the capture-point margin and the plan a solve makes with a swing term of (23).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import minimize

from bipedplan_ros.core.basis import (bump_height, cubic_basis, cubic_coefficients,
                                      linear_height, PiecewisePolynomial, quintic_basis,
                                      step_basis)
from bipedplan_ros.core.constants import FOOT_LENGTH, FOOT_WIDTH
from bipedplan_ros.core.design import (boundedness_row, design, final_position_row,
                                       final_velocity_row, fixed_step_row,
                                       paper_nullspace_vectors, solve_design,
                                       variable_step_length, variable_step_time, ZmpFamily)
from bipedplan_ros.core.footsteps import (Footstep, in_place_footsteps, nominal_footsteps,
                                          wrap_angle)
from bipedplan_ros.core.lip import LipTrajectory
import bipedplan_ros.core.solve as core_solve
from bipedplan_ros.core.swing import total_zmp_along, TwoMassModel, walking_swing
from bipedplan_ros.exceptions import DesignError, InvalidInput
from bipedplan_ros.fast.tail import project_tail, reachable_from, tail_frames
from bipedplan_ros.fast.unit import UnitTransition
from bipedplan_ros.online.horizon import (ANKLE_WEIGHT, build_horizon, double_support,
                                          FINAL_WEIGHT, horizon_key, horizon_timing,
                                          PREP_WEIGHT, TailArrays)
from bipedplan_ros.online.params import PlannerParams
from bipedplan_ros.online.plan import Plan
from bipedplan_ros.online.planner import Planner
from bipedplan_ros.online.solution import given, make_plan, margin
from bipedplan_ros.online.standing import StandingBalance
from bipedplan_ros.online.swing_terms import SwingTerm
from bipedplan_ros.online.timing import (bisect_boundary, bisect_bracket, LEAD_MARGIN,
                                         timing_bounds, timing_room, timing_shift)
from bipedplan_ros.online.walk import initial_feet, Walk

W = 3.5            # [1/s] omega of the tests


def cubic(t: float, a: float, b: float) -> float:
    """The unit cubic of Fig. 1 over [a, b], written out."""
    s = min(max((t - a) / (b - a), 0.0), 1.0)
    return 3 * s * s - 2 * s**3


def lip_state(zmp, t0: float, x0: float, v0: float, breaks: list[float],
              t_end: float) -> tuple[float, float]:
    """(x, v) at ``t_end`` of x'' = w^2 (x - zmp(t)) from (x0, v0) at t0: DOP853 per piece."""
    cuts = [t0] + [b for b in sorted(breaks) if t0 < b < t_end] + [t_end]
    y = np.array([x0, v0])
    for a, b in zip(cuts, cuts[1:]):
        mid = 0.5 * (a + b)
        coeffs = np.polynomial.polynomial.polyfit(
            np.linspace(a, b, 9)[1:-1], [zmp(t) for t in np.linspace(a, b, 9)[1:-1]], 3)

        def rhs(t, s, c=coeffs):
            return [s[1], W**2 * (s[0] - np.polynomial.polynomial.polyval(t, c))]

        assert abs(np.polynomial.polynomial.polyval(mid, coeffs) - zmp(mid)) < 1e-12
        y = solve_ivp(rhs, (a, b), y, method='DOP853', rtol=1e-12, atol=1e-14).y[:, -1]
    return float(y[0]), float(y[1])


def test_rows_of_the_design_hold_for_the_integrated_com_from_any_state() -> None:
    """Boundedness (4), final velocity and final position rows with a fixed ZMP part.

    From t0 = 0.2 s (x0, v0) = (0.03 m, 0.25 m/s), a fixed ZMP 0.05 m + 0.1 m from 0.4 s and
    three free cubic steps: the designed lengths give, under scipy's integrator, v(1.3) =
    0.2 m/s, x(1.3) = 0.3 m and a capture point on the final ZMP (bounded).
    """
    t0, x0, v0, big_t = 0.2, 0.03, 0.25, 1.3
    offset = step_basis(0.4) * 0.1 + 0.05
    windows = [(0.6, 0.8), (1.0, 1.2), (1.4, 1.6)]
    family = ZmpFamily.from_bases([cubic_basis(a, b) for a, b in windows], offset)
    rows = [boundedness_row(family, W, t0, x0, v0),
            final_velocity_row(family, W, t0, x0, v0, big_t, 0.2),
            final_position_row(family, W, t0, x0, v0, big_t, 0.3)]
    alpha = design(family, rows, W, t0, x0, v0).alpha

    def zmp(t: float) -> float:
        return 0.05 + 0.1 * (t >= 0.4) + sum(a * cubic(t, *w) for a, w in zip(alpha, windows))

    breaks = [0.4] + [x for w in windows for x in w]
    x, v = lip_state(zmp, t0, x0, v0, breaks, big_t)
    assert (x, v) == pytest.approx((0.3, 0.2), abs=1e-8)
    x, v = lip_state(zmp, t0, x0, v0, breaks, 1.6)
    final = 0.15 + float(np.sum(alpha))
    assert abs(x + v / W - final) * math.exp(-W * (1.6 - t0)) < 1e-10


def test_step_time_of_13_at_the_edges_of_15() -> None:
    """The variable step time (13) at the edges of (15).

    Where its weight is one, at the latest admissible time, too late, and for a basis that
    does not start at 0.
    """
    # A 1 m point-foot step at t0: weight 1, rho = 0.5, the step 0.198 s later.
    got = variable_step_time(step_basis(0.0), 1.0, W, 0.5, 0.0)
    assert got.capturable and got.ratio == pytest.approx(0.5)
    assert got.step_time == pytest.approx(math.log(2.0) / W, rel=1e-12)
    # The latest admissible time is admissible; a little earlier it is not.
    first = variable_step_time(step_basis(0.4), 0.3, W, 0.02, 0.1)
    again = variable_step_time(step_basis(0.4), 0.3, W, 0.02, 0.1, latest=first.step_time)
    assert again.capturable and again.step_time == first.step_time
    late = variable_step_time(step_basis(0.4), 0.3, W, 0.02, 0.1, latest=first.step_time - 0.01)
    assert late.capturable is False and late.step_time is None
    assert late.ratio == pytest.approx((0.02 + 0.1 / W) / 0.3, rel=1e-12)
    # The basis moves as a whole: its delay is the new start minus its nominal one.
    cubic_step = cubic_basis(0.5, 0.7)
    got = variable_step_time(cubic_step, 0.3, W, 0.02, 0.1)
    assert got.delay == pytest.approx(got.step_time - 0.5, abs=1e-12)
    assert got.basis(got.step_time + 0.2) == pytest.approx(1.0)


def test_null_space_of_20_beyond_two_steps_in_the_papers_normalisation() -> None:
    """The null space of (20) in the paper's normalisation, beyond two steps.

    For three steps and two rows, n/|n|^2 with n ending in -1 spans the null space; for a
    two-dimensional null space the orthonormal basis.
    """
    c_mat = np.array([[1.0, 0.5, 0.25], [0.0, 1.0, 2.0]])
    (vector,) = paper_nullspace_vectors(c_mat).T
    np.testing.assert_allclose(c_mat @ vector, 0.0, atol=1e-14)
    n = vector / -vector[-1]                     # n with last entry -1
    assert n[-1] == -1.0 and vector == pytest.approx(n / (n @ n), rel=1e-12)
    plane = paper_nullspace_vectors(c_mat[:1])
    assert plane.shape == (3, 2)
    np.testing.assert_allclose(plane.T @ plane, np.eye(2), atol=1e-14)
    np.testing.assert_allclose(c_mat[:1] @ plane, 0.0, atol=1e-14)


def kkt(c_mat, b, w, ref) -> np.ndarray:
    """min |W (alpha - ref)|^2 subject to C alpha = b, by its KKT system."""
    q, p = c_mat.shape[1], c_mat.shape[0]
    h = w.T @ w
    k = np.block([[2 * h, c_mat.T], [c_mat, np.zeros((p, p))]])
    return np.linalg.solve(k, np.r_[2 * h @ ref, b])[:q]


def test_cost_of_20_with_weights_or_a_reference_alone_and_with_bounds() -> None:
    """The spare dofs of (20) chosen for a cost are its minimiser.

    By a KKT system here: weights alone (reference 0), a reference alone (weights 1); with
    bounds, by scipy's SLSQP.
    """
    c_mat, b = np.array([[1.0, 0.6, 0.3, 0.1]]), np.array([0.4])
    w = np.array([1.0, 2.0, 3.0, 0.5])
    ref = np.array([0.2, -0.1, 0.3, 0.05])
    got = solve_design(c_mat, b, weights=w).alpha
    np.testing.assert_allclose(got, kkt(c_mat, b, np.diag(w), np.zeros(4)), atol=1e-12)
    got = solve_design(c_mat, b, reference=ref).alpha
    np.testing.assert_allclose(got, kkt(c_mat, b, np.eye(4), ref), atol=1e-12)
    got = solve_design(c_mat, b, weights=w, reference=ref, lower=-0.05, upper=0.25).alpha
    want = minimize(lambda a: float(np.sum((w * (a - ref))**2)), np.full(4, 0.1),
                    method='SLSQP', bounds=[(-0.05, 0.25)] * 4,
                    constraints=[{'type': 'eq', 'fun': lambda a: c_mat @ a - b}],
                    options={'ftol': 1e-15, 'maxiter': 500}).x
    np.testing.assert_allclose(got, want, atol=1e-7)
    np.testing.assert_allclose(c_mat @ got, b, atol=1e-12)


def test_a_polynomials_part_before_its_first_break_under_algebra() -> None:
    """Before its first break a polynomial is its constant ``before``, through the algebra.

    Derivatives are 0 there, negation, scaling, products and shifts carry it; a unit step
    of length 1 counts in a family.
    """
    p = PiecewisePolynomial([0.0], [[1.0, 2.0]], before=3.0)
    q = PiecewisePolynomial([0.5], [[2.0]], before=-0.5)
    t = np.array([-1.0, -0.1])
    assert np.all(p.derivative(1)(t) == 0.0) and np.all(p.derivative(2)(t) == 0.0)
    assert np.all((-p)(t) == -3.0) and np.all((p * 2.0)(t) == 6.0)
    assert np.all((p * q)(t) == -1.5)
    assert np.all(p.shifted(1.0)(t + 1.0) == 3.0)
    family = ZmpFamily.from_bases([step_basis(0.3)], 0.0)
    assert family.zmp([1.0])(0.5) == 1.0


def test_unit_swing_bases_of_24_rest_before_lift_off_and_after_landing() -> None:
    """The quintic (24) is 0 before lift-off and 1 after landing.

    The smooth height is 0 before and after, its apex midway.
    """
    x = quintic_basis(0.2, 0.6)
    assert np.all(x(np.array([0.0, 0.19])) == 0.0) and np.all(x(np.array([0.6, 2.0])) == 1.0)
    z = bump_height(0.2, 0.6, 0.07)
    assert np.all(z(np.array([0.0, 0.19, 0.6, 2.0])) == 0.0)
    assert z(0.4) == pytest.approx(0.07)


def bump(t: float, a: float, b: float, h: float) -> float:
    """16 h s^2 (1 - s)^2 over [a, b], 0 outside: the smooth swing height, written out."""
    if not a <= t <= b:
        return 0.0
    s = (t - a) / (b - a)
    return 16.0 * h * s * s * (1.0 - s) ** 2


def test_walking_swing_with_the_smooth_height_and_its_total_zmp_21() -> None:
    """walking_swing with the smooth height, and the total ZMP (21) along it.

    Half a bump down, full bumps, half a bump up, the foot above f0 = 0 by default; the
    total ZMP equals the moment balance with the height's exact second derivative.
    """
    h, times = 0.05, [0.5, 0.9]                  # phases 0.1 | 0.5 | 0.9 | 1.1 s
    swing = walking_swing(times, 0.1, 1.1, h, height_profile='bump')
    for t in np.linspace(0.1, 1.3, 61):
        want = (bump(t, -0.3, 0.5, h) if t <= 0.5 else bump(t, 0.5, 0.9, h) if t <= 0.9
                else bump(t, 0.9, 1.3, h) if t <= 1.1 else h)
        assert float(swing.z(t)) == pytest.approx(want, abs=1e-12), t
    assert float(swing.z(0.05)) == h
    assert float(swing.x.zmp([0.3, 0.3])(0.1)) == pytest.approx(0.0)
    # Total ZMP of a body at rest over 0.02 m with this swing foot (alpha 0.3, 0.3).
    body = LipTrajectory(W, PiecewisePolynomial.constant(0.02), 0.0, 0.02, 0.0)
    model = TwoMassModel(54.0, 6.0, 9.81)
    x_swing = swing.x.zmp([0.3, 0.3])
    t = np.array([0.6, 0.7, 0.8, 1.0])
    got = total_zmp_along(t, body, x_swing, swing.z, model)
    g = 9.81
    for ti, pi in zip(t, got):
        # Phase 2 lifts the foot from f0 = 0 onto f2 = 0.6, phase 3 from f1 = 0.3 to f2.
        (a, bb), (start, end), (lo, hi) = (((0.5, 0.9), (0.5, 0.9), (0.0, 0.6)) if ti <= 0.9
                                           else ((0.9, 1.3), (0.9, 1.1), (0.3, 0.6)))
        s, d = (ti - a) / (bb - a), (ti - start) / (end - start)
        z = bump(ti, a, bb, h)
        z_acc = 16.0 * h * (2.0 - 12.0 * s + 12.0 * s * s) / (bb - a) ** 2
        xs = lo + (hi - lo) * (10 * d**3 - 15 * d**4 + 6 * d**5)
        x_acc = (hi - lo) * (60 * d - 180 * d**2 + 120 * d**3) / (end - start) ** 2
        want = ((54.0 * g * 0.02 + 6.0 * (g * xs - z * x_acc + xs * z_acc))
                / (60.0 * g + 6.0 * z_acc))
        assert pi == pytest.approx(want, abs=1e-12), ti


def test_12_13_and_15_at_their_tolerances() -> None:
    """The one-step closed forms (12), (13) and (15) at the edges of their tolerances.

    (12): a length of exactly MAX_POSITION is given, one beyond it refused, a weight of
    1e-300 still counts. (13)/(15): nothing is left to capture while |rest| <= 1e-12
    max(1, |x0|) (rho then rest/weight, 0 for a zero-length step); above that a step is
    taken at -ln(rho)/omega.
    """
    unit = step_basis(0.0)                  # x_u*(0; u) = 1: the weight is the length
    assert variable_step_length(unit * 0.5, W, 5000.0, 0.0) == 1e4
    with pytest.raises(DesignError):
        variable_step_length(unit * 0.5, W, 6000.0, 0.0)
    assert variable_step_length(unit * 1e-300, W, 1e-300, 0.0) == pytest.approx(1.0)
    got = variable_step_time(unit, 0.5, W, 5e-13, 0.0)
    assert got.capturable and got.step_time is None
    assert got.ratio == pytest.approx(1e-12, rel=1e-9, abs=0.0)
    got = variable_step_time(unit, 0.0, W, 5e-13, 0.0)
    assert got.capturable and got.ratio == 0.0
    assert variable_step_time(unit, 0.5, W, 1e-12, 0.0).step_time is None   # on the edge
    got = variable_step_time(unit, 0.5, W, 1.5e-12, 0.0)
    assert got.capturable and got.step_time == pytest.approx(-math.log(3e-12) / W, rel=1e-9)
    # At x0 = 2 m the band is 2e-12 m: a rest of 1.5e-12 m is nothing to capture.
    got = variable_step_time(unit, 0.5, W, 2.0, (1.5e-12 - 2.0) * W)
    assert got.capturable and got.step_time is None


def test_fixed_step_and_final_rows_at_their_edges() -> None:
    """A fixed step row for the first and the last parameter; final rows at T = t0.

    At T = t0 the bounded solution is the actual state whatever alpha: the rows are
    x_u*(t0; u_i)/2 (position) and omega x_u*(t0; u_i)/2 (velocity), by quad here.
    """
    from scipy.integrate import quad
    np.testing.assert_array_equal(fixed_step_row(3, 0, 0.2).row, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(fixed_step_row(3, 2, -0.1).row, [0.0, 0.0, 1.0])
    assert fixed_step_row(3, 2, -0.1).value == -0.1
    for index in (-1, 3):
        with pytest.raises(InvalidInput):
            fixed_step_row(3, index, 0.1)
    t0, x0, v0 = 0.2, 0.03, 0.25
    family = ZmpFamily.from_bases([cubic_basis(0.6, 0.8)], 0.05)
    chi = W * quad(lambda s: math.exp(-W * (s - t0)) * cubic(s, 0.6, 0.8), 0.6, 0.8)[0]
    chi += math.exp(-W * (0.8 - t0))                  # the step's constant tail beyond 0.8
    xs0 = x0 - v0 / W
    row = final_position_row(family, W, t0, x0, v0, t0, 0.07)
    assert row.row[0] == pytest.approx(0.5 * chi, rel=1e-10)
    assert row.value == pytest.approx(0.07 - 0.5 * (0.05 + xs0), rel=1e-12)
    row = final_velocity_row(family, W, t0, x0, v0, t0, 0.1)
    assert row.row[0] == pytest.approx(0.5 * W * chi, rel=1e-10)
    assert row.value == pytest.approx(0.1 - 0.5 * W * (0.05 - xs0), rel=1e-12)


def test_null_space_and_bounds_of_20_at_their_edges() -> None:
    """(20) with a null vector ending in 0, and with bounds: one-sided, equal, refused.

    The overdetermined consistent system of full column rank keeps its one solution under
    bounds; one parameter alone under a bound is solved too. Every minimiser is worked out
    here by hand.
    """
    c_mat = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    (vector,) = paper_nullspace_vectors(c_mat).T
    np.testing.assert_allclose(np.abs(vector), [0.0, 1.0, 0.0], atol=1e-15)
    # min |alpha - C+ b| on alpha_0 + 0.6 alpha_1 = 0.4 (C+ b = (0.294, 0.176)):
    row, b = np.array([[1.0, 0.6]]), np.array([0.4])
    got = solve_design(row, b, upper=0.25)            # alpha_0 <= 0.25 holds: (0.25, 0.25)
    np.testing.assert_allclose(got.alpha, [0.25, 0.25], atol=1e-12)
    got = solve_design(row, b, lower=0.2)             # alpha_1 >= 0.2 holds: (0.28, 0.2)
    np.testing.assert_allclose(got.alpha, [0.28, 0.2], atol=1e-12)
    got = solve_design(row, b, lower=[0.1, -np.inf], upper=[0.1, np.inf])
    np.testing.assert_allclose(got.alpha, [0.1, 0.5], atol=1e-12)
    for lower, upper in ((0.3, 0.1), (math.nan, 0.1), (0.0, math.nan)):
        with pytest.raises(InvalidInput):
            solve_design(row, b, lower=lower, upper=upper)
    tall = np.array([[1.0, 0.5], [0.0, 1.0], [1.0, 1.5]])
    got = solve_design(tall, tall @ [0.1, 0.2], lower=0.0, upper=0.3)
    np.testing.assert_allclose(got.alpha, [0.1, 0.2], atol=1e-12)
    assert solve_design([[2.0]], [0.4], upper=0.5).alpha == pytest.approx([0.2])


def test_bounded_design_refuses_an_active_set_that_did_not_settle(monkeypatch) -> None:
    """(20) under bounds returns only a minimiser whose KKT conditions hold.

    min |alpha - C+ b| on alpha_0 + 0.6 alpha_1 = 0.4 with alpha_0 <= 0.25 is (0.25, 0.25)
    (by hand, as above). With an active set that reports it did not settle (its iterate, on
    the constraint, is the minimiser itself here), from the LP vertex and from the bounded
    least squares alike, the design is refused as not converged, with a residual at rounding
    level: not an infeasible design, and not the unfinished iterate returned as a design.
    """
    row, b = np.array([[1.0, 0.6]]), np.array([0.4])
    np.testing.assert_allclose(solve_design(row, b, upper=0.25).alpha, [0.25, 0.25],
                               atol=1e-12)
    real, calls = core_solve.active_set_qp, []

    def unsettled(*args, **kwargs):
        sol = real(*args, **kwargs)
        calls.append(sol.x.copy())
        return dataclasses.replace(sol, converged=False)

    monkeypatch.setattr(core_solve, 'active_set_qp', unsettled)
    with pytest.raises(DesignError, match='did not converge') as err:
        solve_design(row, b, upper=0.25)
    assert len(calls) == 2                        # both starts tried
    np.testing.assert_allclose(calls[0], [0.25, 0.25], atol=1e-12)
    assert err.value.residual <= 1e-12


def test_design_passes_its_options_to_the_solve() -> None:
    """design() solves with the cost it is given: (20)'s minimiser, by a KKT system here."""
    family = ZmpFamily.from_bases([step_basis(0.3), step_basis(0.7)], 0.0)
    row = boundedness_row(family, W, 0.0, 0.02, 0.3)
    got = design(family, [row], W, 0.0, 0.02, 0.3, weights=[1.0, 4.0])
    want = kkt(row.row[None, :], np.array([row.value]), np.diag([1.0, 4.0]), np.zeros(2))
    np.testing.assert_allclose(got.alpha, want, atol=1e-12)
    assert got.omega == W and got.result.method == 'cost'


def test_swing_model_and_profiles_at_their_edges() -> None:
    """The two-mass model's masses, the linear height before lift-off, swings late in time.

    Masses: a body of 0.5 kg and a swing leg of 0 kg are models, no body or a negative one
    is not. The linear height is z_start before it starts. A walking swing 16 s later is
    the same swing shifted (the quintic of (24) written out), with its phases; a negative
    apex or equal times are refused.
    """
    assert TwoMassModel(0.5, 0.0, 0.5).ratio == 0.0
    for masses in ((0.0, 1.0), (-1.0, 1.0), (math.inf, 1.0), (50.0, -0.1)):
        with pytest.raises(InvalidInput):
            TwoMassModel(*masses)
    height = linear_height(0.2, 0.6, 0.05, 0.01)
    assert float(height(0.1)) == 0.05 and float(height(0.4)) == pytest.approx(0.03)
    with pytest.raises(InvalidInput, match='must end'):
        linear_height(0.3, 0.3, 0.05, 0.0)
    with pytest.raises(InvalidInput, match='after lift-off'):
        bump_height(0.3, 0.3, 0.05)
    # The cubic window of Fig. 1 inside its step, to 1e-12 s: on that edge, not beyond it.
    assert cubic_basis(0.5 - 1e-12, 0.6, step_start=0.5)(0.6) == 1.0
    assert cubic_basis(0.5, 0.6 + 1e-12, step_end=0.6)(0.5) == 0.0
    for window in ({'step_start': 0.55}, {'step_end': 0.58}):
        with pytest.raises(InvalidInput, match='its step'):
            cubic_basis(0.5, 0.6, **window)
    late = walking_swing([16.5, 16.9], 16.1, 17.1, 0.05)
    assert late.phases == (16.1, 16.5, 16.9, 17.1)
    alpha = [0.3, 0.25]
    for t in 16.11 + 0.05 * np.arange(22):           # (between the touchdowns)
        if t <= 16.5:
            d, lo, hi = (t - 16.1) / 0.4, 0.0, 0.3          # phase 1: f0 -> f1
        elif t <= 16.9:
            d, lo, hi = (t - 16.5) / 0.4, 0.0, 0.55         # phase 2: f0 -> f2
        else:
            d, lo, hi = min((t - 16.9) / 0.2, 1.0), 0.3, 0.55   # last: f1 -> f2
        want = lo + (hi - lo) * (10 * d**3 - 15 * d**4 + 6 * d**5)
        assert float(late.x.zmp(alpha)(t)) == pytest.approx(want, abs=1e-9), t
    for times, apex, match in (([0.5, 0.5], 0.05, 'increasing'), ([0.5, 0.9], -0.01, 'apex')):
        with pytest.raises(InvalidInput, match=match):
            walking_swing(times, 0.1, 1.1, apex)


def test_in_place_footsteps_alternate_on_the_feet() -> None:
    """Stepping in place: the swing foot first, then the sides alternate on their feet."""
    left = Footstep(np.array([0.0, 0.1]), 0.2, 'left', -math.inf)
    right = Footstep(np.array([0.05, -0.1]), 0.1, 'right', -math.inf)
    steps = in_place_footsteps(left, right, 3)
    assert [s.side for s in steps] == ['right', 'left', 'right']
    for s, foot in zip(steps, (right, left, right)):
        np.testing.assert_array_equal(s.position, foot.position)
        assert s.yaw == foot.yaw and math.isnan(s.touchdown_time)


def test_cost_of_20_with_a_weight_matrix() -> None:
    """A nonsingular weight matrix W, as solve_design documents, is the KKT minimiser.

    (The mutation run found core/solve.py's _weight_matrix returning None for a (q, q) matrix:
    no return after its checks.)
    """
    c_mat, b = np.array([[1.0, 0.6, 0.3]]), np.array([0.4])
    w = np.array([[1.0, 0.2, 0.0], [0.0, 2.0, 0.0], [0.0, 0.5, 3.0]])
    got = solve_design(c_mat, b, weights=w).alpha
    np.testing.assert_allclose(got, kkt(c_mat, b, w, np.zeros(3)), atol=1e-12)


def test_touchdown_shift_of_the_online_13_from_the_zonotope_by_hand() -> None:
    """How much earlier the next touchdown must be (online (13)) against intervals by hand.

    s = exp(-omega d) scales the boundedness weights of the moving targets; the limits allow
    the equality when s beta lies in the zonotope {E(s) a : lb <= a <= ub}. With E the
    identity the zonotope is the box itself: s beta in [-0.2, 0.3] x [-0.2, 0.2] for s in
    [-0.4, 0.6], so d = -ln(0.6 (1 - EDGE))/omega; room for less than that uses the room.
    Nothing to do without room, when the latest s is above 1, or when the nominal timing
    works; the room when no s works; the middle of an interval of s narrower than EDGE.
    """
    edge = 1e-3
    eye = np.eye(2)
    lb, ub = np.array([-0.2, -0.2]), np.array([0.3, 0.2])
    beta = np.array([0.5, 0.1])
    assert timing_shift(1.0, W, eye, beta, lb, ub, eye) == pytest.approx(
        -math.log(0.6 * (1.0 - edge)) / W, rel=1e-9)
    assert timing_shift(0.1, W, eye, beta, lb, ub, eye) == pytest.approx(0.1, rel=1e-12)
    assert timing_shift(0.0, W, eye, beta, lb, ub, eye) == 0.0
    assert timing_shift(-0.1, W, eye, beta, lb, ub, eye) == 0.0
    # Without room even when a shift of 0.5 ms would do (s up to 1.0005).
    wide = np.array([0.2001, 0.2])
    assert timing_shift(0.0, W, eye, np.array([0.2, 0.0]), lb, wide, eye) == 0.0
    # s in [1.25, 2.5]: a later touchdown would do, never a later one than planned.
    assert timing_shift(1.0, W, eye, np.array([0.2, 0.0]), np.array([0.25, -0.1]),
                        np.array([0.5, 0.1]), eye) == 0.0
    # x asks s in [0.6, 0.6002], narrower than the slack EDGE keeps from its end: its middle.
    assert timing_shift(1.0, W, eye, beta, np.array([0.3, -0.2]), np.array([0.3001, 0.2]),
                        eye) == pytest.approx(-math.log(0.6001) / W, rel=1e-9)
    # x asks s in [0.75, 1.25], y in [0.2, 0.5]: none works, the whole room is used.
    assert timing_shift(1.0, W, eye, np.array([0.4, 1.0]), np.array([0.3, 0.2]),
                        np.array([0.5, 0.5]), eye) == pytest.approx(1.0, rel=1e-12)
    # A target that does not move: E(s) = [[1, 0.5 s], [0, 1]], a in [-0.2, 0.2]^2, so
    # s beta = (a1 + 0.5 s a2, a2) needs |s b1 - 0.5 s^2 b2| <= 0.2 and |s b2| <= 0.2.
    moving, full = eye, np.array([[1.0, 0.5], [0.0, 1.0]])
    box = np.full(2, 0.2)
    assert timing_shift(1.0, W, full, np.array([0.24, 0.1]), -box, box, moving) == 0.0
    s_star = 4.0 - math.sqrt(12.0)        # 0.4 s - 0.05 s^2 = 0.2, the smaller root
    got = timing_shift(1.0, W, full, np.array([0.4, 0.1]), -box, box, moving)
    assert got == pytest.approx(-math.log(s_star * (1.0 - edge)) / W, abs=1e-8)
    assert timing_shift(0.1, W, full, np.array([2.0, 0.1]), -box, box, moving) == 0.1
    # Room for just a little more than s_star: the shift is s_star's, not beyond the room.
    room = -math.log(s_star - 1e-5) / W
    got = timing_shift(room, W, full, np.array([0.4, 0.1]), -box, box, moving)
    assert got <= room and got == pytest.approx(-math.log(s_star) / W, abs=1e-8)
    # Limits that rule out the earliest touchdown too (steps of 0.25-0.3 m: s beta_x = 0.5 s
    # in [0.25, 0.3], s in [0.5, 0.6]) with a target that does not move (a still part of
    # 1e-6): the latest s that works is ~0.6, as without the still part, from any room that
    # reaches it; not the whole room, where the CoM is not bounded (mutation run 5).
    still = eye + np.array([[0.0, 1e-6], [0.0, 0.0]])
    step_lb, step_ub, beta_x = np.array([0.25, -0.2]), np.array([0.3, 0.2]), np.array([0.5, 0.0])
    exact = -math.log(0.6 * (1.0 - edge)) / W
    assert timing_shift(1.0, W, eye, beta_x, step_lb, step_ub, eye) == pytest.approx(exact)
    for room in (1.0, 0.2, exact + 1e-3):
        got = timing_shift(room, W, still, beta_x, step_lb, step_ub, eye)
        assert got == pytest.approx(exact, abs=1e-5), room
    # Room that reaches only s above 0.6 (touchdowns too late for any step): the whole room.
    assert timing_shift(0.1, W, still, beta_x, step_lb, step_ub, eye) == 0.1


def test_touchdown_room_keeps_the_minimum_step_duration_and_the_weight_shift() -> None:
    """How much earlier the next touchdown may come: after min_step_duration and the shift.

    From the previous touchdown (or from now for the first transition), and never before
    now: the largest of the three, by hand.
    """
    times = np.array([0.8, 1.5])
    assert timing_room(1.0, times, 1, 0.3, 0.1) == pytest.approx(1.5 - 1.1)    # 0.8 + 0.3
    assert timing_room(1.0, times, 1, 0.05, 0.25) == pytest.approx(1.5 - 1.05)  # + shift
    assert timing_room(1.0, times, 1, 0.05, 0.1) == pytest.approx(1.5 - 1.0)   # not before t
    assert timing_room(1.0, times, 0, 0.3, 0.4) == pytest.approx(0.8 - 1.3)    # from t


def rot(yaw: float) -> np.ndarray:
    """The 2-D rotation by ``yaw``, written out."""
    return np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])


def test_nominal_footsteps_to_a_goal_within_the_nominal_step_limits() -> None:
    """Nominal footholds: as many steps as the longest of the three nominal limits needs.

    The mid-point of the feet moves in n equal parts to the goal while the heading turns;
    n is the most of |forward|/length, |sideways|/lateral and |turn|/0.3 rad, rounded up
    (an exact multiple is no extra step), and 1 at least; the sides alternate from the
    swing foot and the last step puts the feet together at the goal.
    """
    left = Footstep(np.array([1.0, 0.5]), 0.5, 'left', -math.inf)
    right = Footstep(np.array([1.25, 0.0]), 0.5, 'right', -math.inf)
    mid0 = np.array([1.125, 0.25])

    def expected(goal, n, turn=None, width=0.2):
        out, side = [], 'right'
        turn = goal[2] - 0.5 if turn is None else turn
        for j in range(1, n + 1):
            yaw = 0.5 + turn * j / n
            sign = 1.0 if side == 'left' else -1.0
            out.append((mid0 + (np.array(goal[:2]) - mid0) * j / n
                        + rot(yaw) @ [0.0, 0.5 * width * sign], yaw, side))
            side = 'left' if side == 'right' else 'right'
        sign = 1.0 if side == 'left' else -1.0
        out.append((np.array(goal[:2]) + rot(goal[2]) @ [0.0, 0.5 * width * sign],
                    goal[2], side))
        return out

    ahead = mid0 + rot(0.5) @ [0.5, 0.0]             # exactly 2 nominal lengths ahead
    beside = mid0 + rot(0.5) @ [0.1, 0.25]           # exactly 2 lateral steps sideways
    cases = [((*ahead, 0.5), 2), ((*beside, 0.5), 2), ((*mid0, 1.1), 2),   # 0.6 rad: 2
             ((*mid0, 0.5), 1), ((*(mid0 + [0.05, 0.0]), 0.5), 1), ((*mid0, -0.4), 3)]
    for goal, n in cases:
        got = nominal_footsteps(left, right, goal, 0.25, 0.2, 0.125)
        want = expected(goal, n)
        assert len(got) == len(want), goal
        for s, (position, yaw, side) in zip(got, want):
            np.testing.assert_allclose(s.position, position, atol=1e-12)
            assert s.yaw == pytest.approx(yaw, abs=1e-12) and s.side == side
            assert math.isnan(s.touchdown_time)
    # A heading 4 rad to the left is reached turning 2 pi - 4 rad to the right: 8 steps.
    got = nominal_footsteps(left, right, (*mid0, 4.5), 0.25, 0.2, 0.125)
    want = expected((*mid0, 4.5), 8, turn=4.0 - 2.0 * math.pi)
    assert [s.side for s in got] == [side for _, _, side in want]
    for s, (position, yaw, _) in zip(got, want):
        np.testing.assert_allclose(s.position, position, atol=1e-12)
        assert s.yaw == pytest.approx(yaw, abs=1e-12)
    assert wrap_angle(math.pi) == -math.pi and wrap_angle(-4.0) == pytest.approx(
        2.0 * math.pi - 4.0, abs=1e-15)
    # A goal exactly MAX_GOAL_DISTANCE = 100 m away is accepted, one farther refused.
    far = nominal_footsteps(left, right, (mid0[0] + 100.0, mid0[1], 0.5), 0.25, 0.2, 0.125)
    assert len(far) == math.ceil(100.0 * math.sin(0.5) / 0.125) + 1   # sideways: 385
    with pytest.raises(InvalidInput):
        nominal_footsteps(left, right, (mid0[0] + 100.01, mid0[1], 0.5), 0.25, 0.2, 0.125)


def step_increments(feet: dict, steps: list) -> np.ndarray:
    """(along, lateral) of each listed step, in its frame, from the other side's foothold.

    Lateral is positive outwards (to the left for a left foot), as the limits read it.
    """
    out, last = [], {side: foot.position for side, foot in feet.items()}
    for s in steps:
        c, sn = math.cos(s.yaw), math.sin(s.yaw)
        d = s.position - last['left' if s.side == 'right' else 'right']
        sign = 1.0 if s.side == 'left' else -1.0
        out.append((c * d[0] + sn * d[1], sign * (c * d[1] - sn * d[0])))
        last[s.side] = s.position
    return np.array(out)


def test_listed_footsteps_beyond_the_horizon_are_steps_within_the_limits() -> None:
    """After a push every listed footstep, beyond the horizon too, is a step within the limits.

    A walk to 4 m with a horizon of 2 steps, pushed 0.5 m/s to the right at 1.2 s (the
    touchdown comes earlier): at every replan each listed step's increment from the other
    foot is within the length and width limits, and the touchdowns after the next are
    step_duration apart.
    """
    params = PlannerParams(horizon_steps=2)
    planner = Planner(params)
    x, v, t = np.zeros(2), np.zeros(2), 0.0
    planner.replan(t, x, v)
    planner.set_goal(4.0, 0.0, 0.0)
    adapted = False
    for k in range(300):
        if k == 120:
            v = v + [0.0, -0.5]
        plan = planner.replan(t, x, v)
        adapted |= bool(plan.timing_adapted)
        if plan.footsteps:
            inc = step_increments(planner.feet, plan.footsteps)
            assert np.all(np.abs(inc[:, 0]) <= params.max_step_length + 1e-9), (t, inc)
            assert np.all(inc[:, 1] >= params.min_step_width - 1e-9), (t, inc)
            assert np.all(inc[:, 1] <= params.max_step_width + 1e-9), (t, inc)
            gaps = np.diff([s.touchdown_time for s in plan.footsteps])
            assert np.all(gaps >= params.min_step_duration - 1e-9), (t, gaps)
            np.testing.assert_allclose(gaps[1:], params.step_duration, atol=1e-9)
        x, v = plan.propagate(t, x, v, t + 0.01)
        t += 0.01
    assert adapted and plan.capturable


def one_step_walk(feet: dict, t: float) -> Walk:
    """A walk of one right step to (0.3, -0.1) from ``feet`` (0.5 s steps), landed to ``t``."""
    walk = Walk()
    walk.begin(0.0, feet['left'], feet['right'],
               [Footstep(np.array([0.3, -0.1]), 0.0, 'right', math.nan)], 0.5, 0.3)
    walk.land(t, feet, 0.1)
    return walk


def _walk_from_standing(p: PlannerParams, goal: tuple[float, float, float]):
    """Feet side by side at the origin, the nominal footsteps to ``goal`` and their walk."""
    feet = initial_feet(np.zeros(2), p.nominal_step_width)
    steps = nominal_footsteps(feet['left'], feet['right'], goal, p.nominal_step_length,
                              p.nominal_step_width, 0.1)
    walk = Walk()
    walk.begin(0.0, feet['left'], feet['right'], steps, p.step_duration, p.min_step_duration)
    return feet, steps, walk


def test_horizon_qp_has_the_step_limits_per_side_the_final_support_and_the_tail() -> None:
    """The footstep QP of a horizon: step limits per side, the support at its end, the tail.

    A walk from standing to 1.5 m (ZMP move at 0, weight shift onto the left foot at
    0.25 s, steps every 0.5 s from 0.75 s) at t = 0.3 s with 2 free steps (right, left):
    each increment is within +-max_step_length along and [min, max] width outwards; the
    final ZMP offset stays on the last sole of a truncated horizon, within the feet at
    their narrowest width at the end of the walk; the footholds after the horizon are the
    walk's; the ZMP stops a window after the last transition, the next swing lifts off a
    window after the weight shift. The two feet's rectangle for the first ZMP move.
    """
    p = PlannerParams(horizon_steps=2)
    feet, steps, walk = _walk_from_standing(p, (1.5, 0.0, 0.0))
    hz = build_horizon(horizon_key(p, walk, 0.3), walk, feet, p, 0.1, TailArrays())
    length, w_min, w_max = p.max_step_length, p.min_step_width, p.max_step_width
    half_sole = [0.5 * FOOT_LENGTH, 0.5 * FOOT_WIDTH]
    np.testing.assert_allclose(hz.qp.lb, [-length, -w_max, -length, w_min,
                                          -half_sole[0], -half_sole[1]])
    np.testing.assert_allclose(hz.qp.ub, [length, -w_min, length, w_max, *half_sole])
    np.testing.assert_allclose(hz.last_fixed, [0.0, 0.5 * p.nominal_step_width])
    np.testing.assert_allclose(hz.tail[0], [s.position for s in steps[2:]])
    assert hz.timing == (pytest.approx(1.25 + 0.1), pytest.approx(0.25 + 0.1), 'right')
    # Turning: the last sole's frame is that of the horizon's last foothold (2/n of the
    # 0.6 rad turn after 2 of the n steps), in the last ZMP target's map of the final offset.
    turning = nominal_footsteps(feet['left'], feet['right'], (1.5, 0.0, 0.6),
                                p.nominal_step_length, p.nominal_step_width, 0.1)
    walk_turning = Walk()
    walk_turning.begin(0.0, feet['left'], feet['right'], turning, p.step_duration,
                       p.min_step_duration)
    hz = build_horizon(horizon_key(p, walk_turning, 0.3), walk_turning, feet, p, 0.1,
                       TailArrays())
    np.testing.assert_allclose(hz.qp.bmat[-1][:, 4:6], rot(turning[1].yaw), atol=1e-15)
    assert turning[1].yaw == pytest.approx(0.6 * 2 / (len(turning) - 1))
    whole = PlannerParams(horizon_steps=20)
    hz = build_horizon(horizon_key(whole, walk, 0.3), walk, feet, whole, 0.1, TailArrays())
    np.testing.assert_allclose(hz.qp.ub[-2:], [0.5 * FOOT_LENGTH, 0.5 * (w_min + FOOT_WIDTH)])
    assert hz.tail[0].shape == (0, 2)
    r, half = double_support(feet['left'], feet['right'])
    np.testing.assert_allclose(r, np.eye(2), atol=1e-15)
    np.testing.assert_allclose(half, [0.5 * FOOT_LENGTH, 0.5 * (0.2 + FOOT_WIDTH)])


def test_horizon_qp_of_a_walk_from_standing_has_the_free_first_zmp_move() -> None:
    """The footstep QP at the first replan of a walk from standing: 2 n + 4 variables.

    The walk of the test above at t = 0 s, before its first ZMP move: that move is still
    free. The variables are the 2 free increments (right, left), the final ZMP offset on the
    last sole, then the prep offset of the first ZMP move, within the rectangle of both feet
    (0.2 m apart: half extents FOOT_LENGTH / 2 and (0.2 + FOOT_WIDTH) / 2), weighted by
    PREP_WEIGHT alone; only the first ZMP target (the mid-point of the feet) moves with it,
    in the feet's frame (heading 0: the identity).
    """
    p = PlannerParams(horizon_steps=2)
    feet, steps, walk = _walk_from_standing(p, (1.5, 0.0, 0.0))
    key = horizon_key(p, walk, 0.0)
    hz = build_horizon(key, walk, feet, p, 0.1, TailArrays())
    assert hz.prep_free
    length, w_min, w_max = p.max_step_length, p.min_step_width, p.max_step_width
    sole = [0.5 * FOOT_LENGTH, 0.5 * FOOT_WIDTH]
    both = [0.5 * FOOT_LENGTH, 0.5 * (0.2 + FOOT_WIDTH)]
    np.testing.assert_allclose(hz.qp.lb, [-length, -w_max, -length, w_min,
                                          -sole[0], -sole[1], -both[0], -both[1]])
    np.testing.assert_allclose(hz.qp.ub, [length, -w_min, length, w_max, *sole, *both])
    h = np.asarray(hz.qp.h)
    np.testing.assert_allclose(h[6:, 6:], PREP_WEIGHT * np.eye(2), rtol=1e-5)
    np.testing.assert_array_equal(h[6:, :6], 0.0)
    bmat, base = np.asarray(hz.qp.bmat), np.asarray(hz.qp.base)
    np.testing.assert_allclose(base[1], [0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(bmat[1][:, 6:], np.eye(2), atol=1e-15)
    np.testing.assert_array_equal(bmat[1][:, :6], 0.0)
    np.testing.assert_array_equal(np.delete(bmat, 1, axis=0)[:, :, 6:], 0.0)


def three_step_walk() -> Walk:
    """A walk from standing, feet 0.2 m apart at x = 0: right, left, right 0.2 m apart.

    Entries (Walk.begin, step_duration 0.5 s): the first ZMP move at 0 s and the weight shift
    onto the left foot at 0.25 s (both weight shifts), then the steps at 0.75, 1.25 and 1.75 s,
    the last one final. Heading 0 throughout (every step frame the identity).
    """
    feet = initial_feet(np.zeros(2), 0.2)
    steps = [Footstep(np.array([0.2, -0.1]), 0.0, 'right', math.nan),
             Footstep(np.array([0.4, 0.1]), 0.0, 'left', math.nan),
             Footstep(np.array([0.4, -0.1]), 0.0, 'right', math.nan)]
    walk = Walk()
    walk.begin(0.0, feet['left'], feet['right'], steps, 0.5, 0.3)
    return walk


def test_horizon_cost_weighs_the_walks_last_foothold_only_at_the_end_of_the_walk() -> None:
    """The footstep QP's Hessian: FINAL_WEIGHT on the walk's last foothold, 1 on the others.

    The cost is sum_j w_j |z_j - n_j|^2 with z_j = last_fixed + sum_{m <= j} a_m (heading 0),
    so along x (and alike along y) its Hessian in (a_0, a_1, a_2) is, by hand,
    H[m, k] = sum_{j >= max(m, k)} w_j. At t = 0.3 s with 3 free steps the horizon holds the
    end of the walk: w = (1, 1, 1000) gives [[1002, 1001, 1000], [1001, 1001, 1000],
    [1000, 1000, 1000]]. With 2 free steps it does not (the final step beyond it): w = (1, 1),
    [[2, 1], [1, 1]]. No x-y coupling; 1e-9 added on the diagonal (regularisation).
    """
    assert FINAL_WEIGHT == 1000.0
    walk = three_step_walk()
    feet = initial_feet(np.zeros(2), 0.2)
    final_end = [[1002.0, 1001.0, 1000.0], [1001.0, 1001.0, 1000.0], [1000.0, 1000.0, 1000.0]]
    for n, block in ((3, final_end), (2, [[2.0, 1.0], [1.0, 1.0]])):
        p = PlannerParams(horizon_steps=n)
        hz = build_horizon(horizon_key(p, walk, 0.3), walk, feet, p, 0.1, TailArrays())
        assert hz.free_idx == list(range(2, 2 + n)) and not hz.prep_free
        h = np.asarray(hz.qp.h)[:2 * n, :2 * n]
        expected = np.array(block) + 1e-9 * np.eye(n)
        np.testing.assert_allclose(h[0::2, 0::2], expected, rtol=1e-12)
        np.testing.assert_allclose(h[1::2, 1::2], expected, rtol=1e-12)
        np.testing.assert_array_equal(h[0::2, 1::2], 0.0)


def test_horizon_of_a_walk_ending_on_its_last_foothold_ends_between_the_feet() -> None:
    """The last replans of a walk: only the final step left, landed, nothing free.

    A walk from standing with one step: the right foot to (0.3, -0.1) at 0.75 s. At 0.8 s
    the weight shifts are done (Walk.land drops them; the ZMP starts on the left foot at
    (0, 0.1)) and the final step has landed: no free foothold, the QP has only the final
    ZMP offset (2 variables), within the feet at their narrowest width. The final ZMP
    target is the mid-point of the landed step and the other foot, by hand (0.15, 0.0),
    moved by the offset in the last sole's frame (heading 0: the identity). Mirrored (the
    left foot last), the same target between the feet.
    """
    p = PlannerParams()
    feet = initial_feet(np.zeros(2), 0.2)
    walk = one_step_walk(feet, 0.8)
    assert len(walk.entries) == 1 and walk.entries[0].final
    hz = build_horizon(horizon_key(p, walk, 0.8), walk, feet, p, 0.1, TailArrays(), 0.8)
    assert hz.free_idx == [] and hz.first_free == 1
    np.testing.assert_allclose(hz.last_fixed, [0.3, -0.1])
    half = [0.5 * FOOT_LENGTH, 0.5 * (p.min_step_width + FOOT_WIDTH)]
    np.testing.assert_allclose(hz.qp.lb, [-half[0], -half[1]])
    np.testing.assert_allclose(hz.qp.ub, half)
    base, bmat = np.asarray(hz.qp.base), np.asarray(hz.qp.bmat)
    np.testing.assert_allclose(base, [[0.0, 0.1], [0.15, 0.0]], atol=1e-15)
    np.testing.assert_allclose(bmat[1], np.eye(2), atol=1e-15)
    np.testing.assert_array_equal(bmat[0], 0.0)
    # The mirror image, the left foot last to (0.3, 0.1): between it and the right foot.
    feet = initial_feet(np.zeros(2), 0.2)
    walk = Walk()
    walk.begin(0.0, feet['right'], feet['left'],
               [Footstep(np.array([0.3, 0.1]), 0.0, 'left', math.nan)], 0.5, 0.3)
    walk.land(0.8, feet, 0.1)
    hz = build_horizon(horizon_key(p, walk, 0.8), walk, feet, p, 0.1, TailArrays(), 0.8)
    np.testing.assert_allclose(np.asarray(hz.qp.base), [[0.0, -0.1], [0.15, 0.0]], atol=1e-15)


def test_horizon_takes_a_free_first_zmp_move_from_where_the_walk_asked_for_it() -> None:
    """The free first ZMP move is an offset from the walk's point, not from the last solve's.

    A solve moves the first ZMP move of a walk from standing (Solver: the prep entry's foot
    to its target); here by hand to (0.02, -0.01). While the move is still free (t = 0 s)
    the next horizon's first target is again the mid-point of the feet (0, 0), the offset a
    variable; once it has begun (t = 0.3 s) it is fixed where the solve left it.
    """
    p = PlannerParams(horizon_steps=2)
    feet = initial_feet(np.zeros(2), 0.2)
    walk = three_step_walk()
    prep = walk.entries[0]
    moved = prep.foot.moved(position=[1, 0])          # (metres as float, whatever given)
    assert moved.position.dtype == np.float64 and moved.position.tolist() == [1.0, 0.0]
    prep.foot = prep.foot.moved(position=[0.02, -0.01])
    hz = build_horizon(horizon_key(p, walk, 0.0), walk, feet, p, 0.1, TailArrays(), 0.0)
    assert hz.prep_free
    np.testing.assert_allclose(np.asarray(hz.qp.base)[1], [0.0, 0.0], atol=1e-15)
    hz = build_horizon(horizon_key(p, walk, 0.3), walk, feet, p, 0.1, TailArrays(), 0.3)
    assert not hz.prep_free
    np.testing.assert_allclose(np.asarray(hz.qp.base)[1], [0.02, -0.01], atol=1e-15)


def test_horizon_freezes_the_next_foothold_within_the_freeze_time_before_it_lands() -> None:
    """foothold_freeze_time: a foothold landing within it is fixed but listed; one begun is not.

    The walk's first step (right, (0.2, -0.1)) lands at 0.75 s. At 0.72 s, with a freeze time
    of 0.05 s, it is frozen: fixed (the first free foothold is the next, entry 3), still listed
    with the footholds at its planned place with a zero map (the solution does not move it);
    entries 3 and 4 are the free footholds 0 and 1. At 0.75 s it has begun (Walk.key counts a
    transition starting at t as begun): fixed and not frozen.
    """
    p = PlannerParams(horizon_steps=3, foothold_freeze_time=0.05)
    feet = initial_feet(np.zeros(2), 0.2)
    walk = three_step_walk()
    hz = build_horizon(horizon_key(p, walk, 0.72), walk, feet, p, 0.1, TailArrays(), 0.72)
    assert (hz.frozen_idx, hz.free_idx, hz.free_pos) == ([2], [3, 4], {3: 0, 4: 1})
    np.testing.assert_allclose(hz.last_fixed, [0.2, -0.1])
    base, maps = hz.outputs
    n_targets = len(hz.entries) + 1
    np.testing.assert_allclose(base[n_targets], [0.2, -0.1])
    np.testing.assert_array_equal(maps[n_targets], 0.0)
    assert base.shape[0] == n_targets + 3          # frozen, 2 free, no tail
    hz = build_horizon(horizon_key(p, walk, 0.75), walk, feet, p, 0.1, TailArrays(), 0.75)
    assert (hz.frozen_idx, hz.free_idx) == ([], [3, 4])


def test_horizon_cost_is_least_at_the_nominal_footholds_in_the_step_frames() -> None:
    """The footstep QP's cost is least where every free foothold is its nominal one.

    sum_j w_j |z_j - n_j|^2 with z_j = last_fixed + sum_{m <= j} R_m a_m is 0, its minimum,
    at a_m = R_m^T (n_m - n_{m-1}) (n_{-1} = last_fixed) and zero ZMP offsets: by hand, with
    R_m the rotation by the step's heading. A turning walk (to 0.6 rad) at t = 0.3 s with 3
    free steps: the QP's first guess (start) is that point, and so is the minimiser of
    a'Ha / 2 + f'a without bounds (to the 1e-9 regularisation). The final ZMP offset has the
    ankle weight ANKLE_WEIGHT alone.
    """
    p = PlannerParams(horizon_steps=3)
    feet = initial_feet(np.zeros(2), 0.2)
    steps = nominal_footsteps(feet['left'], feet['right'], (1.5, 0.0, 0.6),
                              p.nominal_step_length, p.nominal_step_width, 0.1)
    walk = Walk()
    walk.begin(0.0, feet['left'], feet['right'], steps, p.step_duration, p.min_step_duration)
    hz = build_horizon(horizon_key(p, walk, 0.3), walk, feet, p, 0.1, TailArrays(), 0.3)
    assert hz.free_idx == [2, 3, 4] and not hz.prep_free
    footholds = [feet['left'].position] + [s.position for s in steps[:3]]
    nominal = np.concatenate([rot(steps[m].yaw).T @ (footholds[m + 1] - footholds[m])
                              for m in range(3)])
    assert abs(steps[0].yaw) > 0.05                  # (a turned frame from the first step)
    np.testing.assert_allclose(hz.qp.start, np.concatenate([nominal, [0.0, 0.0]]),
                               atol=1e-15)
    best = np.linalg.solve(np.asarray(hz.qp.h), -np.asarray(hz.qp.f))
    np.testing.assert_allclose(best, np.concatenate([nominal, [0.0, 0.0]]), atol=1e-7)
    h = np.asarray(hz.qp.h)
    np.testing.assert_allclose(h[6:, 6:], ANKLE_WEIGHT * np.eye(2), rtol=1e-12)
    np.testing.assert_array_equal(h[6:, :6], 0.0)


def test_horizon_ends_the_walk_between_its_last_two_footholds() -> None:
    """The final ZMP target of a walk's end: the mid-point of the last two footholds.

    The walk of right, left, right steps at t = 0.3 s (3 free steps a_0, a_1, a_2 from the
    left foot (0, 0.1), heading 0): z_1 = (0, 0.1) + a_0 + a_1, z_2 = z_1 + a_2, so the final
    target is (0, 0.1) + a_0 + a_1 + a_2 / 2, plus the final offset; by hand. A walk of one
    step (right) during its weight shift (t = 0.3 s: the ZMP from the mid-point of the feet
    onto the left foot, the step free): between the left foot and z_0 = (0, 0.1) + a_0, i.e.
    (0, 0.1) + a_0 / 2.
    """
    p = PlannerParams(horizon_steps=3)
    feet = initial_feet(np.zeros(2), 0.2)
    walk = three_step_walk()
    hz = build_horizon(horizon_key(p, walk, 0.3), walk, feet, p, 0.1, TailArrays(), 0.3)
    base, bmat = np.asarray(hz.qp.base), np.asarray(hz.qp.bmat)
    np.testing.assert_allclose(base[-1], [0.0, 0.1], atol=1e-15)
    eye = np.eye(2)
    np.testing.assert_allclose(bmat[-1], np.hstack([eye, eye, 0.5 * eye, eye]), atol=1e-15)
    walk = one_step_walk(feet, 0.3)
    assert len(walk.entries) == 2 and walk.entries[0].shift
    hz = build_horizon(horizon_key(p, walk, 0.3), walk, feet, p, 0.1, TailArrays(), 0.3)
    assert hz.free_idx == [1]
    base, bmat = np.asarray(hz.qp.base), np.asarray(hz.qp.bmat)
    np.testing.assert_allclose(base, [[0.0, 0.0], [0.0, 0.1], [0.0, 0.1]], atol=1e-15)
    np.testing.assert_allclose(bmat[-1], np.hstack([0.5 * eye, eye]), atol=1e-15)


def test_touchdown_room_keeps_the_freeze_lead_and_its_margin() -> None:
    """timing_room with a lead (foothold_freeze_time): never sooner than lead + LEAD_MARGIN.

    At t = 1 s the touchdown planned at 1.6 s, the previous at 0.5 s (min_step_duration 0.3 s,
    weight shift window 0.1 s): without a lead it can come from 0.8 s, i.e. from now (1 s):
    0.6 s of room. With a lead of 0.05 s it cannot come before 1.05 s + 1e-6 s: 0.549999 s.
    A lead that ends before 0.8 s changes nothing: 0.8 s is the earliest, 0.8 s of room.
    """
    assert LEAD_MARGIN == 1e-6
    times = np.array([0.5, 1.6])
    assert timing_room(1.0, times, 1, 0.3, 0.1) == pytest.approx(0.6, abs=1e-12)
    assert timing_room(1.0, times, 1, 0.3, 0.1, 0.05) == pytest.approx(0.549999, abs=1e-12)
    assert timing_room(0.5, times, 1, 0.3, 0.1, 0.2) == pytest.approx(0.8, abs=1e-12)


def test_tail_projection_keeps_each_step_within_the_limits_of_the_one_before() -> None:
    """The footholds beyond the horizon: each the nearest to the asked one within the limits.

    Limits 0.4 m along, 0.1-0.4 m across (outwards). Heading 0 from the left foot at (0, 0.1):
    the right foot asked 0.6 m ahead at (0.6, -0.1) goes to 0.4 m ahead, (0.4, -0.1); the
    next left one asked at (0.8, 0.1) is then 0.4 m along and 0.2 m across: itself, and the
    rest of the walk is taken as asked from there. Heading pi/2 (walking along +y, the left
    side towards -x) from the right foot at (0.1, 0): the left foot asked at (-0.1, 0.6), 0.6 m
    ahead, 0.2 m to the left, goes to (-0.1, 0.4); asked at (0.15, 0.3), 0.05 m to the right
    of the right foot (crossing), to (0.0, 0.3), 0.1 m to its left; asked at (-0.5, 0.0),
    0.6 m to the left, to (-0.3, 0.0). From 0.5 m behind the walk the footholds catch up
    0.4 m at a time until one is back on it; a step beyond the limits after a foothold on
    the walk is projected too (from reachable_from's index on the rest is copied). By hand.
    """
    limits = np.array([0.4, 0.1, 0.4])
    nominal = np.array([[0.6, -0.1], [0.8, 0.1], [1.0, -0.1], [1.2, 0.1]])
    frames = tail_frames(np.zeros(4), np.array([-1.0, 1.0, -1.0, 1.0]))
    np.testing.assert_allclose(frames, [[1.0, 0.0, -1.0], [1.0, 0.0, 1.0], [1.0, 0.0, -1.0],
                                        [1.0, 0.0, 1.0]])
    out = np.full((4, 2), np.nan)
    project_tail(np.array([0.0, 0.1]), nominal, frames, limits, 1, out)
    np.testing.assert_allclose(out, [[0.4, -0.1], [0.8, 0.1], [1.0, -0.1], [1.2, 0.1]],
                               atol=1e-15)
    out = np.full((4, 2), np.nan)                  # (projected to the end: the same)
    project_tail(np.array([0.0, 0.1]), nominal, frames, limits, 4, out)
    np.testing.assert_allclose(out, [[0.4, -0.1], [0.8, 0.1], [1.0, -0.1], [1.2, 0.1]],
                               atol=1e-15)
    # Catching up from 0.5 m behind (each asked step within the limits, settled = 1): the
    # footholds stay 0.4 m apart until one is back on the walk, at (0.55, -0.1) (the first,
    # (-0.1, -0.1), is on the walk's y but 0.2 m short: not back on it).
    behind = np.array([[0.1, -0.1], [0.35, 0.1], [0.55, -0.1], [0.75, 0.1]])
    assert reachable_from(behind, frames, limits) == 1
    out = np.full((4, 2), np.nan)
    project_tail(np.array([-0.5, 0.1]), behind, frames, limits, 1, out)
    np.testing.assert_allclose(out, [[-0.1, -0.1], [0.3, 0.1], [0.55, -0.1], [0.75, 0.1]],
                               atol=1e-12)
    # A step beyond the limits after one on the walk (settled = 2): not copied but projected.
    beyond = np.array([[0.2, -0.1], [0.7, 0.1], [0.9, -0.1]])
    assert reachable_from(beyond, frames[:3], limits) == 2
    out = np.full((3, 2), np.nan)
    project_tail(np.array([0.0, 0.1]), beyond, frames[:3], limits, 2, out)
    np.testing.assert_allclose(out, [[0.2, -0.1], [0.6, 0.1], [0.9, -0.1]], atol=1e-12)
    up = tail_frames(np.full(1, 0.5 * math.pi), np.ones(1))
    for asked, expected in (([-0.1, 0.6], [-0.1, 0.4]), ([0.15, 0.3], [0.0, 0.3]),
                            ([-0.5, 0.0], [-0.3, 0.0])):
        out = np.full((1, 2), np.nan)
        project_tail(np.array([0.1, 0.0]), np.array([asked]), up, limits, 1, out)
        np.testing.assert_allclose(out[0], expected, atol=1e-12)


def test_tail_is_the_walk_asked_for_from_its_last_step_beyond_the_limits() -> None:
    """reachable_from: the first index from which every asked step is within the limits.

    Limits 0.4 m along, 0.1-0.4 m across, heading 0, right, left, right, left, right at
    x = 0.2, 0.4, 0.9, 1.1, 1.3 (y = -+0.1): only the step to x = 0.9 (0.5 m) is beyond them,
    so from index 3 on. With the last three 0.15 m back every step is within: 1. Then the
    last step beyond: a right step exactly 0.4 m long or exactly 0.1 m across (the margin),
    0.05 m to the left of the foot before (crossing) or 0.5 m to its right; a left step 0.45 m
    to the left or 0.05 m to the right: from after it. A tail of one foothold: 1. Turned by
    pi/2 (walking along +y): the same steps rotated, the same index. A right step exactly
    0.4 m across: beyond. Two footholds at heading pi/8: a step 0.39 m along, 0.3 m across,
    within (1); 0.5 m along, beyond (2). By hand.
    """
    limits = np.array([0.4, 0.1, 0.4])
    signs = np.array([-1.0, 1.0, -1.0, 1.0, -1.0])
    walk = np.array([[0.2, -0.1], [0.4, 0.1], [0.9, -0.1], [1.1, 0.1], [1.3, -0.1]])
    flat = tail_frames(np.zeros(5), signs)
    assert reachable_from(walk, flat, limits) == 3
    within = walk.copy()
    within[2:, 0] -= 0.15
    assert reachable_from(within, flat, limits) == 1
    for row, moved in ((4, [1.35, -0.1]), (4, [1.15, 0.0]), (4, [1.15, 0.15]),
                       (4, [1.15, -0.4]), (3, [0.95, 0.35]), (3, [0.95, -0.05])):
        edge = within[:row + 1].copy()
        edge[row] = moved
        assert reachable_from(edge, flat[:row + 1], limits) == row + 1, (row, moved)
    assert reachable_from(walk[:1], flat[:1], limits) == 1
    edge = within.copy()
    edge[4] = [1.15, -0.3]                             # exactly 0.4 m across
    assert reachable_from(edge, flat, limits) == 5
    turned = walk @ rot(0.5 * math.pi).T
    assert reachable_from(turned, tail_frames(np.full(5, 0.5 * math.pi), signs), limits) == 3
    # Two footholds, heading pi/8: a right step 0.39 m along and 0.3 m across is within,
    # 0.5 m along it is beyond (from index 2).
    pair = tail_frames(np.full(2, math.pi / 8), np.array([1.0, -1.0]))
    for along, index in ((0.39, 1), (0.5, 2)):
        two = np.array([[0.0, 0.0], rot(math.pi / 8) @ [along, -0.3]])
        assert reachable_from(two, pair, limits) == index, along


def test_tail_arrays_of_one_walk_revision_end_with_the_walk() -> None:
    """One TailArrays for the horizons of a walk revision: the tail, then none at the end.

    The walk of right, left, right steps with a horizon of 2 steps at 0.3 s: the tail beyond
    it is the last step, (0.4, -0.1) at 1.75 s. Landed at 0.8 s (the weight shifts dropped,
    the same revision) the next horizon holds the rest of the walk: no tail, though the same
    TailArrays made one for that revision.
    """
    p = PlannerParams(horizon_steps=2)
    feet = initial_feet(np.zeros(2), 0.2)
    walk, tail = three_step_walk(), TailArrays()
    hz = build_horizon(horizon_key(p, walk, 0.3), walk, feet, p, 0.1, tail, 0.3)
    np.testing.assert_allclose(hz.tail[0], [[0.4, -0.1]])
    np.testing.assert_allclose(hz.tail[2], [1.75])
    revision = walk.revision
    walk.land(0.8, feet, 0.1)
    assert walk.revision == revision and len(walk.entries) == 3
    hz = build_horizon(horizon_key(p, walk, 0.8), walk, feet, p, 0.1, tail, 0.8)
    assert hz.tail[0].shape == (0, 2) and hz.tail[3] == ()


def test_bisection_returns_a_point_where_the_condition_holds() -> None:
    """bisect_boundary: the end of where a condition holds, on its side (the bench's pushes).

    s <= 0.3 from 0 (holds) and 1 (does not) in 30 halvings: a point s <= 0.3 within 2^-30 of
    0.3; the last bracket straddles 0.3 and is 2^-30 wide. From the other side (good 1 for
    s >= 0.3): a point s >= 0.3.
    """
    got = bisect_boundary(lambda s: s <= 0.3, 0.0, 1.0, 30)
    assert got <= 0.3 and 0.3 - got <= 2.0**-30
    good, bad = bisect_bracket(lambda s: s <= 0.3, 0.0, 1.0, 30)
    assert good <= 0.3 < bad and bad - good == pytest.approx(2.0**-30, rel=1e-9)
    got = bisect_boundary(lambda s: s >= 0.3, 1.0, 0.0, 30)
    assert got >= 0.3 and got - 0.3 <= 2.0**-30


def test_timing_bounds_shrink_the_step_ranges_when_the_first_step_is_at_a_limit() -> None:
    """The bounds the touchdown timing is chosen for, by hand, a left or a right foot first.

    An infeasible solve: the QP's bounds. A first step more than 1e-7 m inside both its
    length and width ranges: no timing change (None). At a limit, within 1e-7 m of it or
    exactly 1e-7 m from it: the step ranges shrunk to 90 % about their centres, the final
    offset's left as they were.
    """
    edge = 1e-7
    for w_lo, w_hi in ((0.1, 0.4), (-0.4, -0.1)):          # the first step's width range
        lb = np.array([-0.4, w_lo, -0.4, -w_hi, -0.1, -0.05])
        ub = np.array([0.4, w_hi, 0.4, -w_lo, 0.1, 0.05])
        given = (lb.copy(), ub.copy())
        mid = 0.5 * (w_lo + w_hi)

        def solved(a0, a1, feasible=True):
            return SimpleNamespace(feasible=feasible, a=np.array([a0, a1, 0.0, -mid, 0.0, 0.0]))

        got = timing_bounds(solved(0.4, mid, False), lb, ub, 2)
        np.testing.assert_array_equal(got[0], lb)
        np.testing.assert_array_equal(got[1], ub)
        for a0, a1 in ((0.2, mid), (0.4 - 2e-7, w_hi - 2e-7), (-0.4 + 2e-7, w_lo + 2e-7)):
            assert timing_bounds(solved(a0, a1), lb, ub, 2) is None, (a0, a1)
        lo = [-0.36, mid - 0.135, -0.36, -mid - 0.135, -0.1, -0.05]
        hi = [0.36, mid + 0.135, 0.36, -mid + 0.135, 0.1, 0.05]
        for a0, a1 in ((0.4, mid), (-0.4 + 5e-8, mid), (0.0, w_lo + 5e-8), (0.0, w_hi - 5e-8),
                       (-0.4 + edge, mid), (0.4 - edge, mid), (0.0, w_lo + edge),
                       (0.0, w_hi - edge)):
            got = timing_bounds(solved(a0, a1), lb, ub, 2)
            assert got is not None, (a0, a1)
            np.testing.assert_allclose(got[0], lo, atol=1e-15)
            np.testing.assert_allclose(got[1], hi, atol=1e-15)
        np.testing.assert_array_equal(lb, given[0])      # the QP's own bounds are untouched
        np.testing.assert_array_equal(ub, given[1])


def test_horizon_timing_double_support_cubic_and_moved_footsteps() -> None:
    """The small pieces: a horizon's timing at its edges, two feet's rectangle, Fig. 1, moves.

    Without transitions the ZMP never stops (None) and no swing starts (inf); without a
    free foothold, or with the first free at index 0, no swing starts either. Two turned
    feet side by side rest the ZMP on the rectangle around both soles, in their heading.
    The cubic of Fig. 1 over d is
    3 s^2/d^2 - 2 s^3/d^3 (no zero window). A moved footstep keeps what is not moved.
    """
    feet = initial_feet(np.zeros(2), 0.2)
    walk = Walk()
    walk.begin(0.0, feet['left'], feet['right'],
               [Footstep(np.array([0.3, -0.1]), 0.0, 'right', math.nan)], 0.5, 0.3)
    entries = walk.entries                               # shift at 0, 0.25; step at 0.75
    times = np.array([e.time for e in entries])
    assert horizon_timing(entries, [2], times, 0.1) == (pytest.approx(0.85),
                                                        pytest.approx(0.35), 'right')
    assert horizon_timing(entries, [], times, 0.1) == (pytest.approx(0.85), math.inf, None)
    assert horizon_timing(entries, [0, 1, 2], times, 0.1)[1:] == (math.inf, None)
    assert horizon_timing(entries, [1, 2], times, 0.1)[1:] == (pytest.approx(0.1), 'left')
    assert horizon_timing([], [], np.zeros(0), 0.1) == (None, math.inf, None)
    across = rot(0.3) @ [0.0, 0.1]
    left = Footstep(np.array([0.1, 0.0]) + across, 0.3, 'left', 0.0)
    right = Footstep(np.array([0.1, 0.0]) - across, 0.3, 'right', 0.0)
    r, half = double_support(left, right)
    np.testing.assert_allclose(r, rot(0.3), atol=1e-15)
    np.testing.assert_allclose(half, [0.5 * FOOT_LENGTH, 0.5 * (0.2 + FOOT_WIDTH)], atol=1e-15)
    np.testing.assert_allclose(cubic_coefficients(0.4), [0.0, 0.0, 3 / 0.16, -2 / 0.064])
    with pytest.raises(InvalidInput):
        cubic_coefficients(0.0)
    moved = left.moved(touchdown_time=2.0)
    np.testing.assert_array_equal(moved.position, left.position)
    assert (moved.yaw, moved.side, moved.touchdown_time) == (0.3, 'left', 2.0)
    moved = left.moved(position=[0.2, 0.3])
    np.testing.assert_array_equal(moved.position, [0.2, 0.3])
    assert moved.touchdown_time == 0.0


def test_boundedness_integral_of_4_across_a_unit_jump_and_from_an_unmatched_state() -> None:
    """x_u* of (4)/(5) for a ZMP 0 then 1 at 0.5 s, and the capture point of a diverging CoM.

    Inside the first piece x_u*(t) = e^{-omega (0.5 - t)}, before it the same; a CoM at 1 m at
    rest over a ZMP at 0 has the capture point e^{omega t} (its boundedness error is 1).
    """
    jump = PiecewisePolynomial([0.0, 0.5], [[0.0], [1.0]])
    t = np.array([-0.3, 0.0, 0.2, 0.5, 0.9])
    want = np.where(t < 0.5, np.exp(-W * (0.5 - t)), 1.0)
    np.testing.assert_allclose(jump.x_u_star(t, W), want, rtol=1e-14)
    com = LipTrajectory(W, PiecewisePolynomial.constant(0.0), 0.0, 1.0, 0.0)
    assert com.boundedness_error == 1.0
    np.testing.assert_allclose(com.x_u(np.array([0.0, 0.5])), np.exp(W * np.array([0.0, 0.5])),
                               rtol=1e-14)


def cubic_plan(times: list[float], values: list[list[float]]) -> Plan:
    """A plan of omega W from (0.02, -0.01) m at (0.1, 0.05) m/s at t0 = 0.1 s.

    Its ZMP moves onto ``values[k + 1]`` at ``times[k]`` along the cubic of a 0.4 s window.
    """
    return Plan(t0=0.1, omega=W, position=np.array([0.02, -0.01]),
                velocity=np.array([0.1, 0.05]), zmp_x=None, zmp_y=None, footsteps=[],
                stance=[], capturable=True, margin=0.0, message='',
                step_lengths=np.zeros((0, 2)), horizon_end=times[-1] + 0.4,
                transition_times=np.array(times), zmp_values=np.array(values),
                unit=UnitTransition(0.4, W))


def integrated_com(plan: Plan, t0: float, pos, vel, t_end: float) -> np.ndarray:
    """CoM (x, y) at ``t_end`` from ``(pos, vel)`` at ``t0``: DOP853 under the cubics by hand."""
    times, values = plan.transition_times, plan.zmp_values
    breaks = [b for tk in times for b in (tk, tk + 0.4)]
    out = []
    for a in range(2):
        def zmp(t, a=a):
            return values[0, a] + sum((values[k + 1, a] - values[k, a]) * cubic(t, tk, tk + 0.4)
                                      for k, tk in enumerate(times))
        out.append(lip_state(zmp, t0, pos[a], vel[a], breaks, t_end)[0])
    return np.array(out)


def test_plan_with_overlapping_transitions_follows_the_integrated_lip() -> None:
    """The closed form off the piece tables (transitions 0.2 s apart in a 0.4 s window).

    Against scipy's DOP853 (``lip_state``) under the ZMP written out as the sum of the Fig. 1
    cubics: a fresh plan propagated from another state, evaluated on 1-D times twice and at a
    0-d time, propagated again once its tables are refused.
    """
    values = [[0.0, 0.0], [0.1, 0.05], [0.25, -0.05]]
    plan = cubic_plan([0.3, 0.5], values)
    pos, vel = np.array([0.03, 0.0]), np.array([-0.1, 0.2])
    want = integrated_com(plan, 0.2, pos, vel, 1.0)
    np.testing.assert_allclose(plan.propagate(0.2, pos, vel, 1.0)[0], want, atol=1e-10)
    t = np.array([0.15, 0.45, 0.8])
    own = [integrated_com(plan, 0.1, plan.position, plan.velocity, x) for x in t]
    for samples in (t, t.copy()):             # (the second once the tables are refused)
        np.testing.assert_allclose(plan.evaluate(samples)['com'], own, atol=1e-10)
    np.testing.assert_allclose(plan.evaluate(np.array(0.45))['com'], own[1], atol=1e-10)
    np.testing.assert_allclose(plan.propagate(0.2, pos, vel, 1.0)[0], want, atol=1e-10)


def test_plan_on_its_tables_at_times_not_contiguous_follows_the_integrated_lip() -> None:
    """The per-piece kernels at every other sample of a float64 array (not C-contiguous).

    Against scipy's DOP853 under the ZMP of two cubics 0.6 s apart written out by hand.
    """
    plan = cubic_plan([0.3, 0.9], [[0.0, 0.0], [0.1, 0.05], [0.25, -0.05]])
    t = np.array([0.15, 0.2, 0.45, 0.5, 1.2, 1.0])
    plan.evaluate(t[::2].copy())
    want = [integrated_com(plan, 0.1, plan.position, plan.velocity, x) for x in t[::2]]
    np.testing.assert_allclose(plan.evaluate(t[::2])['com'], want, atol=1e-10)


def test_com_acceleration_of_the_lip_is_the_integrated_velocitys_slope() -> None:
    """Eq. (1): the CoM acceleration against a central difference of DOP853's velocity.

    A ZMP 0 then 0.1 m at 0.5 s from 0.05 m at 0.2 m/s; at 0.3 s and 0.8 s.
    """
    zmp = PiecewisePolynomial([0.0, 0.5], [[0.0], [0.1]])
    com = LipTrajectory(W, zmp, 0.0, 0.05, 0.2)
    h = 1e-4
    for t in (0.3, 0.8):
        slope = (lip_state(zmp, 0.0, 0.05, 0.2, [0.5], t + h)[1]
                 - lip_state(zmp, 0.0, 0.05, 0.2, [0.5], t - h)[1]) / (2 * h)
        assert abs(float(com.com_acceleration(t)) - slope) < 1e-6


def side_by_side(centre: list[float], yaw: float) -> dict:
    """Feet 0.2 m apart across ``centre``, both turned by ``yaw``."""
    across = rot(yaw) @ [0.0, 0.1]
    return {'left': Footstep(np.array(centre) + across, yaw, 'left', 0.0),
            'right': Footstep(np.array(centre) - across, yaw, 'right', 0.0)}


def test_standing_balance_holds_the_capture_point_of_4_with_the_ankles() -> None:
    """The standing QP: ZMP ``mid + R a`` now, ``mid + R b`` one step duration later.

    x_u* of (4) of that ZMP at t is mid + R((1 - X) a + X b), X = omega * int e^{-omega s}
    u(s - T) ds of the 0.2 s cubic u of Fig. 1 (quad); minimising |a|^2 + 100 |b|^2 on that
    line (inside the rectangle of the soles, so no bound holds) gives by hand a = c (1 - X),
    b = c X / 100 with c = R^T (x_u - mid) / ((1 - X)^2 + X^2 / 100). Two stances in turn
    (the second not the first's problem kept).
    """
    p = PlannerParams()
    unit = UnitTransition(0.2, W)
    lift = [p.step_duration, p.step_duration + 0.2]
    big_x = quad(lambda s: W * math.exp(-W * s) * cubic(s, *lift), 0.0, 5.0, epsabs=1e-14,
                 points=lift)[0]
    balance = StandingBalance()
    for centre, yaw, push in (([0.0, 0.0], 0.0, [0.01, 0.0]), ([0.4, -0.2], 0.3, [0.006, -0.012])):
        feet = side_by_side(centre, yaw)
        x_u = np.array(centre) + push
        out = balance.solve(2.0, x_u, p, feet, unit)
        c = rot(yaw).T @ push / ((1 - big_x) ** 2 + big_x**2 / 100)
        want = np.array(centre) + np.array([rot(yaw) @ (c * (1 - big_x)),
                                            rot(yaw) @ (c * big_x / 100)])
        np.testing.assert_allclose(out.targets, want, atol=1e-10)
        np.testing.assert_allclose((1 - big_x) * out.targets[0] + big_x * out.targets[1], x_u,
                                   atol=1e-12)
        np.testing.assert_allclose(out.e_mat @ out.result.a, out.beta, atol=1e-12)
        np.testing.assert_array_equal(out.times, [2.0 + p.step_duration])
        assert out.fast is False


def vertex_margin(e_mat, lb, ub, beta) -> float:
    """The support of {E a : lb <= a <= ub} along centre -> beta by its vertices, minus beta's."""
    vertices = [e_mat @ v for v in itertools.product(*zip(lb, ub))]
    d = beta - e_mat @ (0.5 * (lb + ub))
    d = d / np.linalg.norm(d) if np.linalg.norm(d) else np.array([1.0, 0.0])
    return max(max(v @ d for v in vertices) - d @ beta, 0.0)


def test_capture_point_margin_is_the_zonotope_support_by_its_vertices() -> None:
    """The margin: the support of {E a : lb <= a <= ub} along centre -> beta, minus beta's.

    The support by enumerating the zonotope's four vertices; beta at the centre (the +x
    direction), off it by less than 1 m and beyond the zonotope (0); an infeasible solve
    (minus its residual's length).
    """
    e_mat = np.array([[1.0, 0.5], [0.0, 1.0]])
    lb, ub = np.array([0.0, 0.0]), np.array([2.0, 1.0])
    centre = e_mat @ [1.0, 0.5]
    for beta in (centre, np.array([1.6, 0.9]), np.array([0.9, 0.3]), np.array([4.0, 0.5])):
        want = vertex_margin(e_mat, lb, ub, beta)
        assert margin(e_mat, lb, ub, beta, True, np.zeros(2)) == pytest.approx(want, abs=1e-14)
    assert margin(e_mat, lb, ub, centre, False, np.array([0.3, -0.4])) == -0.5


def test_standing_plan_of_a_solve_with_a_swing_term_of_23() -> None:
    """make_plan of a standing solve: the feet, the times, the margin, the equivalent ZMP (23).

    The ZMP (0.02, 0) m moving at 2.5 s onto (0.01, 0.03) m along the 0.2 s cubic of Fig. 1;
    one swing term 0.5 + s (local time s) on [2.1, 2.4] s times (0.1, 0.2) + M a added to it,
    written out; the margin by the zonotope's vertices.
    """
    feet = side_by_side([0.0, 0.0], 0.0)
    a = np.array([0.02, 0.0, 0.01, 0.03])
    sol = SimpleNamespace(a=a, feasible=True, residual=np.zeros(2))
    e_mat = np.hstack([0.6 * np.eye(2), 0.4 * np.eye(2)])
    lb, ub = np.full(4, -0.05), np.full(4, 0.05)
    beta = e_mat @ a
    m = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    term = SwingTerm(0.0, (np.array([0.1, 0.2]), m),
                     PiecewisePolynomial([2.1, 2.4], [[0.5, 1.0], [0.0, 0.0]]))
    plan = make_plan(2.0, np.zeros(2), np.zeros(2), feet, False, sol, given(e_mat, beta), lb,
                     ub, np.array([a[:2], a[2:]]), np.array([2.5]), UnitTransition(0.2, W),
                     swings=[[term]], swing_height=0.03)
    assert plan.stance == [feet['left'], feet['right']]
    assert (plan.horizon_end, plan.first_lift, plan.swing_height) == (2.7, math.inf, 0.03)
    assert plan.step_lengths.shape == (0, 2) and plan.capturable
    assert plan.margin == pytest.approx(vertex_margin(e_mat, lb, ub, beta), abs=1e-14)
    for t in (2.2, 2.6):
        zmp = a[:2] + (a[2:] - a[:2]) * cubic(t, 2.5, 2.7)
        if t < 2.4:
            zmp = zmp + (0.5 + (t - 2.1)) * (np.array([0.1, 0.2]) + m @ a)
        assert plan.equivalent_zmp_x(t) == pytest.approx(zmp[0], abs=1e-14)
        assert plan.equivalent_zmp_y(t) == pytest.approx(zmp[1], abs=1e-14)


def test_walking_plan_of_a_solve_has_its_footsteps_stance_and_soles() -> None:
    """make_plan of a walking solve: step lengths, footsteps, stance and soles, the message.

    The three-step walk (right at 0.75 s, left at 1.25 s, right at 1.75 s; the weight shift
    onto the left foot at 0.25 s) with a 0.1 s window and 2 free steps. At 0.5 s the right
    foot swings (lifted off at 0.25 + 0.1 s), the left is the stance, the footholds asked
    for are moved by hand (22 and 32 mm) and the tail (the last step) kept; at 0.9 s the
    right foot has landed at its foothold and the left swings (lifted off at 0.75 + 0.1 s).
    Every expected number is from the walk's timing, not from the horizon's.
    """
    p = PlannerParams(horizon_steps=2)
    unit = UnitTransition(0.1, W)
    a = np.array([0.01, -0.02, 0.03, 0.01, 0.0, 0.0])
    sol = SimpleNamespace(a=a, feasible=True, residual=np.zeros(2))
    e_mat = np.array([[0.5, 0.0, 0.3, 0.0, 0.2, 0.0], [0.0, 0.5, 0.0, 0.3, 0.0, 0.2]])
    beta = e_mat @ a
    cases = {0.5: ([[0.21, -0.12], [0.43, 0.11], [0.4, -0.1]], [0.75, 1.25, 1.75],
                   ('right', 'left', 'right'), 0.35, 1.35, 'left',
                   'foothold 0 by 22 mm, foothold 1 by 32 mm'),
             0.9: ([[0.41, 0.13], [0.4, -0.1]], [1.25, 1.75], ('left', 'right'), 0.85, 1.85,
                   'right', 'foothold 0 by 32 mm')}
    for t, (footholds, touchdowns, sides, lift, end, stance, moved) in cases.items():
        walk, feet = three_step_walk(), initial_feet(np.zeros(2), 0.2)
        walk.land(t, feet, unit.d)
        hz = build_horizon(horizon_key(p, walk, t), walk, feet, p, unit.d, TailArrays(), t)
        footholds = np.array(footholds)
        targets = np.vstack([[0.0, 0.1], footholds, [[0.4, 0.0]]])[-len(hz.times) - 1:]
        plan = make_plan(t, np.zeros(2), np.zeros(2), feet, True, sol, given(e_mat, beta),
                         hz.qp.lb, hz.qp.ub, targets, hz.times, unit, hz, footholds,
                         swing_height=0.04)
        np.testing.assert_array_equal(plan.step_lengths, [[0.01, -0.02], [0.03, 0.01]])
        assert plan.walking and plan.capturable
        assert [(s.side, s.yaw, s.touchdown_time) for s in plan.footsteps] == [
            (side, 0.0, td) for side, td in zip(sides, touchdowns)]
        np.testing.assert_array_equal([s.position for s in plan.footsteps], footholds)
        assert plan.stance == [feet[stance]]
        assert plan.first_lift == pytest.approx(lift, abs=1e-12)
        assert plan.horizon_end == pytest.approx(end, abs=1e-12)
        assert plan.margin == pytest.approx(vertex_margin(e_mat, hz.qp.lb, hz.qp.ub, beta),
                                            abs=1e-14)
        swing = 'right' if stance == 'left' else 'left'
        soles = plan.feet(np.array([t, lift + 0.2, touchdowns[0] + 0.01]))
        np.testing.assert_array_equal(soles[f'{stance}_support'], [True, True, True])
        np.testing.assert_array_equal(soles[f'{swing}_support'], [False, False, True])
        np.testing.assert_allclose(soles[f'{stance}_foot'],
                                   [[*feet[stance].position, 0.0]] * 3, atol=1e-15)
        np.testing.assert_allclose(soles[f'{swing}_foot'][2], [*footholds[0], 0.0], atol=1e-12)
        assert 0.0 < soles[f'{swing}_foot'][0, 2] < soles[f'{swing}_foot'][1, 2]
        assert soles[f'{swing}_foot'][1, 2] == pytest.approx(0.04, abs=1e-12)  # mid-swing
        assert plan.message == ('step lengths (+0.010, -0.020), (+0.030, +0.010); moved from '
                                'the request: ' + moved)


def test_plan_of_a_solve_without_transitions_or_capture_stands_still() -> None:
    """make_plan with no ZMP transition left and an infeasible solve: standing, not capturable.

    The ZMP stays at (0.01, 0.02) m from t = 3 s: the ZMP is constant from t on (the horizon
    ends at t), there is no footstep, both feet hold still on the ground; the solve missed the
    equality by (0.3, -0.4) m, so the margin is minus its length, 0.5 m, and the message says
    so.
    """
    feet = side_by_side([0.1, 0.0], 0.0)
    sol = SimpleNamespace(a=np.zeros(2), feasible=False, residual=np.array([0.3, -0.4]))
    e_mat = np.eye(2)
    plan = make_plan(3.0, np.zeros(2), np.zeros(2), feet, False, sol,
                     given(e_mat, np.array([1.0, 0.0])), np.full(2, -0.1), np.full(2, 0.1),
                     np.array([[0.01, 0.02]]), np.array([]), UnitTransition(0.1, W))
    assert plan.horizon_end == 3.0 and plan.first_lift == math.inf
    assert plan.footsteps == [] and not plan.walking and not plan.capturable
    assert plan.stance == [feet['left'], feet['right']]
    soles = plan.feet(np.array([3.0, 4.0]))
    for side in ('left', 'right'):
        np.testing.assert_array_equal(soles[f'{side}_support'], [True, True])
        np.testing.assert_allclose(soles[f'{side}_foot'], [[*feet[side].position, 0.0]] * 2,
                                   atol=1e-15)
    assert plan.margin == -0.5
    assert plan.message == ('not capturable: capture point 0.5000 m beyond what the step limits '
                            'can absorb')
    np.testing.assert_allclose(plan.zmp(np.array([3.0, 9.0])), [[0.01, 0.02]] * 2, atol=1e-15)


def test_touchdown_shift_counts_a_target_as_still_only_below_its_relative_tolerance() -> None:
    """A part of E that does not move counts as none only below 1e-12 of E's largest entry.

    Weights of 0.01 (E = 0.01 I for the moving targets) and a still part of 1e-11 in x:
    1e-9 of E, not nothing, so the latest touchdown that works is bisected. s beta =
    (0.002 s, 0) lies in the zonotope for s up to 0.2001 / 0.2 = 1.0005 > 1: the nominal
    timing works and the touchdown stays (the exact interval of a still part that is nothing
    keeps EDGE from the interval's end instead: -ln(1.0005 (1 - EDGE)) / omega, 0.14 ms, to
    the zonotope's membership tolerance, 1e-12 on products of these 1e-3 entries: < 0.1 us).
    """
    moving = 0.01 * np.eye(2)
    full = moving + np.array([[0.0, 1e-11], [0.0, 0.0]])
    lb, ub, beta = np.array([-0.2, -0.2]), np.array([0.2001, 0.2]), np.array([0.002, 0.0])
    assert timing_shift(1.0, W, full, beta, lb, ub, moving) == 0.0
    assert timing_shift(1.0, W, moving, beta, lb, ub, moving) == pytest.approx(
        -math.log(1.0005 * (1.0 - 1e-3)) / W, abs=1e-7)


def test_tail_foothold_at_the_mirror_image_of_the_one_asked_is_not_on_the_walk() -> None:
    """A foothold at (x, -y) of the one asked (x, y) is not back on the walk: keep projecting.

    Limits 0.4 m along, 0.1-0.4 m across. From the left foot at (0, 0): the right foot asked
    at (0.4, 0.1), across to the left, goes to the narrowest width, (0.4, -0.1): the asked
    foothold's mirror image. The left foot asked at (0.75, 0.35) is then 0.45 m across: to
    0.4 m, (0.75, 0.3); the right asked at (1.1, 0.1) is within the limits of that: on the
    walk. Every asked step after the first is within the limits (settled = 1). By hand.
    """
    limits = np.array([0.4, 0.1, 0.4])
    nominal = np.array([[0.4, 0.1], [0.75, 0.35], [1.1, 0.1]])
    frames = tail_frames(np.zeros(3), np.array([-1.0, 1.0, -1.0]))
    assert reachable_from(nominal, frames, limits) == 1
    out = np.full((3, 2), np.nan)
    project_tail(np.array([0.0, 0.0]), nominal, frames, limits, 1, out)
    np.testing.assert_allclose(out, [[0.4, -0.1], [0.75, 0.3], [1.1, 0.1]], atol=1e-15)
