# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Piecewise polynomials in time, with their exact exponential integrals.

Every basis of the paper (:mod:`bipedplan_ros.core.basis`) is a piecewise polynomial in
time. This module represents them by :class:`PiecewisePolynomial` and integrates them
against the LIP's two exponentials in closed form:

.. math::

    x_u^*(t; f) = \omega \int_t^\infty e^{-\omega(\tau - t)} f(\tau)\, d\tau
    \qquad \text{(eq. (5) of the paper, at any } t\text{)}

    S(t; t_0, f) = \omega \int_{t_0}^t e^{-\omega(t - \tau)} f(\tau)\, d\tau

For one polynomial piece :math:`q` the antiderivatives are exact:
:math:`\omega\int e^{-\omega\tau} q = -e^{-\omega\tau}\sum_j q^{(j)}/\omega^j` and
:math:`\omega\int e^{\omega\tau} q = e^{\omega\tau}\sum_j (-1)^j q^{(j)}/\omega^j`.
No quadrature and no time stepping happen here.
"""

from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np

from .checks import check_finite
from ..exceptions import InvalidInput

ArrayLike = float | Sequence[float] | np.ndarray


def _taylor_shift(coeffs: np.ndarray, delta: float | np.ndarray) -> np.ndarray:
    """Coefficients (ascending) of q(tau + delta) for q given by ``coeffs``.

    ``coeffs`` (..., n) with ``delta`` a scalar or an array broadcasting against
    ``coeffs[..., 0]`` (one shift per row).
    """
    coeffs = np.asarray(coeffs, dtype=float)
    n = coeffs.shape[-1]
    j = np.arange(n)
    binom = np.array([[math.comb(a, b) for b in range(n)] for a in range(n)], dtype=float)
    power = np.clip(j[:, None] - j[None, :], 0, None)                  # j - k
    d = np.asarray(delta, dtype=float)[..., None, None]
    # q(tau + d) = sum_j c_j sum_k binom(j, k) d^(j-k) tau^k
    shift = binom * np.where(j[:, None] >= j[None, :], d ** power, 0.0)
    return np.einsum('...j,...jk->...k', coeffs, shift)


def _derivative_coeffs(coeffs: np.ndarray) -> np.ndarray:
    n = coeffs.shape[-1]
    if n == 1:
        return np.zeros_like(coeffs)
    return coeffs[..., 1:] * np.arange(1, n)


def _exp_sum_coeffs(coeffs: np.ndarray, omega: float, sign: float) -> np.ndarray:
    """Coefficients of sum_j sign^j q^(j) / omega^j (the exponential antiderivative)."""
    out = np.array(coeffs, dtype=float)
    term = np.array(coeffs, dtype=float)
    factor = 1.0
    for _ in range(coeffs.shape[-1] - 1):
        term = _derivative_coeffs(term)
        factor *= sign / omega
        out[..., : term.shape[-1]] += factor * term
    return out


def _horner(coeffs: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Evaluate rows of ascending ``coeffs`` (shape (N, D+1)) at ``tau`` (shape (N,))."""
    out = np.array(coeffs[..., -1], dtype=float)
    for j in range(coeffs.shape[-1] - 2, -1, -1):
        out = out * tau + coeffs[..., j]
    return out


