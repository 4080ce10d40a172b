# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Swing-leg compensation: eq. (21)-(24) of the paper.

Two masses, the body :math:`M` at :math:`(x_c, z_c)` and the swing leg :math:`m` at
:math:`(x_{swg}, z_{swg})`, share the total ZMP through the moment balance (21),

.. math::

    -M z_c \ddot x_c = m z_{swg} \ddot x_{swg} - Mg(x_c - x^{tot}_{zmp})
    - mg(x_{swg} - x^{tot}_{zmp}) + m(x^{tot}_{zmp} - x_{swg}) \ddot z_{swg}.

For a known swing motion the body obeys the LIP (22) driven by the *equivalent* ZMP (23),

.. math::

    x^{eq}_{zmp} = \frac{m+M}{M} x^{tot,des}_{zmp} + \frac{m}{M}\left(
    \ddot x_{swg}\frac{z_{swg}}{g} + \ddot z_{swg}\frac{x^{tot,des}_{zmp} - x_{swg}}{g}
    - x_{swg}\right).

With :math:`x_{swg} = x_{swg,0} + \sum_i \alpha_i q_i` (24) and a height profile that does
not depend on :math:`\alpha`, :math:`x^{eq}_{zmp}` is affine in :math:`\alpha`: this module
builds it as a :class:`~bipedplan_ros.core.family.ZmpFamily`, so the design of
:mod:`bipedplan_ros.core.design` stays linear. All positions are in one fixed frame; (21) only
involves differences of positions, so it holds in any frame.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence

import numpy as np

from .basis import ArrayLike, bump_height, linear_height, PiecewisePolynomial, quintic_basis
from .constants import GRAVITY
from .family import ZmpFamily
from .lip import LipTrajectory
from ..exceptions import InvalidInput

#: The terms of (23) a design can keep: the static swing-mass term
#: :math:`\frac{m}{M}(x^{tot} - x_{swg})`, the horizontal acceleration term
#: :math:`\frac{m}{M}\ddot x_{swg} z_{swg}/g` and the vertical one
#: :math:`\frac{m}{M}\ddot z_{swg}(x^{tot} - x_{swg})/g`.
SWING_TERMS = ('x_swing', 'x_swing_acceleration', 'z_swing_acceleration')

HEIGHT_PROFILES = ('linear', 'bump')


