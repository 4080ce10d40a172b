# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What horizons of the same walk share, made once: the walk's tail, the last QPs built.

:class:`TailArrays` holds the footholds of the walk beyond a horizon as arrays (made once
per walk revision and sliced per horizon) and the QPs of the last horizons, keyed on every
number they are built from, so that a horizon built again from the same numbers (a
touchdown moved earlier) starts from the old one's factorisations.
"""

from __future__ import annotations

import numpy as np

from .parametric import ParametricBoxQP
from .params import PlannerParams
from .walk import Entry, Walk
from ..core.footsteps import Footstep, LEFT
from ..fast.horizon import horizon_qp_flat, HorizonInput, HorizonOutput
from ..fast.tail import tail_frames

QPS_KEPT = 4             # horizons' QPs kept for a horizon built from the same numbers
#: Positions (T, 2), yaws, touchdown times, sides and step frames of the walk's tail.
Tail = tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, ...], np.ndarray]


class TailArrays:
    """The footholds of a walk beyond a horizon, as arrays made once per walk revision.

    A touchdown's horizon has the last one's tail but its first step, so the arrays of the
    whole walk are made once and sliced (a walk to a goal 20 m away has ~100 steps).

    It also keeps the QPs of the last horizons built (:meth:`qp`), keyed on every number they
    are built from: a touchdown moved earlier (:meth:`.Walk.shift_times`) makes a new walk
    revision, so a new horizon, but its QP does not depend on the times (only the boundedness
    weights do, at every solve), and the new horizon's solve starts from the old one's
    factorisations instead of assembling and factorising again.
    """

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self._memo: tuple | None = None     # ((revision, params), serial -> row, arrays,
        #                                     the steps and their positions' arrays)
        self._qps: dict[tuple, list] = {}
        self._last: tuple | None = None     # (the objects of the last QP's input, its cell)

    def same_as_last(self, objects: tuple) -> list | None:
        """The QP cell (:meth:`qp`) of the last horizon built, if built from these very objects.

        ``objects``: the parameters, the walk's entries in the horizon and what else its QP input
        is made of (:func:`build_horizon`); entries keep their footholds, nominal points and sides
        while they are the same objects in the same places, so the input is the same.
        """
        last = self._last
        if last is None or len(last[0]) != len(objects):
            return None
        for a, b in zip(last[0], objects):
            if a is not b:
                return None
        return last[1]

    def qp(self, qp_in: HorizonInput, nv: int) -> list:
        """``[qp_out, qp, horizon]``: the QP built from ``qp_in`` with ``nv`` variables.

        The same one while it is kept, with the last horizon built on it (None: a new QP); the
        builder puts each new horizon there.
        """
        key = None
        if self.enabled:
            key = (qp_in.prep_free, qp_in.walk_end, qp_in.positions.shape[0], nv,
                   b''.join([a.tobytes() for a in qp_in[:14]]))
            kept = self._qps.get(key)
            if kept is not None:
                return kept
        qp_out = HorizonOutput.empty(nv, qp_in.positions.shape[0], qp_in.yaws.shape[0])
        horizon_qp(qp_in, qp_out)
        made = [qp_out, ParametricBoxQP(qp_out.h, qp_out.f, qp_out.bmat, qp_out.base, qp_out.lb,
                                        qp_out.ub, qp_out.start, qp_out.limits), None]
        if key is not None:
            if len(self._qps) >= QPS_KEPT:
                self._qps.pop(next(iter(self._qps)))
            self._qps[key] = made
        return made

    def remember(self, objects: tuple, made: list) -> None:
        """Make ``made`` the last horizon's QP, built from ``objects`` (:meth:`same_as_last`)."""
        if self.enabled:
            self._last = (objects, made)

    def __call__(self, walk: Walk, start: int, params: PlannerParams) -> Tail:
        """Positions (T, 2), yaws, touchdown times, sides and step frames from entry ``start`` on.

        Weight shifts skipped; the frames are :func:`.tail_frames`'.
        """
        rest = walk.entries[start:]
        first = next((e for e in rest if not e.shift), None)
        memo = self._memo
        j = memo[1].get(first.serial) if memo is not None and first is not None else None
        if j is not None and memo[0] == (walk.revision, params):
            return tuple(a[j:] for a in memo[2])
        steps = [e for e in rest if not e.shift]
        feet = [e.foot for e in steps]
        if j is not None and memo[0][1] is params and _same_steps(memo, j, steps, feet):
            # (Only the times moved, :meth:`.Walk.shift_times`: a new revision, the same steps.)
            positions, yaws, _, sides, frames = (a[j:] for a in memo[2])
            arrays = (positions, yaws, np.array([s.touchdown_time for s in feet], dtype=float),
                      sides, frames)
            rows = memo[1] if j == 0 else {e.serial: k for k, e in enumerate(steps)}
            self._memo = ((walk.revision, params), rows, arrays, steps,
                          memo[4][j:] if j else memo[4])
            return arrays
        yaws = np.array([s.yaw for s in feet], dtype=float)
        sides = tuple([s.side for s in feet])
        arrays = (np.array([s.position for s in feet], dtype=float).reshape(-1, 2), yaws,
                  np.array([s.touchdown_time for s in feet], dtype=float), sides,
                  tail_frames(yaws, [1.0 if side == LEFT else -1.0 for side in sides]))
        if self.enabled:
            self._memo = ((walk.revision, params), {e.serial: k for k, e in enumerate(steps)},
                          arrays, steps, [s.position for s in feet])
        return arrays


def horizon_qp(qp_in: HorizonInput, qp_out: HorizonOutput) -> None:
    """:func:`~bipedplan_ros.fast.horizon.horizon_qp` of a new QP, by ``horizon_qp_flat``.

    (With plain tuples, which numba's dispatcher types faster: a NamedTuple's fields it types in
    Python.)
    """
    horizon_qp_flat(tuple(qp_in), tuple(qp_out))


def _same_steps(memo: tuple, j: int, steps: list[Entry], feet: list[Footstep]) -> bool:
    """``steps`` are the memo's from row ``j`` on, their footholds' positions the same arrays."""
    old_steps, old_positions = memo[3], memo[4]
    if len(old_steps) - j != len(steps):
        return False
    for k, (entry, foot) in enumerate(zip(steps, feet)):
        if old_steps[j + k] is not entry or old_positions[j + k] is not foot.position:
            return False
    return True
