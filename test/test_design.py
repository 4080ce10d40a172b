# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Section III design: constraint rows, the paper's closed forms, and the C alpha = b solver."""

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st
from scipy.integrate import solve_ivp

from bipedplan_ros.core.basis import cubic_basis, step_basis
from bipedplan_ros.core.design import (ZmpFamily, boundedness_row, capture_point_step, design,
                                  final_position_row, final_velocity_row, fixed_step_row,
                                  solve_design, stack, total_distance_row,
                                  variable_step_length, variable_step_time)
from bipedplan_ros.exceptions import DesignError, InvalidInput
from bipedplan_ros.tools.scenario import load_scenario, plan_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / 'config' / 'scenarios'


def family(kind, times, double_support=0.1, offset=0.0):
    """Unit bases for steps ending at ``times`` (cubic windows centred in each interval)."""
    bases, previous = [], 0.0
    for t in times:
        if kind == 'step':
            bases.append(step_basis(t))
        else:
            mid, half = 0.5 * (previous + t), 0.5 * min(double_support, t - previous)
            bases.append(cubic_basis(mid - half, mid + half, previous, t))
        previous = t
    return ZmpFamily.from_bases(bases, offset)


def simulate(omega, zmp, x0, v0, t_end):
    """CoM at ``t_end`` integrated by solve_ivp (DOP853), restarted at the ZMP's breaks."""
    cuts = sorted({0.0, *[b for b in zmp.breaks if 0.0 < b < t_end], t_end})
    y = np.array([x0, v0], float)
    for a, b in zip(cuts, cuts[1:]):
        mid = 0.5 * (a + b)
        piece = zmp.refine([a, b])
        k = int(np.searchsorted(piece.breaks, mid, side='right') - 1)
        coeffs, origin = (piece.coeffs[k], piece.breaks[k]) if k >= 0 else ([piece.before], 0)

        def rhs(t, s, coeffs=coeffs, origin=origin):
            return [s[1], omega**2 * (s[0] - np.polynomial.polynomial.polyval(t - origin,
                                                                              coeffs))]

        y = solve_ivp(rhs, (a, b), y, method='DOP853', rtol=1e-12, atol=1e-13).y[:, -1]
    return y


@st.composite
def designs(draw):
    """A random well-posed design: bases, state, and 1..4 rows for >= as many free steps."""
    kind = draw(st.sampled_from(['step', 'cubic']))
    n = draw(st.integers(1, 5))
    times = np.cumsum([draw(st.floats(0.15, 0.5)) for _ in range(n)])
    omega = draw(st.floats(2.0, 6.0))
    x0, v0 = draw(st.floats(-0.1, 0.1)), draw(st.floats(-0.6, 0.6))
    extra = draw(st.lists(st.sampled_from(['velocity', 'position', 'distance']),
                          max_size=min(3, n - 1), unique=True))
    return kind, times, omega, x0, v0, extra, draw(st.floats(-1.0, 1.0))


def build_rows(fam, omega, x0, v0, extra, target):
    """The boundedness row plus the requested extra rows, with final time T = last break."""
    T = float(max(u.breaks[-1] for u in fam.bases))
    rows = [boundedness_row(fam, omega, 0.0, x0, v0)]
    for name in extra:
        if name == 'velocity':
            rows.append(final_velocity_row(fam, omega, 0.0, x0, v0, T, 0.2 * target))
        elif name == 'position':
            rows.append(final_position_row(fam, omega, 0.0, x0, v0, T, 0.5 * target))
        else:
            rows.append(total_distance_row(fam, target))
    return rows, T


@settings(max_examples=60, deadline=None)
@given(designs())
def test_every_design_satisfies_its_constraints(case):
    """For random bases, states and row sets, the solved alpha has |C alpha - b| < 1e-9."""
    kind, times, omega, x0, v0, extra, target = case
    fam = family(kind, times)
    rows, _ = build_rows(fam, omega, x0, v0, extra, target)
    C, b = stack(rows)
    assume(np.linalg.matrix_rank(C) == C.shape[0] and np.linalg.cond(C) < 1e8)
    result = solve_design(C, b)
    assert result.residual < 1e-9
    assert np.max(np.abs(C @ result.alpha - b)) < 1e-9
    assert result.nullspace_dim == len(times) - len(rows)


