# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Swing-leg compensation (21)-(24): the planned body reproduces the desired total ZMP."""

import math

from hypothesis import assume, given, settings, strategies as st
import numpy as np
import pytest

from bipedplan_ros.core.basis import step_basis
from bipedplan_ros.core.design import boundedness_row, design, total_distance_row, ZmpFamily
from bipedplan_ros.core.swing import (equivalent_zmp_family, SWING_TERMS, total_zmp,
                                      total_zmp_along, TwoMassModel, walking_swing)
from bipedplan_ros.exceptions import InvalidInput

OMEGA_HEIGHT = 0.30
GRAVITY = 9.81
OMEGA = math.sqrt(GRAVITY / OMEGA_HEIGHT)
MAX_BODY_SPEED = 1.6    # [m/s] the fastest body a design of the hypothesis test may ask for


def plan(times, end, profile, model, terms=SWING_TERMS, distance=0.4, x0=0.0, v0=0.0,
         apex=0.05) -> tuple:
    """Design the 2-mass walk of IV-C: boundedness from (x0, v0) and total distance."""
    total = ZmpFamily.from_bases([step_basis(t) for t in times])
    motion = walking_swing(times, 0.0, end, apex, 0.0, profile)
    eq = equivalent_zmp_family(total, motion.x, motion.z, model, terms)
    d = design(eq, [boundedness_row(eq, OMEGA, 0.0, x0, v0), total_distance_row(total, distance)]
               if len(times) > 1 else [boundedness_row(eq, OMEGA, 0.0, x0, v0)],
               OMEGA, 0.0, x0, v0)
    return total, motion, d


def sample_times(breaks, end, count=400) -> np.ndarray:
    """Times in [0, end] kept 3e-4 s away from every break (where accelerations jump)."""
    t = np.linspace(0.0, end, count)
    for b in breaks:
        t = t[np.abs(t - b) > 3e-4]
    return t


def finite_difference_acceleration(com, t, h=2e-4) -> np.ndarray:
    """Body acceleration by central differences of the closed-form velocity, extrapolated.

    Richardson's step from h and h / 2 (error O(h^4) instead of O(h^2)) lets h be large
    enough that the velocity's rounding (~1e-11 m/s near the end of a walk, divided by h)
    stays far below the tolerance: with h = 1e-5 and no extrapolation a heavy swing leg on a
    light body (13 kg on 20 kg, a 0.14 m bump in 0.31 s steps, found by hypothesis) was
    off by 1.4e-6 m of ZMP. h stays below the samples' distance to the breaks.
    """
    def central(step: float) -> np.ndarray:
        return (com.com_velocity(t + step) - com.com_velocity(t - step)) / (2.0 * step)

    return (4.0 * central(0.5 * h) - central(h)) / 3.0


@settings(max_examples=20, deadline=None)
@given(profile=st.sampled_from(['linear', 'bump']), swing_mass=st.floats(0.5, 15.0),
       body_mass=st.floats(20.0, 80.0), apex=st.floats(0.0, 0.15),
       steps=st.integers(2, 4), duration=st.floats(0.3, 0.6), v0=st.floats(-0.3, 0.3))
def test_compensated_body_reproduces_desired_total_zmp(profile, swing_mass, body_mass, apex,
                                                       steps, duration, v0) -> None:
    """(21) with the planned body and swing gives the desired total ZMP within 1e-6 m.

    For piecewise-linear and smooth (z'' != 0) swing heights and random masses; designs
    whose body would move faster than MAX_BODY_SPEED are not a biped's (a 13 kg leg on a
    20 kg body swung 0.14 m high in 0.30 s steps asks for 2.8 m/s), and their closed form's
    rounding, amplified by the finite difference, reaches 1e-4 m there.
    """
    model = TwoMassModel(body_mass, swing_mass, GRAVITY)
    times = [duration * (i + 1) for i in range(steps)]
    end = times[-1] + 0.5 * duration
    total, motion, d = plan(times, end, profile, model, v0=v0, apex=apex)
    assert d.result.residual < 1e-9
    alpha = d.alpha
    x_swg = motion.x.zmp(alpha)
    breaks = np.union1d(x_swg.breaks, motion.z.breaks)
    t = sample_times(breaks, end + 0.3)
    assume(np.max(np.abs(d.com.com_velocity(t))) < MAX_BODY_SPEED)
    body_acc = finite_difference_acceleration(d.com, t)
    achieved = total_zmp(d.com.com(t), body_acc, x_swg(t), x_swg.derivative(2)(t),
                         motion.z(t), motion.z.derivative(2)(t), model, OMEGA_HEIGHT)
    assert np.max(np.abs(achieved - total.zmp(alpha)(t))) < 1e-6


def test_equivalent_zmp_family_is_eq_23_pointwise() -> None:
    """The affine family evaluated at any alpha equals (23) computed from the trajectories."""
    rng = np.random.default_rng(5)
    times = [0.4, 0.8, 1.2]
    model = TwoMassModel(50.0, 8.0)
    total = ZmpFamily.from_bases([step_basis(t) for t in times], 0.05)
    motion = walking_swing(times, 0.0, 1.4, 0.06, 0.05, 'bump')
    eq = equivalent_zmp_family(total, motion.x, motion.z, model)
    t = sample_times(np.union1d(motion.z.breaks, times), 1.6)
    for _ in range(5):
        alpha = rng.uniform(-0.3, 0.4, 3)
        p, x = total.zmp(alpha)(t), motion.x.zmp(alpha)
        z, zdd, xdd = motion.z(t), motion.z.derivative(2)(t), x.derivative(2)(t)
        r, g = model.ratio, model.gravity
        direct = (1 + r) * p + r * (xdd * z / g + zdd * (p - x(t)) / g - x(t))
        np.testing.assert_allclose(eq.zmp(alpha)(t), direct, atol=1e-12)


