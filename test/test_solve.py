# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Solving C alpha = b (core.solve) and the active-set method under it (core.qp)."""

import itertools
import math

import numpy as np
import pytest

from bipedplan_ros.core.design import solve_design
from bipedplan_ros.core.qp import active_set_qp, feasible_point
from bipedplan_ros.exceptions import DesignError, InvalidInput


def test_general_solution_20_with_given_v() -> None:
    """(20): alpha = C^+ b + (I - C^+ C) v solves C alpha = b for any v."""
    rng = np.random.default_rng(1)
    C, b, v = rng.normal(size=(2, 5)), rng.normal(size=2), rng.normal(size=5)
    pinv = np.linalg.pinv(C)
    result = solve_design(C, b, v=v)
    np.testing.assert_allclose(result.alpha, pinv @ b + (np.eye(5) - pinv @ C) @ v,
                               atol=1e-12)
    assert result.residual < 1e-12 and result.method == 'nullspace'
    assert np.linalg.norm(solve_design(C, b).alpha - pinv @ b) < 1e-12


def kkt_equality_qp(H, g, C, b) -> np.ndarray:
    """Solve min 1/2 x'Hx + g'x s.t. C x = b through its KKT matrix."""
    p, q = C.shape
    K = np.block([[H, C.T], [C, np.zeros((p, p))]])
    return np.linalg.lstsq(K, np.concatenate([-g, b]), rcond=None)[0][:q]


def test_cost_closed_form_is_the_constrained_minimiser() -> None:
    """The closed-form v minimising ||W(alpha - ref)||^2 equals the KKT solution."""
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.integers(2, 6)
        p = rng.integers(1, q)
        C, b = rng.normal(size=(p, q)), rng.normal(size=p)
        w, ref = rng.uniform(0.2, 3.0, q), rng.normal(size=q)
        result = solve_design(C, b, weights=w, reference=ref)
        H = np.diag(w**2)
        np.testing.assert_allclose(result.alpha, kkt_equality_qp(H, -H @ ref, C, b),
                                   atol=1e-10)
        assert result.method == 'cost'


def brute_force_bounded(H, g, C, b, lo, hi) -> np.ndarray | None:
    """Global minimiser by enumerating every active set (free / at lower / at upper)."""
    q = H.shape[0]
    best, best_value = None, math.inf
    for pattern in itertools.product((0, 1, 2), repeat=q):
        fixed = np.array([p != 0 for p in pattern])
        x = np.where(np.array(pattern) == 1, lo, np.where(np.array(pattern) == 2, hi, 0.0))
        free = ~fixed
        if free.any():
            Cf = C[:, free]
            rhs_b = b - C[:, fixed] @ x[fixed]
            rhs_g = g[free] + H[np.ix_(free, fixed)] @ x[fixed]
            m = Cf.shape[0]
            K = np.block([[H[np.ix_(free, free)], Cf.T], [Cf, np.zeros((m, m))]])
            sol = np.linalg.lstsq(K, np.concatenate([-rhs_g, rhs_b]), rcond=None)[0]
            x[free] = sol[:free.sum()]
        if np.linalg.norm(C @ x - b) > 1e-9 or np.any(x < lo - 1e-12) or np.any(x > hi + 1e-12):
            continue
        value = 0.5 * x @ H @ x + g @ x
        if value < best_value - 1e-14:
            best, best_value = x, value
    return best


def test_bounded_design_is_exact_against_brute_force() -> None:
    """With step-length bounds the active-set QP finds the global optimum (all active sets)."""
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(60):
        q = int(rng.integers(2, 6))
        p = int(rng.integers(1, q))
        C, b = rng.normal(size=(p, q)), 0.3 * rng.normal(size=p)
        lo, hi = -rng.uniform(0.05, 0.4, q), rng.uniform(0.05, 0.4, q)
        w, ref = rng.uniform(0.5, 2.0, q), 0.5 * rng.normal(size=q)
        H = np.diag(w**2)
        truth = brute_force_bounded(H, -H @ ref, C, b, lo, hi)
        if truth is None:
            with pytest.raises(DesignError) as info:
                solve_design(C, b, weights=w, reference=ref, lower=lo, upper=hi)
            assert info.value.residual > 1e-9
            continue
        result = solve_design(C, b, weights=w, reference=ref, lower=lo, upper=hi)
        np.testing.assert_allclose(result.alpha, truth, atol=1e-8)
        assert result.residual < 1e-9
        assert np.all(result.alpha >= lo - 1e-12) and np.all(result.alpha <= hi + 1e-12)
        checked += 1
    assert checked > 20


