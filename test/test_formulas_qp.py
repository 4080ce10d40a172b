# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The exact QP solvers of core.qp where the fifth mutation run found them untested.

Against minimisers and iterates worked out by hand or by brute force over every face of the
limits (test/RESULTS-mutation.md, fifth run): the active set's iteration count and its cap (a
design that did not settle is refused on that flag), the limits the footstep QP reports as
held (+1 lower, -1 upper, which the compiled parametric solve multiplies as signs), and the
footstep QP's minimiser within the step limits, capturable or not, from any warm start.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from bipedplan_ros.core.qp import active_set_qp, PENALTY, solve_box_qp, zonotope_scale_interval

NO_ROWS = (np.zeros((0, 2)), np.zeros(0))


def test_active_set_counts_its_iterations_and_stops_unconverged_at_its_cap() -> None:
    """min |x|^2/2 - 2 (x1 + x2) on [0, 1]^2 from (0.5, 0.5): three iterations by hand.

    1: the Newton step to (2, 2) is blocked at x1 = 1 (both bounds at 1/3 of it: the first
    index); 2: x2 blocked at 1; 3: no free variable, both multipliers -1 + 2 = 1 >= 0:
    converged at (1, 1) with both upper bounds held. With a cap of 2 iterations it stops
    there, not converged, at its last iterate; a cap of 0 returns the start. Minimising
    |x|^2/2 - (x1 + x2)/2 from (0.2, 0.2) ends in the first iteration, inside the box.
    """
    h, f = np.eye(2), np.array([-2.0, -2.0])
    lb, ub = np.zeros(2), np.ones(2)
    start = np.array([0.5, 0.5])
    sol = active_set_qp(h, f, *NO_ROWS, lb, ub, start)
    assert sol.converged and sol.iterations == 3
    np.testing.assert_array_equal(sol.x, [1.0, 1.0])
    np.testing.assert_array_equal(sol.active, [-1, -1])
    capped = active_set_qp(h, f, *NO_ROWS, lb, ub, start, max_iter=2)
    assert not capped.converged and capped.iterations == 2
    np.testing.assert_array_equal(capped.x, [1.0, 1.0])
    np.testing.assert_array_equal(capped.active, [-1, -1])
    none = active_set_qp(h, f, *NO_ROWS, lb, ub, start, max_iter=0)
    assert not none.converged and none.iterations == 0
    np.testing.assert_array_equal(none.x, start)
    np.testing.assert_array_equal(none.active, [0, 0])
    inside = active_set_qp(h, np.array([-0.5, -0.5]), *NO_ROWS, lb, ub, np.array([0.2, 0.2]))
    assert inside.converged and inside.iterations == 1
    np.testing.assert_allclose(inside.x, [0.5, 0.5], atol=1e-15)


def test_footstep_qp_reports_the_limits_it_holds_as_plus_and_minus_one() -> None:
    """min |a|^2/2 - 2 a1 + 2 a2 on [-1, 1]^4 with (a3, a4) = (0.3, -0.2) for boundedness.

    The minimiser (1, -1, 0.3, -0.2): a1 at its upper limit (-1), a2 at its lower (+1), the
    two that meet the equality free (0).
    """
    e = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    sol = solve_box_qp(np.eye(4), np.array([-2.0, 2.0, 0.0, 0.0]), e, np.array([0.3, -0.2]),
                       -np.ones(4), np.ones(4))
    assert sol.feasible
    np.testing.assert_allclose(sol.a, [1.0, -1.0, 0.3, -0.2], atol=1e-15)
    np.testing.assert_array_equal(sol.active, [-1, 1, 0, 0])


def face_minimisers(h, f, e, beta, lb, ub):
    """Every face's minimiser within the bounds, by brute force: (cost, a) for each pattern.

    Each variable held at its lower bound, its upper bound or free; on the face the KKT
    system of the free ones with ``E a = beta`` (when ``e`` has rows), solved with numpy.
    """
    n, m = h.shape[0], e.shape[0]
    for pattern in itertools.product((-1, 0, 1), repeat=n):
        held = np.array(pattern)
        free = held == 0
        a = np.where(held < 0, lb, np.where(held > 0, ub, 0.0))
        nf = int(free.sum())
        if nf < m:
            continue
        kkt = np.zeros((nf + m, nf + m))
        kkt[:nf, :nf] = h[np.ix_(free, free)]
        kkt[:nf, nf:] = e[:, free].T
        kkt[nf:, :nf] = e[:, free]
        rhs = np.concatenate([-f[free] - h[np.ix_(free, ~free)] @ a[~free],
                              beta - e[:, ~free] @ a[~free]])
        try:
            a[free] = np.linalg.solve(kkt, rhs)[:nf]
        except np.linalg.LinAlgError:
            continue
        if np.all(a >= lb - 1e-12) and np.all(a <= ub + 1e-12):
            yield 0.5 * a @ h @ a + f @ a, a


