# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The online planner: footholds adapted from every measured CoM state (push recovery).

At every :meth:`Planner.replan` the boundedness constraint (4) is re-solved in x and y from
the measured state. The ZMP is a sum of transitions onto successive footholds,

.. math:: p(t) = v_0 + \\sum_k (v_k - v_{k-1})\\, u_b(t - \\tau_k),

(``u_b`` the step or the cubic basis), so its boundedness integral is linear in the
footholds: :math:`x_u^*(t; p) = \\sum_k (X_k - X_{k+1}) v_k` with
:math:`X_k = x_u^*(t; u_b(\\cdot - \\tau_k))`. Footholds already on the ground are fixed;
the free ones are chosen as the footholds nearest to the nominal ones (least squares) whose
step increments respect the length and width limits and that make the CoM bounded — a small
QP solved exactly (:mod:`.boxqp`). When no footholds within the limits can, the next
touchdown is moved earlier, within ``[min_step_duration, step_duration]``: eq. (13)
generalised, solved exactly on the 2-D set of reachable capture points. What is left is
reported as "not capturable" with the plan whose capture point comes closest.

Between touchdowns only the weights of (4) move with time, so the QP of a horizon is built
once (:meth:`Planner._horizon`) and re-solved parametrically
(:class:`~bipedplan_ros.online.boxqp.ParametricBoxQP`): such a replan is one compiled call
(:func:`~bipedplan_ros.fast.kernels.replan_step`), as numpy's per-call cost would dominate its
little arithmetic.
"""

from __future__ import annotations

import functools
import itertools
import math
import operator
import time
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..fast import kernels
from ..core.basis import PiecewisePolynomial
from .boxqp import (FEASIBILITY_TOL, BoxQPResult, ParametricBoxQP, solve_box_qp,
                    zonotope_scale_interval)
from ..exceptions import InvalidInput
from ..core.footsteps import (FOOT_LENGTH, FOOT_WIDTH, LEFT, MAX_GOAL_DISTANCE, RIGHT, Footstep,
                        check_pose, in_place_footsteps, nominal_footsteps, other_side,
                        rotation, side_sign)
from ..core.lip import check_state, require_finite
from .params import PlannerParams, from_mapping
from .plan import TABLE_EXPONENT, Plan, UnitTransition

FINAL_WEIGHT = 1000.0    # cost weight of the walk's last foothold (reach the goal)
ANKLE_WEIGHT = 1e5       # cost weight of the ZMP offset inside the final support
PREP_WEIGHT = 30.0       # cost weight of the first ZMP move of a walk from standing
RECOVERY_STEPS = 4       # steps in place taken to recover from a push while standing
RECOVERY_PREP = 0.1      # [step durations] shortest first ZMP move of a recovery
TIMING_BISECTIONS = 30   # bisection steps of the touchdown time when it is not exact
MAX_FOOTSTEPS = 200      # longest explicit footstep list accepted
MIN_WINDOW = 1e-6        # [s] shorter double-support windows are planned as steps
MAX_POSITION = 1e5       # [m] larger CoM coordinates are refused as absurd
MAX_SPEED = 1e3          # [m/s] larger CoM velocities are refused as absurd
GOAL_TOLERANCE = 0.01    # [m] a walk that ends farther from its goal walks on to it
MAX_GOAL_RETRIES = 3     # times a walk is restarted towards the same goal
PREP_TIMES = (0.5, 1.0, 2.0)  # [step durations] first ZMP move of a walk from standing
MAX_EXTENSIONS = 3       # times a walk is lengthened by two steps to absorb a push


_SERIALS = itertools.count()


@dataclass(eq=False)
class _Entry:
    """One ZMP transition of the walk: onto a foothold (or, last, between the feet)."""

    _foot: Footstep           # planned foothold (position adapted by the planner): ``foot``
    nominal: np.ndarray       # [m] foothold the user or the goal asked for
    time: float               # [s] start of the ZMP transition (touchdown)
    shift: bool = False       # weight shift onto a foot already on the ground
    prep: bool = False        # first move of the ZMP inside the double support (free once)
    final: bool = False       # last transition: the ZMP goes between the two feet
    serial: int = field(default_factory=lambda: next(_SERIALS))  # identity in its horizon
    # While free in the horizon in use, the position is row ``_row`` of the footholds its
    # last solve gave, ``_cell[0]`` (shared by the horizon's free entries: a replan sets
    # one array, not every entry); the Footstep record is made when something reads it.
    _cell: list | None = field(default=None, repr=False)
    _row: int = field(default=0, repr=False)
    _seen: Any = field(default=None, repr=False)    # the footholds ``_foot`` was made from

    @property
    def foot(self) -> Footstep:
        cell = self._cell
        if cell is not None:
            xy = cell[0]
            if xy is not None and xy is not self._seen:
                old = self._foot
                self._foot = Footstep(xy[self._row], old.yaw, old.side, old.touchdown_time)
                self._seen = xy
        return self._foot

    @foot.setter
    def foot(self, value: Footstep) -> None:
        self._foot = value           # (until the next solve of its horizon moves it)
        self._seen = self._cell[0] if self._cell is not None else None


@dataclass(eq=False)
class _Horizon:
    """The QP of one horizon (see :meth:`Planner._horizon`) and what its solution maps to."""

    key: tuple
    entries: list[_Entry]     # transitions in the horizon
    free_idx: list[int]       # entries whose foothold is free
    first_free: int
    prep_free: bool
    times: np.ndarray         # [s] start of every transition
    z_map: np.ndarray         # free footholds = last_fixed + z_map @ a
    last_fixed: np.ndarray
    free_pos: dict[int, int]  # entry index -> free foothold index
    qp: ParametricBoxQP
    tail: tuple               # footholds of the walk beyond the horizon: Planner._tail
    timing: tuple             # horizon end, swing lift-off and side (:func:`_timing`)
    layout: tuple | None = None   # kernels.scratch_layout of its replans and the unit's
    #                               _PieceMap (made by the first)
    cell: list | None = None      # [footholds of its last solve], once in use (:meth:`use`)

    @functools.cached_property
    def outputs(self) -> tuple[np.ndarray, np.ndarray]:
        """ZMP targets, free footholds and the tail's footholds, stacked, as ``base + map @
        a`` (rows of 2; the map stops before the tail's rows, which do not depend on ``a``:
        :func:`~bipedplan_ros.fast.kernels.affine_rows`)."""
        n_free = len(self.free_idx)
        base = np.vstack([self.qp.base, np.tile(self.last_fixed, (n_free, 1)), self.tail[0]])
        maps = np.concatenate([self.qp.bmat, self.z_map], axis=0)
        return np.ascontiguousarray(base), np.ascontiguousarray(maps)

    @functools.cached_property
    def feet_meta(self) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
        """Yaws, touchdown times and sides of the free footholds then the tail (what
        :meth:`Plan.footstep_arrays` needs besides the solution)."""
        free = [self.entries[i].foot for i in self.free_idx]
        _, yaws, touchdowns, sides = self.tail
        return (np.concatenate([np.array([s.yaw for s in free], dtype=float), yaws]),
                np.concatenate([np.array([s.touchdown_time for s in free], dtype=float),
                                touchdowns]),
                tuple(s.side for s in free) + sides)

    def use(self) -> list:
        """Make this the horizon whose solves place its free entries (before its first
        solve); returns the cell to put each solve's footholds in."""
        if self.cell is None:
            self.cell = [None]
            for j, i in enumerate(self.free_idx):
                e = self.entries[i]
                e._foot = e.foot             # (where the horizon before left it)
                e._cell, e._row, e._seen = self.cell, j, None
        return self.cell


