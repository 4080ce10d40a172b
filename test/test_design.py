# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Section III design: constraint rows, the paper's closed forms.

Designs that keep the CoM bounded (the solver of C alpha = b itself: test_solve.py).
"""

import math
from pathlib import Path

from hypothesis import assume, given, settings, strategies as st
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bipedplan_ros.core.basis import cubic_basis, step_basis
from bipedplan_ros.core.design import (boundedness_row, capture_point_step, design,
                                       final_position_row, final_velocity_row, fixed_step_row,
                                       solve_design, stack, total_distance_row,
                                       variable_step_length, variable_step_time, ZmpFamily)
from bipedplan_ros.tools.scenario import load_scenario, plan_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / 'config' / 'scenarios'


def family(kind, times, double_support=0.1, offset=0.0) -> ZmpFamily:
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


def simulate(omega, zmp, x0, v0, t_end) -> np.ndarray:
    """CoM at ``t_end`` integrated by solve_ivp (DOP853), restarted at the ZMP's breaks."""
    cuts = sorted({0.0, *[b for b in zmp.breaks if 0.0 < b < t_end], t_end})
    y = np.array([x0, v0], float)
    for a, b in zip(cuts, cuts[1:]):
        mid = 0.5 * (a + b)
        piece = zmp.refine([a, b])
        k = int(np.searchsorted(piece.breaks, mid, side='right') - 1)
        coeffs, origin = (piece.coeffs[k], piece.breaks[k]) if k >= 0 else ([piece.before], 0)

        def rhs(t, s, coeffs=coeffs, origin=origin) -> list[float]:
            return [s[1], omega**2 * (s[0] - np.polynomial.polynomial.polyval(t - origin,
                                                                              coeffs))]

        y = solve_ivp(rhs, (a, b), y, method='DOP853', rtol=1e-12, atol=1e-13).y[:, -1]
    return y


@st.composite
def designs(draw) -> tuple:
    """A random well-posed design: bases, state, and 1..4 rows for >= as many free steps."""
    kind = draw(st.sampled_from(['step', 'cubic']))
    n = draw(st.integers(1, 5))
    times = np.cumsum([draw(st.floats(0.15, 0.5)) for _ in range(n)])
    omega = draw(st.floats(2.0, 6.0))
    x0, v0 = draw(st.floats(-0.1, 0.1)), draw(st.floats(-0.6, 0.6))
    extra = draw(st.lists(st.sampled_from(['velocity', 'position', 'distance']),
                          max_size=min(3, n - 1), unique=True))
    return kind, times, omega, x0, v0, extra, draw(st.floats(-1.0, 1.0))


def build_rows(fam, omega, x0, v0, extra, target) -> list:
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
def test_every_design_satisfies_its_constraints(case) -> None:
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
def test_designed_com_converges_while_unmatched_state_diverges(case) -> None:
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


def test_cosh_row_is_half_the_scaled_velocity_row_plus_the_boundedness_row() -> None:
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


def test_three_step_design_of_iiib_matches_the_paper_matrix() -> None:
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
def test_first_step_from_rest_is_backward(kind, times) -> None:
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
def test_eq_11_step_boundedness_integral(t1, omega) -> None:
    """(11): x_u*(0; u_step(t - t1)) = e^{-omega t1}."""
    assert float(step_basis(t1).x_u_star(0.0, omega)) == pytest.approx(math.exp(-omega * t1),
                                                                       rel=1e-13)


@given(t1=st.floats(0.0, 1.0), omega=st.floats(1.0, 8.0), x0=st.floats(-0.2, 0.2),
       v0=st.floats(-1.0, 1.0))
def test_eq_12_and_14_step_length(t1, omega, x0, v0) -> None:
    """(12): alpha = e^{w t1}(x0 + v0/w); at t1 = 0 it is the capture point (14)."""
    alpha = variable_step_length(step_basis(t1), omega, x0, v0)
    assert alpha == pytest.approx(math.exp(omega * t1) * (x0 + v0 / omega), rel=1e-12,
                                  abs=1e-14)
    assert variable_step_length(step_basis(0.0), omega, x0, v0) == pytest.approx(
        capture_point_step(x0, v0, omega), abs=1e-15)
    assert capture_point_step(x0, v0, omega) == x0 + v0 / omega


