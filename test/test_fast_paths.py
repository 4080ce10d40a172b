# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The replan's shortcuts give what the plain computations give.

A replan reuses the horizon's QP between touchdowns, re-solves it parametrically, and does
its small arithmetic on floats. These tests run the same closed loops with every cache
dropped before each replan and compare, and compare each float routine with numpy.
"""

import math

import numpy as np
import pytest

from bipedplan_ros import Planner, PlannerParams
from bipedplan_ros.exceptions import InvalidInput
from bipedplan_ros.fast.unit import UnitTransition
from bipedplan_ros.online.solution import margin as plan_margin
from bipedplan_ros.online.state import checked_state as _check_input


def lockstep(params, goal, pushes, duration, period=0.005, prepare=None):
    """Drive one robot with a reusing planner and compare every plan with a fresh one.

    The planner reuses what did not change; the other reuses nothing (``reuse=False``: every
    horizon built and solved from scratch). ``prepare``: the first prepares touchdowns that close
    after each replan.
    """
    hot, cold = Planner(params), Planner(params, reuse=False)
    x, v, t = np.zeros(2), np.zeros(2), 0.0
    for planner in (hot, cold):
        planner.replan(t, x, v)
        planner.set_goal(*goal)
    pending = sorted(pushes)
    worst = worst_time = 0.0
    samples = np.linspace(0.0, 2.0, 41)
    walking = 0
    for _ in range(int(round(duration / period))):
        while pending and pending[0][0] <= t + 1e-12:
            v = v + np.asarray(pending.pop(0)[1], float)
        a, b = hot.replan(t, x, v), cold.replan(t, x, v)
        walking += b.walking
        if prepare is not None:
            hot.prepare(prepare)
        assert a.capturable == b.capturable
        assert len(a.footsteps) == len(b.footsteps)
        worst_time = max(worst_time, float(np.abs(a.transition_times
                                                  - b.transition_times).max(initial=0.0)))
        # (The ZMP is compared by its values: with the step basis it jumps at touchdowns,
        # which may differ by rounding.)
        ea, eb = a.evaluate(t + samples), b.evaluate(t + samples)
        for key in ('com', 'com_velocity', 'dcm'):
            worst = max(worst, float(np.abs(ea[key] - eb[key]).max()))
        worst = max(worst, float(np.abs(a.zmp_values - b.zmp_values).max()))
        for fa, fb in zip(a.footsteps, b.footsteps):
            worst = max(worst, float(np.abs(fa.position - fb.position).max()))
            worst_time = max(worst_time, abs(fa.touchdown_time - fb.touchdown_time))
            assert fa.side == fb.side and fa.yaw == pytest.approx(fb.yaw, abs=1e-12)
        x, v = a.propagate(t, x, v, t + period)
        t += period
    print(f'largest difference: {worst:.3g} m, touchdown times {worst_time:.3g} s')
    assert worst_time < 1e-9
    # The comparison is not vacuous: the cold planner (the public switch) built a horizon
    # and solved it from scratch at every walking replan, prepared and reused nothing;
    # the hot one solved mostly from the held limits, on horizons kept between touchdowns.
    assert not cold.reuse and hot.reuse
    assert cold.stats.fast_solves == 0 and cold.stats.prepared_used == 0
    assert cold.stats.exact_solves >= walking > 0
    assert cold.stats.horizons_built >= walking
    assert hot.stats.fast_solves > hot.stats.exact_solves
    assert hot.stats.horizons_built < cold.stats.horizons_built
    return worst, hot


@pytest.mark.parametrize('basis', ['cubic', 'step'])
def test_cached_horizon_plans_equal_cold_plans(basis):
    """A reusing planner plans what Planner(reuse=False) plans, which made no fast solve.

    Through two pushes and the timing adaptation: to 1e-6 m, touchdowns to 1e-9 s.
    """
    params = PlannerParams(zmp_basis=basis)
    worst, hot = lockstep(params, (1.5, 0.3, 0.3),
                          [(1.3, (0.3, 0.1)), (2.6, (-0.2, -0.25))], duration=6.0)
    assert worst < 1e-6


@pytest.mark.parametrize('basis', ['cubic', 'step'])
def test_prepared_touchdowns_plan_like_cold_plans(basis):
    """Planner.prepare between replans changes no plan and is used at touchdowns.

    The touchdown's horizon is built ahead, in idle time; no plan changes, through pushes and
    timing adaptation.
    """
    params = PlannerParams(zmp_basis=basis)
    worst, hot = lockstep(params, (1.5, 0.3, 0.3),
                          [(1.3, (0.3, 0.1)), (2.6, (-0.2, -0.25))], duration=6.0,
                          prepare=0.006)
    assert worst < 1e-6
    assert hot.prepared_used >= 5
    # Prepared on every replan (a wide window): only the last before each touchdown is
    # still exact when the touchdown comes, the others are dropped; the same plans.
    worst, early = lockstep(params, (1.0, 0.0, 0.0), [], duration=3.0, prepare=0.1)
    assert worst < 1e-6


def test_most_replans_take_the_parametric_path():
    """Undisturbed, every replan after the walk's first solves from the held limits.

    Touchdowns included (the limits held before a touchdown carry over to its horizon).
    """
    worst, hot = lockstep(PlannerParams(), (20.0, 0.0, 0.0), [], duration=2.0)
    assert worst < 1e-6
    assert hot.stats.horizons_built >= 5
    assert hot.stats.exact_solves <= 3
    assert hot.stats.fast_solves >= 400 - 3


def test_compiled_boundedness_weights_equal_numpy():
    """psi from the kernel equals the differences of the numpy x_u* (psi sums to 1)."""
    for window in (0.0, 0.05, 0.1, 0.37):
        unit = UnitTransition(window, 3.3)
        s = np.concatenate([np.linspace(-4.0, 2.0, 3001), [0.0, window, window - 1e-13]])
        times = np.sort(-s)                     # t = 0: relative times -times = s
        psi = unit.boundedness_weights(0.0, times)
        x = np.concatenate([[1.0], unit.x_u_star(-times), [0.0]])
        np.testing.assert_allclose(psi, x[:-1] - x[1:], rtol=0, atol=1e-12)
        assert abs(psi.sum() - 1.0) < 1e-12


def test_compiled_factorisation_equals_numpy():
    """fast.qp.factor_limits equals the KKT algebra written with numpy's inverse.

    What ParametricBoxQP.factor returns, for random problems and sets of held limits.
    """
    from bipedplan_ros.fast.qp import factor_limits_reference
    from bipedplan_ros.online.parametric import ParametricBoxQP

    rng = np.random.default_rng(11)
    for _ in range(100):
        n, k = int(rng.integers(2, 16)), int(rng.integers(1, 10))
        a = rng.normal(size=(n + 3, n))
        h, f = a.T @ a + 0.1 * np.eye(n), rng.normal(size=n)
        bmat, base = rng.normal(size=(k, 2, n)), rng.normal(size=(k, 2))
        lb, ub = -rng.uniform(0.1, 1, n), rng.uniform(0.1, 1, n)
        active = rng.choice([-1, 0, 0, 1], size=n)
        qp = ParametricBoxQP(h, f, bmat, base, lb, ub)
        fac = qp.factor(active)
        want = factor_limits_reference(h, f, bmat, base, lb, ub, active)
        if want is None:
            assert fac is None
            continue
        np.testing.assert_allclose(fac[0], want[0], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(fac[1], want[1], rtol=1e-9, atol=1e-9)
        assert (fac[2] == active).all() and fac[2] is not active


def test_held_limits_solve_is_the_kkt_minimiser():
    """ParametricBoxQP.held_solution (compiled) equals the KKT system solved by numpy.

    Also where it accepts a solution the exact solver finds the same minimiser.
    """
    from bipedplan_ros.fast.qp import parametric_solve_reference
    from bipedplan_ros.core.qp import solve_box_qp
    from bipedplan_ros.online.parametric import ParametricBoxQP

    rng = np.random.default_rng(17)
    accepted = 0
    for _ in range(300):
        n, k = int(rng.integers(3, 12)), int(rng.integers(2, 8))
        a = rng.normal(size=(n + 3, n))
        h, f = a.T @ a + 0.1 * np.eye(n), rng.normal(size=n)
        bmat, base = rng.normal(size=(k, 2, n)), rng.normal(size=(k, 2))
        lb, ub = -rng.uniform(0.5, 2, n), rng.uniform(0.5, 2, n)
        psi, x_u = rng.dirichlet(np.ones(k)), rng.normal(size=2)
        qp = ParametricBoxQP(h, f, bmat, base, lb, ub)
        e_mat, beta = qp.matrices(psi, x_u)
        exact = solve_box_qp(h, f, e_mat, beta, lb, ub)
        if not exact.feasible:
            continue
        fac = qp.factor(np.asarray(exact.active, dtype=np.int64))
        if fac is None:
            continue
        got = qp.held_solution(fac, psi, x_u)
        assert got is not None, "the exact minimiser's own limits are accepted"
        accepted += 1
        want = parametric_solve_reference(h, f, bmat, base, lb, ub, exact.active, psi, x_u)
        np.testing.assert_allclose(got[0].a, want, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(got[0].a, exact.a, rtol=1e-6, atol=1e-8)
        wrong = -np.asarray(exact.active) if np.any(exact.active) else None
        if wrong is not None and (fac := qp.factor(wrong.astype(np.int64))) is not None:
            other = qp.held_solution(fac, psi, x_u)
            assert other is None or np.allclose(other[0].a, exact.a, atol=1e-8)
    assert accepted > 100


def random_horizon_fields(rng: np.random.Generator, n_free: int, n_e: int) -> list:
    """HorizonInput's fields before its numbers and flags, drawn from ``rng`` (in this order)."""
    slot = np.full(n_e, -1, dtype=np.int64)
    slot[n_e - n_free:] = np.arange(n_free)
    return [rng.uniform(-3, 3, n_free), rng.normal(size=(n_free, 2)),
            rng.choice([-1.0, 1.0], n_free), rng.uniform(1, 1000, n_free),
            rng.normal(size=(n_e, 2)), slot, rng.normal(size=2), rng.normal(size=2),
            rng.normal(size=(2, 2)), rng.uniform(0, 1, 2), rng.normal(size=2),
            rng.normal(size=(2, 2)), rng.uniform(0, 1, 2)]