def test_walking_swing_lands_on_the_footholds() -> None:
    """The swing foot of (24) lands at rest on each new foothold and ends at the apex above it."""
    times, end, apex = [0.4, 0.8, 1.2], 1.4, 0.05
    motion = walking_swing(times, 0.0, end, apex, 0.1)
    alpha = np.array([0.2, 0.3, -0.1])
    footholds = 0.1 + np.cumsum(alpha)
    x = motion.x.zmp(alpha)
    v = x.derivative()
    for t, f in zip(times, footholds):
        assert float(x(t - 1e-12)) == pytest.approx(f, abs=1e-9)
        assert abs(float(v(t - 1e-12))) < 1e-6
        assert float(motion.z(t)) == pytest.approx(0.0, abs=1e-12)
    assert float(x(end + 1.0)) == pytest.approx(footholds[-1])
    assert float(motion.z(end + 1.0)) == pytest.approx(apex)
    assert float(x(-1.0)) == pytest.approx(0.1) and float(motion.z(-1.0)) == pytest.approx(apex)
    assert np.all(motion.z.derivative(2)(np.linspace(0, 2, 101)) == 0.0)


def test_without_compensation_the_error_is_reported_with_figure_6_sign() -> None:
    """Without compensation (21) misses the desired ZMP, pulled forward by the swing foot (Fig. 6).

    Where the forward-moving swing foot is ahead of the stance foot (mid-swing, x''_swg = 0)
    the total ZMP lies ahead of the desired one - the destabilising effect of Fig. 6 - and
    the x_swg term of the compensation moves the equivalent ZMP behind the total ZMP there.
    """
    times, end = [0.4, 0.8], 1.0
    model = TwoMassModel(54.0, 6.0)
    total, motion, plain = plan(times, end, 'linear', model, terms=())
    alpha = plain.alpha
    x_swg = motion.x.zmp(alpha)
    t = sample_times(np.union1d(x_swg.breaks, times), 1.4)
    args = (x_swg(t), x_swg.derivative(2)(t), motion.z(t), motion.z.derivative(2)(t), model,
            OMEGA_HEIGHT)
    error = total_zmp(plain.com.com(t), plain.com.com_acceleration(t), *args) - total.zmp(
        alpha)(t)
    assert np.max(np.abs(error)) > 1e-3
    mid = np.array([0.6])  # mid-swing of phase 2: the foot travels from 0 to 0.4 m
    assert float(x_swg(mid)[0]) > float(total.zmp(alpha)(mid)[0]) + 0.1
    assert float(x_swg.derivative(2)(mid)[0]) == pytest.approx(0.0, abs=1e-9)
    mid_args = (x_swg(mid), x_swg.derivative(2)(mid), motion.z(mid),
                motion.z.derivative(2)(mid), model, OMEGA_HEIGHT)
    mid_error = total_zmp(plain.com.com(mid), plain.com.com_acceleration(mid), *mid_args) \
        - total.zmp(alpha)(mid)
    assert mid_error[0] > 1e-3
    x_only = equivalent_zmp_family(total, motion.x, motion.z, model, ('x_swing',))
    assert float(x_only.zmp(alpha)(mid)[0]) < float(total.zmp(alpha)(mid)[0]) - 1e-3


def test_compensation_terms_reduce_the_error_in_turn() -> None:
    """Keeping more terms of (23) lowers the worst total-ZMP error of (21) to zero."""
    times, end = [0.4, 0.8], 1.0
    model = TwoMassModel(54.0, 6.0)
    worst = []
    for terms in ((), ('x_swing',), SWING_TERMS):
        total, motion, d = plan(times, end, 'linear', model, terms=terms)
        x = motion.x.zmp(d.alpha)
        t = sample_times(np.union1d(x.breaks, times), 1.4)
        achieved = total_zmp_along(t, d.com, x, motion.z, model)
        worst.append(np.max(np.abs(achieved - total.zmp(d.alpha)(t))))
    assert worst[0] > worst[1] > 1e-3 and worst[2] < 1e-9


def test_bad_swing_input_is_refused() -> None:
    """Unknown terms, negative masses and non-increasing phases raise InvalidInput."""
    total = ZmpFamily.from_bases([step_basis(0.4)])
    motion = walking_swing([0.4], 0.0, 0.6, 0.05)
    with pytest.raises(InvalidInput, match='unknown swing terms'):
        equivalent_zmp_family(total, motion.x, motion.z, TwoMassModel(50, 5), ('z_swing',))
    with pytest.raises(InvalidInput, match='swing_mass'):
        TwoMassModel(50.0, -1.0)
    with pytest.raises(InvalidInput, match='strictly increasing'):
        walking_swing([0.4, 0.3], 0.0, 0.6, 0.05)
