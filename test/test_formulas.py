# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The paper's formulas where the other tests did not reach (the mutation run's survivors).

Each test checks a formula of the core against numbers made here independently (scipy's
integrator and quad, the closed forms written out, a KKT system solved with numpy) in the
cases the mutation run of test/RESULTS-mutation.md showed untested: a fixed ZMP part and
t0 != 0 in the rows of C alpha = b ((4), the final-time rows), the edges of (13) and
(15), the null space of (20) beyond two steps and its cost, the swing foot of (24) with the
smooth height and the total ZMP (21) along it, and the part of a polynomial before its
first break.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

from bipedplan_ros.core.basis import (bump_height, cubic_basis, PiecewisePolynomial,
                                      quintic_basis, step_basis)
from bipedplan_ros.core.design import (boundedness_row, design, final_position_row,
                                       final_velocity_row, paper_nullspace_vectors,
                                       solve_design, variable_step_time, ZmpFamily)
from bipedplan_ros.core.lip import LipTrajectory
from bipedplan_ros.core.swing import total_zmp_along, TwoMassModel, walking_swing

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