@dataclass(frozen=True)
class TwoMassModel:
    """Masses of the two-mass model of Section III-D.

    Attributes:
        body_mass: :math:`M` [kg], the upper body whose CoM follows the LIP.
        swing_mass: :math:`m` [kg], the swinging foot/leg.
        gravity: :math:`g` [m/s^2].
    """

    body_mass: float
    swing_mass: float
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        for name in ('body_mass', 'gravity'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise InvalidInput(f'{name} must be positive and finite, got {value!r}')
        if not (math.isfinite(self.swing_mass) and self.swing_mass >= 0.0):
            raise InvalidInput(f'swing_mass must be >= 0 and finite, got {self.swing_mass!r}')

    @property
    def ratio(self) -> float:
        """:math:`m/M` [-]."""
        return self.swing_mass / self.body_mass


def equivalent_zmp_family(total: ZmpFamily, swing_x: ZmpFamily, swing_z: PiecewisePolynomial,
                          model: TwoMassModel,
                          terms: Sequence[str] = SWING_TERMS) -> ZmpFamily:
    r"""The equivalent ZMP (23) as an affine family in the same :math:`\alpha`.

    .. math::

        x^{eq} = x^{tot} + \frac{m}{M}\Big[\underbrace{(x^{tot} - x_{swg})}_{x\_swing}
        + \underbrace{\ddot x_{swg} z_{swg}/g}_{x\_swing\_acceleration}
        + \underbrace{\ddot z_{swg}(x^{tot} - x_{swg})/g}_{z\_swing\_acceleration}\Big]

    With all three terms this is exactly (23); with none it is the plain LIP (no
    compensation); the middle panel of Fig. 6 keeps ``x_swing`` only.

    Args:
        total: Desired total ZMP family :math:`x^{tot,des}` [m].
        swing_x: Swing-foot horizontal family (24) [m], same parameters.
        swing_z: Swing-foot height :math:`z_{swg}(t)` [m], independent of :math:`\alpha`.
        model: Masses and gravity.
        terms: Which terms of (23) to keep, a subset of :data:`SWING_TERMS`.

    Raises:
        InvalidInput: an unknown term or families of different sizes.
    """
    unknown = [t for t in terms if t not in SWING_TERMS]
    if unknown:
        raise InvalidInput(f'unknown swing terms {unknown}; choose from {list(SWING_TERMS)}')
    if total.size != swing_x.size:
        raise InvalidInput(f'total ZMP family has {total.size} parameters, swing family '
                           f'{swing_x.size}')
    r = model.ratio
    g = model.gravity
    z_acc = swing_z.derivative(2)

    def combine(p: PiecewisePolynomial, x: PiecewisePolynomial) -> PiecewisePolynomial:
        out = p
        if 'x_swing' in terms:
            out = out + (p - x) * r
        if 'x_swing_acceleration' in terms:
            out = out + x.derivative(2) * swing_z * (r / g)
        if 'z_swing_acceleration' in terms:
            out = out + z_acc * (p - x) * (r / g)
        return out

    return ZmpFamily(combine(total.offset, swing_x.offset),
                     tuple(combine(p, x) for p, x in zip(total.bases, swing_x.bases)))


def total_zmp(body_position: ArrayLike, body_acceleration: ArrayLike,
              swing_position: ArrayLike, swing_acceleration: ArrayLike,
              swing_height: ArrayLike, swing_height_acceleration: ArrayLike,
              model: TwoMassModel, com_height: float) -> np.ndarray:
    r"""Total ZMP of the two-mass model from the moment balance (21) [m].

    .. math::

        x^{tot}_{zmp} = \frac{M(g x_c - z_c \ddot x_c)
        + m(g x_{swg} - z_{swg}\ddot x_{swg} + x_{swg}\ddot z_{swg})}
        {Mg + mg + m\ddot z_{swg}}

    Args:
        body_position: :math:`x_c` [m].
        body_acceleration: :math:`\ddot x_c` [m/s^2].
        swing_position: :math:`x_{swg}` [m].
        swing_acceleration: :math:`\ddot x_{swg}` [m/s^2].
        swing_height: :math:`z_{swg}` [m].
        swing_height_acceleration: :math:`\ddot z_{swg}` [m/s^2].
        model: Masses and gravity.
        com_height: Constant body CoM height :math:`z_c` [m].
    """
    M, m, g = model.body_mass, model.swing_mass, model.gravity
    xc, ac = np.asarray(body_position, float), np.asarray(body_acceleration, float)
    xs, axs = np.asarray(swing_position, float), np.asarray(swing_acceleration, float)
    zs, azs = np.asarray(swing_height, float), np.asarray(swing_height_acceleration, float)
    numerator = M * (g * xc - com_height * ac) + m * (g * xs - zs * axs + xs * azs)
    return numerator / (M * g + m * g + m * azs)


def total_zmp_along(t: ArrayLike, body: LipTrajectory, swing_x: PiecewisePolynomial,
                    swing_z: PiecewisePolynomial, model: TwoMassModel) -> np.ndarray:
    r"""Total ZMP (21) [m] at times ``t`` [s] for a body motion and a swing-foot motion.

    The body acceleration is the LIP's, :math:`\ddot x_c = \omega^2 (x_c - p)` with the ZMP
    ``body`` is driven by; the swing accelerations are the exact second derivatives of the
    piecewise polynomials (between their breaks). The body CoM height is
    :math:`z_c = g / \omega^2`.
    """
    t = np.asarray(t, dtype=float)
    return total_zmp(body.com(t), body.com_acceleration(t), swing_x(t),
                     swing_x.derivative(2)(t), swing_z(t), swing_z.derivative(2)(t), model,
                     model.gravity / body.omega**2)


# ----------------------------------------------------------------- the walking swing foot
def _window(f: PiecewisePolynomial, start: float, end: float = math.inf) -> PiecewisePolynomial:
    """``f`` on ``[start, end)`` and 0 elsewhere."""
    cuts = [start] + ([end] if math.isfinite(end) else [])
    g = f.refine(cuts)
    keep = (g.breaks >= start - 1e-15) & (g.breaks < end)
    return PiecewisePolynomial(g.breaks, np.where(keep[:, None], g.coeffs, 0.0), 0.0)


def _constant_on(value: float, start: float, end: float = math.inf) -> PiecewisePolynomial:
    """``value`` on ``[start, end)`` and 0 elsewhere."""
    return _window(PiecewisePolynomial.constant(value, start), start, end)


def _zero() -> PiecewisePolynomial:
    """The zero function."""
    return PiecewisePolynomial.constant(0.0)


@dataclass(frozen=True)
class SwingMotion:
    r"""A swing-foot motion linear in the step lengths.

    Attributes:
        x: Horizontal family :math:`x_{swg} = x_{swg,0} + \sum_i \alpha_i q_i` (24) [m].
        z: Height :math:`z_{swg}(t)` [m], the same for every step length.
        phases: Boundaries of the swing phases [s].
    """

    x: ZmpFamily
    z: PiecewisePolynomial
    phases: tuple[float, ...]


def walking_swing(step_times: Sequence[float], start_time: float, end_time: float,
                  apex: float, initial_foothold: float = 0.0,
                  height_profile: str = 'linear') -> SwingMotion:
    r"""The swing foot of a point-foot walk, as in Section IV-C.

    Footholds are :math:`f_0` (``initial_foothold``) and :math:`f_j = f_0 + \sum_{i \le j}
    \alpha_i`. Phase 1, ``[start_time, t_1]``, starts still at height ``apex`` right above
    the stance foot and lands on :math:`f_1`; phase :math:`j` (``[t_{j-1}, t_j]``) lifts the
    foot from :math:`f_{j-2}` and lands it on :math:`f_j`; the last phase,
    ``[t_N, end_time]``, brings the foot from :math:`f_{N-1}` to rest at ``apex`` above the
    new stance foot :math:`f_N`. Horizontally each phase is the rest-to-rest quintic of
    Fig. 5, so :math:`x_{swg}` is linear in :math:`\alpha` (24); vertically the height is
    either piecewise linear (``'linear'``, :math:`\ddot z_{swg} = 0` as in IV-C) or the
    smooth quartic bump of :func:`~bipedplan_ros.core.basis.bump_height` (``'bump'``,
    :math:`\ddot z_{swg} \ne 0`).

    Args:
        step_times: Touchdown times :math:`t_1 < \dots < t_N` [s].
        start_time: Start of the first phase [s], before :math:`t_1`.
        end_time: End of the last phase [s], after :math:`t_N`.
        apex: Swing height [m], >= 0.
        initial_foothold: :math:`f_0` [m].
        height_profile: ``'linear'`` or ``'bump'``.

    Raises:
        InvalidInput: non-increasing times, a negative apex or an unknown profile.
    """
    times = [float(t) for t in step_times]
    if not times:
        raise InvalidInput('a walking swing needs at least one step')
    phases = [float(start_time)] + times + [float(end_time)]
    if not all(math.isfinite(t) for t in phases):
        raise InvalidInput(f'swing phase times must be finite, got {phases}')
    if any(b <= a for a, b in zip(phases, phases[1:])):
        raise InvalidInput(f'swing phase times must be strictly increasing: start '
                           f'{start_time}, steps {times}, end {end_time}')
    if not (math.isfinite(apex) and apex >= 0.0):
        raise InvalidInput(f'swing apex must be >= 0, got {apex!r}')
    if height_profile not in HEIGHT_PROFILES:
        raise InvalidInput(f'height_profile must be one of {list(HEIGHT_PROFILES)}, got '
                           f'{height_profile!r}')
    x = ZmpFamily.from_bases(_swing_bases(phases), initial_foothold)
    z = _swing_height(phases, apex, height_profile)
    return SwingMotion(x, z, tuple(phases))


def _swing_bases(phases: list[float]) -> list[PiecewisePolynomial]:
    r"""The horizontal bases :math:`q_i` of (24), one per step, over the swing phases.

    The coefficient of :math:`\alpha_i` on phase k (1..n+1) is 1 if i <= k-2, the quintic
    of that phase if k-2 < i <= k, else 0; after the last phase 1.
    """
    n = len(phases) - 2
    bases = []
    for i in range(1, n + 1):
        q = _zero()
        for k in range(1, n + 2):
            a, b = phases[k - 1], phases[k]
            if i <= k - 2:
                q = q + _constant_on(1.0, a, b)
            elif i <= k:
                q = q + _window(quintic_basis(a, b), a, b)
        q = q + _constant_on(1.0, phases[-1])
        bases.append(q)
    return bases


def _swing_height(phases: list[float], apex: float, height_profile: str
                  ) -> PiecewisePolynomial:
    """The swing height: apex before, down in phase 1, up and down in the middle phases.

    Up at the end; piecewise linear or made of bumps.
    """
    n = len(phases) - 2
    z = PiecewisePolynomial([phases[0]], np.zeros((1, 1)), before=apex)
    z = z + _constant_on(apex, phases[-1])
    for k in range(1, n + 2):
        a, b = phases[k - 1], phases[k]
        if height_profile == 'linear':
            mid = 0.5 * (a + b)
            if k == 1:
                piece = _window(linear_height(a, b, apex, 0.0), a, b)
            elif k == n + 1:
                piece = _window(linear_height(a, b, 0.0, apex), a, b)
            else:
                piece = (_window(linear_height(a, mid, 0.0, apex), a, mid)
                         + _window(linear_height(mid, b, apex, 0.0), mid, b))
        else:
            if k == 1:
                piece = _window(bump_height(2.0 * a - b, b, apex), a, b)
            elif k == n + 1:
                piece = _window(bump_height(a, 2.0 * b - a, apex), a, b)
            else:
                piece = _window(bump_height(a, b, apex), a, b)
        z = z + piece
    return z