@settings(max_examples=20, deadline=None)
@given(designs())
def test_designed_com_converges_while_unmatched_state_diverges(case):
    """Integrated independently, the designed CoM meets its rows and converges; 2 cm/s off not.

    The same ZMP from an unmatched state grows like e^{omega t}, as Section III says.
    """
    kind, times, omega, x0, v0, extra, target = case
    fam = family(kind, times)
    rows, T = build_rows(fam, omega, x0, v0, extra, target)
    C, b = stack(rows)
    assume(np.linalg.matrix_rank(C) == C.shape[0] and np.linalg.cond(C) < 1e6)
    # Keep e^{omega t_end} * (integrator error ~1e-13) far below the tolerances.
    assume(omega * T <= 10.0)
    d = design(fam, rows, omega, 0.0, x0, v0)
    final = d.zmp.final_value
    t_end = T + 8.0 / omega
    x_T = simulate(omega, d.zmp, x0, v0, T)
    if 'velocity' in extra:
        assert abs(x_T[1] - 0.2 * target) < 1e-6
    if 'position' in extra:
        assert abs(x_T[0] - 0.5 * target) < 1e-6
    end = simulate(omega, d.zmp, x0, v0, t_end)
    assert abs(end[0] - final) < 1e-3 * max(1.0, abs(final - x_T[0]))
    off = simulate(omega, d.zmp, x0, v0 + 0.02, t_end)
    assert abs(off[0] - final) > 0.5 * 0.01 / omega * math.exp(omega * t_end) * 0.9


def test_cosh_row_is_half_the_scaled_velocity_row_plus_the_boundedness_row():
    """The paper's III-B cosh row is (velocity row * (2/w) e^{wT} + boundedness row) / 2.

    For step bases, t0 = 0 and offset 0: sum alpha_i cosh(w t_i) = x_c(0) + v_T e^{wT}/w.
    """
    omega, T, x0, v0, v_T = 3.3, 1.5, 0.04, 0.2, 0.1
    times = [0.4, 0.8, 1.2]
    fam = family('step', times)
    bound = boundedness_row(fam, omega, 0.0, x0, v0)
    vel = final_velocity_row(fam, omega, 0.0, x0, v0, T, v_T)
    scale = 2.0 / omega * math.exp(omega * T)
    row = 0.5 * (scale * vel.row + bound.row)
    value = 0.5 * (scale * vel.value + bound.value)
    np.testing.assert_allclose(row, np.cosh(omega * np.array(times)), rtol=1e-13)
    assert value == pytest.approx(x0 + v_T * math.exp(omega * T) / omega, rel=1e-13)


def test_three_step_design_of_iiib_matches_the_paper_matrix():
    """With step bases the 3x3 system of III-B (cosh row) gives the same alpha as ours."""
    omega, T, x0, v0, v_T, L = 3.5, 1.2, 0.0, 0.0, 0.0, 0.6
    times = np.array([0.4, 0.8, 1.2])
    fam = family('step', times)
    rows = [boundedness_row(fam, omega, 0.0, x0, v0),
            final_velocity_row(fam, omega, 0.0, x0, v0, T, v_T), total_distance_row(fam, L)]
    ours = solve_design(*stack(rows)).alpha
    C = np.vstack([np.exp(-omega * times), np.cosh(omega * times), np.ones(3)])
    b = [x0 + v0 / omega, x0 + v_T * math.exp(omega * T) / omega, L]
    np.testing.assert_allclose(ours, np.linalg.solve(C, b), rtol=1e-10)


