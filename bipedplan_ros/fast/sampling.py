# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""A plan's references at the times a node publishes, in one compiled call.

:func:`sample_references` is what :func:`~bipedplan_ros.ros.paths.sample_plan` asks of a plan
at every state: the ZMP, CoM, CoM velocity and capture point on the piece tables
(:func:`~.pieces.evaluate_pieces`, the tables made first when the plan has none yet,
:func:`~.pieces.piece_tables`), both soles (:func:`~.feet.sole_poses`), the footholds'
touchdowns as integer nanoseconds after the plan's start, and whether every number of them is
finite. Each part is the kernel it calls; only their glue is new, and a test holds the result
equal to those kernels called one by one (``Plan.evaluate``, ``Plan.feet``).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel, M, T, V
from .feet import sole_poses
from .pieces import evaluate_pieces, piece_tables
from .status import OK
from ..core.constants import NS_PER_S

#: Flags of :func:`sample_references`'s result (a negative result: the tables' status, negated)
FOOT_TIMES_FINITE = 1
ALL_FINITE = 2


@kernel(f'int64(float64, {V}, boolean, {V}, {M}, {V}, {V}, {V}, {V}, {V}, {T}, float64, '
        f'{M}, {M}, {V}, {V}, {V}, float64, float64, float64, {V}, {V}, {T}, {T}, {M}, '
        'int64[::1])')
def sample_references(t0: float, t: np.ndarray, make_tables: bool, times: np.ndarray,
                      values: np.ndarray, position: np.ndarray, velocity: np.ndarray,
                      consts: np.ndarray, breaks: np.ndarray, starts: np.ndarray,
                      sources: np.ndarray, t_ref: float, ground: np.ndarray, xy: np.ndarray,
                      yaws: np.ndarray, touchdowns: np.ndarray, signs: np.ndarray,
                      first_lift: float, window: float, apex: float, quintic: np.ndarray,
                      bump: np.ndarray, out: np.ndarray, poses: np.ndarray, support: np.ndarray,
                      foot_offsets_ns: np.ndarray) -> int:
    """A plan's references at times ``t`` (N,) ``>= t0``, its footholds' touchdown offsets.

    With ``make_tables``, first the piece tables of the plan's own state (``times``,
    ``values``, ``position``, ``velocity`` at ``t_ref``) into ``breaks``, ``starts``,
    ``sources``; if they cannot be made, ``-status`` is returned and nothing else is written.
    Then ``out`` (4, N, 2): ZMP, CoM, CoM velocity, capture point (:func:`evaluate_pieces`);
    ``poses`` (2, N, 4), ``support`` (2, N): the soles (:func:`sole_poses`, its arguments from
    ``ground`` to ``bump``); ``foot_offsets_ns`` (K,): ``rint((touchdowns - t0) * 1e9)``, all
    zero when one is not finite. Returns the flags :data:`FOOT_TIMES_FINITE` (the touchdowns
    were finite) and :data:`ALL_FINITE` (and so were the references and footholds written).
    """
    if make_tables:
        status = piece_tables(times, values, t_ref, t_ref, position, velocity, consts, breaks,
                              starts, sources)
        if status != OK:
            return -status
    evaluate_pieces(t, breaks, starts, t_ref, consts, sources, out)
    sole_poses(ground, xy, yaws, touchdowns, signs, first_lift, window, t, apex, quintic, bump,
               poses, support)
    k_count = touchdowns.shape[0]
    offsets = 0.0
    for k in range(k_count):
        offsets += (touchdowns[k] - t0) * NS_PER_S
    flags = 0
    if math.isfinite(offsets):
        flags = FOOT_TIMES_FINITE
        for k in range(k_count):
            foot_offsets_ns[k] = np.int64(np.rint((touchdowns[k] - t0) * NS_PER_S))
    else:
        foot_offsets_ns[:] = 0
    # One sum of them all: finite if and only if they all are (they are far below 1e300).
    total = 0.0
    for i in range(t.shape[0]):
        for a in range(2):
            total += out[0, i, a] + out[1, i, a] + out[3, i, a]
        for side in range(2):
            for c in range(4):
                total += poses[side, i, c]
    for k in range(k_count):
        total += xy[k, 0] + xy[k, 1] + yaws[k]
    if flags and math.isfinite(total):
        flags |= ALL_FINITE
    return flags