def test_bounds_inactive_give_the_pseudoinverse_and_active_ones_are_reported() -> None:
    """Loose bounds reproduce C^+ b; a tight upper bound is held and listed as active."""
    C, b = np.array([[1.0, 2.0, 3.0]]), np.array([1.0])
    free = solve_design(C, b, lower=-1.0, upper=1.0)
    np.testing.assert_allclose(free.alpha, np.linalg.pinv(C) @ b, atol=1e-12)
    held = solve_design(C, b, lower=0.0, upper=0.2)
    np.testing.assert_allclose(held.alpha, [0.08, 0.16, 0.2], atol=1e-12)
    assert held.active_upper == (2,) and held.method == 'bounded'


def test_infeasible_bounds_report_the_best_residual() -> None:
    """Bounds no alpha can meet raise DesignError with the bounded least-squares residual."""
    C, b = np.array([[1.0, 1.0]]), np.array([1.0])
    with pytest.raises(DesignError, match='within the bounds') as info:
        solve_design(C, b, lower=0.0, upper=0.3)
    assert info.value.residual == pytest.approx(0.4, abs=1e-9)
    np.testing.assert_allclose(info.value.alpha, [0.3, 0.3], atol=1e-9)


def test_singular_and_inconsistent_systems_report_the_residual() -> None:
    """Inconsistent systems raise DesignError with the residual and lstsq alpha.

    A singular but consistent one (a repeated row) is solved as the underdetermined system
    of its rank.
    """
    C = np.array([[1.0, 2.0], [2.0, 4.0]])
    dependent = solve_design(C, [1.0, 2.0])
    assert dependent.residual < 1e-12 and dependent.rank == 1 and dependent.nullspace_dim == 1
    np.testing.assert_allclose(dependent.alpha, np.linalg.pinv(C) @ [1.0, 2.0], atol=1e-12)
    with pytest.raises(DesignError, match='singular') as info:
        solve_design(C, [1.0, 0.0])
    assert info.value.residual == pytest.approx(np.linalg.norm(
        C @ np.linalg.lstsq(C, [1.0, 0.0], rcond=None)[0] - [1.0, 0.0]))
    tall = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    with pytest.raises(DesignError, match='inconsistent') as info:
        solve_design(tall, [1.0, 1.0, 3.0])
    lsq = np.linalg.lstsq(tall, [1.0, 1.0, 3.0], rcond=None)[0]
    np.testing.assert_allclose(info.value.alpha, lsq, atol=1e-12)
    assert info.value.residual == pytest.approx(np.linalg.norm(tall @ lsq - [1, 1, 3]))
    with pytest.raises(InvalidInput, match='no spare'):
        solve_design(np.eye(2), [1.0, 1.0], k=0.5)


def test_dependent_rows_with_bounds_solve_like_the_independent_ones() -> None:
    """A consistent C with a repeated (scaled) row gives the design of its other rows.

    The bounded design of its independent rows: the active set works on an equivalent full-rank
    system.
    """
    rng = np.random.default_rng(5)
    for _ in range(20):
        C, b = rng.normal(size=(2, 5)), 0.2 * rng.normal(size=2)
        tall, tall_b = np.vstack([C, 3.0 * C[0]]), np.append(b, 3.0 * b[0])
        lo, hi = -rng.uniform(0.1, 0.5, 5), rng.uniform(0.1, 0.5, 5)
        w, ref = rng.uniform(0.5, 2.0, 5), rng.normal(size=5)
        try:
            expected = solve_design(C, b, weights=w, reference=ref, lower=lo, upper=hi)
        except DesignError:
            with pytest.raises(DesignError):
                solve_design(tall, tall_b, weights=w, reference=ref, lower=lo, upper=hi)
            continue
        got = solve_design(tall, tall_b, weights=w, reference=ref, lower=lo, upper=hi)
        np.testing.assert_allclose(got.alpha, expected.alpha, atol=1e-10)
        assert got.rank == 2 and got.residual < 1e-9