def test_compiled_horizon_qp_equals_numpy():
    """fast.horizon.horizon_qp (the QP of a new horizon) equals the numpy assembly.

    For random horizons with and without the free prep move and the walk's end.
    """
    from bipedplan_ros.fast.horizon import (HorizonInput, HorizonOutput, horizon_qp,
                                            horizon_qp_reference)

    rng = np.random.default_rng(5)
    for trial in range(200):
        n_fixed, n_free = int(rng.integers(0, 3)), int(rng.integers(0, 7))
        n_e = max(n_fixed + n_free, 1)
        prep_free, walk_end = bool(trial % 2), bool(trial % 3 == 0)
        given = HorizonInput(*random_horizon_fields(rng, n_free, n_e),
                             np.array([0.4, 0.1, 0.4, 1e5, 30.0]), int(prep_free), int(walk_end))
        nv = 2 * n_free + 2 + (2 if prep_free else 0)
        out = HorizonOutput(*(np.full(a.shape, np.nan) for a in
                              HorizonOutput.empty(nv, n_e, n_free)))
        horizon_qp(given, out)
        for name, got, want in zip(HorizonOutput._fields, out, horizon_qp_reference(given)):
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9, err_msg=name)


def test_margin_is_the_zonotopes_reach_beyond_the_capture_point():
    """The margin is how far the zonotope of E reaches past beta, by a linear program.

    The zonotope {E a : lb <= a <= ub}, along the direction from its centre to beta (scipy
    linprog); when not feasible, the residual's length, negative.
    """
    from scipy.optimize import linprog

    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(2, 16))
        e_mat = rng.normal(size=(2, n))
        lb, ub = -rng.uniform(0, 1, n), rng.uniform(0, 1, n)
        beta = rng.normal(size=2)
        d = beta - e_mat @ (0.5 * (lb + ub))
        d /= np.linalg.norm(d)
        reach = -linprog(-(e_mat.T @ d), bounds=list(zip(lb, ub)), method='highs').fun
        got = plan_margin(e_mat, lb, ub, beta, True, np.zeros(2))
        assert got == pytest.approx(max(reach - d @ beta, 0.0), abs=1e-9)
    assert plan_margin(e_mat, lb, ub, beta, False, np.array([0.3, 0.4])) == pytest.approx(-0.5)


