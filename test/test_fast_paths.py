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
from bipedplan_ros.online.plan import UnitTransition
from bipedplan_ros.online.planner import _check_input, _margin


class ColdPlanner(Planner):
    """A planner that forgets its horizon QP (and its held limits) and the arrays of the
    walk's later footholds before every replan."""

    def replan(self, t, com_position, com_velocity):
        self._horizon_cache = None
        self._standing_cache = None
        self._tail_cache = None
        return super().replan(t, com_position, com_velocity)


def lockstep(params, goal, pushes, duration, period=0.005, prepare=None):
    """Drive one robot with a caching planner and compare every plan with a cold one;
    ``prepare``: the caching planner prepares touchdowns that close after each replan."""
    hot, cold = Planner(params), ColdPlanner(params)
    x, v, t = np.zeros(2), np.zeros(2), 0.0
    for planner in (hot, cold):
        planner.replan(t, x, v)
        planner.set_goal(*goal)
    pending = sorted(pushes)
    worst = worst_time = 0.0
    samples = np.linspace(0.0, 2.0, 41)
    for _ in range(int(round(duration / period))):
        while pending and pending[0][0] <= t + 1e-12:
            v = v + np.asarray(pending.pop(0)[1], float)
        a, b = hot.replan(t, x, v), cold.replan(t, x, v)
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
    return worst, hot


@pytest.mark.parametrize('basis', ['cubic', 'step'])
def test_cached_horizon_plans_equal_cold_plans(basis):
    params = PlannerParams(zmp_basis=basis)
    worst, hot = lockstep(params, (1.5, 0.3, 0.3),
                          [(1.3, (0.3, 0.1)), (2.6, (-0.2, -0.25))], duration=6.0)
    assert worst < 1e-6