@given(alpha=st.floats(0.05, 0.6), omega=st.floats(1.0, 8.0), x0=st.floats(-0.1, 0.2),
       v0=st.floats(-0.5, 1.5), t_nominal=st.floats(0.0, 0.8))
def test_eq_13_and_15_step_time(alpha, omega, x0, v0, t_nominal) -> None:
    """(13): t1 = -ln[(x0 + v0/w)/alpha]/w, existing exactly when 0 < rho <= 1 (15)."""
    rho = (x0 + v0 / omega) / alpha
    timing = variable_step_time(step_basis(t_nominal), alpha, omega, x0, v0)
    assert timing.ratio == pytest.approx(rho, rel=1e-12, abs=1e-15)
    nothing = abs(x0 + v0 / omega) <= 1e-12   # nothing to capture: no step needed
    assert timing.capturable == (nothing or 0.0 < rho <= 1.0)
    if nothing:
        assert timing.step_time is None and 'no step is needed' in timing.reason
    elif timing.capturable:
        assert timing.step_time == pytest.approx(-math.log(rho) / omega, abs=1e-12)
        lip_zmp = timing.basis * alpha
        assert float(lip_zmp.x_u_star(0.0, omega)) == pytest.approx(x0 + v0 / omega,
                                                                    abs=1e-12)
    else:
        assert timing.step_time is None and timing.reason


def test_eq_15_reports_each_case_clearly() -> None:
    """(15) gives a result, not a math-domain error: at rest, backward, too short, exact."""
    omega = 3.5
    rest = variable_step_time(step_basis(0.4), 0.3, omega, 0.0, 0.0)
    assert rest.capturable and rest.step_time is None and 'already bounded' in rest.reason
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
def test_first_step_only_design_of_iiia2(omega, x0, v0, lengths) -> None:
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
def test_two_step_family_of_ivb(omega, t1, delta, x0, v0, k, kind) -> None:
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


def test_fixed_step_row_and_total_distance_row() -> None:
    """A fixed-length row pins alpha_j; the distance row sums the final values of the bases."""
    fam = family('cubic', [0.4, 0.8, 1.2], offset=0.1)
    rows = [boundedness_row(fam, 4.0, 0.0, 0.1, 0.2), fixed_step_row(3, 1, 0.25),
            total_distance_row(fam, 0.8)]
    alpha = solve_design(*stack(rows)).alpha
    assert alpha[1] == pytest.approx(0.25, abs=1e-12)
    assert fam.zmp(alpha).final_value == pytest.approx(0.8, abs=1e-12)


def test_fig3_scenario_needs_the_papers_initial_velocity() -> None:
    """With the chosen omega the Fig. 3 nominal ZMP asks for x_c'(0) = 0.28 m/s from 0.05 m."""
    plan = plan_scenario(load_scenario(SCENARIOS / 'fig3_nominal.yaml'))
    assert plan.com.omega == pytest.approx(math.sqrt(9.81 / 0.30))
    assert plan.sample()['matched_velocity'] == pytest.approx(0.28, abs=0.0015)
    mismatched = plan_scenario(load_scenario(SCENARIOS / 'fig3_mismatched.yaml'))
    assert not mismatched.capturable and abs(mismatched.com.boundedness_error) > 0.01


def test_fig3_designs_make_the_actual_state_bounded() -> None:
    """Fig. 3's variable length and variable time both satisfy (4) from (0.05, 0.1)."""
    length = plan_scenario(load_scenario(SCENARIOS / 'fig3_variable_length.yaml'))
    timing = plan_scenario(load_scenario(SCENARIOS / 'fig3_variable_duration.yaml'))
    for plan in (length, timing):
        assert abs(plan.com.boundedness_error) < 1e-12
        end = simulate(plan.com.omega, plan.zmp, 0.05, 0.1, 2.0)
        assert abs(end[0] - plan.zmp.final_value) < 1e-3
    assert 0.0 < length.alpha[0] < 0.3
    assert timing.alpha[0] == 0.3 and timing.step_times[0] > 0.4