def test_state_check_fast_path_equals_the_careful_one():
    """The compiled state check accepts, converts and refuses what the careful one does.

    Bad positions, velocities and times: InvalidInput.
    """
    for value in ([1.0, 2.0], (1, 2), np.array([1.0, 2.0]), np.array([[1.0], [2.0]])):
        t, pos, vel, x_u = _check_input(0.5, value, value, 2.0)
        assert t == 0.5 and pos.tolist() == [1.0, 2.0] and vel.tolist() == [1.0, 2.0]
        assert pos.dtype == float and pos.shape == (2,)
        assert x_u.tolist() == [1.5, 3.0]
    for bad in ([1.0, math.nan], [1.0], 'ab', [1.0, 2.0, 3.0], [2e5, 0.0], [-math.inf, 0.0]):
        with pytest.raises(InvalidInput):
            _check_input(0.0, bad, [0.0, 0.0], 3.0)
        if bad != 'ab':        # the compiled check of float64 arrays refuses them too
            with pytest.raises(InvalidInput):
                _check_input(0.0, np.array(bad), np.zeros(2), 3.0)
            with pytest.raises(InvalidInput):
                _check_input(0.0, np.zeros(2), np.array(bad) * 1e3, 3.0)
    for bad_time in ('abc', None, math.nan, math.inf):
        with pytest.raises(InvalidInput):
            _check_input(bad_time, np.zeros(2), np.zeros(2), 3.0)
    strided = np.array([1.0, 9.0, 2.0, 9.0])[::2]
    assert _check_input(0.5, strided, strided, 2.0)[1].tolist() == [1.0, 2.0]
    with pytest.raises(InvalidInput):
        _check_input(0.0, [0.0, 0.0], [0.0, 2e3], 3.0)
    with pytest.raises(InvalidInput):
        _check_input(math.inf, [0.0, 0.0], [0.0, 0.0], 3.0)


def test_plan_summary_and_footstep_arrays_are_what_the_plan_says():
    """Margin and message are made on first read; the footstep arrays list the footsteps."""
    import dataclasses

    planner = Planner()
    planner.replan(0.0, [0.0, 0.0], [0.0, 0.0])
    planner.set_goal(3.0, 0.0, 0.0)
    plan = planner.replan(0.0, [0.0, 0.0], [0.0, 0.0])
    for k in range(60):
        t = plan.t0 + 0.01
        x, v = plan.propagate(plan.t0, plan.position, plan.velocity, t)
        plan = planner.replan(t, x, v + [0.002 * (-1) ** k, 0.0])   # a little noise
    assert plan.message.startswith('step lengths (')
    assert plan.message.count('(') == len(plan.step_lengths)
    assert 0.0 < plan.margin < 10.0
    xy, yaw, times = plan.footstep_arrays()
    assert xy.shape == (len(plan.footsteps), 2) and len(plan.footsteps) > 6
    np.testing.assert_array_equal(xy, [s.position for s in plan.footsteps])
    np.testing.assert_array_equal(yaw, [s.yaw for s in plan.footsteps])
    np.testing.assert_array_equal(times, [s.touchdown_time for s in plan.footsteps])
    # A copy keeps the numbers; given ones are kept as given.
    copy = dataclasses.replace(plan, capturable=False, message='capture point out')
    assert copy.message == 'capture point out' and copy.margin == plan.margin
    assert dataclasses.replace(plan, margin=-1.0).margin == -1.0


