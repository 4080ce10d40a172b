# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Compiled kernels of a replan's arithmetic and of the closed-form evaluation.

A replan works on a dozen numbers: numpy's per-call cost (1-5 us each) and Python's
per-operation cost dominate the few hundred flops it needs. These loops are compiled by
numba when this module is imported (~11 s the first time, then loaded from the disk cache
in ``__pycache__``, with numba itself ~1.2 s); they are plain Python too, which runs when
numba is missing (much slower, the same results) or under ``NUMBA_DISABLE_JIT=1`` for
debugging.

The maths is documented where it is used: :class:`~bipedplan_ros.online.boxqp.ParametricBoxQP`
(the parametric solve and its factorisation), :class:`~bipedplan_ros.online.plan._PieceMap` (the
per-piece closed form), :meth:`~bipedplan_ros.online.plan.UnitTransition.boundedness_weights`
(the weights psi), :meth:`~bipedplan_ros.online.planner.Planner._build_horizon` (the horizon's
QP).
"""

from __future__ import annotations

import math
import os
import warnings

import numpy as np

try:
    import numba
except ImportError:                        # pragma: no cover - numba is a dependency
    numba = None
    warnings.warn('numba is not installed: bipedplan runs its kernels as plain Python '
                  '(the same results, ~100x slower)', RuntimeWarning, stacklevel=2)

COMPILED = numba is not None and os.environ.get('NUMBA_DISABLE_JIT', '0') in ('', '0')


def _kernel(signature: str):
    """Compile with the explicit ``signature`` when the module is imported (from the disk
    cache after the first time): no compilation can happen later, in a control loop, and
    an argument of another type (a strided view, an int array) is refused with a
    TypeError instead of compiling a second version."""
    if numba is None:
        return lambda function: function
    return numba.njit(signature, cache=True, nogil=True)


# Status codes of the kernels.
OK = 0
FAIL = 1          # parametric solve: not the minimiser (the exact solver decides)
OVERLAP = 1       # piece tables: transitions overlap (the reference form then)
TOO_FAR = 2       # piece tables: e^{omega |tau - t_ref|} would not be exact

# The unit transition's constants, one array (fewer arguments: each costs ~0.1 us in the
# call): omega, d, kappa, tail, settle, qs0, the ascending coefficients in c of u, q_u and
# q_s (4 each; see plan._PieceMap), then gap = 1 - q_u(d) of the boundedness weights.
W, D, KAPPA, TAIL, SETTLE, QS0, U_C, Q_U, Q_S, GAP = 0, 1, 2, 3, 4, 5, 6, 10, 14, 18
N_CONSTANTS = 19
TABLES = 10       # replan_step: + the piece tables' status when they are not OK

_V = 'float64[::1]'          # C-contiguous float64 arrays of 1, 2 and 3 dimensions
_M = 'float64[:, ::1]'
_T = 'float64[:, :, ::1]'


@_kernel(f'boolean({_V}, {_V}, float64, float64, float64, {_M})')
def state_rows(position, velocity, omega, max_position, max_speed, out):
    """The usual CoM state (finite, (x, y), not absurd) as rows of ``out`` (3, 2):
    position, velocity, capture point x + v / omega. False (``out`` undefined) for
    anything else, which the careful check then names."""
    if position.shape[0] != 2 or velocity.shape[0] != 2:
        return False
    for a in range(2):
        x = position[a]
        v = velocity[a]
        if not (abs(x) <= max_position and abs(v) <= max_speed):    # (NaN fails too)
            return False
        out[0, a] = x
        out[1, a] = v
        out[2, a] = x + v / omega
    return True


@_kernel(f'void(float64, {_V}, float64, float64, float64, float64, {_V})')
def boundedness_weights(t, times, w, d, kappa, gap, psi):
    r"""psi_k = X_k - X_{k+1} (X_0 = 1, X_{K+1} = 0), X_k = x_u^*(t - times[k]) of the
    unit transition (step when ``d == 0``, else the cubic over ``d``; ``kappa`` its
    x_u^*(0), ``gap`` = 1 - q_u(d)); written to ``psi`` (K + 1,)."""
    prev = 1.0
    for k in range(times.shape[0]):
        x = t - times[k]
        if x < 0.0:
            value = kappa * math.exp(w * x)
        elif x >= d:
            value = 1.0
        else:
            r = x / d                                       # u = (3 - 2r) r^2
            u = (3.0 - 2.0 * r) * r * r
            u1 = 6.0 * r * (1.0 - r) / d
            u2 = (6.0 - 12.0 * r) / (d * d)
            u3 = -12.0 / (d * d * d)
            value = (u + u1 / w + u2 / (w * w) + u3 / (w * w * w)
                     + math.exp(-w * (d - x)) * gap)
        psi[k] = prev - value
        prev = value
    psi[times.shape[0]] = prev


@_kernel(f'int64({_V}, {_M}, {_V}, int64, {_M}, {_V}, float64, {_V}, {_V}, {_V})')
def parametric_solve(psi, q, fac, n, limits, x_u, tol, a, e, out):
    r"""The KKT solution of :class:`~bipedplan_ros.online.boxqp.ParametricBoxQP` for one set of
    held limits: ``product = psi @ q`` gives E (2, n), E_F M scattered (2, n), the sums
    psi base and psi (base + B a0), and the held limits' gradient map; then the 2x2
    multiplier solve and the checks. ``fac`` = (a0 (n), g0 (held), sign (held)),
    ``limits`` = rows lo, hi, lb, ub (4, n). Writes ``a`` (n,), ``e`` (E by rows, 2 n)
    and ``out`` = (beta0, beta1, r0, r1); returns OK, or FAIL when this is not the
    minimiser (a limit crossed beyond 1e-10 of its scale, a multiplier of the wrong sign,
    the equality missed by more than ``tol``, a singular system)."""
    cols = q.shape[1]
    product = np.zeros(cols)
    for k in range(psi.shape[0]):
        pk = psi[k]
        if pk != 0.0:
            for j in range(cols):
                product[j] += pk * q[k, j]
    for j in range(2 * n):
        e[j] = product[j]
    xu0 = x_u[0]
    xu1 = x_u[1]
    beta0 = xu0 - product[4 * n]
    beta1 = xu1 - product[4 * n + 1]
    rhs0 = xu0 - product[4 * n + 2]
    rhs1 = xu1 - product[4 * n + 3]
    out[0] = beta0
    out[1] = beta1
    s00 = s01 = s10 = s11 = 0.0
    for j in range(n):
        s00 += product[j] * product[2 * n + j]
        s01 += product[j] * product[3 * n + j]
        s10 += product[n + j] * product[2 * n + j]
        s11 += product[n + j] * product[3 * n + j]
    det = s00 * s11 - s01 * s10
    if not abs(det) > 1e-300:
        return FAIL
    l0 = (s11 * rhs0 - s01 * rhs1) / det
    l1 = (s00 * rhs1 - s10 * rhs0) / det
    for j in range(n):
        x = fac[j] + l0 * product[2 * n + j] + l1 * product[3 * n + j]
        if x < limits[0, j] or x > limits[1, j]:
            return FAIL
        a[j] = min(max(x, limits[2, j]), limits[3, j])
    held = (fac.shape[0] - n) // 2
    base = 4 * n + 4
    biggest = 0.0
    for i in range(held):
        g = fac[n + i] + l0 * product[base + i] + l1 * product[base + held + i]
        biggest = max(biggest, abs(g))
    gtol = 1e-9 * (1.0 + biggest)
    for i in range(held):
        g = fac[n + i] + l0 * product[base + i] + l1 * product[base + held + i]
        if fac[n + held + i] * g < -gtol:
            return FAIL
    r0 = -beta0
    r1 = -beta1
    for j in range(n):
        r0 += product[j] * a[j]
        r1 += product[n + j] * a[j]
    out[2] = r0
    out[3] = r1
    if abs(r0) > tol or abs(r1) > tol:
        return FAIL
    return OK


@_kernel(f'int64({_M}, {_V}, {_T}, {_M}, {_V}, {_V}, int64[::1], {_M}, {_V})')
def factor_limits(h, f, bmat, base, lb, ub, active, q, fac):
    r"""What :func:`parametric_solve` needs for the limits ``active`` (+1 lower, -1 upper,
    0 free; n,) of :class:`~bipedplan_ros.online.boxqp.ParametricBoxQP` (cost ``h``, ``f``, maps
    ``bmat`` (K, 2, n) and ``base`` (K, 2), bounds ``lb``, ``ub``): with
    :math:`M = H_{FF}^{-1}` (Gauss-Jordan, partial pivoting) and :math:`a_0` the cost
    minimiser for those limits, the rows of ``q`` (K, 4 n + 4 + 2 held) are B_k by rows,
    :math:`(B_k)_F M` scattered by rows, base_k, base_k + B_k a_0 and
    :math:`(B_k)_F M H_{FA} - (B_k)_A` by rows; ``fac`` (n + 2 held) = a_0, the gradient
    on the held limits :math:`(H a_0 + f)_A` and their signs. Returns OK, or FAIL when
    fewer than two variables are free or :math:`H_{FF}` is singular."""
    n = h.shape[0]
    k = bmat.shape[0]
    free = np.empty(n, np.int64)
    held = np.empty(n, np.int64)
    nf = 0
    nh = 0
    for j in range(n):
        if active[j] == 0:
            free[nf] = j
            nf += 1
        else:
            held[nh] = j
            nh += 1
    if nf < 2:
        return FAIL
    g = np.empty((nf, 2 * nf))                  # [H_FF | I] -> [I | M]
    for r in range(nf):
        for c in range(nf):
            g[r, c] = h[free[r], free[c]]
            g[r, nf + c] = 1.0 if r == c else 0.0
    for c in range(nf):
        pivot = c
        best = abs(g[c, c])
        for r in range(c + 1, nf):
            if abs(g[r, c]) > best:
                best = abs(g[r, c])
                pivot = r
        if not best > 0.0:
            return FAIL
        if pivot != c:
            for j in range(2 * nf):
                g[c, j], g[pivot, j] = g[pivot, j], g[c, j]
        scale = 1.0 / g[c, c]
        for j in range(2 * nf):
            g[c, j] *= scale
        for r in range(nf):
            if r != c:
                x = g[r, c]
                if x != 0.0:
                    for j in range(2 * nf):
                        g[r, j] -= x * g[c, j]
    a0 = np.zeros(n)
    for j in range(n):
        if active[j] > 0:
            a0[j] = lb[j]
        elif active[j] < 0:
            a0[j] = ub[j]
    rhs = np.empty(nf)
    for r in range(nf):
        x = f[free[r]]
        for i in range(nh):
            x += h[free[r], held[i]] * a0[held[i]]
        rhs[r] = x
    for r in range(nf):
        x = 0.0
        for c in range(nf):
            x += g[r, nf + c] * rhs[c]
        a0[free[r]] = -x
    for kk in range(k):
        for ax in range(2):
            row = ax * n
            for j in range(n):
                q[kk, row + j] = bmat[kk, ax, j]
                q[kk, 2 * n + row + j] = 0.0
            for c in range(nf):
                x = 0.0
                for r in range(nf):
                    x += bmat[kk, ax, free[r]] * g[r, nf + c]
                q[kk, 2 * n + row + free[c]] = x
            q[kk, 4 * n + ax] = base[kk, ax]
            x = base[kk, ax]
            for j in range(n):
                x += bmat[kk, ax, j] * a0[j]
            q[kk, 4 * n + 2 + ax] = x
            for i in range(nh):
                x = -bmat[kk, ax, held[i]]
                for c in range(nf):
                    x += q[kk, 2 * n + row + free[c]] * h[free[c], held[i]]
                q[kk, 4 * n + 4 + ax * nh + i] = x
    for j in range(n):
        fac[j] = a0[j]
    for i in range(nh):
        x = f[held[i]]
        for j in range(n):
            x += h[held[i], j] * a0[j]
        fac[n + i] = x
        fac[n + nh + i] = float(active[held[i]])
    return OK


@_kernel(f'void({_V}, {_M}, {_V}, {_V}, {_M}, int64[::1], {_V}, {_V}, {_M}, {_V}, {_V}, {_M}, '
         f'{_V}, {_V}, int64, int64, {_M}, {_V}, {_T}, {_M}, {_V}, {_V}, {_V}, {_T})')
def horizon_qp(yaws, nominal, sgn, weights, positions, slot, zmp_start, last_fixed, r_prep,
               half_prep, other, final_r, final_half, limits, prep_free, walk_end, h, f, bmat,
               base, lb, ub, start, z_map):
    r"""The QP of a horizon (:meth:`~bipedplan_ros.online.planner.Planner._build_horizon`, which
    documents it) from its entries' numbers. Variables: the n free step increments in
    their step frames (yaw ``yaws``, side sign ``sgn``), the final ZMP offset, then
    (``prep_free``) the prep ZMP offset. Entry e moves the ZMP onto ``positions[e]``, or
    onto free foothold ``slot[e]`` (-1: fixed). ``limits`` = (max step length, min and
    max width, ankle weight, prep weight). Writes the cost ``h``, ``f``, the target maps
    ``bmat``/``base`` (target 0: ``zmp_start``), the bounds, the nominal ``start`` and
    the footholds' maps ``z_map``; all outputs are zeroed first."""
    n_free = yaws.shape[0]
    nv = h.shape[0]
    i_final = 2 * n_free
    n_t = base.shape[0]
    h[:, :] = 0.0
    f[:] = 0.0
    bmat[:, :, :] = 0.0
    z_map[:, :, :] = 0.0
    start[:] = 0.0
    rot = np.empty((n_free, 2, 2))
    for m in range(n_free):
        c = math.cos(yaws[m])
        s = math.sin(yaws[m])
        rot[m, 0, 0] = c
        rot[m, 0, 1] = -s
        rot[m, 1, 0] = s
        rot[m, 1, 1] = c
    for j in range(n_free):                   # z_j = last_fixed + sum_{m<=j} R_m a_m
        for m in range(j + 1):
            for ax in range(2):
                for b in range(2):
                    z_map[j, ax, 2 * m + b] = rot[m, ax, b]
    base[0, 0] = zmp_start[0]
    base[0, 1] = zmp_start[1]
    for e in range(n_t - 1):
        j = slot[e]
        if j >= 0:
            for ax in range(2):
                base[e + 1, ax] = last_fixed[ax]
                for v in range(nv):
                    bmat[e + 1, ax, v] = z_map[j, ax, v]
        else:
            base[e + 1, 0] = positions[e, 0]
            base[e + 1, 1] = positions[e, 1]
    if prep_free:
        for ax in range(2):
            for b in range(2):
                bmat[1, ax, nv - 2 + b] = r_prep[ax, b]
    last = n_t - 1
    if walk_end:
        partner = n_t - 2                     # the last foothold before the final move
        for ax in range(2):
            if partner >= 1:
                base[last, ax] = 0.5 * (base[last, ax] + base[partner, ax])
                for v in range(nv):
                    bmat[last, ax, v] = 0.5 * (bmat[last, ax, v] + bmat[partner, ax, v])
            else:
                base[last, ax] = 0.5 * (base[last, ax] + other[ax])
                for v in range(nv):
                    bmat[last, ax, v] *= 0.5
    for ax in range(2):
        for b in range(2):
            bmat[last, ax, i_final + b] += final_r[ax, b]
    max_length, min_width, max_width = limits[0], limits[1], limits[2]
    for m in range(n_free):
        lb[2 * m] = -max_length
        ub[2 * m] = max_length
        if sgn[m] > 0:
            lb[2 * m + 1] = min_width
            ub[2 * m + 1] = max_width
        else:
            lb[2 * m + 1] = -max_width
            ub[2 * m + 1] = -min_width
    for b in range(2):
        lb[i_final + b] = -final_half[b]
        ub[i_final + b] = final_half[b]
        if prep_free:
            lb[nv - 2 + b] = -half_prep[b]
            ub[nv - 2 + b] = half_prep[b]
    # Cost: sum_j W_j |z_j - n_j|^2 (+ ankle and prep weights on the offsets).
    for j in range(n_free):
        wj = weights[j]
        for ax in range(2):
            d = last_fixed[ax] - nominal[j, ax]
            for u in range(nv):
                zu = z_map[j, ax, u]
                if zu != 0.0:
                    f[u] += wj * zu * d
                    for v in range(nv):
                        h[u, v] += wj * zu * z_map[j, ax, v]
    for v in range(nv):
        h[v, v] += 1e-9
    for b in range(2):
        h[i_final + b, i_final + b] += limits[3]
        if prep_free:
            h[nv - 2 + b, nv - 2 + b] += limits[4]
    for j in range(n_free):                   # the nominal increments, in step frames
        for b in range(2):
            prev = last_fixed[b] if j == 0 else nominal[j - 1, b]
            d = nominal[j, b] - prev
            for a in range(2):
                start[2 * j + a] += rot[j, b, a] * d