def kkt_residuals(h, f, e, beta, lb, ub, x, active) -> tuple[float, float, float]:
    """Worst equality residual, bound violation and multiplier sign error of a solution.

    A fixed variable, ``lb == ub``, has a multiplier of either sign.
    """
    free = active == 0
    grad = h @ x + f
    mu = np.linalg.lstsq(e[:, free].T, -grad[free], rcond=None)[0] if e.size else np.zeros(0)
    lag = grad + e.T @ mu
    sign = np.where(active > 0, np.maximum(-lag, 0.0),
                    np.where(active < 0, np.maximum(lag, 0.0), 0.0))
    sign[lb == ub] = 0.0
    bounds = np.maximum(np.maximum(lb - x, x - ub), 0.0)
    return (float(np.abs(e @ x - beta).max(initial=0.0)), float(bounds.max()),
            float(max(np.abs(lag[free]).max(initial=0.0), sign.max())))


@pytest.mark.parametrize('seed', range(30))
def test_active_set_meets_the_kkt_conditions_with_infinite_and_equal_bounds(seed) -> None:
    """From an LP vertex, the active set ends at a KKT point.

    Equality, bounds and multiplier signs hold, with some bounds infinite and some variables fixed
    (lb == ub).
    """
    rng = np.random.default_rng(100 + seed)
    n, m = int(rng.integers(3, 9)), int(rng.integers(0, 3))
    a = rng.normal(size=(n, n))
    h, f = a @ a.T + 0.1 * np.eye(n), rng.normal(size=n)
    lb, ub = -rng.uniform(0.1, 1.0, n), rng.uniform(0.1, 1.0, n)
    lb[rng.random(n) < 0.3] = -np.inf
    ub[rng.random(n) < 0.3] = np.inf
    fixed = rng.random(n) < 0.2
    lb[fixed] = ub[fixed] = np.clip(0.1 * rng.normal(size=int(fixed.sum())), -0.1, 0.1)
    e = rng.normal(size=(m, n))
    inside = np.clip(rng.normal(size=n), np.maximum(lb, -1.0), np.minimum(ub, 1.0))
    beta = e @ inside                                      # feasible by construction
    start = feasible_point(e, beta, lb, ub)
    assert start is not None
    sol = active_set_qp(h, f, e, beta, lb, ub, start, max_iter=500)
    assert sol.converged
    equality, bounds, stationarity = kkt_residuals(h, f, e, beta, lb, ub, sol.x, sol.active)
    assert equality < 1e-10 and bounds == 0.0 and stationarity < 1e-8
    assert np.all(sol.x[fixed] == lb[fixed])


def test_active_set_without_equality_rows_is_the_box_qp() -> None:
    """With no equality rows and a warm working set it minimises over the box.

    It matches the enumeration of every active set on small problems.
    """
    rng = np.random.default_rng(8)
    for _ in range(20):
        n = 4
        a = rng.normal(size=(n, n))
        h, f = a @ a.T + 0.1 * np.eye(n), 2.0 * rng.normal(size=n)
        lb, ub = -rng.uniform(0.1, 0.5, n), rng.uniform(0.1, 0.5, n)
        x0 = np.clip(rng.normal(size=n), lb, ub)
        work = np.where(x0 <= lb, 1, np.where(x0 >= ub, -1, 0))
        sol = active_set_qp(h, f, np.zeros((0, n)), np.zeros(0), lb, ub, x0, work)
        truth = brute_force_bounded(h, f, np.zeros((0, n)), np.zeros(0), lb, ub)
        assert sol.converged
        np.testing.assert_allclose(sol.x, truth, atol=1e-10)
