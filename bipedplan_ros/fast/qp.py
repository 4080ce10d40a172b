# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The footstep QP re-solved for held limits, compiled; and the same algebra with numpy.

The QP of a horizon (:class:`~bipedplan_ros.online.parametric.ParametricBoxQP`) is
:math:`\min \tfrac12 a^T H a + f^T a` subject to :math:`E(\psi) a = \beta(\psi)` and box
limits, where only the weights :math:`\psi` move between touchdowns:
:math:`E = \sum_k \psi_k B_k`, :math:`\beta = x_u - \sum_k \psi_k base_k`. With a set of
limits held (A) and the rest free (F), :math:`M = H_{FF}^{-1}` and :math:`a_0` the cost
minimiser for those limits, the minimiser is :math:`a = a_0 + (E_F M)^T \lambda`, the two
multipliers solving :math:`E_F M E_F^T \lambda = x_u - E a_0`. :func:`factor_limits` makes,
once per set of limits, every product of that which :math:`\psi` leaves;
:func:`parametric_solve` then needs one product with :math:`\psi` and a 2x2 solve, and
checks the KKT conditions. :func:`settle_limits` finds the limits held when those of the
last state are not, after :func:`zonotope_interval` (the exact test of the capture points
some plan within the bounds reaches). ``*_reference`` are the same with numpy's inverse.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import inline_helper, kernel, M, T, V
from .status import NOT_BOUNDED, NOT_MINIMISER, OK, SINGULAR


@inline_helper
def pivot_rows(a: np.ndarray, c: int, rows: int) -> bool:
    """Partial pivoting at column ``c``: into row ``c`` the row of ``c..rows-1`` largest there.

    (Whole rows of ``a``.) False when that column is zero from row ``c`` down (singular).
    """
    pivot = c
    best = abs(a[c, c])
    for r in range(c + 1, rows):
        if abs(a[r, c]) > best:
            best = abs(a[r, c])
            pivot = r
    if not best > 0.0:
        return False
    if pivot != c:
        for j in range(a.shape[1]):
            a[c, j], a[pivot, j] = a[pivot, j], a[c, j]
    return True


@inline_helper
def _invert_free(h: np.ndarray, free: np.ndarray, nf: int) -> tuple[np.ndarray, bool]:
    """[H_FF | I] -> [I | M] by Gauss-Jordan with partial pivoting; False when singular."""
    g = np.empty((nf, 2 * nf))
    for r in range(nf):
        for c in range(nf):
            g[r, c] = h[free[r], free[c]]
            g[r, nf + c] = 1.0 if r == c else 0.0
    for c in range(nf):
        if not pivot_rows(g, c, nf):
            return g, False
        scale = 1.0 / g[c, c]
        for j in range(2 * nf):
            g[c, j] *= scale
        for r in range(nf):
            if r != c:
                x = g[r, c]
                if x != 0.0:
                    for j in range(2 * nf):
                        g[r, j] -= x * g[c, j]
    return g, True


@inline_helper
def _cholesky_free(h: np.ndarray, free: np.ndarray, nf: int, chol: np.ndarray) -> bool:
    """H_FF = L L^T into the lower triangle of ``chol`` (False: H_FF is not positive definite)."""
    for r in range(nf):
        for c in range(r + 1):
            x = h[free[r], free[c]]
            for k in range(c):
                x -= chol[r, k] * chol[c, k]
            if r == c:
                if not x > 0.0:
                    return False
                chol[r, r] = math.sqrt(x)
            else:
                chol[r, c] = x / chol[c, c]
    return True


@inline_helper
def _cholesky_solve(chol: np.ndarray, nf: int, x: np.ndarray) -> None:
    """``x`` (nf,) <- H_FF^-1 x, by the factor of :func:`_cholesky_free`."""
    for r in range(nf):
        y = x[r]
        for k in range(r):
            y -= chol[r, k] * x[k]
        x[r] = y / chol[r, r]
    for r in range(nf - 1, -1, -1):
        y = x[r]
        for k in range(r + 1, nf):
            y -= chol[k, r] * x[k]
        x[r] = y / chol[r, r]