@_kernel(f'void({_M}, {_T}, {_V}, {_M})')
def affine_rows(base, maps, a, out):
    """``out = base + maps @ a`` for ``base`` (R, 2) and ``maps`` (R', 2, n): the rows from
    R' on do not depend on ``a`` and are copied from ``base``."""
    dependent = maps.shape[0]
    for r in range(base.shape[0]):
        for c in range(2):
            s = base[r, c]
            if r < dependent:
                for j in range(a.shape[0]):
                    s += maps[r, c, j] * a[j]
            out[r, c] = s


@_kernel(f'int64({_V}, {_M}, float64, float64, {_V}, {_V}, {_V}, float64, {_V}, {_V}, {_T})')
def piece_tables(times, values, t_ref, t0, position, velocity, consts, limit, breaks,
                 starts, sources):
    r"""The per-piece tables of a plan (:class:`~bipedplan_ros.online.plan._PieceMap`) whose ZMP
    moves onto ``values[k + 1]`` at ``times[k]`` (K,) from ``values[0]`` (rows beyond K
    are not read), for the solution
    through ``(position, velocity)`` at ``t0``; exponentials relative to ``t_ref``.

    Writes ``breaks`` (n_steps K: every :math:`\tau_k`, and :math:`\tau_k + d` for the
    cubic), ``starts`` (the cubic's piece starts, K 2 + 1; empty for the step) and
    ``sources`` (axis, V/J_w/beta/alpha, piece) (2, 4, n_steps K + 1). Per axis, with
    :math:`J_k = V_{k+1} - V_k` and :math:`h_k = e^{\omega(\tau_k - t_{ref})}`, piece p =
    n_steps m + inside (inside: during transition m's window) has V = V_m, J_w = J_m
    inside, :math:`\beta` = settle :math:`\sum_{k<m} h_k J_k` (- qs0 :math:`h_m J_m`
    inside) and :math:`\alpha` = kappa :math:`\sum_{k \ge m + inside} J_k / h_k` (+ tail
    :math:`J_m / h_m` inside); then every piece's beta and alpha are shifted so that t0's
    piece has the state's, the others keeping their differences to it.

    Returns OK, OVERLAP when a transition begins before the previous one ended, TOO_FAR
    when :math:`\omega |\tau - t_{ref}|` or :math:`\omega |t_0 - t_{ref}|` exceeds
    ``limit`` (the exponentials would not be exact). ``consts``: see N_CONSTANTS.
    """
    w, d, kappa, tail = consts[W], consts[D], consts[KAPPA], consts[TAIL]
    settle, qs0 = consts[SETTLE], consts[QS0]
    q_u = consts[Q_U:Q_U + 4]
    q_s = consts[Q_S:Q_S + 4]
    n = times.shape[0]
    steps = 2 if d > 0.0 else 1
    pieces = steps * n + 1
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
    if (n and w * max(t_ref - times[0], end - t_ref) > limit) or w * abs(t0 - t_ref) > limit:
        return TOO_FAR
    if steps == 2:
        starts[0] = breaks[0] if n else t_ref
        for p in range(2 * n):
            starts[p + 1] = breaks[p]
    begun = 0                                   # transitions begun by t0 (bisect right)
    while begun < n and times[begun] <= t0:
        begun += 1
    start = steps * begun
    c = 0.0
    if steps == 2 and begun > 0 and t0 < times[begun - 1] + d:
        start -= 1                              # inside the window of the last begun
        c = t0 - times[begun - 1]
    qu_c = ((q_u[3] * c + q_u[2]) * c + q_u[1]) * c + q_u[0]
    qs_c = ((q_s[3] * c + q_s[2]) * c + q_s[1]) * c + q_s[0]
    grow = math.exp(w * (t0 - t_ref))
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
        v = sources[a, 0, start]
        j = sources[a, 1, start]
        u = velocity[a] / w
        shift_beta = (position[a] - u - v - j * qs_c) * grow - sources[a, 2, start]
        shift_alpha = (position[a] + u - v - j * qu_c) / grow - sources[a, 3, start]
        for p in range(pieces):
            sources[a, 2, p] += shift_beta
            sources[a, 3, p] += shift_alpha
    return OK