@pytest.mark.parametrize('basis', ['cubic', 'step'])
def test_prepared_touchdowns_plan_like_cold_plans(basis):
    """Planner.prepare between replans (the touchdown's horizon built ahead, in idle time)
    changes no plan, through pushes and timing adaptation, and is used at touchdowns."""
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
    worst, hot = lockstep(PlannerParams(), (20.0, 0.0, 0.0), [], duration=2.0)
    assert worst < 1e-6
    # The QP now in use (built at the last touchdown) was re-solved without the
    # from-scratch solver on every replan since, its first too (from the limits held
    # before the touchdown).
    qp = hot._horizon_cache.qp
    assert qp.solves >= 40
    assert qp.fast_solves == qp.solves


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
    """kernels.factor_limits (what ParametricBoxQP.factor returns) equals the KKT algebra
    written with numpy's inverse, for random problems and sets of held limits."""
    from bipedplan_ros.online.boxqp import ParametricBoxQP

    rng = np.random.default_rng(11)
    for _ in range(100):
        n, k = int(rng.integers(2, 16)), int(rng.integers(1, 10))
        a = rng.normal(size=(n + 3, n))
        h, f = a.T @ a + 0.1 * np.eye(n), rng.normal(size=n)
        bmat, base = rng.normal(size=(k, 2, n)), rng.normal(size=(k, 2))
        lb, ub = -rng.uniform(0.1, 1, n), rng.uniform(0.1, 1, n)
        active = rng.choice([-1, 0, 0, 1], size=n)
        qp = ParametricBoxQP(h, f, bmat, base, lb, ub)
        free, held = active == 0, active != 0
        fac = qp.factor(active)
        if free.sum() < 2:
            assert fac is None
            continue
        m = np.linalg.inv(h[np.ix_(free, free)])
        a0 = np.where(active > 0, lb, ub)
        a0[free] = -m @ (f[free] + h[np.ix_(free, held)] @ a0[held])
        bm = np.zeros((k, 2, n))
        bm[:, :, free] = bmat[:, :, free] @ m
        y = bmat[:, :, free] @ m @ h[np.ix_(free, held)] - bmat[:, :, held]
        q = np.concatenate([bmat.reshape(k, -1), bm.reshape(k, -1), base, base + bmat @ a0,
                            y.reshape(k, -1)], axis=1)
        vec = np.concatenate([a0, (h @ a0 + f)[held], active[held].astype(float)])
        np.testing.assert_allclose(fac[0], q, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(fac[1], vec, rtol=1e-9, atol=1e-9)
        assert (fac[2] == active).all() and fac[2] is not active


def reference_horizon_qp(yaws, nominal, sgn, weights, positions, slot, zmp_start,
                         last_fixed, r_prep, half_prep, other, final_r, final_half, limits,
                         prep_free, walk_end):
    """The horizon's QP with numpy (what planner.py built before kernels.horizon_qp)."""
    n_free = len(yaws)
    nv = 2 * n_free + 2 + (2 if prep_free else 0)
    i_final = 2 * n_free
    cos, sin = np.cos(yaws), np.sin(yaws)
    rots = np.stack([np.stack([cos, -sin], -1), np.stack([sin, cos], -1)], -2)
    z_map = np.zeros((n_free, 2, nv))
    z_map[:, :, :2 * n_free] = np.einsum('jm,mab->jamb', np.tril(np.ones((n_free, n_free))),
                                         rots).reshape(n_free, 2, 2 * n_free)
    n_t = len(slot) + 1
    base, bmat = np.zeros((n_t, 2)), np.zeros((n_t, 2, nv))
    base[0] = zmp_start
    for k, j in enumerate(slot, start=1):
        if j >= 0:
            base[k], bmat[k] = last_fixed, z_map[j]
        else:
            base[k] = positions[k - 1]
    if prep_free:
        bmat[1, :, -2:] = r_prep
    if walk_end:
        if n_t - 2 >= 1:
            base[-1] = 0.5 * (base[-1] + base[n_t - 2])
            bmat[-1] = 0.5 * (bmat[-1] + bmat[n_t - 2])
        else:
            base[-1] = 0.5 * (base[-1] + other)
            bmat[-1] = 0.5 * bmat[-1]
    bmat[-1, :, i_final:i_final + 2] += final_r
    lb, ub = np.empty(nv), np.empty(nv)
    lb[0:i_final:2], ub[0:i_final:2] = -limits[0], limits[0]
    lb[1:i_final:2] = np.where(sgn > 0, limits[1], -limits[2])
    ub[1:i_final:2] = np.where(sgn > 0, limits[2], -limits[1])
    lb[i_final:i_final + 2], ub[i_final:i_final + 2] = -final_half, final_half
    if prep_free:
        lb[-2:], ub[-2:] = -half_prep, half_prep
    a_mat = z_map.reshape(2 * n_free, nv)
    w_rows = np.repeat(weights, 2)
    h = a_mat.T @ (w_rows[:, None] * a_mat) + 1e-9 * np.eye(nv)
    h[i_final:i_final + 2, i_final:i_final + 2] += limits[3] * np.eye(2)
    if prep_free:
        h[-2:, -2:] += limits[4] * np.eye(2)
    f = a_mat.T @ (w_rows * (last_fixed - nominal).reshape(-1))
    prev = np.vstack([last_fixed, nominal[:-1]]) if n_free else np.zeros((0, 2))
    start = np.zeros(nv)
    start[:i_final] = np.einsum('jba,jb->ja', rots, nominal - prev).reshape(-1)
    return h, f, bmat, base, lb, ub, start, z_map


def test_compiled_horizon_qp_equals_numpy():
    """kernels.horizon_qp (the QP of a new horizon) equals the numpy assembly, for random
    horizons with and without the free prep move and the walk's end."""
    from bipedplan_ros.fast import kernels

    rng = np.random.default_rng(5)
    for trial in range(200):
        n_fixed, n_free = int(rng.integers(0, 3)), int(rng.integers(0, 7))
        n_e = max(n_fixed + n_free, 1)
        prep_free, walk_end = bool(trial % 2), bool(trial % 3 == 0)
        slot = np.full(n_e, -1, dtype=np.int64)
        slot[n_e - n_free:] = np.arange(n_free)
        args = (rng.uniform(-3, 3, n_free), rng.normal(size=(n_free, 2)),
                rng.choice([-1.0, 1.0], n_free), rng.uniform(1, 1000, n_free),
                rng.normal(size=(n_e, 2)), slot, rng.normal(size=2), rng.normal(size=2),
                rng.normal(size=(2, 2)), rng.uniform(0, 1, 2), rng.normal(size=2),
                rng.normal(size=(2, 2)), rng.uniform(0, 1, 2),
                np.array([0.4, 0.1, 0.4, 1e5, 30.0]), prep_free, walk_end)
        nv = 2 * n_free + 2 + (2 if prep_free else 0)
        out = (np.full((nv, nv), np.nan), np.full(nv, np.nan), np.full((n_e + 1, 2, nv), np.nan),
               np.full((n_e + 1, 2), np.nan), np.empty(nv), np.empty(nv), np.full(nv, np.nan),
               np.full((n_free, 2, nv), np.nan))
        kernels.horizon_qp(*args[:14], int(prep_free), int(walk_end), *out)
        for got, want in zip(out, reference_horizon_qp(*args)):
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)