@inline_helper
def _held_minimiser(h: np.ndarray, f: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                    active: np.ndarray, free: np.ndarray, nf: int, held: np.ndarray,
                    nh: int, g: np.ndarray) -> np.ndarray:
    """a_0: the held limits at their bounds, the free variables minimising the cost."""
    n = h.shape[0]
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
    return a0


@kernel(f'int64({M}, {V}, {T}, {M}, {V}, {V}, int64[::1], {M}, {V})')
def factor_limits(h: np.ndarray, f: np.ndarray, bmat: np.ndarray, base: np.ndarray,
                  lb: np.ndarray, ub: np.ndarray, active: np.ndarray, q: np.ndarray,
                  fac: np.ndarray) -> int:
    r"""What :func:`parametric_solve` needs for the limits ``active`` of the QP.

    ``active``: +1 lower, -1 upper, 0 free (n,); the QP has cost ``h``, ``f``, maps ``bmat`` (K, 2,
    n) and ``base`` (K, 2), bounds ``lb``, ``ub``. The rows of ``q`` (K, 4 n + 4 + 2 held) are B_k
    by rows, :math:`(B_k)_F M` scattered by rows, base_k, base_k + B_k a_0 and :math:`(B_k)_F M
    H_{FA} - (B_k)_A` by rows; ``fac`` (n + 2 held) = a_0, the gradient on the held limits
    :math:`(H a_0 + f)_A` and their signs. Returns OK, or SINGULAR when fewer than two variables
    are free or :math:`H_{FF}` is singular.
    """
    n = h.shape[0]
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
        return SINGULAR
    g, regular = _invert_free(h, free, nf)
    if not regular:
        return SINGULAR
    a0 = _held_minimiser(h, f, lb, ub, active, free, nf, held, nh, g)
    for kk in range(bmat.shape[0]):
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


@inline_helper
def _signs_hold(fac: np.ndarray, n: int, product: np.ndarray, l0: float, l1: float) -> bool:
    """The held limits' multipliers have the right signs (to 1e-9 of the largest)."""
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
            return False
    return True


@inline_helper
def _multipliers(psi: np.ndarray, q: np.ndarray, n: int, x_u: np.ndarray,
                 product: np.ndarray) -> tuple[bool, float, float]:
    """Compute ``product = psi @ q`` and the two equality multipliers of the face.

    Returns ``(regular, l0, l1)``; ``regular`` is False when the 2x2 system is singular.
    """
    cols = q.shape[1]
    for k in range(psi.shape[0]):
        pk = psi[k]
        if pk != 0.0:
            for j in range(cols):
                product[j] += pk * q[k, j]
    rhs0 = x_u[0] - product[4 * n + 2]
    rhs1 = x_u[1] - product[4 * n + 3]
    s00 = s01 = s10 = s11 = 0.0
    for j in range(n):
        s00 += product[j] * product[2 * n + j]
        s01 += product[j] * product[3 * n + j]
        s10 += product[n + j] * product[2 * n + j]
        s11 += product[n + j] * product[3 * n + j]
    det = s00 * s11 - s01 * s10
    if not abs(det) > 1e-300:
        return False, 0.0, 0.0
    return True, (s11 * rhs0 - s01 * rhs1) / det, (s00 * rhs1 - s10 * rhs0) / det