@_kernel(f'void({_V}, {_V}, {_V}, float64, float64, {_V}, {_T}, {_T})')
def evaluate_pieces(t, breaks, starts, t_ref, clip, consts, sources, out):
    r"""ZMP, CoM, CoM velocity and capture point at times ``t`` (N,) into ``out`` (4, N,
    2): on the piece of each sample, :math:`x_u = V + J_w q_u(c) + \alpha E`,
    :math:`x_s = V + J_w q_s(c) + \beta / E`, ZMP :math:`V + J_w u(c)`, CoM
    :math:`(x_u + x_s)/2`, velocity :math:`\omega(x_u - x_s)/2`, with c the time since
    the piece began (``starts``; empty for the step, whose J_w is 0) and
    :math:`E = e^{\omega(t - t_{ref})}`, its exponent capped at ``clip`` (beyond, the
    capture point has diverged anyway; zero factors must not meet inf). ``consts``: see
    N_CONSTANTS."""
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
        grow = math.exp(min(g, clip))
        decay = 1.0 / grow if -clip < g < clip else math.exp(min(-g, clip))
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


@_kernel(f'int64({_V}, {_V}, {_M}, float64, {_V}, {_V}, {_V}, float64, float64, {_V}, {_V}, '
         f'{_T}, {_T})')