class PiecewisePolynomial:
    """A scalar function of time made of polynomial pieces.

    ``f(t) = before`` for ``t < breaks[0]``; on ``[breaks[k], breaks[k+1])`` (the last piece
    extends to infinity) ``f(t) = sum_j coeffs[k, j] (t - breaks[k])**j``.

    Args:
        breaks: Start times of the pieces [s], shape (K,), strictly increasing, K >= 1.
        coeffs: Ascending coefficients in local time, shape (K, D+1).
        before: Constant value before the first break.
    """

    __slots__ = ('breaks', 'coeffs', 'before')

    def __init__(self, breaks: ArrayLike, coeffs: ArrayLike, before: float = 0.0) -> None:
        breaks = np.atleast_1d(np.asarray(breaks, dtype=float))
        coeffs = np.asarray(coeffs, dtype=float)
        if coeffs.ndim == 1:
            coeffs = coeffs[:, None]
        if breaks.ndim != 1 or breaks.size == 0:
            raise InvalidInput(f'breaks must be a non-empty 1-D array, got shape {breaks.shape}')
        if coeffs.ndim != 2 or coeffs.shape[0] != breaks.size:
            raise InvalidInput(
                f'coeffs must have shape ({breaks.size}, degree+1), got {coeffs.shape}')
        if not np.all(np.isfinite(breaks)):
            raise InvalidInput(f'breaks must be finite, got {breaks.tolist()}')
        if np.any(np.diff(breaks) <= 0.0):
            raise InvalidInput(f'breaks must be strictly increasing, got {breaks.tolist()}')
        if not np.all(np.isfinite(coeffs)):
            raise InvalidInput('coeffs must be finite')
        self.breaks = breaks
        self.coeffs = coeffs
        self.before = check_finite('before', before)

    # ------------------------------------------------------------------ basic algebra
    @classmethod
    def constant(cls, value: float, at: float = 0.0) -> 'PiecewisePolynomial':
        """The constant function ``value``."""
        return cls([at], [[value]], before=value)

    @property
    def degree(self) -> int:
        """Polynomial degree of the pieces."""
        return self.coeffs.shape[1] - 1

    @property
    def final_value(self) -> float:
        """Limit as t -> infinity; the last piece must be constant."""
        last = self.coeffs[-1]
        if np.any(last[1:] != 0.0):
            raise InvalidInput('the last piece is not constant: no final value')
        return float(last[0])

    def _piece_index(self, t: np.ndarray) -> np.ndarray:
        return np.searchsorted(self.breaks, t, side='right') - 1

    def __call__(self, t: ArrayLike) -> np.ndarray:
        """Value at times ``t`` [s] (any shape)."""
        t = np.asarray(t, dtype=float)
        k = self._piece_index(t)
        kc = np.clip(k, 0, None)
        out = _horner(self.coeffs[kc], t - self.breaks[kc])
        return np.where(k < 0, self.before, out)

    def derivative(self, order: int = 1) -> 'PiecewisePolynomial':
        """Derivative of the given order (piecewise; jumps at breaks are not distributions)."""
        coeffs = self.coeffs
        for _ in range(order):
            coeffs = _derivative_coeffs(coeffs)
        before = self.before if order == 0 else 0.0
        return PiecewisePolynomial(self.breaks, coeffs, before)

    def refine(self, breaks: Iterable[float]) -> 'PiecewisePolynomial':
        """The same function on the union of its breaks and ``breaks``, degree padded."""
        merged = np.union1d(self.breaks, np.asarray(list(breaks), dtype=float))
        k = self._piece_index(merged)
        kc = np.clip(k, 0, None)
        out = _taylor_shift(self.coeffs[kc], merged - self.breaks[kc])
        out[k < 0] = 0.0
        out[k < 0, 0] = self.before
        return PiecewisePolynomial(merged, out, self.before)

    def _pad(self, degree: int) -> np.ndarray:
        extra = degree - self.degree
        if extra <= 0:
            return self.coeffs
        return np.hstack([self.coeffs, np.zeros((self.coeffs.shape[0], extra))])

    def _aligned(self, other: 'PiecewisePolynomial'
                 ) -> tuple['PiecewisePolynomial', 'PiecewisePolynomial']:
        """Both functions on the union of their breaks (for piecewise algebra)."""
        a = self.refine(other.breaks)
        b = other.refine(self.breaks)
        return a, b

    def __add__(self, other: 'PiecewisePolynomial | float') -> 'PiecewisePolynomial':
        if not isinstance(other, PiecewisePolynomial):
            c = self.coeffs.copy()
            c[:, 0] += float(other)
            return PiecewisePolynomial(self.breaks, c, self.before + float(other))
        a, b = self._aligned(other)
        deg = max(a.degree, b.degree)
        return PiecewisePolynomial(a.breaks, a._pad(deg) + b._pad(deg), a.before + b.before)

    __radd__ = __add__

    def __neg__(self) -> 'PiecewisePolynomial':
        return PiecewisePolynomial(self.breaks, -self.coeffs, -self.before)

    def __sub__(self, other: 'PiecewisePolynomial | float') -> 'PiecewisePolynomial':
        return self + (-other)

    def __rsub__(self, other: float) -> 'PiecewisePolynomial':
        return (-self) + other

    def __mul__(self, other: 'PiecewisePolynomial | float') -> 'PiecewisePolynomial':
        if not isinstance(other, PiecewisePolynomial):
            s = float(other)
            return PiecewisePolynomial(self.breaks, self.coeffs * s, self.before * s)
        a, b = self._aligned(other)
        coeffs = np.stack([np.convolve(ca, cb) for ca, cb in zip(a.coeffs, b.coeffs)])
        return PiecewisePolynomial(a.breaks, coeffs, a.before * b.before)

    __rmul__ = __mul__

    def shifted(self, delay: float) -> 'PiecewisePolynomial':
        """``f(t - delay)``: the same shape, ``delay`` seconds later."""
        return PiecewisePolynomial(self.breaks + delay, self.coeffs, self.before)

    # ------------------------------------------------------------ exponential integrals
    def x_u_star(self, t: ArrayLike, omega: float) -> np.ndarray:
        r"""Boundedness integral :math:`x_u^*(t; f)` of eq. (5), exact, at times ``t``.

        .. math:: x_u^*(t; f) = \omega \int_t^\infty e^{-\omega(\tau - t)} f(\tau) d\tau

        Args:
            t: Times [s], any shape.
            omega: LIP natural frequency [1/s], > 0.

        Returns:
            Array like ``t`` [same unit as f]; it is the capture point x_u a bounded CoM
            has at ``t`` under this ZMP.
        """
        t = np.asarray(t, dtype=float)
        qm = _exp_sum_coeffs(self.coeffs, omega, 1.0)
        lengths = np.diff(self.breaks)
        # x_u^* at the start of every piece, by backward recursion from the last one.
        start = np.empty(self.breaks.size)
        end_vals = _horner(qm[:-1], lengths) if lengths.size else np.empty(0)
        decay = np.exp(-omega * lengths)
        start[-1] = qm[-1, 0]
        for k in range(self.breaks.size - 2, -1, -1):
            start[k] = qm[k, 0] + decay[k] * (start[k + 1] - end_vals[k])
        # Correction term of each finite piece: X_{k+1} - Qm_k(h_k).
        corr = np.append(start[1:] - end_vals, 0.0)
        k = self._piece_index(t)
        kc = np.clip(k, 0, None)
        tau = t - self.breaks[kc]
        rem = np.append(lengths, np.inf)[kc] - tau
        with np.errstate(over='ignore', invalid='ignore'):
            inside = _horner(qm[kc], tau) + np.where(
                corr[kc] == 0.0, 0.0, np.exp(-omega * rem) * corr[kc])
            lead = np.exp(-omega * (self.breaks[0] - t))
            first = self.before + lead * (start[0] - self.before)
        return np.where(k < 0, first, inside)

    def stable_convolution(self, t0: float, t: ArrayLike, omega: float) -> np.ndarray:
        r"""Stable-side integral :math:`S(t; t_0, f)`, exact, at times ``t >= t0``.

        .. math:: S(t; t_0, f) = \omega \int_{t_0}^t e^{-\omega(t - \tau)} f(\tau) d\tau

        so that the stable coordinate of eq. (2) is
        :math:`x_s(t) = e^{-\omega(t - t_0)} x_s(t_0) + S(t; t_0, f)`.
        """
        t = np.asarray(t, dtype=float)
        t0 = check_finite('t0', t0)
        if np.any(t < t0 - 1e-12):
            raise InvalidInput(f'stable_convolution needs t >= t0={t0}, got min {t.min()}')
        # Segments from t0 on: [t0, next break), then the remaining pieces. Each segment
        # keeps its piece's polynomial and local-time origin.
        first = int(np.searchsorted(self.breaks, t0, side='right'))  # pieces starting > t0
        edges = np.concatenate([[t0], self.breaks[first:]])
        if first == 0:
            lead = np.zeros((1, self.coeffs.shape[1]))
            lead[0, 0] = self.before
            coeffs = np.vstack([lead, self.coeffs])
            origin = np.concatenate([[t0], self.breaks])
        else:
            coeffs = self.coeffs[first - 1:]
            origin = self.breaks[first - 1:]
        breaks = edges
        qp = _exp_sum_coeffs(coeffs, omega, -1.0)
        lengths = np.diff(breaks)
        start_q = _horner(qp, breaks - origin)
        end_q = _horner(qp[:-1], breaks[1:] - origin[:-1])
        decay = np.exp(-omega * lengths)
        g = np.zeros(breaks.size)  # S at each piece start; S(t0) = 0
        for m in range(lengths.size):
            g[m + 1] = decay[m] * (g[m] - start_q[m]) + end_q[m]
        m = np.clip(np.searchsorted(breaks, t, side='right') - 1, 0, None)
        return (np.exp(-omega * (t - breaks[m])) * (g[m] - start_q[m])
                + _horner(qp[m], t - origin[m]))

    def __repr__(self) -> str:
        return (f'PiecewisePolynomial(breaks={self.breaks.tolist()}, '
                f'coeffs={self.coeffs.tolist()}, before={self.before})')