def test_bisection_finds_the_boundary_from_either_side():
    """The timing's and the benchmark's bisections find a known boundary from either side."""
    from bipedplan_ros.tools.bench.cli import bisect, scan_then_bisect
    from bipedplan_ros.online.timing import bisect_boundary

    assert bisect_boundary(lambda s: s <= 0.3, 0.0, 1.0, 40) == pytest.approx(0.3, abs=1e-9)
    # Largest feasible scale below 1 (the touchdown time): good end at the small side.
    assert bisect_boundary(lambda s: s <= 0.6, 0.2, 1.0, 40) == pytest.approx(0.6, abs=1e-9)
    assert bisect_boundary(lambda s: s >= 0.7, 1.0, 0.2, 40) == pytest.approx(0.7, abs=1e-9)
    assert bisect(lambda dv: dv < 1.234, 0.5, 30) == pytest.approx(1.234, abs=1e-6)
    assert scan_then_bisect(lambda dv: dv < 0.8, 2.0, 10, 30) == pytest.approx(0.8, abs=1e-6)


# ------------------------------------------------------------------ compiled kernels
_WALK = """
import json, sys
import numpy as np
from bipedplan_ros import Planner, PlannerParams, fast
planner = Planner(PlannerParams(zmp_basis=sys.argv[1]))
x, v, t = np.zeros(2), np.zeros(2), 0.0
planner.replan(t, x, v)
planner.set_goal(1.0, 0.3, 0.4)
rows = []
for i in range(300):
    if i == 150:
        v = v + [0.2, -0.15]
    plan = planner.replan(t, x, v)
    if i % 30 == 0:
        out = plan.evaluate(t + np.linspace(0.0, 2.0, 21))
        rows.append([out[k].tolist() for k in ('zmp', 'com', 'com_velocity', 'dcm')])
    x, v = plan.propagate(t, x, v, t + 0.005)
    x, v, t = np.array(x), np.array(v), t + 0.005
print(json.dumps({'compiled': fast.COMPILED, 'rows': rows}))
"""


def test_kernels_are_compiled_with_fixed_signatures():
    """The test run uses the compiled kernels, one signature each: nothing compiles later."""
    import numba

    from bipedplan_ros import fast

    assert fast.COMPILED
    assert len(fast.KERNELS) == 31
    for name in fast.KERNELS:
        function = getattr(fast, name)
        assert isinstance(function, numba.core.registry.CPUDispatcher), name
        assert len(function.signatures) == 1, (name, function.signatures)
    with pytest.raises(TypeError):            # a strided view is refused, not compiled
        fast.affine_rows(np.zeros((3, 4))[:, ::2], np.zeros((3, 2, 1)), np.zeros(1),
                         np.zeros((3, 2)))


@pytest.mark.parametrize('basis', ['cubic', 'step'])
def test_plain_python_kernels_plan_the_same(basis):
    """With NUMBA_DISABLE_JIT=1 (what runs without numba) a pushed walk plans the same."""
    import json
    import os
    import subprocess
    import sys

    def run(disable: str) -> dict:
        env = dict(os.environ, NUMBA_DISABLE_JIT=disable)
        done = subprocess.run([sys.executable, '-c', _WALK, basis], env=env, check=True,
                              capture_output=True, text=True, timeout=300)
        return json.loads(done.stdout)

    compiled, plain = run('0'), run('1')
    assert compiled['compiled'] and not plain['compiled']
    np.testing.assert_allclose(np.array(plain['rows']), np.array(compiled['rows']),
                               rtol=0, atol=1e-9)


def test_one_call_replan_equals_its_steps():
    """fast.replan.replan_step gives what its steps give one by one.

    The weights, the held-limits solve, the affine rows and the piece tables.
    """
    from bipedplan_ros import fast
    from bipedplan_ros.fast.qp import parametric_solve
    from bipedplan_ros.core.qp import FEASIBILITY_TOL
    from bipedplan_ros.online.parametric import ParametricBoxQP

    rng = np.random.default_rng(23)
    checked = 0
    for trial in range(200):
        unit = UnitTransition(0.1 * (trial % 2), rng.uniform(2.0, 6.0))
        k, n = int(rng.integers(2, 7)), int(rng.integers(3, 10))
        times = np.sort(rng.uniform(0.0, 3.0, k)) + np.arange(k) * 0.2
        a = rng.normal(size=(n + 3, n))
        h, f = a.T @ a + 0.1 * np.eye(n), rng.normal(size=n)
        bmat, base = rng.normal(size=(k + 1, 2, n)), rng.normal(size=(k + 1, 2))
        qp = ParametricBoxQP(h, f, bmat, base, -np.ones(n), np.ones(n))
        t, pos, vel = float(rng.uniform(-0.5, 1.0)), rng.normal(size=2), rng.normal(size=2)
        x_u = pos + vel / unit.w
        sol, _, _ = qp.exact(unit.boundedness_weights(t, times), x_u)
        if not sol.feasible or qp.factor(qp.active) is None:
            continue
        q, vec = qp.factor(qp.active)[:2]
        layout = fast.scratch_layout(k, n, unit.d > 0.0)
        rows_base, rows_map = rng.normal(size=(k + 3, 2)), bmat.copy()
        rows_base[:k + 1] = base
        scratch, rows = np.empty(layout[5]), np.empty((k + 3, 2))
        sources = np.empty((2, 4, layout[4] - layout[3] + 1))
        status = fast.replan_step(t, (pos, vel, x_u), (times, unit.consts, rows_base, rows_map),
                                  (q, vec, qp.limits, n, FEASIBILITY_TOL),
                                  (scratch, rows, sources))
        assert status == fast.Status.OK
        psi = unit.boundedness_weights(t, times)
        np.testing.assert_allclose(scratch[:k + 1], psi, atol=1e-15)
        a_one, e_one, out_one = np.empty(n), np.empty(2 * n), np.empty(4)
        assert parametric_solve(psi, q, vec, n, qp.limits, x_u, FEASIBILITY_TOL, a_one, e_one,
                                out_one) == fast.Status.OK
        np.testing.assert_array_equal(scratch[layout[0]:layout[1]], a_one)
        want_rows = np.empty_like(rows)
        fast.affine_rows(rows_base, rows_map, a_one, want_rows)
        np.testing.assert_array_equal(rows, want_rows)
        pm = unit.pieces
        breaks, starts, want_sources = pm.buffers(k)
        assert fast.piece_tables(times, want_rows, t, t, pos, vel, unit.consts, breaks, starts,
                                 want_sources) == fast.Status.OK
        np.testing.assert_array_equal(sources, want_sources)
        checked += 1
    assert checked > 50