@kernel(f'int64({V}, {M}, {V}, int64, {M}, {V}, float64, {V}, {V}, {V})')
def parametric_solve(psi: np.ndarray, q: np.ndarray, fac: np.ndarray, n: int,
                     limits: np.ndarray, x_u: np.ndarray, tol: float, a: np.ndarray,
                     e: np.ndarray, out: np.ndarray) -> int:
    r"""The KKT solution for one set of held limits (module docstring).

    ``product = psi @ q`` gives E (2, n), E_F M scattered (2, n), the sums psi base and psi (base +
    B a0), and the held limits' gradient map; then the 2x2 multiplier solve and the checks. ``q``,
    ``fac`` from :func:`factor_limits`; ``limits`` = rows lo, hi, lb, ub (4, n). Writes ``a`` (n,),
    ``e`` (E by rows, 2 n) and ``out`` = (beta0, beta1, r0, r1); returns OK, or NOT_MINIMISER (a
    limit crossed beyond 1e-10 of its scale, a multiplier of the wrong sign, the equality missed by
    more than ``tol``, a singular system).
    """
    product = np.zeros(q.shape[1])
    regular, l0, l1 = _multipliers(psi, q, n, x_u, product)
    for j in range(2 * n):
        e[j] = product[j]
    beta0 = x_u[0] - product[4 * n]
    beta1 = x_u[1] - product[4 * n + 1]
    out[0] = beta0
    out[1] = beta1
    if not regular:
        return NOT_MINIMISER
    for j in range(n):
        x = fac[j] + l0 * product[2 * n + j] + l1 * product[3 * n + j]
        if x < limits[0, j] or x > limits[1, j]:
            return NOT_MINIMISER
        a[j] = min(max(x, limits[2, j]), limits[3, j])
    if not _signs_hold(fac, n, product, l0, l1):
        return NOT_MINIMISER
    r0 = -beta0
    r1 = -beta1
    for j in range(n):
        r0 += product[j] * a[j]
        r1 += product[n + j] * a[j]
    out[2] = r0
    out[3] = r1
    if abs(r0) > tol or abs(r1) > tol:
        return NOT_MINIMISER
    return OK


@kernel(f'int64({V}, {M}, {V}, int64, {V}, {V}, {V})')
def parametric_candidate(psi: np.ndarray, q: np.ndarray, fac: np.ndarray, n: int,
                         x_u: np.ndarray, a: np.ndarray, g: np.ndarray) -> int:
    """The KKT point of the held limits of ``fac`` without the checks of :func:`parametric_solve`.

    The unclipped minimiser ``a`` (n,) on the face and the held limits' gradients ``g`` (held,),
    from which an active-set step is taken. Returns OK, or SINGULAR when the 2x2 system is.
    """
    product = np.zeros(q.shape[1])
    regular, l0, l1 = _multipliers(psi, q, n, x_u, product)
    if not regular:
        return SINGULAR
    for j in range(n):
        a[j] = fac[j] + l0 * product[2 * n + j] + l1 * product[3 * n + j]
    held = (fac.shape[0] - n) // 2
    base = 4 * n + 4
    for i in range(held):
        g[i] = fac[n + i] + l0 * product[base + i] + l1 * product[base + held + i]
    return OK