class Planner:
    """Online CoM/ZMP planner with footstep and timing adaptation (contract section 7).

    Args:
        params: :class:`PlannerParams`, or a mapping of parameter names to values.
        left, right: Initial footholds; by default they are placed around the first
            measured CoM at ``nominal_step_width``, heading +x.
    """

    def __init__(self, params: PlannerParams | Mapping[str, Any] | None = None,
                 left: Footstep | None = None, right: Footstep | None = None) -> None:
        if params is None:
            params = PlannerParams()
        elif not isinstance(params, PlannerParams):
            params = from_mapping(params)
        else:
            params.validate()
        self._params = params
        self._feet: dict[str, Footstep] | None = None
        if left is not None and right is not None:
            self._feet = {LEFT: left, RIGHT: right}
        self._walk: list[_Entry] = []
        self._zmp_start: np.ndarray | None = None  # ZMP before the walk's first transition
        self._pending_goal: tuple[float, float, float] | None = None
        self._pending_steps: tuple[np.ndarray, np.ndarray] | None = None
        self._last_plan: Plan | None = None
        self._goal: tuple[float, float, float] | None = None
        self._goal_retries = 0
        self._unit_cache: tuple[PlannerParams, UnitTransition] | None = None
        self._horizon_cache: _Horizon | None = None   # QP of the horizon, until it changes
        # Revision of the walk: +1 whenever its entries or their times change (``_rev``), or
        # its first entry is dropped (``_pops``; the rest is the same then).
        self._rev = 0
        self._pops = 0
        self._tail_cache: tuple | None = None     # (key, entries, their arrays): _tail
        self._prepared: tuple[_Horizon, Plan] | None = None   # by prepare(), for the plan
        self.prepared_used = 0           # horizons prepare() built that a replan then used
        self._standing_cache: tuple[tuple, ParametricBoxQP, tuple] | None = None

    # ------------------------------------------------------------------ configuration
    @property
    def params(self) -> PlannerParams:
        """The parameters in force."""
        return self._params

    @property
    def omega(self) -> float:
        """LIP natural frequency [1/s]."""
        return self._params.omega

    @property
    def feet(self) -> dict[str, Footstep] | None:
        """Feet on the ground, by side (None before the first state)."""
        return self._feet

    @property
    def last_plan(self) -> Plan | None:
        """The plan of the latest :meth:`replan`."""
        return self._last_plan

    def set_params(self, params: PlannerParams | Mapping[str, Any]) -> None:
        """Replace the parameters (validated first; on error nothing changes)."""
        if not isinstance(params, PlannerParams):
            params = from_mapping(params, base=self._params)
        else:
            params.validate()
        self._params = params

    def _unit(self) -> UnitTransition:
        """The unit ZMP transition of the parameters in force (built once per parameters)."""
        if self._unit_cache is None or self._unit_cache[0] is not self._params:
            p = self._params
            window = (p.double_support_ratio * p.step_duration if p.zmp_basis == 'cubic'
                      else 0.0)
            window = window if window >= MIN_WINDOW else 0.0  # a vanishing window: the step
            self._unit_cache = (p, UnitTransition(window, p.omega))
        return self._unit_cache[1]

    @property
    def _window(self) -> float:
        """[s] duration of one ZMP transition (0 for the step basis)."""
        return self._unit().d

    def set_goal(self, x: float, y: float, yaw: float = 0.0) -> None:
        """Walk to the goal pose (mid-point of the feet) ``(x, y, yaw)`` [m, m, rad]."""
        x, y, yaw = check_pose(x, y, yaw)
        if self._feet is not None:
            mid = 0.5 * (self._feet[LEFT].position + self._feet[RIGHT].position)
            dist = float(np.hypot(x - mid[0], y - mid[1]))
            if dist > MAX_GOAL_DISTANCE:
                raise InvalidInput(f'goal ({x:.3g}, {y:.3g}) is {dist:.3g} m away, beyond '
                                   f'the {MAX_GOAL_DISTANCE:g} m the planner accepts')
        self._pending_goal = (x, y, yaw)
        self._goal = (x, y, yaw)
        self._goal_retries = 0
        self._pending_steps = None

    def set_footsteps(self, positions: Any, yaws: Any = None) -> list[str]:
        """Walk on explicit footholds, ``positions`` (N, 2) [m], first = the next step.

        Sides alternate, starting with the foot on the side of the first foothold; after
        the last one the ZMP settles between the last two feet.

        Returns:
            One sentence per foothold outside the step limits (length, width, crossing):
            the planner will move those within the limits. Empty when all are reachable.
        """
        try:
            pos = np.asarray(positions, dtype=float)
        except (TypeError, ValueError) as err:
            raise InvalidInput(f'footstep positions are not numbers: {err}') from None
        if pos.ndim != 2 or pos.shape[1] != 2 or pos.shape[0] == 0:
            raise InvalidInput(f'footstep positions must have shape (N, 2), N >= 1, '
                               f'got {pos.shape}')
        if pos.shape[0] > MAX_FOOTSTEPS:
            raise InvalidInput(f'{pos.shape[0]} footsteps exceed the {MAX_FOOTSTEPS} accepted')
        try:
            yaw = np.zeros(pos.shape[0]) if yaws is None else np.asarray(yaws, dtype=float)
        except (TypeError, ValueError) as err:
            raise InvalidInput(f'footstep yaws are not numbers: {err}') from None
        if yaw.shape != (pos.shape[0],):
            raise InvalidInput(f'footstep yaws must have shape ({pos.shape[0]},), '
                               f'got {yaw.shape}')
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(yaw))):
            raise InvalidInput('footstep positions and yaws must be finite')
        if self._feet is not None:
            mid = 0.5 * (self._feet[LEFT].position + self._feet[RIGHT].position)
            far = float(np.max(np.hypot(*(pos - mid).T)))
            if far > MAX_GOAL_DISTANCE:
                raise InvalidInput(f'a footstep is {far:.3g} m away, beyond the '
                                   f'{MAX_GOAL_DISTANCE:g} m the planner accepts')
        self._pending_steps = (pos.copy(), yaw.copy())
        self._pending_goal = None
        self._goal = None
        return self._limit_notices(pos, yaw)

    def _limit_notices(self, pos: np.ndarray, yaw: np.ndarray) -> list[str]:
        """Footholds of an explicit list that the step limits will move (see set_footsteps)."""
        if self._feet is None:
            return []
        p = self._params
        mid = 0.5 * (self._feet[LEFT].position + self._feet[RIGHT].position)
        _, swing = self._stance_for(pos[0] - mid)
        side = swing.side
        prev = self._feet[other_side(side)].position
        notices = []
        for k, (xy, heading) in enumerate(zip(pos, yaw)):
            step = rotation(float(heading)).T @ (xy - prev)
            lateral = step[1] * side_sign(side)
            if abs(step[0]) > p.max_step_length + 1e-9:
                notices.append(f'foothold {k} is {abs(step[0]):.3f} m ahead of the previous '
                               f'one, beyond max_step_length {p.max_step_length:g} m')
            if lateral < p.min_step_width - 1e-9:
                what = 'crosses the other foot' if lateral < 0.0 else 'is too narrow'
                notices.append(f'foothold {k} ({side}) {what}: width {lateral:.3f} m, below '
                               f'min_step_width {p.min_step_width:g} m')
            elif lateral > p.max_step_width + 1e-9:
                notices.append(f'foothold {k} ({side}) is {lateral:.3f} m wide, beyond '
                               f'max_step_width {p.max_step_width:g} m')
            prev = xy
            side = other_side(side)
        return notices

    def reset(self) -> None:
        """Drop goal and plan; stand still on the feet now on the ground."""
        self._set_walk([])
        self._prepared = None
        self._zmp_start = None
        self._pending_goal = None
        self._pending_steps = None
        self._goal = None

    # ------------------------------------------------------------------------ replan
    def replan(self, t: float, com_position: Any, com_velocity: Any) -> Plan:
        """Plan from the CoM state measured at time ``t`` [s].

        Args:
            t: Time of the measurement [s].
            com_position: Measured CoM (x, y) [m].
            com_velocity: Measured CoM velocity (x, y) [m/s].

        Raises:
            InvalidInput: non-finite or malformed input; the planner's state is unchanged.
        """
        start = time.perf_counter()
        p = self._params
        t, pos, vel, x_u = _check_input(t, com_position, com_velocity, self._unit().w)
        if self._feet is None:
            half = 0.5 * p.nominal_step_width
            self._feet = {LEFT: Footstep(pos + [0.0, half], 0.0, LEFT, -math.inf),
                          RIGHT: Footstep(pos - [0.0, half], 0.0, RIGHT, -math.inf)}
        self._advance(t)
        pending = self._pending_goal is not None or self._pending_steps is not None
        if pending and self._walk:
            self._start_walk(t, x_u)        # replace the steps not yet on the ground
        plan = self._extended(t, pos, vel, x_u, self._solve(t, pos, vel, x_u))
        if not self._walk:
            standing_ok = plan.capturable
            goal_far = False
            if self._goal is not None and not pending:
                mid = 0.5 * (self._feet[LEFT].position + self._feet[RIGHT].position)
                goal_far = bool(np.hypot(self._goal[0] - mid[0], self._goal[1] - mid[1])
                                > GOAL_TOLERANCE) and self._goal_retries < MAX_GOAL_RETRIES
                if not goal_far:
                    self._goal = None
            if pending or goal_far or not standing_ok:
                backup = (self._pending_goal, self._pending_steps)
                walk_plan = None
                if pending or goal_far:
                    # (A push may have carried the feet away from the goal: walk on to it.)
                    # From an off-centre rest a longer first ZMP move may be needed.
                    for prep in PREP_TIMES:
                        self._pending_goal, self._pending_steps = backup
                        if goal_far:
                            self._pending_goal = self._goal
                        self._set_walk([])
                        self._zmp_start = None
                        self._start_walk(t, x_u, prep * p.step_duration)
                        walk_plan = self._extended(t, pos, vel, x_u,
                                                   self._solve(t, pos, vel, x_u))
                        if walk_plan.capturable:
                            break
                else:
                    # Standing, and the ankles cannot hold the capture point: step, with
                    # the foot that can catch it (the one on its side first).
                    tried = []
                    for first in (True, False):
                        self._set_walk([])
                        self._zmp_start = None
                        self._start_recovery(t, x_u, first)
                        walk_plan = self._extended(t, pos, vel, x_u,
                                                   self._solve(t, pos, vel, x_u))
                        if walk_plan.capturable:
                            break
                        tried.append((walk_plan.margin, list(self._walk), walk_plan))
                    else:
                        _, walk, walk_plan = max(tried, key=lambda c: c[0])
                        self._set_walk(walk)
                if walk_plan.capturable or not standing_ok:
                    plan = walk_plan
                    if goal_far:
                        self._goal_retries += 1
                else:
                    # Starting now would not keep the CoM bounded: stand, start later.
                    self._set_walk([])
                    self._zmp_start = None
                    self._pending_goal, self._pending_steps = backup
        plan.solve_time = time.perf_counter() - start
        self._last_plan = plan
        return plan

    def prepare(self, within: float) -> bool:
        """Do now what the first replan after the next touchdown would have to: build the
        QP of its horizon and factorise it for the limits it will start from — if that
        touchdown comes within ``within`` seconds of the last replan.

        For idle time: a node calls it after publishing a plan, so that the replan at the
        touchdown (otherwise ~0.2 ms, five times an ordinary one) is as cheap as the others.
        The work is used only by the next replan, and only if nothing changed in between
        (the plans are the same with or without it). Returns whether it prepared.
        """
        plan = self._last_plan
        if plan is None or not self._walk or not within > 0.0:
            return False
        t0 = plan.t0
        t_next = next((e.time for e in self._walk if not e.shift and e.time > t0), None)
        if t_next is None or t_next - t0 > within:
            return False
        saved = (self._walk, self._feet, self._zmp_start, self._horizon_cache, self._rev,
                 self._pops)
        self._walk, self._feet = list(self._walk), dict(self._feet)
        try:
            self._advance(t_next)             # (on copies: the touchdown, as replan sees it)
            hz = self._horizon(t_next)
            if hz is not None and hz is not saved[3] and hz.qp.active is not None:
                hz.qp.factor(hz.qp.active)
        finally:
            (self._walk, self._feet, self._zmp_start, self._horizon_cache, self._rev,
             self._pops) = saved
        if hz is None or hz is saved[3]:
            return False
        self._prepared = (hz, plan)
        return True

    def _extended(self, t: float, pos: np.ndarray, vel: np.ndarray, x_u: np.ndarray,
                  plan: Plan) -> Plan:
        """Lengthen a walk that ends too soon to absorb the state (two steps at a time)."""
        extensions = 0
        while (not plan.capturable and self._walk and self._walk[-1].final
               and extensions < MAX_EXTENSIONS
               and sum(e.time > t and not e.shift for e in self._walk)
               < self._params.horizon_steps):
            self._extend_walk()
            extensions += 1
            plan = self._solve(t, pos, vel, x_u)
        return plan

    # -------------------------------------------------------------- walk bookkeeping
    def _set_walk(self, entries: list[_Entry]) -> None:
        """Replace the walk: a new revision (the horizon and tail caches built from the
        old one no longer apply)."""
        self._walk = entries
        self._rev += 1

    def _advance(self, t: float) -> None:
        """Put on the ground the footholds touched down by ``t``; end a finished walk."""
        for e in self._walk:          # (in time order: the landed ones come first)
            if e.shift:
                continue
            if e.time > t:
                break
            foot = e.foot
            self._feet[foot.side] = foot
        last = self._walk[-1] if self._walk else None     # (the cheap tests first)
        if last is not None and last.final and t >= last.time and t >= last.time + self._window:
            self._set_walk([])
            self._zmp_start = None
            return
        # Drop transitions that are complete and no longer needed as a start value.
        while len(self._walk) > 1 and t >= self._walk[1].time:
            first = self._walk.pop(0)
            self._pops += 1
            self._zmp_start = first.foot.position.copy()

    def _stance_for(self, toward: np.ndarray) -> tuple[Footstep, Footstep]:
        """(stance, swing) to start stepping towards world offset ``toward``: the foot on
        the side of the lateral motion swings first."""
        feet = self._feet
        lateral = float((rotation(feet[LEFT].yaw).T @ toward)[1])
        swing = LEFT if lateral >= 0.0 else RIGHT
        return feet[other_side(swing)], feet[swing]

    def _begin(self, t: float, stance: Footstep, swing: Footstep,
               steps: list[Footstep], prep_time: float | None = None) -> None:
        """Make ``steps`` (nominal footholds, sides alternating from ``swing``) the walk.

        Walking already: the transitions begun stay, the rest is replaced. From standing:
        the ZMP first moves inside the double support (free for the solver, for
        ``prep_time`` s), then onto ``stance``, then the steps follow every step_duration.
        """
        p = self._params
        if self._walk:
            fixed = [e for e in self._walk if e.time <= t or e.shift]
            next_time = max((fixed[-1].time if fixed else t) + p.step_duration,
                            t + p.min_step_duration)
            self._set_walk(fixed)
            for e in self._walk:
                e.final = False
        else:
            # The first, free ZMP move is the anticipatory shift (cf. III-B's backward step).
            mid = 0.5 * (stance.position + swing.position)
            self._zmp_start = mid
            prep = Footstep(mid.copy(), 0.5 * (stance.yaw + swing.yaw), stance.side, t)
            shift_time = t + (0.5 * p.step_duration if prep_time is None else prep_time)
            self._set_walk([_Entry(prep, mid.copy(), t, shift=True, prep=True),
                            _Entry(stance, stance.position.copy(), shift_time, shift=True)])
            next_time = shift_time + p.step_duration
        side = other_side(self._walk[-1].foot.side)
        for s in steps:
            foot = Footstep(s.position.copy(), s.yaw, side, next_time)
            self._walk.append(_Entry(foot, s.position.copy(), next_time))
            next_time += p.step_duration
            side = other_side(side)
        if len(self._walk) >= 2:
            self._walk[-1].final = True

    def _start_walk(self, t: float, x_u: np.ndarray, prep_time: float | None = None) -> None:
        p = self._params
        goal, steps = self._pending_goal, self._pending_steps
        self._pending_goal = self._pending_steps = None
        if self._walk:
            fixed = [e for e in self._walk if e.time <= t or e.shift]
            last = fixed[-1].foot if fixed else None
        else:
            last = None
        if goal is not None:
            toward = np.array(goal[:2]) - 0.5 * (self._feet[LEFT].position
                                                  + self._feet[RIGHT].position)
            if last is not None:
                stance = self._feet[last.side]
                swing = self._feet[other_side(last.side)]
            else:
                # From an off-centre rest, swing first the foot on the capture point's side.
                mid = 0.5 * (self._feet[LEFT].position + self._feet[RIGHT].position)
                lean = rotation(self._feet[LEFT].yaw).T @ (x_u - mid)
                off_centre = abs(float(lean[1])) > 0.25 * self._params.nominal_step_width
                stance, swing = self._stance_for(x_u - mid if off_centre else toward)
            lateral = max(0.8 * min(p.max_step_width - p.nominal_step_width,
                                    p.nominal_step_width - p.min_step_width), 0.02)
            nominal = nominal_footsteps(stance, swing, goal, max(p.nominal_step_length, 0.01),
                                        p.nominal_step_width, lateral)
        else:
            pos, yaws = steps
            mid = 0.5 * (self._feet[LEFT].position + self._feet[RIGHT].position)
            if last is not None:
                stance = self._feet[last.side]
                swing = self._feet[other_side(last.side)]
            else:
                stance, swing = self._stance_for(pos[0] - mid)
            side = swing.side
            nominal = []
            for xy, yaw in zip(pos, yaws):
                nominal.append(Footstep(xy, float(yaw), side, math.nan))
                side = other_side(side)
        self._begin(t, stance, swing, nominal, prep_time)

    def _extend_walk(self) -> None:
        """Insert two steps in place before the final one (same nominal footholds)."""
        p = self._params
        final = self._walk[-1]
        final.final = False
        if len(self._walk) >= 2 and not self._walk[-2].shift:
            before = (self._walk[-2].nominal, self._walk[-2].foot.yaw, self._walk[-2].foot.side)
        else:
            other = self._feet[other_side(final.foot.side)]
            before = (other.position, other.yaw, other.side)
        for nominal, yaw, side in (before, (final.nominal, final.foot.yaw, final.foot.side)):
            time_next = self._walk[-1].time + p.step_duration
            foot = Footstep(nominal.copy(), yaw, side, time_next)
            self._walk.append(_Entry(foot, nominal.copy(), time_next))
        self._walk[-1].final = True
        self._rev += 1

    def _start_recovery(self, t: float, x_u: np.ndarray, toward: bool = True) -> None:
        """Step in place after a push while standing: the weight goes onto the stance foot
        quickly, so the first touchdown can come early. ``toward``: the foot on the side of
        the capture point swings first (else the other one)."""
        mid = 0.5 * (self._feet[LEFT].position + self._feet[RIGHT].position)
        stance, swing = self._stance_for(x_u - mid)
        if not toward:
            stance, swing = swing, stance
        prep = max(self._window, RECOVERY_PREP * self._params.step_duration)
        self._begin(t, stance, swing, in_place_footsteps(stance, swing, RECOVERY_STEPS), prep)

    # ---------------------------------------------------------------------- the QP
    def _horizon(self, t: float) -> '_Horizon | None':
        """The QP of the horizon at ``t``: built once, reused until a touchdown or a change.

        Everything but the weights of the boundedness row (which move with ``t``) stays
        fixed between touchdowns; the key names what it was built from: the parameters,
        the walk's revision (``_rev``, ``_pops``: every change of its entries or their
        times bumps them), the transitions begun and whether the prep move is still free.
        """
        p = self._params
        entries = self._walk
        n_fixed = 0                   # transitions begun or weight shifts: a prefix
        for e in entries:
            if e.time > t and not e.shift:
                break
            n_fixed += 1
        prep_free = bool(entries) and entries[0].prep and entries[0].time >= t
        key = (p, self._rev, self._pops, n_fixed, prep_free)
        old = self._horizon_cache
        if old is not None and old.key == key:
            return old
        prepared, self._prepared = self._prepared, None
        if (prepared is not None and prepared[0].key == key
                and prepared[1] is self._last_plan):      # (no replan since: still exact)
            hz = prepared[0]
            self.prepared_used += 1
        else:
            hz = self._build_horizon(key, n_fixed, prep_free) if entries else None
        if hz is not None and old is not None:
            hz.qp.active = _carried_limits(old, hz)
        self._horizon_cache = hz
        return hz

    def _build_horizon(self, key: tuple, n_fixed: int, prep_free: bool) -> '_Horizon':
        p = self._params
        # Horizon: the n_fixed transitions begun (or weight shifts), then at most
        # horizon_steps free footholds.
        entries = self._walk[:n_fixed + p.horizon_steps]
        free_idx = list(range(n_fixed, len(entries)))
        truncated = len(entries) < len(self._walk)
        walk_end = entries[-1].final and not truncated
        zmp_start = (self._zmp_start if self._zmp_start is not None else
                     0.5 * (self._feet[LEFT].position + self._feet[RIGHT].position))
        n_free = len(free_idx)
        first_free = free_idx[0] if free_idx else len(entries)
        # Variables: free step increments (step frames), final ZMP offset, prep ZMP offset.
        # Footholds are affine maps of them, z_j = last_fixed + sum_{m<=j} R_m a_m; every ZMP
        # target v_k = base_k + B_k vars, k = 0 (start) .. K; the cost is
        # sum_j W_j |z_j - n_j|^2 + ANKLE |final offset|^2 (+ PREP |prep offset|^2); the
        # bounds: step lengths, widths (feet never cross), the offsets within their
        # supports. Built by kernels.horizon_qp from these numbers:
        nv = 2 * n_free + 2 + (2 if prep_free else 0)
        free_feet = [entries[i].foot for i in free_idx]
        last_fixed = entries[first_free - 1].foot.position if first_free > 0 else zmp_start
        slot = np.full(len(entries), -1, dtype=np.int64)
        slot[first_free:] = np.arange(n_free)
        positions = np.zeros((len(entries), 2))
        for k in range(first_free):          # (the fixed ones: a prefix)
            e = entries[k]
            # (The free prep move is an offset from where the walk asked for it.)
            positions[k] = e.nominal if e.prep and prep_free else e.foot.position
        r_prep, half_prep = ((self._double_support(self._feet[LEFT], self._feet[RIGHT]))
                             if prep_free else (np.zeros((2, 2)), np.zeros(2)))
        other = (self._feet[other_side(entries[-1].foot.side)].position
                 if walk_end and len(entries) < 2 else np.zeros(2))
        final_r, final_half = self._final_support(entries, walk_end)
        weights = np.ones(n_free)
        if walk_end and n_free and free_idx[-1] == len(entries) - 1:
            weights[-1] = FINAL_WEIGHT
        h, f = np.empty((nv, nv)), np.empty(nv)
        bmat, base = np.empty((len(entries) + 1, 2, nv)), np.empty((len(entries) + 1, 2))
        lb, ub, start, z_map = np.empty(nv), np.empty(nv), np.empty(nv), np.empty((n_free, 2, nv))
        kernels.horizon_qp(
            np.array([s.yaw for s in free_feet], dtype=float),
            np.array([entries[i].nominal for i in free_idx], dtype=float).reshape(n_free, 2),
            np.array([side_sign(s.side) for s in free_feet], dtype=float), weights, positions,
            slot, np.ascontiguousarray(zmp_start, dtype=float),
            np.ascontiguousarray(last_fixed, dtype=float), np.ascontiguousarray(r_prep),
            np.ascontiguousarray(half_prep, dtype=float), np.ascontiguousarray(other, float),
            np.ascontiguousarray(final_r, dtype=float),
            np.ascontiguousarray(final_half, dtype=float),
            np.array([p.max_step_length, p.min_step_width, p.max_step_width, ANKLE_WEIGHT,
                      PREP_WEIGHT]), int(prep_free), int(walk_end), h, f, bmat, base, lb, ub,
            start, z_map)
        free_pos = {i: j for j, i in enumerate(free_idx)}
        times = np.array([e.time for e in entries])
        qp = ParametricBoxQP(h, f, bmat, base, lb, ub, start)
        return _Horizon(key, entries, free_idx, first_free, prep_free, times, z_map,
                        last_fixed, free_pos, qp, self._tail(len(entries)),
                        _timing(entries, free_idx, times, self._window))

    def _tail(self, start: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple]:
        """The footholds of the walk from entry ``start`` on (weight shifts skipped):
        positions (T, 2), yaws, touchdown times, sides. A touchdown's horizon has the last
        one's tail but its first step: the arrays are made once per walk (``_rev``) and
        sliced (a walk to a goal 20 m away has ~100 steps)."""
        rest = self._walk[start:]
        first = next((e for e in rest if not e.shift), None)
        cache = self._tail_cache
        if cache is not None and cache[0] == (self._rev, self._params) and first is not None:
            index, arrays = cache[1], cache[2]
            j = index.get(first.serial)
            if j is not None:
                return (*(a[j:] for a in arrays[:3]), arrays[3][j:])
        steps = [e for e in rest if not e.shift]
        feet = [e.foot for e in steps]
        arrays = (np.array([s.position for s in feet], dtype=float).reshape(-1, 2),
                  np.array([s.yaw for s in feet], dtype=float),
                  np.array([s.touchdown_time for s in feet], dtype=float),
                  tuple(s.side for s in feet))
        self._tail_cache = ((self._rev, self._params),
                            {e.serial: j for j, e in enumerate(steps)}, arrays)
        return arrays

    def _solve(self, t: float, pos: np.ndarray, vel: np.ndarray, x_u: np.ndarray,
               allow_timing: bool = True) -> Plan:
        """Solve the boundedness constraint (4) for the free footholds of the horizon."""
        p = self._params
        hz = self._horizon(t)
        if hz is None:
            return self._solve_standing(t, pos, vel, x_u)
        entries, free_idx, qp = hz.entries, hz.free_idx, hz.qp
        unit = self._unit()
        # Boundedness (4): x_u(t) = x_u*(t; p) = sum_k psi_k v_k.
        swings = []
        rows = pieces = None
        if p.swing_compensation and p.swing_leg_mass > 0.0:
            psi = unit.boundedness_weights(t, hz.times)
            # The body CoM follows the equivalent ZMP (23): add the swing terms' integrals.
            e_mat, beta = qp.matrices(psi, x_u)
            swings = self._swing_terms(t, entries, qp.base, qp.bmat, hz.free_pos, hz.z_map,
                                       hz.last_fixed, qp.n)
            for terms in swings:
                for chi, (b0, bm), _ in terms:
                    e_mat = e_mat + chi * bm
                    beta = beta - chi * b0
            sol = solve_box_qp(qp.h, qp.f, e_mat, beta, qp.lb, qp.ub, qp.start, qp.active)
            qp.active = sol.active if sol.feasible else None
            equality = _given(e_mat, beta)
        else:
            step = _parametric_step(t, pos, vel, x_u, hz, unit)
            if step is not None:
                sol, equality, rows, pieces = step
            else:
                psi = unit.boundedness_weights(t, hz.times)
                sol, e_mat, beta = qp.solve(psi, x_u)
                equality = _given(e_mat, beta)
        if allow_timing and not sol.feasible and free_idx:
            moving = np.tensordot(psi[hz.first_free + 1:], qp.bmat[hz.first_free + 1:], axes=1)
            shift = self._timing_shift(t, entries, hz.first_free, e_mat, beta, qp.lb, qp.ub,
                                       p.omega, moving)
            if shift > 0.0:
                self._rev += 1
                for e in self._walk[hz.first_free:]:
                    e.time -= shift
                    e.foot = e.foot.moved(touchdown_time=e.time)
                plan = self._solve(t, pos, vel, x_u, allow_timing=False)
                plan.timing_adapted = True
                return plan
        # Commit the solution to the walk: this is the plan in force.
        if rows is None:
            out_base, out_map = hz.outputs
            rows = np.empty(out_base.shape)
            kernels.affine_rows(out_base, out_map, sol.a, rows)
        targets = rows[:len(entries) + 1]                  # ZMP targets (K+1, 2)
        footholds = rows[len(entries) + 1:]                # free footholds, then the tail's
        (hz.cell or hz.use())[0] = footholds
        if hz.prep_free:
            entries[0].foot = entries[0].foot.moved(position=targets[1])
        plan = self._make_plan(t, pos, vel, entries, free_idx, sol, equality, qp.lb, qp.ub,
                               targets, hz.times, swings, hz, footholds, unit)
        if pieces is not None:
            plan._pieces = pieces
        return plan

    def _swing_terms(self, t, entries, base, bmat, free_pos, z_map, last_fixed, nv):
        """Swing-leg terms of the equivalent ZMP (23) for the swings not yet landed.

        During the swing of a step (lift-off after the double support, landing at its
        touchdown) the swing foot moves from its previous foothold to the new one along the
        rest-to-rest quintic of Fig. 5 (24), at the height ``16 h s^2 (1-s)^2`` (z'' kept).
        With :math:`k = m/M` and :math:`A = 1 + \\ddot z/g`, (23) adds
        :math:`k[A (v - x_{swg}) + \\ddot x_{swg} z / g]` to the ZMP, linear in the stance
        target ``v`` and the two footholds. Returns, per swing, three
        ``(x_u* coefficient, (base, map), coefficient polynomial)`` terms.
        """
        p = self._params
        window = self._window
        body = p.total_mass - p.swing_leg_mass
        k_m = p.swing_leg_mass / body
        g = p.gravity
        zero = np.zeros((2, nv))

        def foothold(j):
            if j in free_pos:
                return last_fixed, z_map[free_pos[j]]
            return entries[j].foot.position, zero

        out = []
        for i, e in enumerate(entries):
            if e.shift or e.time <= t:
                continue
            lift = (entries[i - 1].time + window if i >= 1
                    else e.time - (p.step_duration - window))
            dur = e.time - lift
            if dur <= 1e-6:
                continue
            prev = None
            for j in range(i - 1, -1, -1):
                if entries[j].foot.side == e.foot.side and not entries[j].prep:
                    prev = foothold(j)
                    break
            if prev is None:
                prev = (self._feet[e.foot.side].position, zero)
            new = foothold(i)
            stance = (base[i], bmat[i])
            coeffs = _swing_coefficients(round(dur, 12), p.swing_height, g, k_m)
            chis = _piece_x_u_star(coeffs, lift, e.time, t, p.omega)
            terms = []
            for c, chi, target in zip(coeffs, chis, (stance, prev, new)):
                poly = PiecewisePolynomial([lift, e.time], [c, np.zeros_like(c)])
                terms.append((float(chi), target, poly))
            out.append(terms)
        return out

    def _solve_standing(self, t: float, pos: np.ndarray, vel: np.ndarray,
                        x_u: np.ndarray) -> Plan:
        """Standing: hold the capture point with the ankles and bring the CoM back between
        the feet.

        The ZMP rests at ``mid + R a`` now and moves (the ZMP basis) to ``mid + R b`` one
        step duration later, both inside the rectangle of the two footprints; ``b`` is
        weighted far more than ``a``, so the ZMP goes beyond the capture point just enough
        to carry the CoM back towards the middle. Not capturable when the capture point is
        outside the feet: the caller then steps.
        """
        p = self._params
        left, right = self._feet[LEFT], self._feet[RIGHT]
        key = (p, left, right)
        if self._standing_cache is None or self._standing_cache[0] != key:
            mid = 0.5 * (left.position + right.position)
            rot, half = self._double_support(left, right)
            big_x = float(self._unit().x_u_star(np.array([-p.step_duration]))[0])
            bmat = np.zeros((2, 2, 4))
            bmat[0, :, :2] = rot
            bmat[1, :, 2:] = rot
            qp = ParametricBoxQP(np.diag([1.0, 1.0, 100.0, 100.0]), np.zeros(4), bmat,
                                 np.array([mid, mid]), np.tile(-half, 2), np.tile(half, 2),
                                 np.zeros(4))
            self._standing_cache = (key, qp, (np.array([1.0 - big_x, big_x]), mid, rot))
        _, qp, (psi, mid, rot) = self._standing_cache
        sol, e_mat, beta = qp.solve(psi, x_u)
        targets = np.array([mid + rot @ sol.a[:2], mid + rot @ sol.a[2:]])
        times = np.array([t + p.step_duration])
        return self._make_plan(t, pos, vel, [], [], sol, _given(e_mat, beta), qp.lb, qp.ub,
                               targets, times)

    def _timing_shift(self, t: float, entries: list[_Entry], first_free: int,
                      e_mat: np.ndarray, beta: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                      w: float, e_moving: np.ndarray) -> float:
        """How much earlier the next touchdown must be for the CoM to stay bounded [s].

        Moving it (and every later one) earlier by ``d`` scales the boundedness weights of
        the targets that move by ``1/s``, ``s = exp(-w d)``: with ``e_moving`` their part of
        ``e_mat``, the limits allow the equality when ``s beta`` lies in the zonotope of
        ``e_moving + s (e_mat - e_moving)``. When only moving targets have free variables that
        is an exact interval of ``s``; otherwise (the free first ZMP move of a walk from
        standing does not move) the latest touchdown that works is bisected.
        """
        p = self._params
        nxt = entries[first_free]
        prev_time = entries[first_free - 1].time if first_free > 0 else t
        earliest = max(prev_time + p.min_step_duration, t)
        if self._window > 0.0 and first_free > 0:
            earliest = max(earliest, prev_time + self._window)
        room = nxt.time - earliest
        if room <= 0.0:
            return 0.0
        s_min = math.exp(-w * room)
        still = e_mat - e_moving
        zero = np.zeros(2)
        if np.abs(still).max() <= 1e-12 * np.abs(e_mat).max():
            lo, hi = zonotope_scale_interval(e_mat, lb, ub, beta, zero)
            if hi < lo or hi < s_min:
                s = s_min                   # not capturable: the earliest touchdown helps most
            else:
                s = min(1.0, hi * (1.0 - 1e-6))
                if s < lo:
                    s = 0.5 * (lo + hi)
            return -math.log(s) / w if s < 1.0 else 0.0

        def works(s: float) -> bool:
            lo, hi = zonotope_scale_interval(e_moving + s * still, lb, ub, beta, zero)
            return lo <= s <= hi

        if works(1.0):
            return 0.0
        if not works(s_min):
            return room                     # not capturable: the earliest touchdown helps most
        good = bisect_boundary(works, s_min, 1.0, TIMING_BISECTIONS)
        # Keep the slack the exact interval keeps: a plan on the very edge of the limits
        # is a degenerate QP.
        inner = good * (1.0 - 1e-6)
        return -math.log(inner if inner >= s_min and works(inner) else good) / w

    def _double_support(self, a: Footstep, b: Footstep) -> tuple[np.ndarray, np.ndarray]:
        """Frame and half extents of the rectangle around two footprints (mid-point centred).

        The rectangle bounds the support polygon of both feet; it is the region the resting
        ZMP may use (the ankle strategy).
        """
        r = rotation(0.5 * (a.yaw + b.yaw))
        gap = np.abs(r.T @ (a.position - b.position))
        return r, 0.5 * np.array([gap[0] + FOOT_LENGTH, gap[1] + FOOT_WIDTH])

    def _final_support(self, entries: list[_Entry], walk_end: bool):
        """Frame and half extents of the region the resting ZMP may use.

        While the last footholds are still free its size must not depend on them (the
        solution would change the region it was computed in): a sole for a truncated
        horizon, the feet at their narrowest allowed width for the end of a walk; the real
        rectangle of both footprints once they are on the ground.
        """
        p = self._params
        if entries and not walk_end:
            foot = entries[-1].foot
            return rotation(foot.yaw), np.array([0.5 * FOOT_LENGTH, 0.5 * FOOT_WIDTH])
        if walk_end:
            last = entries[-1].foot
            return rotation(last.yaw), 0.5 * np.array([FOOT_LENGTH,
                                                       p.min_step_width + FOOT_WIDTH])
        return self._double_support(self._feet[LEFT], self._feet[RIGHT])

    def _make_plan(self, t, pos, vel, entries, free_idx, sol, equality, lb, ub, targets,
                   times, swings=(), hz: _Horizon | None = None,
                   footholds: np.ndarray | None = None,
                   unit: UnitTransition | None = None) -> Plan:
        if unit is None:
            unit = self._unit()
        n_free = len(free_idx)
        lengths = sol.a[:2 * n_free].reshape(n_free, 2)
        footsteps = sides = feet = None
        if hz is not None:            # (the records are made from the arrays when read)
            yaws, touchdowns, sides = hz.feet_meta
            feet = (footholds, yaws, touchdowns)
            horizon_end, lift_off, swing_side = hz.timing
        else:
            footsteps = [entries[i].foot for i in free_idx]
            horizon_end, lift_off, swing_side = _timing(entries, free_idx, times,
                                                        self._window)
        left, right = self._feet[LEFT], self._feet[RIGHT]
        if t < lift_off:
            stance = [left, right]
        else:
            stance = [right] if swing_side == LEFT else [left]
        feasible = sol.feasible
        walking = bool(self._walk)

        def summary() -> tuple[float, str]:
            # (Made when first read: diagnostics and the replan service, not every state.)
            e_mat, beta = equality()          # (E, beta) of the boundedness equality
            margin = _margin(e_mat, lb, ub, beta, feasible, sol.residual)
            if feasible:
                msg = ('step lengths ' + ', '.join(f'({x:+.3f}, {y:+.3f})'
                                                   for x, y in lengths.tolist())
                       if n_free else ('final transition' if walking else 'standing'))
            else:
                msg = (f'not capturable: capture point {np.linalg.norm(sol.residual):.4f} m '
                       f'beyond what the step limits can absorb')
            return margin, msg

        plan = Plan(t0=t, omega=unit.w, position=pos, velocity=vel, zmp_x=None, zmp_y=None,
                    footsteps=footsteps, stance=stance, capturable=feasible,
                    step_lengths=lengths, horizon_end=t if horizon_end is None else horizon_end,
                    transition_times=times, zmp_values=targets, unit=unit,
                    _summary=summary, _feet=feet, _sides=sides)
        if swings:
            # All swing terms on their (disjoint) swing intervals, as one polynomial per axis.
            breaks, cx, cy = [], [], []
            for terms in swings:
                poly = terms[0][2]
                sx = sum(float((b0 + bm @ sol.a)[0]) * q.coeffs[0] for _, (b0, bm), q in terms)
                sy = sum(float((b0 + bm @ sol.a)[1]) * q.coeffs[0] for _, (b0, bm), q in terms)
                if breaks and breaks[-1] > poly.breaks[0] + 1e-12:
                    continue
                if breaks and abs(breaks[-1] - poly.breaks[0]) <= 1e-12:
                    breaks.pop()
                    cx.pop()
                    cy.pop()
                breaks += [poly.breaks[0], poly.breaks[1]]
                cx += [sx, np.zeros_like(sx)]
                cy += [sy, np.zeros_like(sy)]
            zx, zy = plan.zmp_polynomials()
            eq_x = zx + PiecewisePolynomial(breaks, cx)
            eq_y = zy + PiecewisePolynomial(breaks, cy)
            plan.equivalent_zmp_x, plan.equivalent_zmp_y = eq_x, eq_y
        return plan