def _box_problem(rng, n):
    """A random strictly convex QP on a box and two equality rows that may be out of reach."""
    g = rng.normal(size=(n, n))
    h = g @ g.T + 0.1 * np.eye(n)
    f = rng.normal(size=n)
    lb = -rng.uniform(0.05, 0.5, n)
    ub = rng.uniform(0.05, 0.5, n)
    e = rng.normal(size=(2, n)) * np.logspace(0, -3, n)
    beta = rng.normal(scale=0.3, size=2)
    return h, f, e, beta, lb, ub


def test_compiled_reachable_set_test_equals_numpy():
    """fast.closest.zonotope_interval is core.qp.zonotope_scale_interval, empty sets included."""
    from bipedplan_ros.core.qp import zonotope_scale_interval
    from bipedplan_ros.fast.closest import zonotope_interval

    rng = np.random.default_rng(41)
    empty = 0
    for trial in range(300):
        h, f, e, beta, lb, ub = _box_problem(rng, int(rng.integers(1, 14)))
        if trial % 7 == 0:
            e[:, 0] = 0.0                           # a variable that reaches nothing
        if trial % 11 == 0:
            lb[-1] = ub[-1]                         # a flat generator
        offset = rng.normal(scale=0.05, size=2)
        lo, hi = zonotope_interval(np.ascontiguousarray(e), lb, ub, beta, offset)
        ref = zonotope_scale_interval(e, lb, ub, beta, offset)
        empty += ref[0] > ref[1]
        assert (lo > hi) == (ref[0] > ref[1])
        if ref[0] <= ref[1]:
            np.testing.assert_allclose([lo, hi], ref, rtol=1e-12, atol=1e-12)
    assert 20 < empty < 280                       # both cases met
    assert zonotope_interval(np.zeros((2, 3)), -np.ones(3), np.ones(3), np.zeros(2),
                             np.zeros(2)) == (-math.inf, math.inf)
    assert zonotope_interval(np.zeros((2, 3)), -np.ones(3), np.ones(3), np.zeros(2),
                             np.ones(2)) == (1.0, 0.0)


def test_compiled_active_set_equals_numpy():
    """fast.closest.active_set finds core.qp.active_set_qp's minimiser and limits.

    Without equality rows on penalised problems as solve_box_qp makes them, and with the two
    boundedness rows from a point on them; from cold and warm working sets. The result is the
    QP's KKT point (checked directly), with the same held limits.
    """
    from bipedplan_ros.core.qp import active_set_qp, feasible_point, PENALTY
    from bipedplan_ros.fast.closest import active_set

    rng = np.random.default_rng(43)
    held_some = rows_checked = 0
    for trial in range(300):
        n = int(rng.integers(3, 14))
        h, f, e, beta, lb, ub = _box_problem(rng, n)
        with_rows = trial % 3 == 2
        if with_rows:
            beta = e @ rng.uniform(lb, ub)            # reachable: a point of the box meets it
            x0 = feasible_point(e, beta, lb, ub)
            q, c, rows, rhs, work0 = h, f, e, beta, np.zeros(n, dtype=np.int64)
        else:
            weight = PENALTY if trial % 2 else 1.0
            q, c = h + weight * (e.T @ e), f - weight * (e.T @ beta)
            rows, rhs = np.zeros((0, n)), np.zeros(0)
            x0 = np.clip(rng.normal(scale=0.3, size=n), lb, ub)
            work0 = (rng.integers(-1, 2, n) if trial % 3 == 0
                     else np.zeros(n, dtype=np.int64))
        ref = active_set_qp(q, c, rows, rhs, lb, ub, x0.copy(), work0)
        x, work = x0.copy(), work0.astype(np.int64)
        iterations = active_set(q, c, np.ascontiguousarray(rows), rhs, lb, ub, x, work, 60)
        if iterations == 0:                            # left to numpy's solver
            continue
        assert (iterations > 0) == ref.converged
        if iterations < 0:
            continue
        np.testing.assert_allclose(x, ref.x, rtol=1e-7, atol=1e-9)
        np.testing.assert_array_equal(work, ref.active)
        assert np.all(x >= lb) and np.all(x <= ub)
        grad = q @ x + c                              # KKT, independently
        free = work == 0
        if with_rows:
            assert np.abs(rows @ x - rhs).max() < 1e-9
            mu = np.linalg.lstsq(rows[:, free].T, -grad[free], rcond=None)[0]
            grad = grad + rows.T @ mu
            rows_checked += 1
        scale = 1e-6 * (1.0 + np.abs(q @ x + c).max())
        assert np.all(np.abs(grad[free]) <= scale)
        assert np.all(grad[(work > 0) & (lb < ub)] >= -scale)
        assert np.all(grad[(work < 0) & (lb < ub)] <= scale)
        held_some += bool((work != 0).any())
    assert held_some > 80 and rows_checked > 60, (held_some, rows_checked)