@pytest.mark.parametrize('kind', ['step', 'cubic'])
@pytest.mark.parametrize('times', [(0.4, 0.8, 1.2), (0.3, 0.5, 0.9), (0.5, 1.0, 1.5)])
def test_first_step_from_rest_is_backward(kind, times):
    """Starting at rest, walking L > 0 and stopping at T (III-B), the first step is negative."""
    omega = 5.7184
    fam = family(kind, times, double_support=0.2)
    rows = [boundedness_row(fam, omega, 0.0, 0.0, 0.0),
            final_velocity_row(fam, omega, 0.0, 0.0, 0.0, times[-1], 0.0),
            total_distance_row(fam, 0.6)]
    alpha = solve_design(*stack(rows)).alpha
    assert alpha[0] < 0.0
    assert alpha.sum() == pytest.approx(0.6)


@given(t1=st.floats(0.0, 1.5), omega=st.floats(0.5, 8.0))
def test_eq_11_step_boundedness_integral(t1, omega):
    """(11): x_u*(0; u_step(t - t1)) = e^{-omega t1}."""
    assert float(step_basis(t1).x_u_star(0.0, omega)) == pytest.approx(math.exp(-omega * t1),
                                                                       rel=1e-13)


@given(t1=st.floats(0.0, 1.0), omega=st.floats(1.0, 8.0), x0=st.floats(-0.2, 0.2),
       v0=st.floats(-1.0, 1.0))
def test_eq_12_and_14_step_length(t1, omega, x0, v0):
    """(12): alpha = e^{w t1}(x0 + v0/w); at t1 = 0 it is the capture point (14)."""
    alpha = variable_step_length(step_basis(t1), omega, x0, v0)
    assert alpha == pytest.approx(math.exp(omega * t1) * (x0 + v0 / omega), rel=1e-12,
                                  abs=1e-14)
    assert variable_step_length(step_basis(0.0), omega, x0, v0) == pytest.approx(
        capture_point_step(x0, v0, omega), abs=1e-15)
    assert capture_point_step(x0, v0, omega) == x0 + v0 / omega


@given(alpha=st.floats(0.05, 0.6), omega=st.floats(1.0, 8.0), x0=st.floats(-0.1, 0.2),
       v0=st.floats(-0.5, 1.5), t_nominal=st.floats(0.0, 0.8))
def test_eq_13_and_15_step_time(alpha, omega, x0, v0, t_nominal):
    """(13): t1 = -ln[(x0 + v0/w)/alpha]/w, existing exactly when 0 < rho <= 1 (15)."""
    rho = (x0 + v0 / omega) / alpha
    timing = variable_step_time(step_basis(t_nominal), alpha, omega, x0, v0)
    assert timing.ratio == pytest.approx(rho, rel=1e-12, abs=1e-15)
    assert timing.capturable == (0.0 < rho <= 1.0)
    if timing.capturable:
        assert timing.step_time == pytest.approx(-math.log(rho) / omega, abs=1e-12)
        lip_zmp = timing.basis * alpha
        assert float(lip_zmp.x_u_star(0.0, omega)) == pytest.approx(x0 + v0 / omega,
                                                                    abs=1e-12)
    else:
        assert timing.step_time is None and timing.reason


def test_eq_15_reports_each_case_clearly():
    """(15) gives a result, not a math-domain error: at rest, backward, too short, exact."""
    omega = 3.5
    rest = variable_step_time(step_basis(0.4), 0.3, omega, 0.0, 0.0)
    assert not rest.capturable and 'already bounded' in rest.reason
    back = variable_step_time(step_basis(0.4), 0.3, omega, -0.05, 0.0)
    assert not back.capturable and back.ratio < 0 and 'other way' in back.reason
    short = variable_step_time(step_basis(0.4), 0.1, omega, 0.05, 0.5)
    assert not short.capturable and short.ratio > 1 and '(15)' in short.reason
    now = variable_step_time(step_basis(0.4), 0.3, omega, 0.3, 0.0)
    assert now.capturable and now.step_time == pytest.approx(0.0, abs=1e-15)
    late = variable_step_time(step_basis(0.4), 0.3, omega, 0.01, 0.0, latest=0.5)
    assert not late.capturable and 'latest' in late.reason