def tables_and_evaluate(t, times, values, t_ref, position, velocity, consts, limit, clip,
                        breaks, starts, sources, out):
    """:func:`piece_tables` of the plan's own state, then :func:`evaluate_pieces` (a plan's
    first evaluation, one call); returns the status of the tables (``out`` is written
    only when OK)."""
    status = piece_tables(times, values, t_ref, t_ref, position, velocity, consts, limit,
                          breaks, starts, sources)
    if status == OK:
        evaluate_pieces(t, breaks, starts, t_ref, clip, consts, sources, out)
    return status


@_kernel('UniTuple(int64, 6)(int64, int64, boolean)')
def scratch_layout(k, n, cubic):
    """Where :func:`replan_step`'s ``scratch`` holds what, for K = ``k`` transitions and n
    variables (the one statement of it, for the kernel and its caller): psi (K + 1) first,
    then the offsets of a (n), E by rows (2 n), (beta0, beta1, r0, r1), the breaks (K, 2 K
    for the cubic), the piece starts (2 K + 1 for the cubic, none for the step), and the
    length."""
    n_breaks = 2 * k if cubic else k
    o_a = k + 1
    o_e = o_a + n
    o_out = o_e + 2 * n
    o_breaks = o_out + 4
    o_starts = o_breaks + n_breaks
    return o_a, o_e, o_out, o_breaks, o_starts, o_starts + (n_breaks + 1 if cubic else 0)


