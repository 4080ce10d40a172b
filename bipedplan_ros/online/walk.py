# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The walk: the ZMP transitions planned ahead of the robot, and the revision that names them.

A walk is a list of :class:`Entry`, one per ZMP transition: onto a foothold at its
touchdown, a weight shift onto a foot already on the ground, and last the move between the
two final feet. Everything computed from a walk (the horizon's QP, the arrays of its later
footholds) is keyed on :attr:`Walk.revision` and on the identity of its first entry, so
:class:`Walk` is the only place that changes entries' times or the list itself, and every
such change bumps the revision. What a solve writes (the adapted positions of free
footholds) is an output, not an input of those computations, and does not.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import itertools
import math
from typing import Iterator

import numpy as np

from ..core.footsteps import Footstep, LEFT, other_side, RIGHT, rotation

_SERIALS = itertools.count()
_REVISIONS = itertools.count(1)   # one sequence for every walk and copy: never a reused key


class Placement:
    """The footholds the last solve of one horizon gave its free entries, as one array.

    A replan sets :attr:`rows` once instead of every free entry; an entry makes its
    :class:`Footstep` from its row when something reads it.
    """

    __slots__ = ('rows',)

    def __init__(self) -> None:
        self.rows: np.ndarray | None = None


@dataclass(eq=False)
class Entry:
    """One ZMP transition of the walk: onto a foothold (or, last, between the feet)."""

    _foot: Footstep           # planned foothold (position adapted by the planner): ``foot``
    nominal: np.ndarray       # [m] foothold the user or the goal asked for
    time: float               # [s] start of the ZMP transition (touchdown)
    shift: bool = False       # weight shift onto a foot already on the ground
    prep: bool = False        # first move of the ZMP inside the double support (free once)
    final: bool = False       # last transition: the ZMP goes between the two feet
    serial: int = field(default_factory=lambda: next(_SERIALS))  # identity across horizons
    # While free in the horizon in use: row ``_row`` of ``_placement.rows``; ``_seen`` is
    # the array ``_foot`` was last made from.
    _placement: Placement | None = field(default=None, repr=False)
    _row: int = field(default=0, repr=False)
    _seen: np.ndarray | None = field(default=None, repr=False)
    # ``time`` moved since ``_foot`` was made (:meth:`Walk.shift_times`): its touchdown follows.
    _retimed: bool = field(default=False, repr=False)

    @property
    def foot(self) -> Footstep:
        """The planned foothold: where the last solve put it, or as set; landing at ``time``."""
        placement = self._placement
        if placement is not None:
            rows = placement.rows
            if rows is not None and rows is not self._seen:
                old = self._foot
                self._foot = Footstep(rows[self._row], old.yaw, old.side, old.touchdown_time)
                self._seen = rows
        if self._retimed:
            self._retimed = False
            self._foot = self._foot.moved(touchdown_time=self.time)
        return self._foot

    @foot.setter
    def foot(self, value: Footstep) -> None:
        self._foot = value           # (until the next solve of its horizon moves it)
        self._seen = self._placement.rows if self._placement is not None else None
        self._retimed = False

    def place(self, placement: Placement, row: int) -> None:
        """From now on, take the position from row ``row`` of ``placement``'s solves."""
        self._foot = self.foot       # (where the horizon before left it)
        self._placement, self._row, self._seen = placement, row, None


def mid_point(feet: dict[str, Footstep]) -> np.ndarray:
    """[m] The point between the two feet."""
    return 0.5 * (feet[LEFT].position + feet[RIGHT].position)


def stance_for(feet: dict[str, Footstep], toward: np.ndarray) -> tuple[Footstep, Footstep]:
    """(stance, swing) to start stepping towards world offset ``toward``.

    The foot on the side of the lateral motion swings first.
    """
    lateral = float((rotation(feet[LEFT].yaw).T @ toward)[1])
    swing = LEFT if lateral >= 0.0 else RIGHT
    return feet[other_side(swing)], feet[swing]