def reference_margin(e_mat, lb, ub, beta):
    centre = e_mat @ (0.5 * (lb + ub))
    d = beta - centre
    d = d / np.linalg.norm(d)
    proj = e_mat.T @ d
    return max(float(np.sum(np.maximum(proj * lb, proj * ub))) - float(d @ beta), 0.0)


def test_margin_on_floats_equals_numpy():
    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(2, 16))
        e_mat = rng.normal(size=(2, n))
        lb, ub = -rng.uniform(0, 1, n), rng.uniform(0, 1, n)
        beta = rng.normal(size=2)
        got = _margin(e_mat, lb, ub, beta, True, np.zeros(2))
        assert got == pytest.approx(reference_margin(e_mat, lb, ub, beta), abs=1e-12)
    assert _margin(e_mat, lb, ub, beta, False, np.array([0.3, 0.4])) == pytest.approx(-0.5)


def test_state_check_fast_path_equals_the_careful_one():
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
    from bipedplan_ros.tools.bench.cli import bisect, scan_then_bisect
    from bipedplan_ros.online.planner import bisect_boundary

    assert bisect_boundary(lambda s: s <= 0.3, 0.0, 1.0, 40) == pytest.approx(0.3, abs=1e-9)
    # Largest feasible scale below 1 (the touchdown time): good end at the small side.
    assert bisect_boundary(lambda s: s <= 0.6, 0.2, 1.0, 40) == pytest.approx(0.6, abs=1e-9)
    assert bisect_boundary(lambda s: s >= 0.7, 1.0, 0.2, 40) == pytest.approx(0.7, abs=1e-9)
    assert bisect(lambda dv: dv < 1.234, 0.5, 30) == pytest.approx(1.234, abs=1e-6)
    assert scan_then_bisect(lambda dv: dv < 0.8, 2.0, 10, 30) == pytest.approx(0.8, abs=1e-6)


# ------------------------------------------------------------------ compiled kernels
_WALK = '''
import json, sys
import numpy as np
from bipedplan_ros import Planner, PlannerParams
from bipedplan_ros.fast import kernels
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
print(json.dumps({'compiled': kernels.COMPILED, 'rows': rows}))
'''


def test_kernels_are_compiled_with_fixed_signatures():
    """The test run uses the compiled kernels, one signature each: nothing compiles later."""
    import numba

    from bipedplan_ros.fast import kernels

    assert kernels.COMPILED
    for name in ('boundedness_weights', 'parametric_solve', 'affine_rows', 'piece_tables',
                 'evaluate_pieces', 'tables_and_evaluate', 'replan_step', 'state_rows',
                 'factor_limits', 'horizon_qp', 'scratch_layout'):
        function = getattr(kernels, name)
        assert isinstance(function, numba.core.registry.CPUDispatcher), name
        assert len(function.signatures) == 1, (name, function.signatures)
    with pytest.raises(TypeError):            # a strided view is refused, not compiled
        kernels.affine_rows(np.zeros((3, 4))[:, ::2], np.zeros((3, 2, 1)), np.zeros(1),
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