def _given(e_mat: np.ndarray, beta: np.ndarray):
    """``() -> (e_mat, beta)``: the boundedness equality for :meth:`Planner._make_plan`."""
    return lambda: (e_mat, beta)


def _parametric_step(t: float, pos: np.ndarray, vel: np.ndarray, x_u: np.ndarray,
                     hz: _Horizon, unit: UnitTransition):
    """The usual replan between touchdowns, in one compiled call
    (:func:`~bipedplan_ros.fast.kernels.replan_step`): the weights at ``t``, the parametric
    solve for the limits the last solution held, the plan's ZMP values and footholds, and
    its piece tables. Returns ``(result, () -> (E, beta), rows, piece tables or False)``,
    or None
    when those limits are not the minimiser's (the exact solver decides then)."""
    qp = hz.qp
    warm = qp.active
    fac = qp.factor(warm) if warm is not None else None
    if fac is None:
        return None
    q, vec, active = fac
    n = qp.n
    times = hz.times
    k = times.shape[0]
    rows_base, rows_map = hz.outputs
    if hz.layout is None:
        hz.layout = (*kernels.scratch_layout(k, n, unit.d > 0.0), unit.pieces)
    o_a, o_e, o_out, o_breaks, o_starts, size, pm = hz.layout
    scratch = np.empty(size)
    rows = np.empty(rows_base.shape)
    sources = np.empty((2, 4, o_starts - o_breaks + 1))
    status = kernels.replan_step(t, times, pm.consts, q, vec, n, qp.limits, x_u,
                                 FEASIBILITY_TOL, rows_base, rows_map, pos, vel,
                                 TABLE_EXPONENT, scratch, rows, sources)
    if status == kernels.FAIL:
        return None
    qp.solves += 1
    qp.fast_solves += 1
    pieces = ((sources, scratch[o_breaks:o_starts], scratch[o_starts:], pm)
              if status == kernels.OK else False)

    def equality() -> tuple[np.ndarray, np.ndarray]:
        return scratch[o_e:o_out].reshape(2, n), scratch[o_out:o_out + 2]

    return (BoxQPResult(scratch[o_a:o_e], scratch[o_out + 2:o_breaks], True, active, 1),
            equality, rows, pieces)