def random_box_qp(rng: np.random.Generator, k: int, n: int) -> tuple:
    """(H, B, base, lb, ub) of a random ParametricBoxQP: k transitions, n variables."""
    g = rng.normal(size=(n, n))
    h = g @ g.T + 0.1 * np.eye(n)
    bmat = rng.normal(size=(k, 2, n)) * 0.5
    base = rng.normal(scale=0.1, size=(k, 2))
    return h, bmat, base, -0.2 * np.ones(n), 0.2 * np.ones(n)


def test_not_capturable_plans_are_the_penalised_minimisers():
    """ParametricBoxQP.exact on an out-of-reach capture point is solve_box_qp's closest plan.

    The compiled path, cold and then warm from the last such plan's limits, to 1e-9 m.
    """
    from bipedplan_ros.core.qp import solve_box_qp
    from bipedplan_ros.online.parametric import ParametricBoxQP

    rng = np.random.default_rng(47)
    checked = 0
    for _ in range(40):
        k, n = 4, 8
        h, bmat, base, lb, ub = random_box_qp(rng, k, n)
        qp = ParametricBoxQP(h, np.zeros(n), bmat, base, lb, ub)
        psi = np.abs(rng.normal(size=k))
        for x_u in (np.array([3.0, -2.0]), np.array([3.01, -2.02])):
            sol, e, beta = qp.exact(psi, x_u)
            ref = solve_box_qp(h, np.zeros(n), e, beta, lb, ub)
            assert not sol.feasible and not ref.feasible
            np.testing.assert_allclose(sol.a, ref.a, atol=1e-9)
            checked += 1
        assert qp.closest is not None and qp.active is None
    assert checked == 80


def test_compiled_tail_projection_equals_numpy():
    """fast.tail.project_tail equals the step-by-step numpy projection.

    Keeps reachable footholds where they are and puts every step within the limits.
    """
    from bipedplan_ros.fast.tail import (project_tail, project_tail_reference, reachable_from,
                                         tail_frames)

    rng = np.random.default_rng(29)
    limits = np.array([0.4, 0.1, 0.4])
    for trial in range(200):
        n = int(rng.integers(1, 30))
        nominal = np.cumsum(rng.normal(0.0, 0.4 if trial % 2 else 0.05, (n, 2)), axis=0)
        yaws = rng.uniform(-1.0, 1.0, n)
        signs = np.where(np.arange(n) % 2 == 0, 1.0, -1.0) * rng.choice([-1.0, 1.0])
        prev = rng.normal(0.0, 0.3, 2)
        out = np.empty((n, 2))
        frames = tail_frames(yaws, signs)
        project_tail(prev, nominal, frames, limits, reachable_from(nominal, frames, limits), out)
        np.testing.assert_allclose(out, project_tail_reference(prev, nominal, yaws, signs,
                                                               limits), atol=1e-12)
        last = prev
        for j in range(n):
            c, s = math.cos(yaws[j]), math.sin(yaws[j])
            d = out[j] - last
            assert abs(c * d[0] + s * d[1]) <= limits[0] + 1e-12
            assert limits[1] - 1e-12 <= (c * d[1] - s * d[0]) * signs[j] <= limits[2] + 1e-12
            last = out[j]
    walk = np.array([[0.2, 0.1], [0.4, -0.1], [0.6, 0.1]])
    out = np.empty((3, 2))
    frames = tail_frames(np.zeros(3), [1.0, -1.0, 1.0])
    assert reachable_from(walk, frames, limits) == 1
    project_tail(np.array([0.0, -0.1]), walk, frames, limits, 1, out)
    np.testing.assert_allclose(out, walk, atol=1e-15)
    # A walk on which the robot stands, with a step out of reach later: the copy of the rest
    # of the walk must not start before it.
    x = 0.2 * np.arange(1, 9)
    x[5:] += 1.0                                    # step 5 asks for 1.2 m
    jump = np.stack([x, 0.1 * np.where(np.arange(8) % 2 == 0, 1.0, -1.0)], axis=1)
    signs = np.where(np.arange(8) % 2 == 0, 1.0, -1.0)
    frames = tail_frames(np.zeros(8), signs)
    settled = reachable_from(jump, frames, limits)
    assert settled == 6
    out = np.empty((8, 2))
    project_tail(np.array([0.0, -0.1]), jump, frames, limits, settled, out)
    reference = project_tail_reference(np.array([0.0, -0.1]), jump, np.zeros(8), signs, limits)
    np.testing.assert_allclose(out, reference, atol=1e-12)
    assert out[5, 0] == pytest.approx(jump[4, 0] + limits[0])


def test_compiled_foot_poses_equal_numpy():
    """fast.feet.foot_poses equals its numpy reference on random schedules and times."""
    from bipedplan_ros.fast.feet import BUMP, QUINTIC, foot_poses, foot_poses_reference

    rng = np.random.default_rng(31)
    for _ in range(100):
        k = int(rng.integers(0, 5))
        land = np.cumsum(rng.uniform(0.3, 0.8, k))
        lift = land - rng.uniform(0.05, 0.3, k)
        start, end = rng.normal(size=3), rng.normal(size=(k, 3))
        t = np.concatenate([rng.uniform(-0.5, 4.0, 60), lift, land])
        out, support = np.empty((len(t), 4)), np.empty(len(t))
        foot_poses(t, start, lift, land, end, QUINTIC, 0.07, BUMP, support, out, np.empty(3))
        want, want_support = foot_poses_reference(t, start, lift, land, end, 0.07)
        np.testing.assert_allclose(out, want, atol=1e-12)
        np.testing.assert_array_equal(support > 0.5, want_support)


