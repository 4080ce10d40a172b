# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Swing-leg compensation online: the terms of the equivalent ZMP (23) of each swing.

During the swing of a step (lift-off after the double support, landing at its touchdown)
the swing foot moves from its previous foothold to the new one along the rest-to-rest
quintic of Fig. 5 (24) at the height of :func:`~bipedplan_ros.core.basis.bump_coefficients`
— the profiles of :mod:`bipedplan_ros.core.swing`. With :math:`k = m/M` and
:math:`A = 1 + \ddot z/g`, (23) adds :math:`k[A (v - x_{swg}) + \ddot x_{swg} z / g]` to the
ZMP, linear in the stance target ``v`` and the two footholds: three polynomials times
three affine functions of the QP's variables, whose boundedness integrals (the exact
:meth:`~bipedplan_ros.core.basis.PiecewisePolynomial.x_u_star`) enter the equality.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from .horizon import Horizon
from .params import PlannerParams
from ..core.basis import bump_coefficients, PiecewisePolynomial, quintic_coefficients
from ..core.footsteps import Footstep

P = np.polynomial.polynomial
COEFFICIENTS = 10        # length of the terms' coefficient rows (degree 9 at most)


class SwingTerm(NamedTuple):
    """One term of (23): ``poly(t) * (base + map @ a)`` on the swing's interval."""

    chi: float                   # x_u*(t) of ``poly``
    target: tuple                # (base (2,), map (2, n)) of the affine factor
    poly: PiecewisePolynomial    # the polynomial on [lift-off, landing], zero elsewhere


@functools.lru_cache(maxsize=64)
def swing_coefficients(duration: float, apex: float, gravity: float,
                       mass_ratio: float) -> np.ndarray:
    """Local-time polynomials (rows) multiplying the stance target.

    The previous and the new foothold in the swing terms of (23), for a swing of ``duration`` [s].
    """
    q = quintic_coefficients(duration)                           # x: (24), 0 -> 1
    z = bump_coefficients(duration, apex)                        # z: 0 -> apex -> 0
    q2 = P.polyder(q, 2)
    a = P.polyadd([1.0], P.polyder(z, 2) / gravity)             # 1 + z''/g
    acc = P.polymul(q2, z) / gravity                            # x''_swg z / g (unit)
    c_stance = mass_ratio * a
    c_prev = mass_ratio * P.polysub(-P.polymul(a, P.polysub([1.0], q)), acc)
    c_new = mass_ratio * P.polyadd(-P.polymul(a, q), acc)
    out = np.array([np.pad(c, (0, COEFFICIENTS - len(c))) for c in (c_stance, c_prev, c_new)])
    out.setflags(write=False)
    return out


def swing_terms(t: float, hz: Horizon, feet: dict[str, Footstep], params: PlannerParams,
                window: float) -> list[list[SwingTerm]]:
    """The terms of (23) of every swing of the horizon ``hz`` not yet landed at ``t``.

    Three per swing: stance target, previous foothold, new foothold.
    """
    p = params
    entries = hz.entries
    k_m = p.swing_leg_mass / (p.total_mass - p.swing_leg_mass)
    zero = np.zeros((2, hz.qp.n))

    def foothold(j: int) -> tuple[np.ndarray, np.ndarray]:
        if j in hz.free_pos:
            return hz.last_fixed, hz.z_map[hz.free_pos[j]]
        return entries[j].foot.position, zero

    out = []
    for i, e in enumerate(entries):
        if e.shift or e.time <= t:
            continue
        lift = (entries[i - 1].time + window if i >= 1
                else e.time - (p.step_duration - window))
        if e.time - lift <= 1e-6:
            continue
        prev = next((foothold(j) for j in range(i - 1, -1, -1)
                     if entries[j].foot.side == e.foot.side and not entries[j].prep),
                    (feet[e.foot.side].position, zero))
        coeffs = swing_coefficients(round(e.time - lift, 12), p.swing_height, p.gravity, k_m)
        terms = []
        for c, target in zip(coeffs, ((hz.qp.base[i], hz.qp.bmat[i]), prev, foothold(i))):
            poly = PiecewisePolynomial([lift, e.time], [c, np.zeros_like(c)])
            terms.append(SwingTerm(float(poly.x_u_star(t, p.omega)), target, poly))
        out.append(terms)
    return out


def add_to_equality(terms: list[list[SwingTerm]], e_mat: np.ndarray,
                    beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The boundedness equality ``E a = beta`` with the swing terms' integrals added.

    The body CoM follows the equivalent ZMP (23).
    """
    for swing in terms:
        for chi, (b0, bm), _ in swing:
            e_mat = e_mat + chi * bm
            beta = beta - chi * b0
    return e_mat, beta


def equivalent_zmp(zmp: tuple[PiecewisePolynomial, PiecewisePolynomial],
                   terms: list[list[SwingTerm]],
                   a: np.ndarray) -> tuple[PiecewisePolynomial, PiecewisePolynomial]:
    """The equivalent ZMP (23) per axis for the solution ``a``.

    The ZMP plus every swing's terms on its (disjoint) interval, as one polynomial per axis.
    """
    breaks: list[float] = []
    cx: list[np.ndarray] = []
    cy: list[np.ndarray] = []
    for swing in terms:
        poly = swing[0].poly
        sx = sum(float((b0 + bm @ a)[0]) * q.coeffs[0] for _, (b0, bm), q in swing)
        sy = sum(float((b0 + bm @ a)[1]) * q.coeffs[0] for _, (b0, bm), q in swing)
        if breaks and breaks[-1] > poly.breaks[0] + 1e-12:
            continue
        if breaks and abs(breaks[-1] - poly.breaks[0]) <= 1e-12:
            breaks.pop()
            cx.pop()
            cy.pop()
        breaks += [poly.breaks[0], poly.breaks[1]]
        cx += [sx, np.zeros_like(sx)]
        cy += [sy, np.zeros_like(sy)]
    return zmp[0] + PiecewisePolynomial(breaks, cx), zmp[1] + PiecewisePolynomial(breaks, cy)