class Walk:
    """The transitions still to come (and the last ones begun), in time order.

    Attributes:
        entries: The transitions; read freely, changed only through the methods here.
        revision: A new number (never used by another walk) at every change of the list
            or of an entry's time.
        zmp_start: [m] The ZMP before the first entry (None: between the feet).
        prep_open: The first ZMP move of a walk from standing stays free until the weight
            shift onto the stance foot begins (not only until it begins itself). Over that
            time it is the walk's ankle strategy: it absorbs what the first states get wrong
            (noise, a wrong omega) instead of the first footholds, where an error is
            amplified by e^(omega t) until the first touchdown. The planner opens it on a
            robot whose states it estimates; an ideal robot's plans would change with the
            replan rate (the prep move is re-chosen at every replan).
    """

    def __init__(self, prep_open: bool = False) -> None:
        self.entries: list[Entry] = []
        self.revision = next(_REVISIONS)
        self.zmp_start: np.ndarray | None = None
        self.prep_open = prep_open

    def __bool__(self) -> bool:
        return bool(self.entries)

    def __len__(self) -> int:
        return len(self.entries)

    def __iter__(self) -> Iterator[Entry]:
        return iter(self.entries)

    def copy(self) -> Walk:
        """A walk with the same entries (shared) whose list and fields can change alone."""
        out = Walk(self.prep_open)
        out.entries = list(self.entries)
        out.revision = self.revision
        out.zmp_start = self.zmp_start
        return out

    def replace(self, entries: list[Entry], zmp_start: np.ndarray | None) -> None:
        """Make ``entries`` the walk, the ZMP starting from ``zmp_start``."""
        self.entries = entries
        self.zmp_start = zmp_start
        self.revision = next(_REVISIONS)

    def clear(self) -> None:
        """No walk: standing."""
        self.replace([], None)

    def keep_begun(self, t: float) -> list[Entry]:
        """Keep only the transitions begun by ``t`` and the weight shifts; returns them."""
        fixed = [e for e in self.entries if e.time <= t or e.shift]
        self.entries = fixed
        self.revision = next(_REVISIONS)
        for e in fixed:
            e.final = False
        return fixed

    def append(self, entry: Entry) -> None:
        """Add ``entry`` after the last one."""
        self.entries.append(entry)
        self.revision = next(_REVISIONS)

    def shift_times(self, first: int, shift: float) -> None:
        """Move entry ``first`` and every later one ``shift`` [s] earlier (eq. (13)).

        (Their footholds land at the new times too: each made when read, :attr:`Entry.foot`.)
        """
        self.revision = next(_REVISIONS)
        for e in self.entries[first:]:
            e.time -= shift
            e._retimed = True

    def n_fixed(self, t: float, freeze: float = 0.0) -> int:
        """How many leading entries are fixed at ``t``.

        Begun by ``t``, weight shifts, or footholds landing within ``freeze`` [s] of ``t``
        (``foothold_freeze_time``: no longer moved).
        """
        n = 0
        for e in self.entries:
            if e.time > t + (0.0 if e.prep else freeze) and not e.shift:
                break
            n += 1
        return n

    def key(self, t: float, freeze: float = 0.0) -> tuple[int, int | None, int, bool]:
        """What a horizon at ``t`` depends on in the walk.

        Its revision, its first entry, how many entries are fixed (:meth:`n_fixed`, ``freeze``
        as there) and whether the first ZMP move is still free (:meth:`prep_free`).
        """
        entries = self.entries
        if not entries:
            return self.revision, None, 0, False
        first = entries[0]
        n = 0
        for e in entries:
            if e.time > t + (0.0 if e.prep else freeze) and not e.shift:
                break
            n += 1
        return self.revision, first.serial, n, first.prep and (
            first.time >= t or (self.prep_open and len(entries) > 1 and t < entries[1].time))

    def prep_free(self, t: float) -> bool:
        """The first ZMP move of a walk from standing is still free: the solver moves it.

        Until it begins, or with :attr:`prep_open` until the weight shift onto the stance foot
        begins.
        """
        return self.key(t)[3] if self.entries else False

    def next_touchdown(self, after: float, freeze: float = 0.0) -> float | None:
        """[s] The first moment later than ``after`` at which the horizon changes (None: none).

        A touchdown, or any transition beginning (the one before it is then dropped: a weight
        shift too), the first ZMP move of a walk from standing ceasing to be free
        (:meth:`prep_free`), and with ``freeze`` a foothold frozen (:meth:`n_fixed`): what a
        caller prepares the next horizon for.
        """
        # (The first float at which the freeze has begun, or the prep move is no longer free: a
        # fixed step such as 1e-9 s is below the resolution of epoch-sized times, ~2.4e-7 s.)
        # (The entries are in time order, and no moment of an entry is before its time less
        # the freeze: the first entry whose that is not before the earliest moment found ends
        # the search.)
        best = math.inf
        for e in self.entries:
            if (e.time - freeze if freeze > 0.0 else e.time) >= best:
                break
            if freeze > 0.0 and not e.shift and not e.prep:
                m = frozen_from(e.time, freeze)
                if after < m < best:
                    best = m
            if after < e.time < best:
                best = e.time
        first = self.entries[0] if self.entries else None
        if first is not None and first.prep and not self.prep_open:
            ceased = math.nextafter(first.time, math.inf)
            if after < ceased < best:
                best = ceased
        return best if best < math.inf else None

    def steps_ahead(self, t: float) -> int:
        """How many footholds touch down after ``t``."""
        return sum(e.time > t and not e.shift for e in self.entries)

    def land(self, t: float, feet: dict[str, Footstep], window: float) -> None:
        """Put into ``feet`` the footholds touched down by ``t``.

        End a finished walk and drop transitions that are complete and no longer needed as a start
        value.
        """
        for e in self.entries:       # (in time order: the landed ones come first)
            if e.shift:
                continue
            if e.time > t:
                break
            foot = e.foot
            feet[foot.side] = foot
        last = self.entries[-1] if self.entries else None
        if last is not None and last.final and t >= last.time and t >= last.time + window:
            self.clear()
            return
        while len(self.entries) > 1 and t >= self.entries[1].time:
            first = self.entries.pop(0)      # (a new first entry: a new horizon key)
            self.zmp_start = first.foot.position.copy()

    def begin(self, t: float, stance: Footstep, swing: Footstep, steps: list[Footstep],
              step_duration: float, min_step_duration: float,
              prep_time: float | None = None) -> None:
        """Make ``steps`` (nominal footholds, sides alternating from ``swing``) the walk.

        Walking already: the transitions begun stay, the rest is replaced. From standing:
        the ZMP first moves inside the double support (free for the solver, for
        ``prep_time`` s; cf. III-B's anticipatory backward step), then onto ``stance``,
        then the steps follow every ``step_duration``.
        """
        if self.entries:
            fixed = self.keep_begun(t)
            next_time = max((fixed[-1].time if fixed else t) + step_duration,
                            t + min_step_duration)
        else:
            mid = 0.5 * (stance.position + swing.position)
            prep = Footstep(mid.copy(), 0.5 * (stance.yaw + swing.yaw), stance.side, t)
            shift_time = t + (0.5 * step_duration if prep_time is None else prep_time)
            self.replace([Entry(prep, mid.copy(), t, shift=True, prep=True),
                          Entry(stance, stance.position.copy(), shift_time, shift=True)],
                         zmp_start=mid)
            next_time = shift_time + step_duration
        side = other_side(self.entries[-1].foot.side)
        for s in steps:
            foot = Footstep(s.position.copy(), s.yaw, side, next_time)
            self.append(Entry(foot, s.position.copy(), next_time))
            next_time += step_duration
            side = other_side(side)
        if len(self.entries) >= 2:
            self.entries[-1].final = True

    def extend(self, feet: dict[str, Footstep], step_duration: float) -> None:
        """Insert two steps in place before the final one (the same nominal footholds)."""
        final = self.entries[-1]
        final.final = False
        if len(self.entries) >= 2 and not self.entries[-2].shift:
            e = self.entries[-2]
            before = (e.nominal, e.foot.yaw, e.foot.side)
        else:
            other = feet[other_side(final.foot.side)]
            before = (other.position, other.yaw, other.side)
        for nominal, yaw, side in (before, (final.nominal, final.foot.yaw, final.foot.side)):
            time_next = self.entries[-1].time + step_duration
            foot = Footstep(nominal.copy(), yaw, side, time_next)
            self.append(Entry(foot, nominal.copy(), time_next))
        self.entries[-1].final = True


def frozen_from(time: float, freeze: float) -> float:
    """[s] The first float ``t`` at which a foothold landing at ``time`` is frozen.

    That is, ``t + freeze >= time`` in floating point (:meth:`Walk.n_fixed`).
    """
    t = time - freeze
    while t + freeze < time:
        t = math.nextafter(t, math.inf)
    return t


def initial_feet(position: np.ndarray, width: float) -> dict[str, Footstep]:
    """The feet placed around the first measured CoM at ``width``, heading +x."""
    half = 0.5 * width
    return {LEFT: Footstep(position + [0.0, half], 0.0, LEFT, -math.inf),
            RIGHT: Footstep(position - [0.0, half], 0.0, RIGHT, -math.inf)}
