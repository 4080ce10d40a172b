# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The parametric footstep QP equals the from-scratch exact solution.

Also reuses its factorisations while the held limits stay the same.
"""

import numpy as np
import pytest

from bipedplan_ros.core.qp import solve_box_qp
from bipedplan_ros.online.parametric import ParametricBoxQP


def random_problem(rng, k=7, n=10) -> tuple:
    a = rng.normal(size=(n, n))
    h = a @ a.T + 0.1 * np.eye(n)
    f = rng.normal(size=n)
    bmat = rng.normal(size=(k, 2, n)) * np.exp(-np.arange(k))[:, None, None]
    base = rng.normal(size=(k, 2))
    lb = -rng.uniform(0.1, 1.0, n)
    ub = rng.uniform(0.1, 1.0, n)
    return h, f, bmat, base, lb, ub


@pytest.mark.parametrize('seed', range(20))
def test_parametric_solutions_equal_the_exact_solver(seed) -> None:
    rng = np.random.default_rng(seed)
    h, f, bmat, base, lb, ub = random_problem(rng)
    qp = ParametricBoxQP(h, f, bmat, base, lb, ub, np.zeros(h.shape[0]))
    psi0 = rng.uniform(0.2, 1.0, bmat.shape[0])
    # A reachable capture point, then small changes of weights and state (replanning).
    x_u = psi0 @ base + (psi0 @ bmat.reshape(len(psi0), -1)).reshape(2, -1) @ (
        0.3 * np.clip(rng.normal(size=h.shape[0]), lb, ub))
    feasible = 0
    for step in range(40):
        psi = psi0 * np.exp(0.01 * step)
        target = x_u + 0.002 * step * np.array([1.0, -0.5])
        sol, e, beta = qp.solve(psi, target)
        e_ref = np.tensordot(psi, bmat, axes=1)
        beta_ref = target - psi @ base
        np.testing.assert_allclose(e, e_ref, rtol=0, atol=1e-14)
        np.testing.assert_allclose(beta, beta_ref, rtol=0, atol=1e-14)
        ref = solve_box_qp(h, f, e_ref, beta_ref, lb, ub, np.zeros(h.shape[0]))
        assert sol.feasible == ref.feasible
        if ref.feasible:
            feasible += 1
            np.testing.assert_allclose(sol.a, ref.a, rtol=0, atol=1e-8)
            assert np.abs(e_ref @ sol.a - beta_ref).max() <= 1e-9
            assert np.all(sol.a >= lb) and np.all(sol.a <= ub)
    assert feasible >= 5 and qp.fast_solves >= feasible // 2


def test_unreachable_capture_points_fall_back_to_the_closest_plan() -> None:
    rng = np.random.default_rng(7)
    h, f, bmat, base, lb, ub = random_problem(rng)
    qp = ParametricBoxQP(h, f, bmat, base, lb, ub)
    psi = np.ones(bmat.shape[0])
    sol, e, beta = qp.solve(psi, np.array([1e3, -1e3]))
    ref = solve_box_qp(h, f, e, beta, lb, ub)
    assert not sol.feasible and not ref.feasible
    np.testing.assert_allclose(sol.a, ref.a, atol=1e-9)
    assert qp.active is None