@given(omega=st.floats(2.0, 6.0), x0=st.floats(0.0, 0.1), v0=st.floats(0.0, 1.0),
       lengths=st.lists(st.floats(0.05, 0.4), min_size=1, max_size=3))
def test_first_step_only_design_of_iiia2(omega, x0, v0, lengths):
    """III-A.2: only the first step varies, in length or in time, with the paper's closed forms.

    alpha_1 = e^{w t1}[x_u(0) - sum_{i>=2} alpha_i e^{-w t_i}], t1 = -ln(...)/w.
    """
    t1 = 0.4
    later = [(0.4 * (i + 2), a) for i, a in enumerate(lengths)]
    others = sum((step_basis(t) * a for t, a in later), step_basis(10.0) * 0.0)
    rest = x0 + v0 / omega - sum(a * math.exp(-omega * t) for t, a in later)
    alpha1 = variable_step_length(step_basis(t1), omega, x0, v0, others=others)
    assert alpha1 == pytest.approx(math.exp(omega * t1) * rest, rel=1e-10, abs=1e-13)
    timing = variable_step_time(step_basis(t1), 0.3, omega, x0, v0, others=others)
    if 0.0 < rest / 0.3 <= 1.0:
        assert timing.step_time == pytest.approx(-math.log(rest / 0.3) / omega, abs=1e-10)
    else:
        assert not timing.capturable


@given(omega=st.floats(2.0, 8.0), t1=st.floats(0.0, 0.5), delta=st.floats(0.05, 0.5),
       x0=st.floats(-0.1, 0.1), v0=st.floats(-1.0, 1.0), k=st.floats(-1.0, 1.0),
       kind=st.sampled_from(['step', 'cubic']))
def test_two_step_family_of_ivb(omega, t1, delta, x0, v0, k, kind):
    """IV-B: alpha = {b[1, e] + k[e, -1]}/(1 + e^2), e = e^{-w D21}, b the one-step (10)."""
    if kind == 'step':
        u1 = step_basis(t1)
    else:
        u1 = cubic_basis(t1, t1 + 0.05)
    u2 = u1.shifted(delta)
    fam = ZmpFamily.from_bases([u1, u2])
    row = boundedness_row(fam, omega, 0.0, x0, v0)
    result = solve_design(row.row[None], [row.value], k=k)
    e = math.exp(-omega * delta)
    b = (x0 + v0 / omega) / float(u1.x_u_star(0.0, omega))
    paper = (b * np.array([1.0, e]) + k * np.array([e, -1.0])) / (1.0 + e * e)
    np.testing.assert_allclose(result.alpha, paper, rtol=1e-9, atol=1e-12)
    assert result.nullspace_dim == 1 and result.residual < 1e-12


def test_general_solution_20_with_given_v():
    """(20): alpha = C^+ b + (I - C^+ C) v solves C alpha = b for any v."""
    rng = np.random.default_rng(1)
    C, b, v = rng.normal(size=(2, 5)), rng.normal(size=2), rng.normal(size=5)
    pinv = np.linalg.pinv(C)
    result = solve_design(C, b, v=v)
    np.testing.assert_allclose(result.alpha, pinv @ b + (np.eye(5) - pinv @ C) @ v,
                               atol=1e-12)
    assert result.residual < 1e-12 and result.method == 'nullspace'
    assert np.linalg.norm(solve_design(C, b).alpha - pinv @ b) < 1e-12


def kkt_equality_qp(H, g, C, b):
    """Solve min 1/2 x'Hx + g'x s.t. C x = b through its KKT matrix."""
    p, q = C.shape
    K = np.block([[H, C.T], [C, np.zeros((p, p))]])
    return np.linalg.lstsq(K, np.concatenate([-g, b]), rcond=None)[0][:q]