@pytest.mark.parametrize('seed', range(12))
def test_footstep_qp_is_the_least_cost_face_minimiser_within_the_step_limits(seed) -> None:
    """The footstep QP's solution against every face of the limits (3^4 of them) by brute force.

    Four increments within limits like a step's (length [-0.4, 0.4], width [0.1, 0.4] and
    the mirror), the boundedness rows E a = beta of (4) with beta a point of the zonotope
    {E a : lb <= a <= ub} (capturable: the least-cost feasible face minimiser, exactly) or
    far outside it (not capturable: the penalised box problem, whose faces have no rows).
    Solved from scratch, from the limits the minimiser holds, from a start, and from wrong
    limits (every warm start must end at the same minimiser).
    """
    rng = np.random.default_rng(seed)
    g = rng.normal(size=(4, 4))
    h = g @ g.T + 0.5 * np.eye(4)
    f = rng.normal(size=4)
    e = rng.normal(size=(2, 4)) * [[1.0], [0.5]]
    lb, ub = np.array([-0.4, 0.1, -0.4, -0.4]), np.array([0.4, 0.4, 0.4, -0.1])
    inside = e @ rng.uniform(lb, ub)
    cost, best = min(face_minimisers(h, f, e, inside, lb, ub), key=lambda c: c[0])
    held = np.where(best <= lb + 1e-12, 1, np.where(best >= ub - 1e-12, -1, 0))
    for warm in (None, held, -held, np.ones(4, dtype=int)):
        for start in (None, rng.uniform(lb, ub)):
            sol = solve_box_qp(h, f, e, inside, lb, ub, start, warm)
            assert sol.feasible
            np.testing.assert_allclose(sol.a, best, atol=1e-9)
            np.testing.assert_allclose(sol.residual, e @ sol.a - inside, atol=0.0)
            assert np.abs(sol.residual).max() <= 1e-9
            np.testing.assert_array_equal(sol.active, held)
    beyond = inside + 10.0 * np.array([1.0, -1.0])
    q, c = h + PENALTY * e.T @ e, f - PENALTY * e.T @ beyond
    _, closest = min(face_minimisers(q, c, np.zeros((0, 4)), np.zeros(0), lb, ub),
                     key=lambda c: c[0])
    near = np.where(closest <= lb + 1e-9, 1, np.where(closest >= ub - 1e-9, -1, 0))
    for start in (None, rng.uniform(lb, ub)):
        sol = solve_box_qp(h, f, e, beyond, lb, ub, start)
        assert not sol.feasible
        np.testing.assert_allclose(sol.a, closest, atol=1e-7)
        np.testing.assert_allclose(sol.residual, e @ sol.a - beyond, atol=1e-12)
        np.testing.assert_array_equal(sol.active, near)


def hull_interval(e, lb, ub, q, offset) -> tuple[float, float]:
    """The s with s q - offset in {E a : lb <= a <= ub}: the convex hull of its 2^n vertices.

    Each facet n . x + c <= 0 of scipy's hull bounds s n . q <= n . offset - c.
    """
    vertices = np.array([e @ v for v in itertools.product(*zip(lb, ub))])
    lo, hi = -np.inf, np.inf
    for *normal, c in ConvexHull(vertices).equations:
        slope, room = np.dot(normal, q), np.dot(normal, offset) - c
        if slope > 0.0:
            hi = min(hi, room / slope)
        elif slope < 0.0:
            lo = max(lo, room / slope)
        elif room < 0.0:
            return 1.0, 0.0
    return lo, hi


def same_interval(got, want) -> None:
    """Equal intervals to 1e-9, or both empty (lo > hi: its ends then say nothing)."""
    if want[0] > want[1]:
        assert got[0] > got[1]
    else:
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize('seed', range(8))
def test_reachable_capture_points_are_the_zonotope_of_the_step_limits(seed) -> None:
    """Whether the limits allow the boundedness (4): s beta in the zonotope of E and the limits.

    The interval of s against the convex hull of the zonotope's vertices (scipy's Qhull), for a
    direction at random and an offset that puts s = 0.7 inside, and for the boundedness point
    of the footstep QP (offset 0, s = 1 inside the interval exactly when the limits allow it).
    Its degenerate cases by hand: no direction (every s or none, as the offset lies in the
    zonotope or not), a zonotope of one point (E = 0: s q = offset, s = 0.5 here), a generator
    of zero length.
    """
    rng = np.random.default_rng(seed)
    e = rng.normal(size=(2, 4))
    lb, ub = np.array([-0.4, 0.1, -0.4, -0.4]), np.array([0.4, 0.4, 0.4, -0.1])
    q = rng.normal(size=2)
    offset = 0.7 * q - e @ rng.uniform(lb, ub)          # (s = 0.7 lies in the interval)
    lo, hi = zonotope_scale_interval(e, lb, ub, q, offset)
    assert lo < 0.7 < hi
    same_interval(zonotope_scale_interval(e, lb, ub, q, offset),
                  hull_interval(e, lb, ub, q, offset))
    for beta in (e @ rng.uniform(lb, ub), e @ rng.uniform(lb, ub) * 3.0):
        lo, hi = zonotope_scale_interval(e, lb, ub, beta, np.zeros(2))
        want = hull_interval(e, lb, ub, beta, np.zeros(2))
        same_interval((lo, hi), want)
        assert (lo <= 1.0 <= hi) == (want[0] <= 1.0 <= want[1])
    centre = e @ (0.5 * (lb + ub))
    assert zonotope_scale_interval(e, lb, ub, np.zeros(2), -centre) == (-np.inf, np.inf)
    lo, hi = zonotope_scale_interval(e, lb, ub, np.zeros(2), np.array([50.0, 0.0]))
    assert lo > hi
    lo, hi = zonotope_scale_interval(np.zeros((2, 4)), lb, ub, np.array([1.0, 2.0]),
                                     np.array([0.5, 1.0]))
    assert lo == pytest.approx(0.5, abs=1e-11) and hi == pytest.approx(0.5, abs=1e-11)
    lo, hi = zonotope_scale_interval(np.zeros((2, 4)), lb, ub, np.array([1.0, 2.0]),
                                     np.array([0.5, 0.0]))
    assert lo > hi
    e0 = e.copy()
    e0[:, 2] = 0.0
    same_interval(zonotope_scale_interval(e0, lb, ub, q, offset),
                  hull_interval(e0, lb, ub, q, offset))
