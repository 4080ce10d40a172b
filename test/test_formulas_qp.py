# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The exact QP solvers of core.qp where the fifth mutation run found them untested.

Against minimisers and iterates worked out by hand (test/RESULTS-mutation.md, fifth run):
the active set's iteration count and its cap (a design that did not settle is refused on
that flag), and the limits the footstep QP reports as held (+1 lower, -1 upper, which the
compiled parametric solve multiplies as signs).
"""

from __future__ import annotations

import numpy as np

from bipedplan_ros.core.qp import active_set_qp, solve_box_qp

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
