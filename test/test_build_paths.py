# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The cheaper horizon build gives the same numbers as the code it replaced (issue 14)."""

import numpy as np
from test_fast_paths import random_box_qp, random_horizon_fields

from bipedplan_ros.fast.horizon import horizon_qp, HorizonInput, HorizonOutput
from bipedplan_ros.fast.tail import reachable_from, reachable_from_reference, tail_frames
from bipedplan_ros.online.parametric import ParametricBoxQP


def test_compiled_reachable_index_equals_numpy():
    """fast.tail.reachable_from (compiled) equals its numpy reference, edges of the limits too."""
    rng = np.random.default_rng(3)
    limits = np.array([0.4, 0.1, 0.4])
    for trial in range(400):
        k = int(rng.integers(0, 12))
        yaws = rng.uniform(-1.0, 1.0, k)
        signs = rng.choice([-1.0, 1.0], k)
        frames = tail_frames(yaws, signs)
        steps = np.zeros((k, 2))
        for j in range(1, k):       # mostly within the limits, some beyond or on an edge
            along = rng.choice([rng.uniform(-0.3, 0.3), 0.4 - 1e-9, rng.uniform(0.4, 0.6)],
                               p=[0.8, 0.1, 0.1])
            lateral = rng.choice([rng.uniform(0.15, 0.35), 0.1 + 1e-9, 0.05], p=[0.8, 0.1, 0.1])
            c, s = np.cos(yaws[j]), np.sin(yaws[j])
            ay = lateral * signs[j]
            steps[j] = steps[j - 1] + [c * along - s * ay, s * along + c * ay]
        if trial % 50 == 7 and k > 2:
            steps[1, 0] = np.nan
        assert reachable_from(steps, frames, limits) == \
            reachable_from_reference(steps, frames, limits), trial


def test_horizon_qp_limits_are_the_parametric_qps():
    """The limits rows horizon_qp writes are the ones ParametricBoxQP computes (bit for bit)."""
    rng = np.random.default_rng(11)
    for trial in range(100):
        n_free = int(rng.integers(0, 6))
        prep_free = bool(trial % 2)
        n_e = max(n_free, 1)
        fields = random_horizon_fields(rng, n_free, n_e)
        given = HorizonInput(*fields, np.array([rng.uniform(0.2, 0.6), 0.1, 0.4, 1e5, 1e-3]),
                             int(prep_free), int(trial % 3 == 0))
        nv = 2 * n_free + 2 + (2 if prep_free else 0)
        out = HorizonOutput.empty(nv, n_e, n_free)
        horizon_qp(given, out)
        qp = ParametricBoxQP(out.h, out.f, out.bmat, out.base, out.lb, out.ub, out.start)
        assert np.array_equal(qp.limits, out.limits), trial


def test_first_closest_plan_after_bounded_ones_starts_from_their_limits():
    """The first out-of-reach capture point after a bounded plan: the same closest plan warm.

    ParametricBoxQP._closest starts from the limits the bounded plan held (not the clipped
    cost minimiser's): solve_box_qp's closest plan to 1e-9 m, in fewer iterations here.
    """
    from bipedplan_ros.core.qp import solve_box_qp

    rng = np.random.default_rng(5)
    checked = fewer = 0
    for _ in range(60):
        k, n = 4, 8
        h, bmat, base, lb, ub = random_box_qp(rng, k, n)
        psi = np.abs(rng.normal(size=k))
        corner = (psi @ bmat.reshape(k, 2 * n)).reshape(2, n) @ np.where(
            rng.random(n) < 0.5, lb, ub)              # a capture point the limits reach...
        warm = ParametricBoxQP(h, np.zeros(n), bmat, base, lb, ub)
        if not warm.exact(psi, psi @ base + 0.9 * corner)[0].feasible:
            continue
        far = psi @ base + 1.3 * corner               # ... and one beyond, often out of reach
        cold = ParametricBoxQP(h, np.zeros(n), bmat, base, lb, ub)
        got, e, beta = warm.exact(psi, far)
        want = cold.exact(psi, far)[0]
        if want.feasible:
            continue
        ref = solve_box_qp(h, np.zeros(n), e, beta, lb, ub)
        assert not got.feasible and not ref.feasible
        np.testing.assert_allclose(got.a, ref.a, atol=1e-9)
        np.testing.assert_allclose(got.a, want.a, atol=1e-9)
        checked += 1
        fewer += got.iterations < want.iterations
    assert checked >= 10 and fewer >= 1, (checked, fewer)


def test_flat_horizon_qp_equals_the_named_one():
    """fast.horizon.horizon_qp_flat (plain tuples, what a build calls) writes horizon_qp's QP."""
    from bipedplan_ros.fast.horizon import horizon_qp_flat

    rng = np.random.default_rng(2)
    for trial in range(50):
        n_free = int(rng.integers(0, 6))
        n_e = max(n_free + int(rng.integers(0, 3)), 1)
        given = HorizonInput(*random_horizon_fields(rng, n_free, n_e),
                             np.array([0.4, 0.1, 0.4, 1e5, 1e-3]), int(trial % 2),
                             int(trial % 3 == 0))
        nv = 2 * n_free + 2 + (2 if trial % 2 else 0)
        named, flat = (HorizonOutput.empty(nv, n_e, n_free) for _ in range(2))
        horizon_qp(given, named)
        horizon_qp_flat(tuple(given), tuple(flat))
        for name, a, b in zip(HorizonOutput._fields, named, flat):
            assert np.array_equal(a, b), (trial, name)
