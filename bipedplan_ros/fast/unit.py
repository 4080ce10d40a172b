# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The unit ZMP transition and its exact LIP integrals, as numpy formulas and kernel numbers.

The planner's ZMP is a sum of unit transitions (the Heaviside step, or the cubic of Fig. 1
over a double-support window ``d``; :func:`~bipedplan_ros.core.basis.cubic_coefficients` is
its one definition). For relative time :math:`s = t - \tau`:

.. math::

    x_u^*(s) = \omega\int_s^\infty e^{-\omega(r-s)}u(r)\,dr, \qquad
    F(s) = \omega\int_{-\infty}^s e^{-\omega(s-r)}u(r)\,dr.

Inside the window, with :math:`q_{u,s} = u \pm u'/\omega + u''/\omega^2 \pm u'''/\omega^3`,
:math:`x_u^* = q_u(s) + e^{-\omega(d-s)}(1 - q_u(d))` and
:math:`F = q_s(s) - e^{-\omega s} q_s(0)`; before it :math:`x_u^* = \kappa e^{\omega s}`,
after it :math:`x_u^* = 1`, :math:`F = 1 + e^{-\omega(s-d)}(F(d) - 1)`.

:func:`unit_constants` puts what the kernels need in one array (layout below);
:class:`UnitTransition` evaluates the same formulas with numpy over any array of times
(the reference of the kernels, and the evaluation where they do not apply).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ._jit import kernel, V
from ..core.basis import cubic_coefficients

if TYPE_CHECKING:                       # (pieces builds on this module)
    from .pieces import PieceMap

# Layout of the constants array: omega, d, kappa = x_u*(0), tail = (1 - q_u(d)) e^{-w d},
# settle = (F(d) - 1) e^{w d}, qs0 = q_s(0), the ascending coefficients of u, q_u and q_s
# (4 each), gap = 1 - q_u(d).
W, D, KAPPA, TAIL, SETTLE, QS0, U_C, Q_U, Q_S, GAP = 0, 1, 2, 3, 4, 5, 6, 10, 14, 18
N_CONSTANTS = 19
MIN_WINDOW = 1e-6        # [s] shorter double-support windows are planned as steps


def unit_constants(window: float, omega: float) -> np.ndarray:
    """The constants array (layout above) of the unit transition.

    The transition takes ``window`` [s] (0: the step), for natural frequency ``omega`` [1/s].
    """
    w, d = float(omega), float(window)
    out = np.zeros(N_CONSTANTS)
    out[W], out[D] = w, d
    if d <= 0.0:
        out[KAPPA], out[SETTLE] = 1.0, -1.0        # F(s) = 1 - e^{-w s}
        return out
    u = np.asarray(cubic_coefficients(d), dtype=float)     # the cubic of Fig. 1 on [0, d]
    derivatives = [u]
    for _ in range(3):
        derivatives.append(np.append(np.polynomial.polynomial.polyder(derivatives[-1]), 0.0))
    even = derivatives[0] + derivatives[2] / w**2
    odd = derivatives[1] / w + derivatives[3] / w**3
    q_u, q_s = even + odd, even - odd
    qu_d = float(np.polynomial.polynomial.polyval(d, q_u))
    gap = 1.0 - qu_d
    f_end = float(np.polynomial.polynomial.polyval(d, q_s)) - math.exp(-w * d) * q_s[0]
    out[KAPPA] = q_u[0] + math.exp(-w * d) * gap
    out[TAIL] = gap * math.exp(-w * d)
    out[SETTLE] = (f_end - 1.0) * math.exp(w * d)
    out[QS0] = q_s[0]
    out[U_C:U_C + 4], out[Q_U:Q_U + 4], out[Q_S:Q_S + 4] = u, q_u, q_s
    out[GAP] = gap
    return out


