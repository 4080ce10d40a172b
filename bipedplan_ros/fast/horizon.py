# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The QP of a new horizon assembled from its entries' numbers, compiled; and with numpy.

:mod:`bipedplan_ros.online.horizon` states the problem. Variables: the n free step
increments in their step frames (yaw, side sign), the final ZMP offset, then (when the
first ZMP move of a walk from standing is still free) the prep offset. Transition e moves
the ZMP onto a fixed position or onto free foothold ``slot[e]``. A touchdown builds one
horizon; the assembly's ~40 small numpy operations are one compiled call
(:func:`horizon_qp`), :func:`horizon_qp_reference` is the same with numpy.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ._jit import inline_helper, kernel, numba


class HorizonInput(NamedTuple):
    """The numbers a horizon's QP is built from."""

    yaws: np.ndarray          # (n,) [rad] heading of each free foothold
    nominal: np.ndarray       # (n, 2) [m] the footholds asked for
    sgn: np.ndarray           # (n,) +1 left, -1 right
    weights: np.ndarray       # (n,) cost weight of each foothold's distance to nominal
    positions: np.ndarray     # (E, 2) [m] the fixed transitions' targets (prefix)
    slot: np.ndarray          # (E,) int64: free foothold of transition e, -1 when fixed
    zmp_start: np.ndarray     # (2,) [m] the ZMP before the first transition
    last_fixed: np.ndarray    # (2,) [m] the foothold the first free increment starts from
    r_prep: np.ndarray        # (2, 2) frame of the free prep move's support
    half_prep: np.ndarray     # (2,) [m] its half extents
    other: np.ndarray         # (2,) [m] the other foot, for a walk ending on one foothold
    final_r: np.ndarray       # (2, 2) frame of the final support
    final_half: np.ndarray    # (2,) [m] its half extents
    limits: np.ndarray        # (5,) max step length, min and max width [m], ankle and
    #                           prep weights
    prep_free: int            # the prep move is a variable
    walk_end: int             # the horizon ends the walk (the ZMP goes between the feet)


class HorizonOutput(NamedTuple):
    """The QP: cost, target maps v_k = base_k + B_k a, bounds.

    The nominal point and the free footholds' maps z_j = last_fixed + z_map_j a.
    """

    h: np.ndarray             # (nv, nv)
    f: np.ndarray             # (nv,)
    bmat: np.ndarray          # (E + 1, 2, nv)
    base: np.ndarray          # (E + 1, 2)
    lb: np.ndarray            # (nv,)
    ub: np.ndarray            # (nv,)
    start: np.ndarray         # (nv,)
    z_map: np.ndarray         # (n, 2, nv)
    limits: np.ndarray        # (4, nv) :attr:`ParametricBoxQP.limits` of these bounds

    @classmethod
    def empty(cls, nv: int, n_entries: int, n_free: int) -> HorizonOutput:
        """Buffers for ``nv`` variables, ``n_entries`` transitions, ``n_free`` footholds."""
        return cls(np.empty((nv, nv)), np.empty(nv), np.empty((n_entries + 1, 2, nv)),
                   np.empty((n_entries + 1, 2)), np.empty(nv), np.empty(nv), np.empty(nv),
                   np.empty((n_free, 2, nv)), np.empty((4, nv)))


def _signature() -> object:
    """``void(HorizonInput, HorizonOutput)`` as numba types (None without numba)."""
    if numba is None:
        return None
    t = numba.types
    v, m, c = t.float64[::1], t.float64[:, ::1], t.float64[:, :, ::1]
    given = t.NamedTuple((v, m, v, v, m, t.int64[::1], v, v, m, v, v, m, v, v, t.int64,
                          t.int64), HorizonInput)
    made = t.NamedTuple((m, v, c, m, v, v, v, c, m), HorizonOutput)
    return t.void(given, made)


@inline_helper
def _rotations(yaws: np.ndarray) -> np.ndarray:
    """The step frames R_m (n, 2, 2)."""
    rot = np.empty((yaws.shape[0], 2, 2))
    for m in range(yaws.shape[0]):
        c = math.cos(yaws[m])
        s = math.sin(yaws[m])
        rot[m, 0, 0] = c
        rot[m, 0, 1] = -s
        rot[m, 1, 0] = s
        rot[m, 1, 1] = c
    return rot