def _timing(entries: list[_Entry], free_idx: list[int], times: np.ndarray,
            window: float) -> tuple[float | None, float, str | None]:
    """(time after which the ZMP is constant (None: no transition), time from which the
    next swing foot is off the ground (inf: none), that foot's side) of a horizon."""
    horizon_end = float(times[-1] + window) if times.size else None
    first_free = free_idx[0] if free_idx else len(entries)
    if free_idx and first_free > 0:
        return horizon_end, entries[first_free - 1].time + window, entries[first_free]._foot.side
    return horizon_end, math.inf, None


def _carried_limits(old: _Horizon, new: _Horizon) -> np.ndarray | None:
    """The limits held in ``old``'s last solution, for the same footholds in ``new``: the
    first guess of the new horizon's solve after a touchdown (only a guess: the solve checks
    it and starts from scratch if it is not the minimiser's)."""
    held = old.qp.active
    if held is None or old.prep_free or new.prep_free:
        return None
    where = {old.entries[i].serial: j for j, i in enumerate(old.free_idx)}
    out = np.zeros(new.qp.n, dtype=held.dtype)
    for j, i in enumerate(new.free_idx):
        k = where.get(new.entries[i].serial)
        if k is not None:
            out[2 * j:2 * j + 2] = held[2 * k:2 * k + 2]
    n_old, n_new = len(old.free_idx), len(new.free_idx)
    out[2 * n_new:2 * n_new + 2] = held[2 * n_old:2 * n_old + 2]     # final ZMP offset
    return out