def _cubic(coeffs: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The cubic with ascending ``coeffs`` at ``c`` (Horner)."""
    return ((coeffs[3] * c + coeffs[2]) * c + coeffs[1]) * c + coeffs[0]


class UnitTransition:
    """The unit transition of one window and omega, evaluated with numpy.

    ``value(s)``, ``x_u_star(s)`` and ``filtered(s)`` (F of the module docstring) at any
    array of relative times ``s = t - tau``; ``consts`` is the kernels' array.
    """

    def __init__(self, window: float, omega: float) -> None:
        self.consts = unit_constants(window, omega)
        self.d = float(window)
        self.w = float(omega)
        self._pieces = None

    def _inside(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """value, x_u* and F at ``c`` in [0, d] (the window)."""
        k, w, d = self.consts, self.w, self.d
        value = _cubic(k[U_C:U_C + 4], c)
        x_u = _cubic(k[Q_U:Q_U + 4], c) + np.exp(-w * (d - c)) * k[GAP]
        filt = _cubic(k[Q_S:Q_S + 4], c) - np.exp(-w * c) * k[QS0]
        return value, x_u, filt

    def all(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # noqa: A003
        """``value``, ``x_u_star`` and ``filtered`` at once (one pass over ``s``)."""
        w, d, k = self.w, self.d, self.consts
        before = k[KAPPA] * np.exp(w * np.minimum(s, 0.0))
        if d <= 0.0:
            value = (s >= 0.0).astype(float)
            x_u = np.where(s < 0.0, before, 1.0)
            filt = np.where(s > 0.0, 1.0 - np.exp(-w * np.maximum(s, 0.0)), 0.0)
            return value, x_u, filt
        value, x_u, filt = self._inside(np.clip(s, 0.0, d))
        after = s >= d
        f_end = 1.0 + k[SETTLE] * math.exp(-w * d)
        f_after = 1.0 + np.exp(-w * np.maximum(s - d, 0.0)) * (f_end - 1.0)
        return (value, np.where(s < 0.0, before, np.where(after, 1.0, x_u)),
                np.where(s <= 0.0, 0.0, np.where(after, f_after, filt)))

    def value(self, s: np.ndarray) -> np.ndarray:
        """The transition u(s): 0 before, 1 after the window."""
        return self.all(s)[0]

    def x_u_star(self, s: np.ndarray) -> np.ndarray:
        """:math:`x_u^*(s)` of the unit transition."""
        return self.all(s)[1]

    def filtered(self, s: np.ndarray) -> np.ndarray:
        """:math:`F(s)` of the unit transition."""
        return self.all(s)[2]

    def boundedness_weights(self, t: float, times: np.ndarray) -> np.ndarray:
        r"""psi_k = X_k - X_{k+1} (X_0 = 1, X_{K+1} = 0) with X_k = ``x_u_star(t - times[k])``.

        :math:`x_u^*(t) = \sum_k \psi_k v_k` for a ZMP moving onto the targets v_1..v_K at
        ``times`` from v_0 (compiled: :func:`boundedness_weights`). ``times`` (K,) float64.
        """
        psi = np.empty(times.shape[0] + 1)
        boundedness_weights(float(t), times, self.consts, psi)
        return psi

    @property
    def pieces(self) -> PieceMap:
        """The per-piece evaluation's buffers maker (:class:`~.pieces.PieceMap`)."""
        if self._pieces is None:
            from .pieces import PieceMap     # (built on this module)

            self._pieces = PieceMap(self)
        return self._pieces


@kernel(f'void(float64, {V}, {V}, {V})')
def boundedness_weights(t: float, times: np.ndarray, consts: np.ndarray,
                        psi: np.ndarray) -> None:
    r"""psi_k = X_k - X_{k+1} (X_0 = 1, X_{K+1} = 0).

    X_k = :math:`x_u^*(t - \tau_k)` of the unit transition ``consts``
    (:meth:`UnitTransition.x_u_star`, one sample at a time), for the K transitions at ``times``;
    written to ``psi`` (K + 1,).
    """
    w, d, kappa, gap = consts[W], consts[D], consts[KAPPA], consts[GAP]
    prev = 1.0
    for k in range(times.shape[0]):
        x = t - times[k]
        if x < 0.0:
            value = kappa * math.exp(w * x)
        elif x >= d:
            value = 1.0
        else:
            value = ((consts[Q_U + 3] * x + consts[Q_U + 2]) * x + consts[Q_U + 1]) * x \
                + consts[Q_U] + math.exp(-w * (d - x)) * gap
        psi[k] = prev - value
        prev = value
    psi[times.shape[0]] = prev