def factor_limits_reference(h: np.ndarray, f: np.ndarray, bmat: np.ndarray, base: np.ndarray,
                            lb: np.ndarray, ub: np.ndarray,
                            active: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`factor_limits` with numpy's inverse.

    ``(q, fac)``, or None when fewer than two variables are free.
    """
    free, held = active == 0, active != 0
    if free.sum() < 2:
        return None
    k, n = bmat.shape[0], h.shape[0]
    m = np.linalg.inv(h[np.ix_(free, free)])
    a0 = np.where(active > 0, lb, ub).astype(float)
    a0[free] = -m @ (f[free] + h[np.ix_(free, held)] @ a0[held])
    scattered = np.zeros((k, 2, n))
    scattered[:, :, free] = bmat[:, :, free] @ m
    held_map = bmat[:, :, free] @ m @ h[np.ix_(free, held)] - bmat[:, :, held]
    q = np.concatenate([bmat.reshape(k, -1), scattered.reshape(k, -1), base, base + bmat @ a0,
                        held_map.reshape(k, -1)], axis=1)
    fac = np.concatenate([a0, (h @ a0 + f)[held], active[held].astype(float)])
    return q, fac


def parametric_solve_reference(h: np.ndarray, f: np.ndarray, bmat: np.ndarray,
                               base: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                               active: np.ndarray, psi: np.ndarray,
                               x_u: np.ndarray) -> np.ndarray:
    """The minimiser with ``active`` held, from the KKT system solved by numpy (no checks).

    What :func:`parametric_solve` returns when it returns OK.
    """
    free = active == 0
    e = np.tensordot(psi, bmat, axes=1)
    beta = x_u - psi @ base
    a = np.where(active > 0, lb, np.where(active < 0, ub, 0.0)).astype(float)
    nf = int(free.sum())
    kkt = np.zeros((nf + 2, nf + 2))
    kkt[:nf, :nf] = h[np.ix_(free, free)]
    kkt[:nf, nf:] = e[:, free].T
    kkt[nf:, :nf] = e[:, free]
    rhs = np.concatenate([-(f[free] + h[np.ix_(free, ~free)] @ a[~free]),
                          beta - e[:, ~free] @ a[~free]])
    a[free] = np.linalg.solve(kkt, rhs)[:nf]
    return a


@kernel(f'UniTuple(float64, 2)({M}, {V}, {V}, {V}, {V})')
def zonotope_interval(e: np.ndarray, lb: np.ndarray, ub: np.ndarray, q: np.ndarray,
                      offset: np.ndarray) -> tuple[float, float]:
    """Interval of ``s`` for which ``s q - offset`` lies in ``{E a : l <= a <= u}`` (2-D).

    Centre ``E (l + u) / 2``, generators ``E_i (u_i - l_i) / 2``, membership checked along
    every generator and its normal; ``(1, 0)`` (empty) when a direction excludes every ``s``.
    """
    n = e.shape[1]
    c0 = 0.0
    c1 = 0.0
    gens = np.empty((2, n))
    for i in range(n):
        mid = 0.5 * (lb[i] + ub[i])
        half = 0.5 * (ub[i] - lb[i])
        c0 += e[0, i] * mid
        c1 += e[1, i] * mid
        gens[0, i] = e[0, i] * half
        gens[1, i] = e[1, i] * half
    normals = np.empty((2, 2 * n))
    count = 0
    for i in range(2 * n):
        if i < n:
            a, b = gens[0, i], gens[1, i]
        else:
            a, b = -gens[1, i - n], gens[0, i - n]
        if abs(a) + abs(b) > 0.0:
            normals[0, count] = a
            normals[1, count] = b
            count += 1
    if count == 0:
        normals[0, 0], normals[1, 0], normals[0, 1], normals[1, 1] = 1.0, 0.0, 0.0, 1.0
        count = 2
    lo = -math.inf
    hi = math.inf
    steep = False
    for k in range(count):
        a, b = normals[0, k], normals[1, k]
        radius = 0.0
        for i in range(n):
            radius += abs(a * gens[0, i] + b * gens[1, i])
        slope = a * q[0] + b * q[1]
        icpt = a * (offset[0] + c0) + b * (offset[1] + c1)
        reach = radius + 1e-12 * (1.0 + radius)
        if abs(slope) < 1e-15:
            if abs(icpt) > reach:
                return 1.0, 0.0
            continue
        s1 = (icpt - reach) / slope
        s2 = (icpt + reach) / slope
        lo = max(lo, min(s1, s2))
        hi = min(hi, max(s1, s2))
        steep = True
    if not steep:
        return -math.inf, math.inf
    return lo, hi


@inline_helper
def boundedness_equality(bmat: np.ndarray, base: np.ndarray, psi: np.ndarray, x_u: np.ndarray,
                         e: np.ndarray, beta: np.ndarray) -> None:
    r"""E (2, n) and beta (2,) of the weights ``psi`` into ``e``, ``beta`` (module docstring).

    :math:`E = \sum_k \psi_k B_k`, :math:`\beta = x_u - \sum_k \psi_k base_k`.
    """
    n = e.shape[1]
    for ax in range(2):
        beta[ax] = x_u[ax]
        for j in range(n):
            e[ax, j] = 0.0
    for kk in range(bmat.shape[0]):
        pk = psi[kk]
        if pk != 0.0:
            for ax in range(2):
                beta[ax] -= pk * base[kk, ax]
                for j in range(n):
                    e[ax, j] += pk * bmat[kk, ax, j]


@inline_helper
def _settle(h: np.ndarray, f: np.ndarray, bmat: np.ndarray, base: np.ndarray, lb: np.ndarray,
            ub: np.ndarray, limits: np.ndarray, psi: np.ndarray, x_u: np.ndarray,
            active: np.ndarray, max_steps: int, a: np.ndarray, e: np.ndarray,
            beta: np.ndarray, bounded_test: bool) -> int:
    """:func:`settle_limits`, leaving the KKT point ``a`` of the limits found and E, beta.

    ``bounded_test``: first the test whether any plan within the bounds is bounded.
    """
    n = h.shape[0]
    boundedness_equality(bmat, base, psi, x_u, e, beta)
    if bounded_test:
        lo, hi = zonotope_interval(e, lb, ub, beta, np.zeros(2))
        if not lo <= 1.0 <= hi:
            return NOT_BOUNDED
    free = np.empty(n, np.int64)
    held = np.empty(n, np.int64)
    g = np.empty(n)
    em = np.empty((2, n))
    new = np.empty(n, np.int64)
    chol = np.empty((n, n))
    a0 = np.empty(n)
    rhs = np.empty(n)
    for _ in range(max_steps):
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
            return SINGULAR
        # M = H_FF^-1 by Cholesky (H is positive definite), applied to what needs it: a_0 (the
        # held limits at their bounds, the free variables minimising the cost) and E_F M
        if not _cholesky_free(h, free, nf, chol):
            return SINGULAR
        for j in range(n):
            a0[j] = lb[j] if active[j] > 0 else ub[j] if active[j] < 0 else 0.0
        for r in range(nf):
            x = f[free[r]]
            for i in range(nh):
                x += h[free[r], held[i]] * a0[held[i]]
            rhs[r] = -x
        _cholesky_solve(chol, nf, rhs)
        for r in range(nf):
            a0[free[r]] = rhs[r]
        # E_F M, scattered onto the free variables (zero on the held ones)
        for ax in range(2):
            for j in range(n):
                em[ax, j] = 0.0
            for r in range(nf):
                rhs[r] = e[ax, free[r]]
            _cholesky_solve(chol, nf, rhs)
            for r in range(nf):
                em[ax, free[r]] = rhs[r]
        s00 = s01 = s10 = s11 = 0.0
        r0 = beta[0]
        r1 = beta[1]
        for j in range(n):
            s00 += e[0, j] * em[0, j]
            s01 += e[0, j] * em[1, j]
            s10 += e[1, j] * em[0, j]
            s11 += e[1, j] * em[1, j]
            r0 -= e[0, j] * a0[j]
            r1 -= e[1, j] * a0[j]
        det = s00 * s11 - s01 * s10
        if not abs(det) > 1e-300:
            return SINGULAR
        l0 = (s11 * r0 - s01 * r1) / det
        l1 = (s00 * r1 - s10 * r0) / det
        for j in range(n):
            a[j] = a0[j] + l0 * em[0, j] + l1 * em[1, j]
        # The held limits' gradients: (H a_0 + f)_A + lam . (E_F M H_FA - E_A)
        biggest = 0.0
        for i in range(nh):
            col = held[i]
            x = f[col]
            for j in range(n):
                x += h[col, j] * a0[j]
            for ax in range(2):
                lam = l0 if ax == 0 else l1
                y = -e[ax, col]
                for c in range(nf):
                    y += em[ax, free[c]] * h[free[c], col]
                x += lam * y
            g[i] = x
            biggest = max(biggest, abs(x))
        gtol = 1e-9 * (1.0 + biggest)
        changed = False
        i = 0
        for j in range(n):
            new[j] = active[j]
            if active[j] != 0:
                if active[j] * g[i] < -gtol:
                    new[j] = 0
                    changed = True
                i += 1
            elif a[j] < limits[0, j]:
                new[j] = 1
                changed = True
            elif a[j] > limits[1, j]:
                new[j] = -1
                changed = True
        if not changed:
            return OK
        for j in range(n):
            active[j] = new[j]
    return NOT_MINIMISER


@kernel(f'int64({M}, {V}, {T}, {M}, {V}, {V}, {M}, {V}, {V}, int64[::1], int64)')
def settle_limits(h: np.ndarray, f: np.ndarray, bmat: np.ndarray, base: np.ndarray,
                  lb: np.ndarray, ub: np.ndarray, limits: np.ndarray, psi: np.ndarray,
                  x_u: np.ndarray, active: np.ndarray, max_steps: int) -> int:
    """The limits the minimiser holds, by primal-dual active-set steps from ``active``.

    Each step takes the KKT point of the held limits for these weights (what
    :func:`factor_limits` and :func:`parametric_candidate` give, for this ``psi`` only: E and beta
    once, then per step :math:`M = H_{FF}^{-1}`, a_0, the 2x2 multiplier solve): free variables
    beyond ``limits`` rows lo, hi join the held set, held ones whose multiplier has the wrong sign
    (beyond 1e-9 of the largest) leave. On OK ``active`` (written in place) holds the limits whose
    KKT point meets both; NOT_MINIMISER when that takes more than ``max_steps`` steps, SINGULAR
    when a step leaves fewer than two variables free or a singular system, NOT_BOUNDED (before any
    step) when no point within the bounds meets the equality (:func:`zonotope_interval`: then the
    closest plan, whatever the limits).
    """
    n = h.shape[0]
    return _settle(h, f, bmat, base, lb, ub, limits, psi, x_u, active, max_steps, np.empty(n),
                   np.empty((2, n)), np.empty(2), True)


@kernel(f'int64({M}, {V}, {T}, {M}, {V}, {V}, {M}, {V}, {V}, int64[::1], int64, float64, {V}, '
        f'{V}, {V})')
def settle_point(h: np.ndarray, f: np.ndarray, bmat: np.ndarray, base: np.ndarray,
                 lb: np.ndarray, ub: np.ndarray, limits: np.ndarray, psi: np.ndarray,
                 x_u: np.ndarray, active: np.ndarray, max_steps: int, tol: float, a: np.ndarray,
                 e: np.ndarray, out: np.ndarray) -> int:
    """:func:`settle_limits` without its first test, then the minimiser as parametric_solve gives.

    ``a`` (n,) the KKT point of the limits found, clipped to the bounds; ``e`` E by rows (2 n);
    ``out`` = (beta0, beta1, r0, r1). Returns settle_limits' status, or NOT_MINIMISER when the
    equality is missed by more than ``tol``. Where no plan within the bounds is bounded no face
    settles (its KKT point would be such a plan): the steps fail (SINGULAR, NOT_MINIMISER) instead
    of NOT_BOUNDED at once, which saves the test (~1.5 us) where the caller knows or the state
    usually is (a replan from the limits its last bounded plan held).
    """
    n = h.shape[0]
    e2 = np.empty((2, n))
    beta = np.empty(2)
    status = _settle(h, f, bmat, base, lb, ub, limits, psi, x_u, active, max_steps, a, e2, beta,
                     False)
    if status != OK:
        return status
    r0 = -beta[0]
    r1 = -beta[1]
    for j in range(n):
        a[j] = min(max(a[j], limits[2, j]), limits[3, j])
        e[j] = e2[0, j]
        e[n + j] = e2[1, j]
        r0 += e2[0, j] * a[j]
        r1 += e2[1, j] * a[j]
    out[0], out[1], out[2], out[3] = beta[0], beta[1], r0, r1
    if abs(r0) > tol or abs(r1) > tol:
        return NOT_MINIMISER
    return OK