def bisect_boundary(holds: Any, good: float, bad: float, iterations: int) -> float:
    """The end of the interval where ``holds`` is true, between ``good`` (where it holds)
    and ``bad`` (where it does not), to ``|bad - good| / 2^iterations``; returns a point
    where it holds."""
    for _ in range(iterations):
        mid = 0.5 * (good + bad)
        if holds(mid):
            good = mid
        else:
            bad = mid
    return good


def _piece_x_u_star(coeffs: np.ndarray, start: float, end: float, t: float,
                    omega: float) -> np.ndarray:
    """x_u*(t) of functions that are polynomials ``coeffs`` (rows, local time from
    ``start``) on [start, end] and zero elsewhere; exact (see :mod:`.basis`)."""
    qm = _exp_sum(coeffs, omega)
    dur = end - start
    end_val = np.polynomial.polynomial.polyval(dur, qm.T)
    if t <= start:
        return math.exp(-omega * (start - t)) * (qm[:, 0] - math.exp(-omega * dur) * end_val)
    if t >= end:
        return np.zeros(coeffs.shape[0])
    tau = t - start
    return (np.polynomial.polynomial.polyval(tau, qm.T)
            - math.exp(-omega * (end - t)) * end_val)


def _exp_sum(coeffs: np.ndarray, omega: float) -> np.ndarray:
    """Rows of sum_j q^(j) / omega^j (the antiderivative factor of x_u*)."""
    out = coeffs.copy()
    term = coeffs.copy()
    n = coeffs.shape[1]
    for j in range(1, n):
        term = np.hstack([term[:, 1:] * np.arange(1, term.shape[1]), np.zeros((len(term), 1))])
        out += term / omega**j
    return out