def test_cost_closed_form_is_the_constrained_minimiser():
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


def brute_force_bounded(H, g, C, b, lo, hi):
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


def test_bounded_design_is_exact_against_brute_force():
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


def test_bounds_inactive_give_the_pseudoinverse_and_active_ones_are_reported():
    """Loose bounds reproduce C^+ b; a tight upper bound is held and listed as active."""
    C, b = np.array([[1.0, 2.0, 3.0]]), np.array([1.0])
    free = solve_design(C, b, lower=-1.0, upper=1.0)
    np.testing.assert_allclose(free.alpha, np.linalg.pinv(C) @ b, atol=1e-12)
    held = solve_design(C, b, lower=0.0, upper=0.2)
    np.testing.assert_allclose(held.alpha, [0.08, 0.16, 0.2], atol=1e-12)
    assert held.active_upper == (2,) and held.method == 'bounded'


def test_infeasible_bounds_report_the_best_residual():
    """Bounds no alpha can meet raise DesignError with the bounded least-squares residual."""
    C, b = np.array([[1.0, 1.0]]), np.array([1.0])
    with pytest.raises(DesignError, match='within the bounds') as info:
        solve_design(C, b, lower=0.0, upper=0.3)
    assert info.value.residual == pytest.approx(0.4, abs=1e-9)
    np.testing.assert_allclose(info.value.alpha, [0.3, 0.3], atol=1e-9)


def test_singular_and_inconsistent_systems_report_the_residual():
    """Singular and inconsistent systems raise DesignError with the residual and lstsq alpha."""
    C = np.array([[1.0, 2.0], [2.0, 4.0]])
    with pytest.raises(DesignError, match='singular') as info:
        solve_design(C, [1.0, 2.0])
    assert info.value.residual < 1e-12 and info.value.details['rank'] == 1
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


def test_fixed_step_row_and_total_distance_row():
    """A fixed-length row pins alpha_j; the distance row sums the final values of the bases."""
    fam = family('cubic', [0.4, 0.8, 1.2], offset=0.1)
    rows = [boundedness_row(fam, 4.0, 0.0, 0.1, 0.2), fixed_step_row(3, 1, 0.25),
            total_distance_row(fam, 0.8)]
    alpha = solve_design(*stack(rows)).alpha
    assert alpha[1] == pytest.approx(0.25, abs=1e-12)
    assert fam.zmp(alpha).final_value == pytest.approx(0.8, abs=1e-12)


def test_fig3_scenario_needs_the_papers_initial_velocity():
    """With the chosen omega the Fig. 3 nominal ZMP asks for x_c'(0) = 0.28 m/s from 0.05 m."""
    plan = plan_scenario(load_scenario(SCENARIOS / 'fig3_nominal.yaml'))
    assert plan.com.omega == pytest.approx(math.sqrt(9.81 / 0.30))
    assert plan.sample()['matched_velocity'] == pytest.approx(0.28, abs=0.0015)
    mismatched = plan_scenario(load_scenario(SCENARIOS / 'fig3_mismatched.yaml'))
    assert not mismatched.capturable and abs(mismatched.com.boundedness_error) > 0.01


def test_fig3_designs_make_the_actual_state_bounded():
    """Fig. 3's variable length and variable time both satisfy (4) from (0.05, 0.1)."""
    length = plan_scenario(load_scenario(SCENARIOS / 'fig3_variable_length.yaml'))
    timing = plan_scenario(load_scenario(SCENARIOS / 'fig3_variable_duration.yaml'))
    for plan in (length, timing):
        assert abs(plan.com.boundedness_error) < 1e-12
        end = simulate(plan.com.omega, plan.zmp, 0.05, 0.1, 2.0)
        assert abs(end[0] - plan.zmp.final_value) < 1e-3
    assert 0.0 < length.alpha[0] < 0.3
    assert timing.alpha[0] == 0.3 and timing.step_times[0] > 0.4