def test_active_set_steps_on_compiled_factorisations_find_the_minimisers_limits():
    """ParametricBoxQP.settle, from the limits held for one state.

    Finds those the exact solver's minimiser holds for a nearby state (a noisy one) when it returns
    any, and most of the time it does.
    """
    from bipedplan_ros.core.qp import solve_box_qp
    from bipedplan_ros.online.parametric import ParametricBoxQP

    rng = np.random.default_rng(37)
    found = tried = 0
    for _ in range(300):
        n, k = int(rng.integers(4, 12)), int(rng.integers(2, 8))
        a = rng.normal(size=(n + 3, n))
        h, f = a.T @ a + 0.1 * np.eye(n), rng.normal(size=n)
        bmat, base = rng.normal(size=(k, 2, n)), rng.normal(size=(k, 2))
        qp = ParametricBoxQP(h, f, bmat, base, -rng.uniform(0.2, 1, n), rng.uniform(0.2, 1, n))
        psi, x_u = rng.dirichlet(np.ones(k)), rng.normal(size=2)
        first, _, _ = qp.exact(psi, x_u)
        if not first.feasible:
            continue
        x_near = x_u + rng.normal(0.0, 0.05, 2)
        e_mat, beta = qp.matrices(psi, x_near)
        want = solve_box_qp(h, f, e_mat, beta, qp.lb, qp.ub)
        if not want.feasible:
            continue
        tried += 1
        got = qp.settle(psi, x_near)
        if got is None:
            continue
        found += 1
        fac = qp.factor(got)
        sol = qp.held_solution(fac, psi, x_near)
        assert sol is not None, 'the limits it settles on give the minimiser'
        np.testing.assert_allclose(sol[0].a, want.a, rtol=1e-6, atol=1e-8)
    assert tried > 100 and found > 0.8 * tried, (found, tried)


def random_boundedness_problem(rng: np.random.Generator) -> tuple:
    """A random ParametricBoxQP, weights and capture point: ``(qp, psi, x_u, bounded)``.

    ``bounded``: some point within the bounds meets the equality (numpy's E, beta and the
    zonotope test).
    """
    from bipedplan_ros.fast.qp import zonotope_interval
    from bipedplan_ros.online.parametric import ParametricBoxQP

    k, n = int(rng.integers(2, 10)), int(rng.choice([4, 6, 8, 10]))
    h, bmat, base, lb, ub = random_box_qp(rng, k, n)
    f = rng.normal(scale=0.1, size=n)
    qp = ParametricBoxQP(h, f, bmat, base, lb, ub)
    psi, x_u = np.abs(rng.normal(size=k)), rng.normal(scale=1.0, size=2)
    e, beta = qp.matrices(psi, x_u)
    lo, hi = zonotope_interval(np.ascontiguousarray(e), lb, ub, beta, np.zeros(2))
    return qp, psi, x_u, bool(lo <= 1.0 <= hi)


def test_settle_stops_at_once_where_no_plan_is_bounded():
    """settle_limits answers NOT_BOUNDED, before any step, exactly where the zonotope test does.

    (A bounded state that turns unbounded, a push or a noisy state at the support's edge: its
    active-set steps could only fail, after all of them.) Elsewhere it settles as before.
    """
    from bipedplan_ros.fast.qp import settle_limits
    from bipedplan_ros.fast.status import NOT_BOUNDED, OK

    rng = np.random.default_rng(53)
    outcomes = {True: 0, False: 0}
    for _ in range(400):
        qp, psi, x_u, bounded = random_boundedness_problem(rng)
        start = rng.integers(-1, 2, size=qp.n).astype(np.int64)
        held = start.copy()
        status = settle_limits(qp.h, qp.f, qp.bmat, qp.base, qp.lb, qp.ub, qp.limits, psi, x_u,
                               held, 12)
        if bounded:
            assert status != NOT_BOUNDED
            if status == OK:
                assert qp.held_solution(qp.factor(held), psi, x_u) is not None
        else:
            assert status == NOT_BOUNDED and np.array_equal(held, start)
        outcomes[bounded] += 1
    assert min(outcomes.values()) > 50, outcomes