@functools.lru_cache(maxsize=64)
def _swing_coefficients(duration: float, apex: float, gravity: float,
                        mass_ratio: float) -> np.ndarray:
    """Local-time polynomials multiplying the stance target, the previous and the new
    foothold in the swing terms of (23), for a swing of ``duration`` [s]."""
    scale = duration ** -np.arange(6.0)
    q = np.array([0.0, 0.0, 0.0, 10.0, -15.0, 6.0]) * scale          # quintic (24)
    q2 = np.polynomial.polynomial.polyder(q, 2)
    z = 16.0 * apex * np.array([0.0, 0.0, 1.0, -2.0, 1.0]) * scale[:5]
    z2 = np.polynomial.polynomial.polyder(z, 2)
    P = np.polynomial.polynomial
    a = P.polyadd([1.0], z2 / gravity)                                # 1 + z''/g
    acc = P.polymul(q2, z) / gravity                                  # x''_swg z / g (unit)
    c_stance = mass_ratio * a
    c_prev = mass_ratio * P.polysub(-P.polymul(a, P.polysub([1.0], q)), acc)
    c_new = mass_ratio * P.polyadd(-P.polymul(a, q), acc)
    size = 10
    out = np.array([np.pad(c, (0, size - len(c))) for c in (c_stance, c_prev, c_new)])
    out.setflags(write=False)
    return out


