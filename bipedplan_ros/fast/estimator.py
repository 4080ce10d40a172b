# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""One state of the estimator, compiled (:mod:`bipedplan_ros.online.estimator`).

:func:`estimator_update` is :meth:`~bipedplan_ros.online.estimator.StateEstimator.update`
after its committed ZMP is known, step for step in the same order of operations: restart or
predict and correct the filter, advance every candidate lag's applied ZMP and its regression
(:class:`~bipedplan_ros.online.estimator.LagFit`), move the lag in use, and the equivalent
state. In Python the identification took ~11 us of a replan's ~36 (nine candidate lags, a few
hundred float operations through the interpreter).

Its state is two arrays, laid out by the ``S_*`` indices (scalars) and ``C_*`` rows (one column
per candidate lag); :func:`estimator_arrays` makes them.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_helper, kernel, M, V

# The scalars: the settings (fixed), then the estimate
S_OMEGA, S_FILTER, S_TOLD, S_MEMORY, S_W2, S_UNIT, S_RATE, S_RELATIVE, S_OUTLIER = range(9)
S_SCALE_TIME, S_LO, S_HI = 9, 10, 11
S_X0, S_X1, S_V0, S_V1, S_COUNT = 12, 13, 14, 15, 16      # the filtered state, states averaged
S_ZMP0, S_ZMP1, S_HAS_ZMP = 17, 18, 19                    # the applied ZMP (at the lag in use)
S_LAG, S_RATIO, S_SCALE = 20, 21, 22                      # the lag and ratio in use, residual
S_J, S_U, S_STARTED = 23, 24, 25                          # its bracket; candidates' ZMP set
S_SIZE = 26
# The rows, one column per candidate lag: the lags, their prior cost, regression sums and ZMP
C_LAG, C_PRIOR, C_XX, C_XY, C_A0, C_A1 = range(6)
C_SIZE = 6