@_kernel(f'int64(float64, {_V}, {_V}, {_M}, {_V}, int64, {_M}, {_V}, float64, {_M}, {_T}, '
         f'{_V}, {_V}, float64, {_V}, {_M}, {_T})')
def replan_step(t, times, consts, q, fac, n, limits, x_u, tol, rows_base, rows_map, position,
                velocity, limit, scratch, rows, sources):
    """A replan between touchdowns in one call (entering a compiled call costs ~1 us, more
    with every array): the weights psi at ``t`` of the K transitions at ``times``
    (:func:`boundedness_weights`), the parametric solve for the held limits ``fac``
    (:func:`parametric_solve`), the plan's ZMP values and footholds ``rows = rows_base +
    rows_map @ a`` (:func:`affine_rows`), and the plan's piece tables from its state
    ``(position, velocity)`` at ``t`` (:func:`piece_tables`, the values being the first
    K + 1 rows). ``scratch`` holds psi, a, E, (beta0, beta1, r0, r1), the breaks and the
    piece starts as :func:`scratch_layout` says.

    Returns OK; FAIL when the solve is not the minimiser (the rest unwritten: the exact
    solver decides) or ``scratch`` is not of the layout's length; TABLES + their status
    when only the tables failed (the plan then evaluates by its reference form)."""
    o_a, o_e, o_out, o_breaks, o_starts, size = scratch_layout(times.shape[0], n,
                                                               consts[D] > 0.0)
    if scratch.shape[0] != size:
        return FAIL
    psi = scratch[0:o_a]
    a = scratch[o_a:o_e]
    e = scratch[o_e:o_out]
    out = scratch[o_out:o_breaks]
    breaks = scratch[o_breaks:o_starts]
    starts = scratch[o_starts:size]
    boundedness_weights(t, times, consts[W], consts[D], consts[KAPPA], consts[GAP], psi)
    if parametric_solve(psi, q, fac, n, limits, x_u, tol, a, e, out) != OK:
        return FAIL
    affine_rows(rows_base, rows_map, a, rows)
    status = piece_tables(times, rows, t, t, position, velocity, consts, limit, breaks, starts,
                          sources)
    return OK if status == OK else TABLES + status
