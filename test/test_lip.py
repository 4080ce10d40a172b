# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The closed-form LIP motion and the exact integrals against independent numerics."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from bipedplan_ros.core.basis import (bump_coefficients, bump_height, cubic_basis,
                                      cubic_coefficients, linear_height, PiecewisePolynomial,
                                      quintic_basis, quintic_coefficients, step_basis)
from bipedplan_ros.core.lip import LipTrajectory
from bipedplan_ros.exceptions import InvalidInput

KINDS = ('step', 'cubic', 'quintic')


def unit_basis(kind, start, end) -> PiecewisePolynomial:
    """A unit ZMP basis of the given kind moving over [start, end]."""
    if kind == 'step':
        return step_basis(end)
    if kind == 'cubic':
        return cubic_basis(start, end)
    return quintic_basis(start, end)


@st.composite
def zmp_sequences(draw, max_steps=4) -> PiecewisePolynomial:
    """A random ZMP: a foothold plus 1..max_steps scaled unit bases of one kind.

    Transitions last at least 0.1 s: with omega >= 2 the exact antiderivatives of
    basis.py keep ~1e-10 accuracy (they lose digits like eps / (omega * width)**degree).
    """
    kind = draw(st.sampled_from(KINDS))
    n = draw(st.integers(1, max_steps))
    t = draw(st.floats(0.0, 0.1))
    zmp = None
    for _ in range(n):
        start = t + draw(st.floats(0.0, 0.1))
        end = start + draw(st.floats(0.1, 0.3))
        u = unit_basis(kind, start, end) * draw(st.floats(-0.4, 0.4))
        zmp = u if zmp is None else zmp + u
        t = end
    return zmp + draw(st.floats(-0.2, 0.2))


def integrate_lip(omega, zmp, t0, x0, v0, t_eval) -> np.ndarray:
    """CoM and velocity from scipy's DOP853, restarted at every break of the ZMP."""
    cuts = sorted({t0, *[b for b in zmp.breaks if t0 < b < t_eval[-1]], t_eval[-1]})
    state = np.array([x0, v0], float)
    out = np.empty((t_eval.size, 2))
    for a, b in zip(cuts, cuts[1:]):
        # The polynomial of this open segment, so that a break never switches pieces.
        piece = zmp.refine([a, b])
        k = int(np.searchsorted(piece.breaks, 0.5 * (a + b), side='right') - 1)
        coeffs = piece.coeffs[k] if k >= 0 else np.array([piece.before])
        origin = piece.breaks[k] if k >= 0 else 0.0

        def rhs(t, y, coeffs=coeffs, origin=origin) -> list[float]:
            p = np.polynomial.polynomial.polyval(t - origin, coeffs)
            return [y[1], omega**2 * (y[0] - p)]

        mask = (t_eval >= a) & (t_eval <= b)
        times = np.concatenate([t_eval[mask], [b]])
        sol = solve_ivp(rhs, (a, b), state, method='DOP853', rtol=1e-12, atol=1e-13,
                        t_eval=np.unique(times))
        values = dict(zip(sol.t, sol.y.T))
        if mask.any():
            out[mask] = [values[tt] for tt in t_eval[mask]]
        state = sol.y[:, -1]
    return out


@settings(max_examples=40, deadline=None)
@given(zmp=zmp_sequences(), omega=st.floats(2.0, 6.0), x0=st.floats(-0.2, 0.2),
       v0=st.floats(-1.0, 1.0), t0=st.floats(0.0, 0.2))
def test_closed_form_com_solves_the_lip_equation(zmp, omega, x0, v0, t0) -> None:
    """The closed-form CoM and velocity equal solve_ivp's solution of (1) within 1e-7."""
    t_end = max(float(zmp.breaks[-1]), t0) + 0.2
    t = np.linspace(t0, t_end, 60)
    lip = LipTrajectory(omega, zmp, t0, x0, v0)
    numeric = integrate_lip(omega, zmp, t0, x0, v0, t)
    assert np.max(np.abs(lip.com(t) - numeric[:, 0])) < 1e-7
    assert np.max(np.abs(lip.com_velocity(t) - numeric[:, 1])) < 1e-7 * max(1.0, omega)


@settings(max_examples=40, deadline=None)
@given(zmp=zmp_sequences(), omega=st.floats(2.0, 8.0), x0=st.floats(-0.5, 0.5),
       v0=st.floats(-1.0, 1.0))
def test_com_and_velocity_continuous_at_every_break(zmp, omega, x0, v0) -> None:
    """CoM position and velocity have no jump at any basis boundary, only the ZMP may."""
    lip = LipTrajectory(omega, zmp, -0.01, x0, v0)
    eps = 1e-9
    for b in zmp.breaks:
        before, after = np.array([b - eps]), np.array([b + eps])
        scale = 1.0 + abs(float(lip.com(before)[0])) + abs(float(lip.com_velocity(before)[0]))
        assert abs(lip.com(after) - lip.com(before))[0] < 1e-7 * scale
        assert abs(lip.com_velocity(after) - lip.com_velocity(before))[0] < 1e-6 * scale


ALL_BASES = {
    'step': lambda: step_basis(0.3),
    'cubic': lambda: cubic_basis(0.1, 0.45),
    'cubic (zero window)': lambda: cubic_basis(0.2, 0.2),
    'quintic': lambda: quintic_basis(0.05, 0.5),
    'linear height': lambda: linear_height(0.1, 0.4, 0.05, 0.0),
    'bump height': lambda: bump_height(0.0, 0.4, 0.05),
    'sum of steps': lambda: step_basis(0.2) * 0.3 + cubic_basis(0.4, 0.6) * -0.1 + 0.05,
}