@inline_helper
def _targets(g: HorizonInput, o: HorizonOutput, nv: int) -> None:
    """base and bmat of every ZMP target (target 0: the start)."""
    n_t = o.base.shape[0]
    o.base[0, 0] = g.zmp_start[0]
    o.base[0, 1] = g.zmp_start[1]
    for e in range(n_t - 1):
        j = g.slot[e]
        if j >= 0:
            for ax in range(2):
                o.base[e + 1, ax] = g.last_fixed[ax]
                for v in range(nv):
                    o.bmat[e + 1, ax, v] = o.z_map[j, ax, v]
        else:
            o.base[e + 1, 0] = g.positions[e, 0]
            o.base[e + 1, 1] = g.positions[e, 1]
    if g.prep_free:
        for ax in range(2):
            for b in range(2):
                o.bmat[1, ax, nv - 2 + b] = g.r_prep[ax, b]
    last = n_t - 1
    if g.walk_end:
        partner = n_t - 2                     # the last foothold before the final move
        for ax in range(2):
            if partner >= 1:
                o.base[last, ax] = 0.5 * (o.base[last, ax] + o.base[partner, ax])
                for v in range(nv):
                    o.bmat[last, ax, v] = 0.5 * (o.bmat[last, ax, v] + o.bmat[partner, ax, v])
            else:
                o.base[last, ax] = 0.5 * (o.base[last, ax] + g.other[ax])
                for v in range(nv):
                    o.bmat[last, ax, v] *= 0.5
    i_final = 2 * g.yaws.shape[0]
    for ax in range(2):
        for b in range(2):
            o.bmat[last, ax, i_final + b] += g.final_r[ax, b]


@inline_helper
def _bounds(g: HorizonInput, o: HorizonOutput, nv: int) -> None:
    """Step lengths, widths (feet never cross), the final and prep offsets' supports."""
    n_free = g.yaws.shape[0]
    i_final = 2 * n_free
    max_length, min_width, max_width = g.limits[0], g.limits[1], g.limits[2]
    for m in range(n_free):
        o.lb[2 * m] = -max_length
        o.ub[2 * m] = max_length
        if g.sgn[m] > 0:
            o.lb[2 * m + 1] = min_width
            o.ub[2 * m + 1] = max_width
        else:
            o.lb[2 * m + 1] = -max_width
            o.ub[2 * m + 1] = -min_width
    for b in range(2):
        o.lb[i_final + b] = -g.final_half[b]
        o.ub[i_final + b] = g.final_half[b]
        if g.prep_free:
            o.lb[nv - 2 + b] = -g.half_prep[b]
            o.ub[nv - 2 + b] = g.half_prep[b]


@inline_helper
def _box_limits(lb: np.ndarray, ub: np.ndarray, limits: np.ndarray) -> None:
    """Rows lo, hi (the bounds widened by 1e-10 of their scale), lb, ub (ParametricBoxQP)."""
    big_lb = 0.0
    big_ub = 0.0
    for v in range(lb.shape[0]):
        big_lb = max(big_lb, abs(lb[v]))
        big_ub = max(big_ub, abs(ub[v]))
    margin = 1e-10 * (1.0 + big_lb + big_ub)
    for v in range(lb.shape[0]):
        limits[0, v] = lb[v] - margin
        limits[1, v] = ub[v] + margin
        limits[2, v] = lb[v]
        limits[3, v] = ub[v]


@inline_helper
def _cost(g: HorizonInput, o: HorizonOutput, nv: int, rot: np.ndarray) -> None:
    """sum_j W_j |z_j - n_j|^2 (+ ankle and prep weights on the offsets).

    Also the nominal increments in their step frames.
    """
    n_free = g.yaws.shape[0]
    i_final = 2 * n_free
    for j in range(n_free):
        wj = g.weights[j]
        for ax in range(2):
            d = g.last_fixed[ax] - g.nominal[j, ax]
            for u in range(nv):
                zu = o.z_map[j, ax, u]
                if zu != 0.0:
                    o.f[u] += wj * zu * d
                    for v in range(nv):
                        o.h[u, v] += wj * zu * o.z_map[j, ax, v]
    for v in range(nv):
        o.h[v, v] += 1e-9
    for b in range(2):
        o.h[i_final + b, i_final + b] += g.limits[3]
        if g.prep_free:
            o.h[nv - 2 + b, nv - 2 + b] += g.limits[4]
    for j in range(n_free):
        for b in range(2):
            prev = g.last_fixed[b] if j == 0 else g.nominal[j - 1, b]
            d = g.nominal[j, b] - prev
            for a in range(2):
                o.start[2 * j + a] += rot[j, b, a] * d