def test_boundedness_rows_and_closest_plan_are_the_numpy_ones():
    """boundedness_rows is qp.matrices + the zonotope test, closest_plan the penalised QP.

    (ParametricBoxQP.exact makes both in compiled calls; numpy made E, beta and the penalised
    Q, c.) E and beta to 1e-15, the same verdict, the same closest plan as active_set on numpy's
    Q and c from the same start.
    """
    from bipedplan_ros.core.qp import PENALTY
    from bipedplan_ros.fast.closest import active_set, boundedness_rows, closest_plan

    rng = np.random.default_rng(59)
    unbounded = 0
    for _ in range(200):
        qp, psi, x_u, want_bounded = random_boundedness_problem(rng)
        n, h, f, lb, ub = qp.n, qp.h, qp.f, qp.lb, qp.ub
        e, beta = np.empty((2, n)), np.empty(2)
        bounded = boundedness_rows(qp.bmat, qp.base, psi, x_u, lb, ub, e, beta)
        want_e, want_beta = qp.matrices(psi, x_u)
        np.testing.assert_allclose(e, want_e, atol=1e-15 * (1 + np.abs(want_e).max()), rtol=0)
        np.testing.assert_allclose(beta, want_beta, atol=1e-15 * (1 + np.abs(want_beta).max()),
                                   rtol=0)
        assert bounded == want_bounded
        if bounded:
            continue
        unbounded += 1
        start = np.clip(rng.normal(scale=0.1, size=n), lb, ub)
        work = np.where(start <= lb, 1, np.where(start >= ub, -1, 0)).astype(np.int64)
        x, x_ref, w_ref = start.copy(), start.copy(), work.copy()
        got = closest_plan(qp.h, qp.f, e, beta, PENALTY, lb, ub, x, work, 60)
        q = h + PENALTY * (want_e.T @ want_e)
        c = f - PENALTY * (want_e.T @ want_beta)
        want = active_set(q, c, np.zeros((0, n)), np.zeros(0), lb, ub, x_ref, w_ref, 60)
        assert (got > 0) == (want > 0)
        if got > 0:
            np.testing.assert_allclose(x, x_ref, atol=1e-9, rtol=0)
    assert unbounded > 30


def test_timing_shift_kernel_is_the_python_one():
    """fast.timing.timing_shift_kernel is online.timing.timing_shift_reference, bit for bit.

    Over random equalities that do and do not need a shift, with and without targets that do
    not move (then the bisection, and the scan when the earliest touchdown fails too).
    """
    from bipedplan_ros.fast.timing import timing_shift_kernel
    from bipedplan_ros.online.timing import (EDGE, SCAN_POINTS, TIMING_BISECTIONS,
                                             timing_shift_reference)

    rng = np.random.default_rng(61)
    kinds = {'none': 0, 'shift': 0, 'room': 0}
    for k in range(600):
        n = int(rng.choice([4, 6, 8]))
        e_moving = rng.normal(size=(2, n))
        still = np.zeros((2, n)) if k % 3 == 0 else rng.normal(scale=0.5, size=(2, n))
        e_mat = e_moving + still
        lb, ub = -rng.uniform(0.05, 0.3, n), rng.uniform(0.05, 0.3, n)
        beta = rng.normal(scale=0.6, size=2)
        room, omega = float(rng.uniform(-0.05, 0.4)), 3.5
        want = timing_shift_reference(room, omega, e_mat, beta, lb, ub, e_moving)
        got = timing_shift_kernel(room, omega, e_mat, beta, lb, ub, e_moving, EDGE, SCAN_POINTS,
                                  TIMING_BISECTIONS)
        assert got == want, (k, got, want)
        kinds['none' if want == 0.0 else 'room' if want == room else 'shift'] += 1
    assert min(kinds.values()) > 20, kinds


def test_lip_propagate_is_the_superposition():
    """fast.lip_propagate (a control delay's prediction) is the closed form over all transitions.

    Random ZMPs (cubic windows of 0.1 and 0.25 s, overlapping ones too, and steps), spans of a
    delay and of seconds, across breaks; to 1e-12 (times the LIP's growth over the span). A
    planner's plans give the same from
    ``Plan.propagate`` as from their piece tables.
    """
    from bipedplan_ros.fast.pieces import lip_propagate, superposition

    rng = np.random.default_rng(67)
    overlapping = 0
    for trial in range(1500):
        d, w = (0.0, 0.1, 0.25)[trial % 3], float(rng.uniform(2.5, 6.0))
        unit = UnitTransition(d, w)
        k = int(rng.integers(0, 8))
        times = (np.sort(rng.uniform(0.0, 3.0, k)) if trial % 4
                 else np.cumsum(rng.uniform(0.02, 0.6, k)))
        overlapping += bool(d and k > 1 and np.diff(times).min() < d)
        values = rng.uniform(-0.5, 0.5, (k + 1, 2))
        t0 = float(rng.uniform(-0.5, 3.0))
        t = t0 + float(rng.uniform(0.0, 0.03) if trial % 2 else rng.uniform(0.0, 1.5))
        pos, vel = rng.uniform(-0.3, 0.3, 2), rng.uniform(-0.5, 0.5, 2)
        out = np.empty((2, 2))
        lip_propagate(times, values, unit.consts, t0, pos, vel, t, out)
        want = superposition(unit, np.array([t]), times, values, t0, pos, vel)
        tol = 1e-12 * (1.0 + math.exp(w * (t - t0)))     # (rounding grows as the LIP does)
        np.testing.assert_allclose(out[0], want['com'][0], atol=tol, rtol=0)
        np.testing.assert_allclose(out[1], want['com_velocity'][0], atol=w * tol, rtol=0)
    assert overlapping > 50
    planner = Planner(PlannerParams(control_delay=0.01))
    planner.replan(0.0, [0.0, 0.0], [0.0, 0.0])
    planner.set_goal(1.0, 0.0)
    for k in range(1, 400):
        plan = planner.replan(0.002 * k, [0.0005 * k, 0.0], [0.25, 0.0])
        if k % 40 == 0:
            for span in (0.01, 0.3):
                got = plan.propagate(plan.t0, plan.position, plan.velocity, plan.t0 + span)
                tables = plan._closed_form(np.array([plan.t0 + span]), plan.t0, plan.position,
                                           plan.velocity)
                np.testing.assert_allclose(got[0], tables['com'][0], atol=1e-12, rtol=0)
                np.testing.assert_allclose(got[1], tables['com_velocity'][0], atol=1e-11, rtol=0)