@pytest.mark.parametrize('name', sorted(ALL_BASES))
@pytest.mark.parametrize('omega', [0.7, 3.5, 9.0])
def test_x_u_star_and_stable_convolution_match_quad(name, omega) -> None:
    """x_u*(t; f) of (5) and S(t; t0, f) equal scipy quad of their defining integrals."""
    f = ALL_BASES[name]()
    tail = float(f.breaks[-1])
    for t in (-0.3, 0.0, 0.15, 0.33, 0.47, 0.8):
        points = [b for b in f.breaks if b > t]
        head = 0.0
        if points:
            head = quad(lambda s, t=t: omega * math.exp(-omega * (s - t)) * float(f(s)), t,
                        max(points[-1], t), points=points, epsabs=1e-13, epsrel=1e-13,
                        limit=200)[0]
        upper = max(tail, t)
        rest = float(f(upper + 1.0)) * math.exp(-omega * (upper - t))  # constant tail
        assert abs(float(f.x_u_star(t, omega)) - head - rest) < 1e-10
    t0 = -0.2
    for t in (-0.2, 0.1, 0.37, 0.9):
        inner = [b for b in f.breaks if t0 < b < t]
        exact = quad(lambda s, t=t: omega * math.exp(-omega * (t - s)) * float(f(s)), t0, t,
                     points=inner or None, epsabs=1e-13, epsrel=1e-13, limit=200)[0]
        assert abs(float(f.stable_convolution(t0, t, omega)) - exact) < 1e-10


@settings(max_examples=60, deadline=None)
@given(kind=st.sampled_from(KINDS), start=st.floats(0.0, 0.5), width=st.floats(0.1, 0.5),
       delay=st.floats(0.0, 2.0), omega=st.floats(2.0, 8.0))
def test_shifting_property_of_footnote_2(kind, start, width, delay, omega) -> None:
    """x_u*(0; g(t - T)) = e^{-omega T} x_u*(0; g) for a basis g that is 0 before 0."""
    # 1e-9: the exact antiderivatives lose digits like eps / (omega * width)**degree.
    g = unit_basis(kind, start, start + width)
    shifted = float(g.shifted(delay).x_u_star(0.0, omega))
    assert shifted == pytest.approx(math.exp(-omega * delay) * float(g.x_u_star(0.0, omega)),
                                    rel=1e-9, abs=1e-15)


def test_bounded_state_converges_and_unmatched_diverges() -> None:
    """A state meeting (4) converges to the final ZMP; 1 cm/s off it grows like e^{omega t}."""
    omega = 3.5
    zmp = cubic_basis(0.1, 0.3) * 0.3 + cubic_basis(0.5, 0.7) * 0.25
    x0 = 0.02
    v0 = omega * (float(zmp.x_u_star(0.0, omega)) - x0)
    t = np.linspace(0.0, 4.0, 9)
    bounded = LipTrajectory(omega, zmp, 0.0, x0, v0)
    assert abs(bounded.boundedness_error) < 1e-15
    assert abs(float(bounded.com(4.0)) - 0.55) < 1e-5
    numeric = integrate_lip(omega, zmp, 0.0, x0, v0, t)
    assert abs(numeric[-1, 0] - 0.55) < 1e-4
    off = LipTrajectory(omega, zmp, 0.0, x0, v0 + 0.01)
    assert abs(float(off.com(4.0)) - 0.55) > 0.5 * 0.01 / omega * math.exp(omega * 4.0) * 0.9


@settings(max_examples=40, deadline=None)
@given(d=st.floats(0.01, 3.0), apex=st.floats(-0.2, 0.2))
def test_transition_polynomials_meet_their_end_conditions(d, apex) -> None:
    """Cubic (Fig. 1), quintic (24) and bump rise as the paper says, and are the bases' pieces."""
    poly = np.polynomial.polynomial
    cubic, quintic, bump = (cubic_coefficients(d), quintic_coefficients(d),
                            bump_coefficients(d, apex))
    # value and derivatives at s = 0 and s = d: 0 -> 1, flat ends (quintic: no acceleration).
    for coeffs, order in ((cubic, 1), (quintic, 2)):
        for k in range(order + 1):
            c = poly.polyder(coeffs, k)
            assert poly.polyval(0.0, c) == pytest.approx(0.0, abs=1e-9 / d**k)
            assert poly.polyval(d, c) == pytest.approx(1.0 if k == 0 else 0.0, abs=1e-9 / d**k)
    assert poly.polyval(0.5 * d, bump) == pytest.approx(apex, abs=1e-12)
    for s in (0.0, d):
        assert poly.polyval(s, bump) == pytest.approx(0.0, abs=1e-12)
        assert poly.polyval(s, poly.polyder(bump)) == pytest.approx(0.0, abs=1e-9 / d)
    np.testing.assert_array_equal(cubic_basis(0.0, d).coeffs[0], cubic)
    np.testing.assert_array_equal(quintic_basis(0.0, d).coeffs[0], quintic)
    np.testing.assert_array_equal(bump_height(0.0, d, apex).coeffs[0], bump)


@pytest.mark.parametrize('make', [cubic_coefficients, quintic_coefficients,
                                  lambda d: bump_coefficients(d, 0.05)])
@pytest.mark.parametrize('duration', [0.0, -0.1, math.inf, math.nan])
def test_transition_polynomials_refuse_empty_or_bad_durations(make, duration) -> None:
    """A transition over no time (or a non-finite one) has no polynomial: InvalidInput."""
    with pytest.raises(InvalidInput, match='must be'):
        make(duration)
