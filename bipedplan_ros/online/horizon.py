# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The QP of a horizon: the free footholds that keep the CoM bounded, built from the walk.

The horizon is the transitions begun (or weight shifts) and at most ``horizon_steps`` free
footholds after them. Variables: the free step increments in their step frames, the final
ZMP offset inside the last support, and, for a walk from standing, the offset of the first
ZMP move. Footholds are affine in them, :math:`z_j = z_{fixed} + \sum_{m \le j} R_m a_m`;
so is every ZMP target, :math:`v_k = base_k + B_k a`. The cost is
:math:`\sum_j W_j |z_j - n_j|^2` (nominal footholds :math:`n_j`) plus stiff weights on the
offsets; the bounds are the step-length and step-width limits (feet never cross) and the
supports. Between touchdowns only the weights of the boundedness row (4) move with time,
so a horizon is built once per touchdown and re-solved parametrically
(:class:`~bipedplan_ros.online.parametric.ParametricBoxQP`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import functools
import math

import numpy as np

from .horizon_memo import Tail, TailArrays
from .parametric import ParametricBoxQP
from .params import PlannerParams
from .timing import first_step_window
from .walk import Entry, mid_point, Placement, Walk
from ..core.constants import FOOT_LENGTH, FOOT_WIDTH
from ..core.footsteps import Footstep, LEFT, other_side, RIGHT, rotation
from ..fast.horizon import HorizonInput
from ..fast.tail import project_tail, reachable_from

FINAL_WEIGHT = 1000.0    # cost weight of the walk's last foothold (reach the goal)
ANKLE_WEIGHT = 1e5       # cost weight of the ZMP offset inside the final support
# The first ZMP move of a walk from standing (inside the double support) is nearly free: a
# walk starts by moving the ZMP and keeps the footholds asked for, which move only when
# that move cannot keep the CoM bounded.
PREP_WEIGHT = 1e-3       # cost weight of the first ZMP move of a walk from standing


@dataclass(eq=False)
class Horizon:
    """The QP of one horizon and what its solution maps to."""

    key: tuple
    entries: list[Entry]      # transitions in the horizon
    free_idx: list[int]       # entries whose foothold is free
    first_free: int
    prep_free: bool
    times: np.ndarray         # [s] start of every transition
    z_map: np.ndarray         # free footholds = last_fixed + z_map @ a
    last_fixed: np.ndarray
    free_pos: dict[int, int]  # entry index -> free foothold index
    qp: ParametricBoxQP
    tail: Tail                # footholds of the walk beyond the horizon (:class:`TailArrays`)
    timing: tuple             # horizon end, swing lift-off and side (:func:`horizon_timing`)
    step_limits: np.ndarray | None = None  # (max step length, min and max width) [m]
    layout: tuple | None = None     # the kernel's arguments (solver.PerHorizon), first solve
    placement: Placement | None = None   # its solves' footholds, once in use (:meth:`use`)
    # Fixed entries still to touch down (``foothold_freeze_time``): listed before the free ones.
    frozen_idx: list[int] = field(default_factory=list)

    @functools.cached_property
    def outputs(self) -> tuple[np.ndarray, np.ndarray]:
        """ZMP targets, the frozen footholds, the free ones and the tail's, stacked.

        As ``base + map @ a`` (rows of 2; the map stops before the tail's rows, which do not depend
        on ``a``: :func:`~bipedplan_ros.fast.pieces.affine_rows`).
        """
        qp, frozen_idx = self.qp, self.frozen_idx
        n_targets = qp.base.shape[0]
        free_at = n_targets + len(frozen_idx)
        listed = free_at + len(self.free_idx)
        tail = self.tail[0]
        base = np.empty((listed + tail.shape[0], 2))
        base[:n_targets] = qp.base
        for j, k in enumerate(frozen_idx, start=n_targets):
            base[j] = self.entries[k].foot.position
        base[free_at:listed] = self.last_fixed
        base[listed:] = tail
        maps = np.zeros((listed,) + qp.bmat.shape[1:])
        maps[:n_targets] = qp.bmat
        maps[free_at:] = self.z_map
        return base, maps

    @functools.cached_property
    def feet_meta(self) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
        """Yaws, touchdown times and sides of the frozen and free footholds, then the tail.

        What :meth:`Plan.footstep_arrays` needs besides the solution.
        """
        feet = [self.entries[i].foot for i in self.frozen_idx + self.free_idx]
        _, yaws, touchdowns, sides, _ = self.tail
        return (np.concatenate([[s.yaw for s in feet], yaws]),
                np.concatenate([[s.touchdown_time for s in feet], touchdowns]),
                tuple([s.side for s in feet]) + sides)

    @functools.cached_property
    def first_step_window(self) -> tuple[float, float, float, float]:
        """Where the first free step is clear of the edges of its ranges (:mod:`.timing`)."""
        return first_step_window(self.qp.lb, self.qp.ub)

    @functools.cached_property
    def first_step_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """The first free step's frame: the map of its increment to the foothold and its inverse.

        (Its foothold is ``last_fixed + frame @ a[:2]``; returned as ``(inverse, frame)``.)
        """
        frame = np.ascontiguousarray(self.z_map[0][:, :2])
        return np.linalg.inv(frame), frame

    @functools.cached_property
    def tail_frames(self) -> tuple[np.ndarray, int]:
        """The tail's step frames and from where its steps are within the limits.

        Each step's (cos yaw, sin yaw, side sign +1 left) (:func:`.tail_frames`) and
        :func:`.reachable_from`'s index.
        """
        frames = self.tail[4]
        return frames, reachable_from(self.tail[0], frames, self.step_limits)

    def keep_tail_reachable(self, footholds: np.ndarray) -> None:
        """Move the tail's rows of ``footholds`` within the step limits.

        The frozen and free ones, then the tail's, each within the limits of the footholds before
        them (:mod:`bipedplan_ros.fast.tail`).
        """
        n_listed = len(self.frozen_idx) + len(self.free_idx)
        if footholds.shape[0] > n_listed:
            prev = (footholds[n_listed - 1] if n_listed
                    else np.ascontiguousarray(self.last_fixed, dtype=float))
            frames, settled = self.tail_frames
            project_tail(prev, self.tail[0], frames, self.step_limits, settled,
                         footholds[n_listed:])

    @functools.cached_property
    def nominal_free(self) -> np.ndarray:
        """[m] The footholds asked for at the free entries (n, 2)."""
        return np.array([self.entries[i].nominal for i in self.free_idx],
                        dtype=float).reshape(-1, 2)

    def use(self) -> Placement:
        """Make this the horizon whose solves place its free entries (before its first solve).

        Returns the placement to put each solve's footholds in.
        """
        if self.placement is None:
            self.placement = Placement()
            for j, i in enumerate(self.free_idx, start=len(self.frozen_idx)):
                self.entries[i].place(self.placement, j)
        return self.placement


def horizon_key(params: PlannerParams, walk: Walk, t: float) -> tuple:
    """Everything a horizon at ``t`` is built from.

    The parameters, the walk's revision and first entry, the transitions begun, and whether the
    first ZMP move is still free.
    """
    return (params, *walk.key(t, params.foothold_freeze_time))


_last_support: tuple = (None, None, None)     # the last feet and their double support


def double_support(a: Footstep, b: Footstep) -> tuple[np.ndarray, np.ndarray]:
    """Frame and half extents of a rectangle inside both footprints' hull (mid-point centred).

    :func:`double_support_of`; the last feet's again while they are the same objects (the
    standing QP and the horizon's ask for the same feet): read only.
    """
    global _last_support
    last = _last_support     # (one read and one write: planners in other threads see whole ones)
    if last[0] is not a or last[1] is not b:
        last = _last_support = (a, b, double_support_of(a, b))
    return last[2]


def double_support_of(a: Footstep, b: Footstep) -> tuple[np.ndarray, np.ndarray]:
    """Frame and half extents of a rectangle inside both footprints' hull (mid-point centred).

    The region the resting ZMP may use (the ankle strategy). Side by side (the same yaw, the
    offset across the feet) that hull is the rectangle bounding both soles. Otherwise
    (staggered, turned) the rectangle lies along the segment between the soles' centres: as
    wide as a sole's chord across it allows for both soles (a point at that offset from both
    centres lies in both soles, so the segment between such points lies in the hull), as long
    as the segment plus what both soles still reach beyond their centres at that width.
    """
    r = rotation(0.5 * (a.yaw + b.yaw))
    offset = a.position - b.position
    gap = np.abs(r.T @ offset)
    if abs(a.yaw - b.yaw) < 1e-12 and gap[0] < 1e-12:
        return r, 0.5 * np.array([gap[0] + FOOT_LENGTH, gap[1] + FOOT_WIDTH])
    length = float(np.hypot(*offset))
    if length < 1e-12:
        return rotation(a.yaw), 0.5 * np.array([FOOT_LENGTH, FOOT_WIDTH])
    along = -offset / length                      # from a to b
    across = np.array([-along[1], along[0]])
    soles = [(rotation(f.yaw), 0.5 * np.array([FOOT_LENGTH, FOOT_WIDTH])) for f in (a, b)]
    width = min(float(np.min(half / np.maximum(np.abs(rot.T @ across), 1e-300)))
                for rot, half in soles)
    reach = math.inf
    for rot, half in soles:
        u, n = rot.T @ along, rot.T @ across
        for tau in (-width, width):               # the sole's chord along ``along`` there
            for k in range(2):
                if abs(u[k]) > 1e-12:
                    reach = min(reach, (half[k] - tau * n[k] * np.sign(u[k])) / abs(u[k]))
    frame = np.column_stack([along, across])
    return frame, np.array([0.5 * length + max(reach, 0.0), width])


def final_support(entries: list[Entry], walk_end: bool, feet: dict[str, Footstep],
                  min_step_width: float) -> tuple[np.ndarray, np.ndarray]:
    """Frame and half extents of the region the resting ZMP may use at a horizon's end.

    While the last footholds are still free its size must not depend on them (the
    solution would change the region it was computed in): a sole for a truncated
    horizon, the feet at their narrowest allowed width for the end of a walk; the real
    rectangle of both footprints once they are on the ground. (Read only: the arrays may be
    the last call's.)
    """
    if entries and not walk_end:
        return _sole_frame(entries[-1].foot.yaw), _SOLE_HALF
    if walk_end:
        return _sole_frame(entries[-1].foot.yaw), 0.5 * np.array([FOOT_LENGTH,
                                                                  min_step_width + FOOT_WIDTH])
    return double_support(feet[LEFT], feet[RIGHT])


_SOLE_HALF = np.array([0.5 * FOOT_LENGTH, 0.5 * FOOT_WIDTH])
_last_frame: tuple = (math.nan, None)     # the last yaw and its rotation


def _sole_frame(yaw: float) -> np.ndarray:
    """``rotation(yaw)``, the last one again for the same yaw (the same sign of a zero too)."""
    global _last_frame
    last = _last_frame
    if not (yaw == last[0] and math.copysign(1.0, yaw) == math.copysign(1.0, last[0])):
        last = _last_frame = (yaw, rotation(yaw))
    return last[1]


def _last_fixed(entries: list[Entry], n_fixed: int, zmp_start: np.ndarray) -> np.ndarray:
    """[m] Where the first free increment starts: the last fixed foothold, or the ZMP start."""
    return np.ascontiguousarray(entries[n_fixed - 1].foot.position if n_fixed > 0 else zmp_start,
                                dtype=float)


_ZERO_FRAME = (np.zeros((2, 2)), np.zeros(2))    # (the prep move's support, when not free)
_numbers: tuple = (None,)               # the last parameters, their limits and step limits


def _limits(p: PlannerParams) -> tuple[np.ndarray, np.ndarray]:
    """The QP input's limits of ``p`` and the step limits, made once per parameters object."""
    global _numbers
    numbers = _numbers        # (one read and one write: planners in other threads see whole ones)
    if numbers[0] is not p:
        numbers = _numbers = (p, np.array([p.max_step_length, p.min_step_width,
                                           p.max_step_width, ANKLE_WEIGHT, PREP_WEIGHT]),
                              np.array([p.max_step_length, p.min_step_width, p.max_step_width]))
    return numbers[1], numbers[2]


def _qp_input(entries: list[Entry], n_fixed: int, prep_free: bool, walk_end: bool,
              zmp_start: np.ndarray, feet: dict[str, Footstep],
              p: PlannerParams) -> HorizonInput:
    """The numbers of the horizon's QP (:class:`~bipedplan_ros.fast.horizon.HorizonInput`)."""
    n_entries = len(entries)
    free = entries[n_fixed:]
    n_free = len(free)
    # (``foot`` makes each free entry's Footstep from the last solve's rows: here, at a build
    # ahead of a touchdown (:meth:`.Solver.prepare`), not in the replan after it.)
    free_feet = [e.foot for e in free]
    last_fixed = _last_fixed(entries, n_fixed, zmp_start)
    slot = np.arange(-n_fixed, n_free, dtype=np.int64)
    slot[:n_fixed] = -1
    positions = np.zeros((n_entries, 2))
    for k in range(n_fixed):             # (the fixed ones: a prefix)
        e = entries[k]
        # (The free prep move is an offset from where the walk asked for it.)
        positions[k] = e.nominal if e.prep and prep_free else e.foot.position
    r_prep, half_prep = double_support(feet[LEFT], feet[RIGHT]) if prep_free else _ZERO_FRAME
    other = (feet[other_side(entries[-1].foot.side)].position
             if walk_end and n_entries < 2 else _ZERO_FRAME[1])
    final_r, final_half = final_support(entries, walk_end, feet, p.min_step_width)
    weights = np.ones(n_free)
    if walk_end and n_free:
        weights[-1] = FINAL_WEIGHT
    return HorizonInput(
        np.array([s.yaw for s in free_feet], dtype=float),
        np.array([e.nominal for e in free], dtype=float).reshape(n_free, 2),
        np.array([1.0 if s.side == LEFT else -1.0 for s in free_feet]), weights, positions,
        slot, np.ascontiguousarray(zmp_start, dtype=float),
        last_fixed, np.ascontiguousarray(r_prep),
        np.ascontiguousarray(half_prep, dtype=float), np.ascontiguousarray(other, float),
        np.ascontiguousarray(final_r, dtype=float), np.ascontiguousarray(final_half, float),
        _limits(p)[0], int(prep_free), int(walk_end))


#: What a horizon caches that its QP and its tail's footholds fix (not the times).
TIMELESS = ('outputs', 'tail_frames', 'first_step_window', 'first_step_frame', 'nominal_free')


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """``np.array_equal(a, b)`` of two float arrays, without its conversions."""
    return a is b or (a.shape == b.shape and bool((a == b).all()))


def _made_ready(hz: Horizon, before: Horizon | None) -> None:
    """Compute what every solve of ``hz`` reads, or take it from ``before`` where it is the same.

    ``before``: the last horizon built on the same QP (a touchdown moved earlier since). Done
    here, a horizon prepared ahead of its touchdown (:meth:`.Solver.prepare`) has it ready.
    """
    if (before is not None and before.entries == hz.entries and before.frozen_idx == hz.frozen_idx
            and before.tail[3] == hz.tail[3] and _same(before.tail[0], hz.tail[0])
            and _same(before.tail[1], hz.tail[1])):
        for name in TIMELESS:
            if name in before.__dict__:
                hz.__dict__[name] = before.__dict__[name]
    hz.outputs
    hz.feet_meta
    if hz.free_idx:
        hz.first_step_window
    if hz.tail[0].shape[0]:
        hz.tail_frames


def build_horizon(key: tuple, walk: Walk, feet: dict[str, Footstep], params: PlannerParams,
                  window: float, tail: TailArrays, t: float = -math.inf) -> Horizon:
    """The QP of the horizon ``key`` (:func:`horizon_key`) of ``walk`` at ``t`` (module docstring).

    Assembled by :func:`~bipedplan_ros.fast.horizon.horizon_qp` (or the same QP again,
    :meth:`TailArrays.qp`). The fixed footholds landing after ``t`` are frozen
    (``foothold_freeze_time``).
    """
    p = params
    n_fixed, prep_free = key[3], key[4]
    entries = walk.entries[:n_fixed + p.horizon_steps]
    n_entries = len(entries)
    free_idx = list(range(n_fixed, n_entries))
    walk_end = entries[-1].final and n_entries == len(walk.entries)
    zmp_start = walk.zmp_start if walk.zmp_start is not None else mid_point(feet)
    first_free = min(n_fixed, n_entries)
    # (What the QP input is made of, by identity: the entries keep their footholds, nominal
    # points and sides while they are the same objects; their times are not in it.)
    objects = (p, first_free, prep_free, walk_end, walk.zmp_start, feet[LEFT], feet[RIGHT],
               *entries, *[e.foot.position for e in entries[:first_free]])
    made = tail.same_as_last(objects)
    if made is None:
        qp_in = _qp_input(entries, first_free, prep_free, walk_end, zmp_start, feet, p)
        made = tail.qp(qp_in, 2 * len(free_idx) + 2 + (2 if prep_free else 0))
    tail.remember(objects, made)
    qp_out, qp, before = made
    times = np.array([e.time for e in entries])
    frozen = [k for k in range(first_free) if not entries[k].shift and entries[k].time > t]
    hz = Horizon(key, entries, free_idx, first_free, prep_free, times, qp_out.z_map,
                 _last_fixed(entries, first_free, zmp_start),
                 {i: j for j, i in enumerate(free_idx)}, qp,
                 tail(walk, n_entries, p),
                 horizon_timing(entries, frozen + free_idx, times, window),
                 _limits(p)[1], frozen_idx=frozen)
    _made_ready(hz, before)
    made[2] = hz if tail.enabled else None
    return hz


def retimed(hz: Horizon, key: tuple, shift: float, window: float) -> Horizon:
    """``hz`` after :meth:`.Walk.shift_times` moved its free entries and tail ``shift`` earlier.

    What :func:`build_horizon` would build for ``key`` (the walk's new revision, the same first
    entry, entries fixed and free first move): its QP, footholds and entries are the same (the QP
    does not depend on the times, only the boundedness weights do, at every solve), so only what
    the times make is made again (the times, the timing, the touchdowns of the free footholds and
    of the tail); the rest is shared. ``hz`` is left as it was (plans made on it read it).
    """
    out = Horizon.__new__(Horizon)
    out.__dict__.update(hz.__dict__)
    out.key = key
    times = hz.times.copy()
    times[hz.first_free:] -= shift
    out.times = times
    out.timing = horizon_timing(hz.entries, hz.frozen_idx + hz.free_idx, times, window)
    positions, yaws, touchdowns, sides, frames = hz.tail
    out.tail = (positions, yaws, touchdowns - shift, sides, frames)
    if 'feet_meta' in hz.__dict__:
        meta_yaws, meta_touchdowns, meta_sides = hz.feet_meta
        moved = meta_touchdowns.copy()
        moved[len(hz.frozen_idx):] -= shift
        out.__dict__['feet_meta'] = (meta_yaws, moved, meta_sides)
    out.layout = None
    return out


def horizon_timing(entries: list[Entry], free_idx: list[int], times: np.ndarray,
                   window: float) -> tuple[float | None, float, str | None]:
    """When the ZMP of a horizon stops and its next swing starts, and which foot.

    ``free_idx``: the entries still to touch down (frozen ones first, then the free).

    (time after which the ZMP is constant (None: no transition), time from which the next swing
    foot is off the ground (inf: none), that foot's side).
    """
    horizon_end = float(times[-1] + window) if times.size else None
    first_free = free_idx[0] if free_idx else len(entries)
    if free_idx and first_free > 0:
        return horizon_end, entries[first_free - 1].time + window, entries[first_free]._foot.side
    return horizon_end, math.inf, None


def carried_limits(old: Horizon, new: Horizon, closest: bool = False) -> np.ndarray | None:
    """The limits held in ``old``'s last solution, for the same footholds in ``new``.

    The first guess of the new horizon's solve after a touchdown (only a guess: the solve checks it
    and starts from scratch if it is not the minimiser's). ``closest``: those of its last plan
    closest to bounded instead (the start of the new horizon's when a lengthened walk is solved
    again).
    """
    held = old.qp.closest if closest else old.qp.active
    if held is None or old.prep_free or new.prep_free:
        return None
    if old.qp is new.qp and old.free_idx == new.free_idx and old.entries == new.entries:
        return held         # (the same QP and footholds: the same limits, kept by identity)
    where = {old.entries[i].serial: j for j, i in enumerate(old.free_idx)}
    out = np.zeros(new.qp.n, dtype=held.dtype)
    for j, i in enumerate(new.free_idx):
        k = where.get(new.entries[i].serial)
        if k is not None:
            out[2 * j:2 * j + 2] = held[2 * k:2 * k + 2]
    n_old, n_new = len(old.free_idx), len(new.free_idx)
    out[2 * n_new:2 * n_new + 2] = held[2 * n_old:2 * n_old + 2]     # final ZMP offset
    return out