def _margin(e_mat, lb, ub, beta, feasible, residual) -> float:
    """Spare capture-point capacity along the needed correction [m] (< 0: shortfall).

    The support function of the zonotope {E a : lb <= a <= ub} along the direction from
    its centre to ``beta``, minus how far ``beta`` already is (floats: tiny problem).
    """
    if not feasible:
        return -math.hypot(*residual.tolist())
    e0, e1 = e_mat.tolist()
    lo, hi = lb.tolist(), ub.tolist()
    mid = [0.5 * (a + b) for a, b in zip(lo, hi)]
    b0, b1 = beta.tolist()
    d0 = b0 - math.fsum(map(operator.mul, e0, mid))
    d1 = b1 - math.fsum(map(operator.mul, e1, mid))
    norm = math.hypot(d0, d1)
    d0, d1 = (d0 / norm, d1 / norm) if norm >= 1e-12 else (1.0, 0.0)
    support = math.fsum(max(p * a, p * b) for p, a, b in
                        zip([d0 * x + d1 * y for x, y in zip(e0, e1)], lo, hi))
    return max(support - (d0 * b0 + d1 * b1), 0.0)


def _check_input(t: Any, position: Any, velocity: Any, omega: float):
    """``(t, position, velocity, capture point)`` checked: finite, (x, y) pairs, not absurd
    (:class:`InvalidInput` naming what is wrong otherwise)."""
    # The usual case, 1-D float64 arrays of finite numbers, in one compiled check whose
    # output rows are the three arrays (numpy's and Python's per-call costs dominate at
    # this size). The kernel refuses other types with a TypeError (and, run as plain
    # Python, fails on them somehow): the careful path converts and checks those.
    try:
        t_value = float(t)
    except (TypeError, ValueError):
        t_value = math.nan
    if math.isfinite(t_value):
        rows = np.empty((3, 2))
        try:
            fine = kernels.state_rows(position, velocity, omega, MAX_POSITION, MAX_SPEED, rows)
        except (TypeError, ValueError, AttributeError, IndexError):
            fine = False
        if fine:
            return t_value, rows[0], rows[1], rows[2]     # (indexing: unpacking is slower)
    # Anything else: the checks that name what is wrong.
    (t,) = require_finite(time=t)
    try:
        pos = np.asarray(position, dtype=float).reshape(2)
        vel = np.asarray(velocity, dtype=float).reshape(2)
    except (TypeError, ValueError):
        raise InvalidInput(f'CoM position and velocity must be (x, y) pairs, got '
                           f'{position!r}, {velocity!r}') from None
    for axis in range(2):
        check_state(pos[axis], vel[axis])
    if np.abs(pos).max() > MAX_POSITION:
        raise InvalidInput(f'CoM position {pos.tolist()} is absurd (beyond {MAX_POSITION:g} m)')
    if np.abs(vel).max() > MAX_SPEED:
        raise InvalidInput(f'CoM velocity {vel.tolist()} is absurd (beyond {MAX_SPEED:g} m/s)')
    return t, pos.copy(), vel.copy(), pos + vel / omega