def estimator_arrays(omega: float, filter_time: float, told_lag: float, memory: float,
                     lags: tuple[float, ...], unit: float, omega_prior: float, prior: float,
                     lag_prior_scale: float,
                     rate: float, relative: float, outlier: float, scale_time: float,
                     ratio_range: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's ``(state, candidates)`` at the start (the estimator's settings in them)."""
    state = np.zeros(S_SIZE)
    state[[S_OMEGA, S_FILTER, S_TOLD, S_MEMORY, S_W2, S_UNIT]] = (
        omega, filter_time, told_lag, memory, omega * omega, unit)
    state[[S_RATE, S_RELATIVE, S_OUTLIER, S_SCALE_TIME, S_LO, S_HI]] = (
        rate, relative, outlier, scale_time, *ratio_range)
    state[S_LAG], state[S_RATIO] = told_lag, 1.0
    candidates = np.zeros((C_SIZE, max(len(lags), 1)))
    candidates[C_LAG, :len(lags)] = lags
    candidates[C_XX] = candidates[C_XY] = omega_prior * unit
    candidates[C_PRIOR, :len(lags)] = [prior * unit * (lag / lag_prior_scale) ** 2
                                       for lag in lags]
    return state, candidates


@inline_helper
def _sample(dt: float, c0: float, c1: float, dv0: float, dv1: float, i0: float, i1: float,
            s: np.ndarray, cand: np.ndarray) -> None:
    """``LagFit.sample`` and ``LagFit._identified`` (``i``: the applied ZMP at the lag in use)."""
    w2dt = s[S_W2] * dt
    phi0, phi1 = w2dt * (c0 - i0), w2dt * (c1 - i1)
    kappa = s[S_RATIO] * s[S_RATIO]
    r0, r1 = dv0 - kappa * phi0, dv1 - kappa * phi1
    residual = math.sqrt(r0 * r0 + r1 * r1)
    size2 = phi0 * phi0 + phi1 * phi1
    scale = s[S_SCALE]
    limit = max(s[S_RELATIVE] * math.sqrt(size2), s[S_OUTLIER] * scale)
    weight = 1.0 if residual <= limit else limit / residual
    s[S_SCALE] = scale + (min(residual, 5.0 * scale + 1e-12) - scale) * min(
        1.0, dt / s[S_SCALE_TIME])
    info = size2 / dt
    keep = 1.0 - min(dt / s[S_MEMORY] * min(1.0, info / (s[S_UNIT] * dt)), 1.0)
    n = cand.shape[1]
    best, best_cost = 0, math.inf
    kappas = np.ones(n)
    costs = np.empty(n)
    for k in range(n):
        f0, f1 = w2dt * (c0 - cand[C_A0, k]), w2dt * (c1 - cand[C_A1, k])
        sxx = keep * cand[C_XX, k] + weight * ((f0 * f0 + f1 * f1) / dt)
        sxy = keep * cand[C_XY, k] + weight * (f0 * dv0 + f1 * dv1) / dt
        cand[C_XX, k], cand[C_XY, k] = sxx, sxy
        cost = cand[C_PRIOR, k]
        if sxx > 0.0:
            kappas[k] = sxy / sxx
            cost -= sxy * kappas[k]
        costs[k] = cost
        if cost < best_cost:
            best, best_cost = k, cost
    lags = cand[C_LAG]
    lag = lags[best]
    if 0 < best < n - 1:
        t0, t1, t2 = lags[best - 1], lags[best], lags[best + 1]
        j0, j1, j2 = costs[best - 1], costs[best], costs[best + 1]
        den = (t0 - t1) * (t0 - t2) * (t1 - t2)
        curve = (t2 * (j1 - j0) + t1 * (j0 - j2) + t0 * (j2 - j1)) / den
        slope = (t2 * t2 * (j0 - j1) + t1 * t1 * (j2 - j0) + t0 * t0 * (j1 - j2)) / den
        if curve > 0.0:
            lag = min(max(-slope / (2.0 * curve), t0), t2)
    step = s[S_RATE] * dt
    lag = min(max(lag, s[S_LAG] - step), s[S_LAG] + step)
    j, u = 0, 0.0
    if n > 1:
        while j < n - 2 and lags[j + 1] <= lag:
            j += 1
        u = (lag - lags[j]) / (lags[j + 1] - lags[j])
    s[S_J], s[S_U], s[S_LAG] = j, u, lag
    kappa = kappas[j] + u * (kappas[j + 1] - kappas[j]) if u != 0.0 else kappas[j]
    lo, hi = s[S_LO], s[S_HI]
    s[S_RATIO] = min(max(math.sqrt(kappa) if kappa > 0.0 else lo, lo), hi)


@kernel(f'{M}(float64, boolean, boolean, float64, float64, float64, float64, float64, float64, '
        f'float64, boolean, {V}, {M})')
def estimator_update(dt: float, restart: bool, has_p: bool, p0: float, p1: float, y0: float,
                     y1: float, u0: float, u1: float, w: float, frozen: bool, s: np.ndarray,
                     cand: np.ndarray) -> np.ndarray:
    """The equivalent (position, velocity, capture point) rows of this measured state.

    ``restart``: the estimate starts again from it (no committed ZMP ``p``, a gap, the first
    state); else it is predicted over ``dt`` under ``p`` and corrected. ``w``: the natural
    frequency planned with; ``frozen``: the measurement is the one before (not a sample of the
    identification). Updates ``s`` and ``cand`` in place.
    """
    identify = s[S_MEMORY] > 0.0
    if restart:
        s[S_X0], s[S_X1], s[S_V0], s[S_V1], s[S_COUNT] = y0, y1, u0, u1, 1.0
        if has_p and s[S_HAS_ZMP] == 0.0:
            s[S_ZMP0], s[S_ZMP1], s[S_HAS_ZMP] = p0, p1, 1.0
    else:
        wr = s[S_OMEGA] * s[S_RATIO]
        filter_time, told = s[S_FILTER], s[S_TOLD]
        gain = 1.0 - math.exp(-dt / filter_time) if filter_time > 0.0 else 1.0
        keep = math.exp(-dt / told) if told > 0.0 else 0.0
        c, sh = math.cosh(wr * dt), math.sinh(wr * dt)
        n = cand.shape[1]
        if identify:               # (every candidate's applied ZMP; the one at the lag in use)
            if s[S_STARTED] == 0.0:
                s0, s1 = (s[S_ZMP0], s[S_ZMP1]) if s[S_HAS_ZMP] != 0.0 else (p0, p1)
                for k in range(n):
                    cand[C_A0, k], cand[C_A1, k] = s0, s1
                s[S_STARTED] = 1.0
            for k in range(n):
                lag = cand[C_LAG, k]
                q = math.exp(-dt / lag) if lag > 0.0 else 0.0
                cand[C_A0, k] = p0 + (cand[C_A0, k] - p0) * q
                cand[C_A1, k] = p1 + (cand[C_A1, k] - p1) * q
            j, u = int(s[S_J]), s[S_U]
            if u == 0.0:
                a0, a1 = cand[C_A0, j], cand[C_A1, j]
            else:
                a0 = cand[C_A0, j] + u * (cand[C_A0, j + 1] - cand[C_A0, j])
                a1 = cand[C_A1, j] + u * (cand[C_A1, j + 1] - cand[C_A1, j])
        elif s[S_HAS_ZMP] != 0.0 and keep > 0.0:
            a0 = p0 + (s[S_ZMP0] - p0) * keep
            a1 = p1 + (s[S_ZMP1] - p1) * keep
        else:
            a0, a1 = p0, p1
        s[S_ZMP0], s[S_ZMP1], s[S_HAS_ZMP] = a0, a1, 1.0
        x0, x1, v0, v1 = s[S_X0], s[S_X1], s[S_V0], s[S_V1]
        if gain < 1.0:
            d0, d1 = x0 - a0, x1 - a1
            e0, e1 = a0 + c * d0 + sh * v0 / wr, a1 + c * d1 + sh * v1 / wr
            f0, f1 = wr * sh * d0 + c * v0, wr * sh * d1 + c * v1
            s[S_COUNT] += 1.0
            if s[S_COUNT] * gain < 1.0:
                gain = 1.0 / s[S_COUNT]
            n0, n1 = e0 + gain * (y0 - e0), e1 + gain * (y1 - e1)
            m0, m1 = f0 + gain * (u0 - f0), f1 + gain * (u1 - f1)
        else:
            n0, n1, m0, m1 = y0, y1, u0, u1
        if identify and not frozen:
            _sample(dt, x0 + 0.5 * dt * v0, x1 + 0.5 * dt * v1, m0 - v0, m1 - v1, a0, a1, s,
                    cand)
        s[S_X0], s[S_X1], s[S_V0], s[S_V1] = n0, n1, m0, m1
    out = np.empty((3, 2))
    x0, x1, v0, v1 = s[S_X0], s[S_X1], s[S_V0], s[S_V1]
    w_robot = s[S_OMEGA] * s[S_RATIO]
    xi0, xi1 = x0 + v0 / w_robot, x1 + v1 / w_robot
    if s[S_LAG] > 0.0 and s[S_HAS_ZMP] != 0.0:
        k = w_robot * s[S_LAG]
        xi0 += k * (xi0 - s[S_ZMP0])
        xi1 += k * (xi1 - s[S_ZMP1])
    out[0, 0], out[0, 1] = x0, x1
    out[1, 0], out[1, 1] = w * (xi0 - x0), w * (xi1 - x1)
    out[2, 0], out[2, 1] = xi0, xi1
    return out