@inline_helper
def _assemble(g: HorizonInput, o: HorizonOutput) -> None:
    """:func:`horizon_qp`'s body."""
    nv = o.h.shape[0]
    o.h[:, :] = 0.0
    o.f[:] = 0.0
    o.bmat[:, :, :] = 0.0
    o.z_map[:, :, :] = 0.0
    o.start[:] = 0.0
    rot = _rotations(g.yaws)
    for j in range(g.yaws.shape[0]):          # z_j = last_fixed + sum_{m<=j} R_m a_m
        for m in range(j + 1):
            for ax in range(2):
                for b in range(2):
                    o.z_map[j, ax, 2 * m + b] = rot[m, ax, b]
    _targets(g, o, nv)
    _bounds(g, o, nv)
    _box_limits(o.lb, o.ub, o.limits)
    _cost(g, o, nv, rot)


def _flat_signature() -> object:
    """:func:`_signature` with plain tuples (None without numba)."""
    if numba is None:
        return None
    given, made = _signature().args
    return numba.types.void(numba.types.Tuple(given.types), numba.types.Tuple(made.types))


@kernel(_signature())
def horizon_qp(g: HorizonInput, o: HorizonOutput) -> None:
    """Write the QP of the horizon ``g`` into ``o`` (every output zeroed first)."""
    _assemble(g, o)


@kernel(_flat_signature())
def horizon_qp_flat(given: tuple, made: tuple) -> None:
    """:func:`horizon_qp` of the fields as plain tuples, ``tuple(g), tuple(o)`` (a build's call).

    (numba's dispatcher types a NamedTuple's fields in Python at every call, ~3 us for these 23
    arrays, more where that code is not in the caches; a plain tuple's in C.)
    """
    _assemble(HorizonInput(*given), HorizonOutput(*made))


def horizon_qp_reference(g: HorizonInput) -> HorizonOutput:
    """:func:`horizon_qp` with numpy."""
    n_free = len(g.yaws)
    nv = 2 * n_free + 2 + (2 if g.prep_free else 0)
    i_final = 2 * n_free
    rots = np.stack([np.stack([np.cos(g.yaws), -np.sin(g.yaws)], -1),
                     np.stack([np.sin(g.yaws), np.cos(g.yaws)], -1)], -2)
    z_map = np.zeros((n_free, 2, nv))
    z_map[:, :, :i_final] = np.einsum('jm,mab->jamb', np.tril(np.ones((n_free, n_free))),
                                      rots).reshape(n_free, 2, i_final)
    n_t = len(g.slot) + 1
    base, bmat = np.zeros((n_t, 2)), np.zeros((n_t, 2, nv))
    base[0] = g.zmp_start
    for k, j in enumerate(g.slot, start=1):
        base[k], bmat[k] = (g.last_fixed, z_map[j]) if j >= 0 else (g.positions[k - 1], 0.0)
    if g.prep_free:
        bmat[1, :, -2:] = g.r_prep
    if g.walk_end:
        partner = (base[n_t - 2], bmat[n_t - 2]) if n_t - 2 >= 1 else (g.other, 0.0)
        base[-1], bmat[-1] = 0.5 * (base[-1] + partner[0]), 0.5 * (bmat[-1] + partner[1])
    bmat[-1, :, i_final:i_final + 2] += g.final_r
    lb, ub = np.empty(nv), np.empty(nv)
    lb[0:i_final:2], ub[0:i_final:2] = -g.limits[0], g.limits[0]
    lb[1:i_final:2] = np.where(g.sgn > 0, g.limits[1], -g.limits[2])
    ub[1:i_final:2] = np.where(g.sgn > 0, g.limits[2], -g.limits[1])
    lb[i_final:i_final + 2], ub[i_final:i_final + 2] = -g.final_half, g.final_half
    if g.prep_free:
        lb[-2:], ub[-2:] = -g.half_prep, g.half_prep
    a_mat = z_map.reshape(i_final, nv)
    w_rows = np.repeat(g.weights, 2)
    h = a_mat.T @ (w_rows[:, None] * a_mat) + 1e-9 * np.eye(nv)
    h[i_final:i_final + 2, i_final:i_final + 2] += g.limits[3] * np.eye(2)
    if g.prep_free:
        h[-2:, -2:] += g.limits[4] * np.eye(2)
    f = a_mat.T @ (w_rows * (g.last_fixed - g.nominal).reshape(-1))
    prev = np.vstack([g.last_fixed, g.nominal[:-1]]) if n_free else np.zeros((0, 2))
    start = np.zeros(nv)
    start[:i_final] = np.einsum('jba,jb->ja', rots, g.nominal - prev).reshape(-1)
    scale = 1.0 + np.abs(lb).max() + np.abs(ub).max()
    limits = np.array([lb - 1e-10 * scale, ub + 1e-10 * scale, lb, ub])
    return HorizonOutput(h, f, bmat, base, lb, ub, start, z_map, limits)
