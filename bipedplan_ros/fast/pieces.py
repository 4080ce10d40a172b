# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""A plan's ZMP, CoM, CoM velocity and capture point in closed form, piece by piece.

With non-overlapping transitions, time splits into pieces at the breaks (every
:math:`\tau_k`, and every :math:`\tau_k + d` for the cubic). On a piece the ZMP is
:math:`V + J_w u(c)` (:math:`c` the time since the piece began, :math:`J_w` the jump under
way, 0 between transitions) and the LIP solution from the plan's state is

.. math::

    x_u = V + J_w q_u(c) + \alpha E,\qquad x_s = V + J_w q_s(c) + \beta / E,\qquad
    E = e^{\omega (t - t_{ref})},

(:mod:`.unit` for :math:`q_{u,s}`). :math:`\alpha` sums the transitions still to come,
:math:`\kappa J_k / h_k` with :math:`h_k = e^{\omega(\tau_k - t_{ref})}`, and the running
window's tail :math:`(1 - q_u(d)) e^{-\omega d} J_m / h_m`; :math:`\beta` the completed
windows' :math:`(F(d) - 1) e^{\omega d} h_k J_k` and the running one's
:math:`-q_s(0) h_m J_m`; both also hold the state's share, constant over the pieces. The
CoM is :math:`(x_u + x_s)/2`, its velocity :math:`\omega (x_u - x_s)/2`.

:func:`superposition` is the same closed form summed over all transitions at once, with
numpy: the reference of these kernels, and the evaluation when transitions overlap.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_helper, kernel, M, T, V
from .status import OK, OVERLAP, TOO_FAR
from .unit import D, KAPPA, Q_S, Q_U, QS0, SETTLE, TAIL, U_C, UnitTransition, W

TABLE_EXPONENT = 600.0  # largest omega |tau_k - t_ref| of the tables (e^600 ~ 1e260: exact)
EXP_CLIP = 700.0        # omega |t - t_ref| at which the growing exponential is capped


class PieceMap:
    """The buffers of the per-piece tables of one unit transition."""

    def __init__(self, unit: UnitTransition) -> None:
        self.consts = unit.consts
        self.d = unit.d
        self.n_steps = 2 if unit.d > 0.0 else 1      # breaks per transition

    def buffers(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Empty (breaks, piece starts, sources) of the tables of ``k`` transitions."""
        n = self.n_steps * k
        return np.empty(n), np.empty(n + 1 if self.n_steps == 2 else 0), np.empty((2, 4, n + 1))


@kernel(f'void({M}, {T}, {V}, {M})')
def affine_rows(base: np.ndarray, maps: np.ndarray, a: np.ndarray, out: np.ndarray) -> None:
    """``out = base + maps @ a`` for ``base`` (R, 2) and ``maps`` (R', 2, n).

    The rows from R' on do not depend on ``a`` and are copied from ``base``.
    """
    dependent = maps.shape[0]
    for r in range(base.shape[0]):
        for c in range(2):
            s = base[r, c]
            if r < dependent:
                for j in range(a.shape[0]):
                    s += maps[r, c, j] * a[j]
            out[r, c] = s


@inline_helper
def _fill_sources(times: np.ndarray, values: np.ndarray, t_ref: float, consts: np.ndarray,
                  steps: int, sources: np.ndarray) -> None:
    """The sources (V, J_w, beta, alpha) of every piece, before the state's shift."""
    w, kappa, tail = consts[W], consts[KAPPA], consts[TAIL]
    settle, qs0 = consts[SETTLE], consts[QS0]
    n = times.shape[0]
    h = np.empty(n)
    for k in range(n):
        h[k] = math.exp(w * (times[k] - t_ref))
    coming = np.zeros(n + 1)                    # sum_{k >= m} J_k / h_k
    for a in range(2):
        for k in range(n - 1, -1, -1):
            coming[k] = coming[k + 1] + (values[k + 1, a] - values[k, a]) / h[k]
        done = 0.0                              # sum_{k < m} h_k J_k
        for m in range(n + 1):
            p = steps * m
            sources[a, 0, p] = values[m, a]
            sources[a, 1, p] = 0.0
            sources[a, 2, p] = settle * done
            sources[a, 3, p] = kappa * coming[m]
            if m < n:
                jump = values[m + 1, a] - values[m, a]
                if steps == 2:
                    sources[a, 0, p + 1] = values[m, a]
                    sources[a, 1, p + 1] = jump
                    sources[a, 2, p + 1] = settle * done - qs0 * h[m] * jump
                    sources[a, 3, p + 1] = kappa * coming[m + 1] + tail * jump / h[m]
                done += h[m] * jump


@inline_helper
def _shift_to_state(times: np.ndarray, t_ref: float, t0: float, position: np.ndarray,
                    velocity: np.ndarray, consts: np.ndarray, steps: int,
                    sources: np.ndarray) -> None:
    """Shift every piece's beta and alpha so that ``t0``'s piece has the state's.

    The others keep their differences to it.
    """
    w, d = consts[W], consts[D]
    n = times.shape[0]
    begun = 0                                   # transitions begun by t0 (bisect right)
    while begun < n and times[begun] <= t0:
        begun += 1
    start = steps * begun
    c = 0.0
    if steps == 2 and begun > 0 and t0 < times[begun - 1] + d:
        start -= 1                              # inside the window of the last begun
        c = t0 - times[begun - 1]
    q_u = consts[Q_U:Q_U + 4]
    q_s = consts[Q_S:Q_S + 4]
    qu_c = ((q_u[3] * c + q_u[2]) * c + q_u[1]) * c + q_u[0]
    qs_c = ((q_s[3] * c + q_s[2]) * c + q_s[1]) * c + q_s[0]
    grow = math.exp(w * (t0 - t_ref))
    for a in range(2):
        v = sources[a, 0, start]
        j = sources[a, 1, start]
        u = velocity[a] / w
        shift_beta = (position[a] - u - v - j * qs_c) * grow - sources[a, 2, start]
        shift_alpha = (position[a] + u - v - j * qu_c) / grow - sources[a, 3, start]
        for p in range(sources.shape[2]):
            sources[a, 2, p] += shift_beta
            sources[a, 3, p] += shift_alpha


@kernel(f'int64({V}, {M}, float64, float64, {V}, {V}, {V}, {V}, {V}, {T})')
def piece_tables(times: np.ndarray, values: np.ndarray, t_ref: float, t0: float,
                 position: np.ndarray, velocity: np.ndarray, consts: np.ndarray,
                 breaks: np.ndarray, starts: np.ndarray, sources: np.ndarray) -> int:
    r"""The per-piece tables (module docstring) of a ZMP moving onto ``values``.

    The ZMP moves onto ``values[k + 1]`` at ``times[k]`` (K,) from ``values[0]`` (rows beyond K are
    not read); the tables are those of the solution through ``(position, velocity)`` at ``t0``,
    exponentials relative to ``t_ref``.

    Writes ``breaks`` (every :math:`\tau_k`, and :math:`\tau_k + d` for the cubic),
    ``starts`` (the cubic's piece starts; empty for the step) and ``sources`` (axis,
    V/J_w/beta/alpha, piece). Returns OK, OVERLAP when a transition begins before the
    previous one ended, TOO_FAR when :math:`\omega |\tau - t_{ref}|` or
    :math:`\omega |t_0 - t_{ref}|` exceeds TABLE_EXPONENT (the exponentials would not be
    exact).
    """
    w, d = consts[W], consts[D]
    n = times.shape[0]
    steps = 2 if d > 0.0 else 1
    end = -np.inf
    for k in range(n):
        tk = times[k]
        if tk < end:
            return OVERLAP
        end = tk + d
        if steps == 2:
            breaks[2 * k] = tk
            breaks[2 * k + 1] = end
        else:
            breaks[k] = tk
    if ((n and w * max(t_ref - times[0], end - t_ref) > TABLE_EXPONENT)
            or w * abs(t0 - t_ref) > TABLE_EXPONENT):
        return TOO_FAR
    if steps == 2:
        starts[0] = breaks[0] if n else t_ref
        for p in range(2 * n):
            starts[p + 1] = breaks[p]
    _fill_sources(times, values, t_ref, consts, steps, sources)
    _shift_to_state(times, t_ref, t0, position, velocity, consts, steps, sources)
    return OK


@kernel(f'void({V}, {V}, {V}, float64, {V}, {T}, {T})')
def evaluate_pieces(t: np.ndarray, breaks: np.ndarray, starts: np.ndarray, t_ref: float,
                    consts: np.ndarray, sources: np.ndarray, out: np.ndarray) -> None:
    r"""ZMP, CoM, CoM velocity and capture point at times ``t`` (N,) into ``out`` (4, N, 2).

    Each sample on its piece (module docstring); :math:`E`'s exponent is capped at EXP_CLIP
    (beyond, the capture point has diverged anyway; zero factors must not meet inf).
    """
    w = consts[W]
    u_c = consts[U_C:U_C + 4]
    q_u = consts[Q_U:Q_U + 4]
    q_s = consts[Q_S:Q_S + 4]
    n_breaks = breaks.shape[0]
    cubic = starts.shape[0] > 0
    for i in range(t.shape[0]):
        ti = t[i]
        lo = 0                                   # searchsorted(breaks, ti, 'right')
        hi = n_breaks
        while lo < hi:
            mid = (lo + hi) >> 1
            if breaks[mid] <= ti:
                lo = mid + 1
            else:
                hi = mid
        p = lo
        g = w * (ti - t_ref)
        grow = math.exp(min(g, EXP_CLIP))
        decay = 1.0 / grow if -EXP_CLIP < g < EXP_CLIP else math.exp(min(-g, EXP_CLIP))
        u = qu = qs = 0.0
        if cubic:
            c = ti - starts[p]
            u = ((u_c[3] * c + u_c[2]) * c + u_c[1]) * c + u_c[0]
            qu = ((q_u[3] * c + q_u[2]) * c + q_u[1]) * c + q_u[0]
            qs = ((q_s[3] * c + q_s[2]) * c + q_s[1]) * c + q_s[0]
        for a in range(2):
            v = sources[a, 0, p]
            j = sources[a, 1, p]
            x_u = v + j * qu + sources[a, 3, p] * grow
            x_s = v + j * qs + sources[a, 2, p] * decay
            out[0, i, a] = v + j * u
            out[1, i, a] = 0.5 * (x_u + x_s)
            out[2, i, a] = 0.5 * w * (x_u - x_s)
            out[3, i, a] = x_u


@kernel(f'int64({V}, {V}, {M}, float64, {V}, {V}, {V}, {V}, {V}, {T}, {T})')
def tables_and_evaluate(t: np.ndarray, times: np.ndarray, values: np.ndarray, t_ref: float,
                        position: np.ndarray, velocity: np.ndarray, consts: np.ndarray,
                        breaks: np.ndarray, starts: np.ndarray, sources: np.ndarray,
                        out: np.ndarray) -> int:
    """:func:`piece_tables` of the plan's own state.

    Then :func:`evaluate_pieces` (a plan's first evaluation, one call); returns the status of the
    tables (``out`` is written only when OK).
    """
    status = piece_tables(times, values, t_ref, t_ref, position, velocity, consts, breaks,
                          starts, sources)
    if status == OK:
        evaluate_pieces(t, breaks, starts, t_ref, consts, sources, out)
    return status


@kernel(f'int64({V}, float64)')
def first_bad_sample(t: np.ndarray, t_min: float) -> int:
    """The index of the first sample of ``t`` that is not a number or lies before ``t_min``.

    Or -1 when there is none.
    """
    for i in range(t.shape[0]):
        if not t[i] >= t_min:                  # (NaN fails too)
            return i
    return -1


@kernel(f'void({V}, {M}, {V}, float64, {V}, {V}, float64, {M})')
def lip_propagate(times: np.ndarray, values: np.ndarray, consts: np.ndarray, t0: float,
                  position: np.ndarray, velocity: np.ndarray, t: float, out: np.ndarray) -> None:
    r"""The LIP state at ``t >= t0`` from ``(position, velocity)`` at ``t0``, in ``out`` (2, 2).

    Under the ZMP of :func:`superposition` (``values[k + 1]`` from ``times[k]``, the unit
    transition's cubic over its window, or a step), interval by interval between the breaks
    in ``[t0, t]``: on each the ZMP is a cubic :math:`z(\tau)` (overlapping transitions add),
    so the solution is :math:`z + \ddot z / \omega^2` plus the homogeneous
    :math:`A \cosh \omega\tau + B \sinh \omega\tau`. Rows: position, velocity. For a short
    ``t - t0`` (a control delay) it touches only the transitions under way, where the piece
    tables (:func:`piece_tables`) are made for every one.
    """
    w, d = consts[W], consts[D]
    w2 = w * w
    n = times.shape[0]
    for ax in range(2):
        x, v, s = position[ax], velocity[ax], t0
        while s < t:
            end = t
            a0, a1, a2, a3 = values[0, ax], 0.0, 0.0, 0.0
            for k in range(n):
                tk = times[k]
                jump = values[k + 1, ax] - values[k, ax]
                if tk > s:
                    end = min(end, tk)
                elif d <= 0.0 or s >= tk + d:
                    a0 += jump
                else:                        # (under way: u(c0 + tau), ascending coefficients)
                    c0 = s - tk
                    b0, b1, b2, b3 = consts[U_C], consts[U_C + 1], consts[U_C + 2], consts[U_C + 3]
                    a0 += jump * (((b3 * c0 + b2) * c0 + b1) * c0 + b0)
                    a1 += jump * ((3.0 * b3 * c0 + 2.0 * b2) * c0 + b1)
                    a2 += jump * (3.0 * b3 * c0 + b2)
                    a3 += jump * b3
                    end = min(end, tk + d)
            span = end - s
            h0 = x - (a0 + 2.0 * a2 / w2)
            h1 = (v - (a1 + 6.0 * a3 / w2)) / w
            ch, sh = math.cosh(w * span), math.sinh(w * span)
            x = (((a3 * span + a2) * span + a1) * span + a0 + (2.0 * a2 + 6.0 * a3 * span) / w2
                 + h0 * ch + h1 * sh)
            v = ((3.0 * a3 * span + 2.0 * a2) * span + a1 + 6.0 * a3 / w2
                 + w * (h0 * sh + h1 * ch))
            s = end
        out[0, ax], out[1, ax] = x, v


def superposition(unit: UnitTransition, t: np.ndarray, times: np.ndarray, values: np.ndarray,
                  t0: float, position: np.ndarray,
                  velocity: np.ndarray) -> dict[str, np.ndarray]:
    """The closed form summed over all transitions, (N, K) at once, with numpy.

    ZMP, CoM, CoM velocity and capture point at ``t`` (N,) of the solution through ``(position,
    velocity)`` at ``t0`` for a ZMP moving onto ``values[k + 1]`` at ``times[k]``.
    """
    w = unit.w
    v0 = values[0]
    jumps = np.diff(values, axis=0)                     # (K, 2)
    val, xus, filt = unit.all(t[:, None] - times[None, :])
    _, xus0, filt0 = unit.all(t0 - times)
    xu_star = v0 + xus @ jumps
    decay = np.exp(-w * (t - t0))[:, None]
    x_u = xu_star + (position + velocity / w - (v0 + xus0 @ jumps)) / decay
    x_s = (decay * (position - velocity / w) + v0 * (1.0 - decay)
           + (filt - decay * filt0[None, :]) @ jumps)
    return {'zmp': v0 + val @ jumps, 'com': 0.5 * (x_u + x_s),
            'com_velocity': 0.5 * w * (x_u - x_s), 'dcm': x_u}
