# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""One solve of the boundedness constraint (4) for the free footholds of the horizon.

The ZMP is a sum of transitions onto successive footholds,

.. math:: p(t) = v_0 + \sum_k (v_k - v_{k-1})\, u_b(t - \tau_k),

so its boundedness integral is linear in the footholds:
:math:`x_u^*(t; p) = \sum_k \psi_k v_k` (:meth:`~bipedplan_ros.fast.unit.UnitTransition.
boundedness_weights`). The free footholds are the ones nearest to the nominal ones whose
increments respect the limits and that make the CoM bounded (:mod:`.horizon`). When none
can, the next touchdown comes earlier (:mod:`.timing`); what is left is reported as "not
capturable" with the plan whose capture point comes closest.

:class:`Solver` keeps what a solve reuses (the horizon's QP between touchdowns, one built
ahead by :meth:`Solver.prepare`, the walk's later footholds, the standing QP), each keyed
on exactly what it is built from; ``reuse=False`` turns all of it off, which is how the
tests check that reusing changes no plan.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, NamedTuple

import numpy as np

from .horizon import build_horizon, carried_limits, Horizon, horizon_key, retimed
from .horizon_memo import TailArrays
from .parametric import ParametricBoxQP
from .params import PlannerParams
from .plan import Plan
from .solution import given, make_plan, plan_template, retimed_template, Template
from .standing import StandingBalance
from .swing_terms import add_to_equality, swing_terms
from .timing import adaptation_constants
from .walk import Walk
from ..core.footsteps import Footstep
from ..core.qp import solve_box_qp
from ..fast._jit import direct
from ..fast.pieces import affine_rows
from ..fast.replan import scratch_layout, walk_constants
from ..fast.status import OK
from ..fast.timing import timing_adaptation
from ..fast.unit import UnitTransition

# (Its arguments are the solve's arrays, made contiguous float64: :func:`~..fast._jit.direct`.)
_timing_adaptation = direct(timing_adaptation)

#: A minimum-jerk swing's displacement per peak acceleration and squared duration, sqrt(3) / 10.
RETARGET = 0.1 * 3.0 ** 0.5

StateRows = tuple[np.ndarray, np.ndarray, np.ndarray]     # position, velocity, capture point


@dataclass
class SolveStats:
    """What the solves did (counters since the planner was made)."""

    horizons_built: int = 0    # QPs of new horizons assembled
    prepared_used: int = 0     # horizons :meth:`Solver.prepare` built that a replan used
    fast_solves: int = 0       # solves from the held limits (one compiled call)
    exact_solves: int = 0      # solves by the exact active-set solver
    jump_limited: int = 0      # solves whose swinging foothold the acceleration limit held
    retimed: int = 0           # horizons of a touchdown moved earlier made from the one in use
    warmed: int = 0            # walks begun ahead for the caches (:meth:`Solver.warm`)


def jump_box(t: float, hz: Horizon, params: PlannerParams,
             last_plan: Plan | None) -> tuple[np.ndarray, np.ndarray] | None:
    """Where ``swing_foot_acceleration`` keeps the first free step increment at ``t`` (lo, hi).

    Only while that step's foot swings (and no frozen foothold comes before it): a
    minimum-jerk swing retargeted by d with T left to its touchdown needs a peak acceleration
    of 10 / sqrt(3) d / T^2 more, so the foothold stays within that reach of where the last
    solve put it, along each axis of its step frame, and inside the step's own limits. None:
    no limit.
    """
    accel = params.swing_foot_acceleration
    if accel <= 0.0 or last_plan is None or hz.frozen_idx or not hz.free_idx \
            or t < hz.timing[1]:
        return None
    entry = hz.entries[hz.first_free]
    left = max(entry.time - t, 0.0)
    reach = accel * left * left * RETARGET
    inverse, _ = hz.first_step_frame
    prev = inverse @ (entry.foot.position - hz.last_fixed)
    lb, ub = hz.qp.lb[:2], hz.qp.ub[:2]
    lo = np.minimum(np.maximum(lb, prev - reach), ub)
    return lo, np.maximum(np.minimum(ub, prev + reach), lb)


class Solver:
    """Solves of the walk's horizons (module docstring)."""

    def __init__(self, reuse: bool = True) -> None:
        self.reuse = reuse
        self.stats = SolveStats()
        self._horizon: Horizon | None = None               # the horizon in use
        self._prepared: tuple[Horizon, Plan | None] | None = None
        self._tail = TailArrays(reuse)
        self._standing = StandingBalance(reuse)

    @property
    def horizon_in_use(self) -> Horizon | None:
        """The horizon the last solve used (None: standing)."""
        return self._horizon

    def _horizon_at(self, t: float, walk: Walk, feet: dict[str, Footstep],
                    params: PlannerParams, window: float,
                    last_plan: Plan | None) -> Horizon | None:
        """The horizon at ``t``: the one in use while its key holds.

        Else the prepared one when it is for this key and nothing was planned since, else a new
        one.
        """
        key = (params, *walk.key(t, params.foothold_freeze_time))   # (horizon_key, inlined)
        old = self._horizon
        if self.reuse and old is not None and old.key == key:
            return old
        prepared, self._prepared = self._prepared, None
        if prepared is not None and prepared[0].key == key and prepared[1] is last_plan:
            hz = prepared[0]
            self.stats.prepared_used += 1
        elif walk.entries:
            hz = build_horizon(key, walk, feet, params, window, self._tail, t)
            self.stats.horizons_built += 1
            if self.reuse and old is not None:
                hz.qp.active = carried_limits(old, hz)
        else:
            hz = None
        self._horizon = hz
        return hz

    def prepare(self, t_next: float, walk: Walk, feet: dict[str, Footstep],
                params: PlannerParams, unit: UnitTransition, last_plan: Plan | None) -> bool:
        """Build and factorise the horizon of the touchdown at ``t_next`` ahead.

        With ``walk`` and ``feet`` as they will be then, factorised for the limits it will start
        from, its replans' arguments made (:func:`per_horizon`); the next solve uses it if nothing
        was planned in between. A walk ended by then: the standing QP of ``feet``
        (:meth:`.StandingBalance.prepare`). Returns whether it prepared.
        """
        if not self.reuse:
            return False
        if not walk.entries:
            return self._standing.prepare(params, feet, unit)
        key = horizon_key(params, walk, t_next)
        old = self._horizon
        if old is not None and old.key == key:
            return False
        hz = build_horizon(key, walk, feet, params, unit.d, self._tail, t_next)
        self.stats.horizons_built += 1
        if old is not None:
            hz.qp.active = carried_limits(old, hz)
        if hz.qp.active is not None:
            hz.qp.factor(hz.qp.active)
        hz.layout = per_horizon(hz, unit, params)
        self._prepared = (hz, last_plan)
        return True

    def warm(self, t: float, walk: Walk, feet: dict[str, Footstep], params: PlannerParams,
             unit: UnitTransition, x_u: np.ndarray) -> bool:
        """Build and solve the horizon of a walk that may begin at ``t``, for its caches only.

        ``walk`` is not the planner's (a copy begun as the planner would, from the capture point
        ``x_u`` predicted then): its QP, kept by its numbers (:class:`.TailArrays`), and the
        factorisations of the limits its solve holds are there for a walk begun later with the
        same footholds, whatever its times; the code on that path has just run. Nothing the
        solver plans with changes (the horizon in use, the one prepared), nor any plan.
        """
        if not self.reuse or not walk.entries:
            return False
        hz = build_horizon(horizon_key(params, walk, t), walk, feet, params, unit.d, self._tail,
                           t)
        hz.qp.exact(unit.boundedness_weights(t, hz.times), x_u)
        self.stats.warmed += 1
        return True

    def factor_held(self) -> None:
        """Factorise the limits the horizon in use holds, if not yet (for idle time).

        After limits settled in a replan (:meth:`.ParametricBoxQP.replan_settled`), the next
        replan's solve from them needs their factorisation.
        """
        hz = self._horizon
        if self.reuse and hz is not None and hz.qp.active is not None:
            fac = hz.qp.factor(hz.qp.active)
            if fac is not None:
                hz.qp.active = fac[2]     # (found by identity: ParametricBoxQP.replan_held)

    def forget(self) -> None:
        """Drop the prepared horizon (the walk changed)."""
        self._prepared = None

    def solve(self, t: float, state: StateRows, walk: Walk, feet: dict[str, Footstep],
              params: PlannerParams, unit: UnitTransition, last_plan: Plan | None,
              allow_timing: bool = True) -> Plan:
        """The plan from ``state`` at ``t`` for the walk (standing when it is empty).

        The next touchdown may come earlier (:mod:`.timing`).
        """
        p = params
        old = self._horizon
        hz = self._horizon_at(t, walk, feet, p, unit.d, last_plan)
        if hz is None:
            return self._solve_standing(t, state, feet, p, unit)
        if (hz is not old and old is not None and self.reuse and hz.qp.closest is None
                and hz.qp.active is None and old.qp.closest is not None):
            # (A new QP after plans that could not be bounded, a lengthened walk's: its
            # closest plan starts from the limits the last one held.)
            hz.qp.closest = carried_limits(old, hz, closest=True)
        groups = hz.layout
        if groups is None:
            groups = hz.layout = per_horizon(hz, unit, p)
        swinging = p.swing_compensation and p.swing_leg_mass > 0.0
        fused = None if swinging else self._held(t, state, hz, unit, groups)
        if fused is not None:       # (its rows have the tail within reach: :meth:`_held`)
            sol, equality, rows, tables, clear, psi = fused
            swings = []
        else:
            sol, equality, swings, psi = self._exact(t, state, hz, feet, p, unit)
            rows = tables = None
            clear = False
        lb, ub = hz.qp.lb, hz.qp.ub
        # (jump_box's first test, here: no limit is the usual case, at every replan.)
        box = jump_box(t, hz, p, last_plan) if p.swing_foot_acceleration > 0.0 else None
        if box is not None and not (np.all(box[0] <= sol.a[:2]) and np.all(sol.a[:2] <= box[1])):
            sol, equality, lb, ub, psi = self._within_reach(t, state, hz, unit, box, equality,
                                                            psi, bool(swings))
            rows = tables = None
            clear = False
        shift = (self._adapt_timing(t, hz, sol, equality, psi, lb, ub, walk, p, unit, groups)
                 if allow_timing and hz.free_idx and not clear else 0.0)
        if shift > 0.0:
            if self.reuse:
                self._retime(t, hz, walk, p, unit, shift)
            plan = self.solve(t, state, walk, feet, p, unit, last_plan, allow_timing=False)
            plan.timing_adapted = True
            return plan
        # Commit the solution to the walk (it is the plan in force), then the plan.
        n_targets = len(hz.entries) + 1
        if rows is None:
            out_base, out_map = hz.outputs
            rows = np.empty(out_base.shape)
            affine_rows(out_base, out_map, sol.a, rows)
            hz.keep_tail_reachable(rows[n_targets:])
        targets, footholds = rows[:n_targets], rows[n_targets:]   # frozen, free, the tail
        (hz.placement or hz.use()).rows = footholds
        if hz.prep_free:
            first = hz.entries[0]
            first.foot = first.foot.moved(position=targets[1])
        return make_plan(t, state[0], state[1], feet, bool(walk.entries), sol, equality, lb, ub,
                         targets, hz.times, unit, hz, footholds, swings, tables, p.swing_height,
                         groups.template)

    def _exact(self, t: float, state: StateRows, hz: Horizon, feet: dict[str, Footstep],
               p: PlannerParams, unit: UnitTransition) -> tuple:
        """The solve by the exact solvers: ``(solution, its equality, swing terms, psi)``.

        With the swing legs' terms of (23) in the equality when compensating.
        """
        qp = hz.qp
        psi = unit.boundedness_weights(t, hz.times)
        swings: list = []
        if p.swing_compensation and p.swing_leg_mass > 0.0:
            swings = swing_terms(t, hz, feet, p, unit.d)
            e_mat, beta = add_to_equality(swings, *qp.matrices(psi, state[2]))
            sol = solve_box_qp(qp.h, qp.f, e_mat, beta, qp.lb, qp.ub, qp.start, qp.active)
            qp.active = sol.active if sol.feasible else None
        else:
            sol, e_mat, beta = qp.exact(psi, state[2])
        self.stats.exact_solves += 1
        return sol, given(e_mat, beta), swings, psi

    def _within_reach(self, t: float, state: StateRows, hz: Horizon, unit: UnitTransition,
                      box: tuple[np.ndarray, np.ndarray], equality: Callable,
                      psi: np.ndarray | None, swings: bool) -> tuple:
        """The same QP with the swinging foot's foothold kept in ``box`` (:func:`jump_box`).

        Returns the solution, its equality, the bounds it was solved within and ``psi``.
        """
        qp = hz.qp
        lb, ub = qp.lb.copy(), qp.ub.copy()
        lb[:2], ub[:2] = box
        if swings:
            sol = solve_box_qp(qp.h, qp.f, *equality(), lb, ub, qp.start, qp.active)
        else:
            held = ParametricBoxQP(qp.h, qp.f, qp.bmat, qp.base, lb, ub, qp.start)
            held.active, held.closest = qp.active, qp.closest
            psi = unit.boundedness_weights(t, hz.times) if psi is None else psi
            sol, e_mat, beta = held.exact(psi, state[2])
            equality = given(e_mat, beta)
        self.stats.jump_limited += 1
        self.stats.exact_solves += 1
        return sol, equality, lb, ub, psi

    @staticmethod
    def _adapt_timing(t: float, hz: Horizon, sol: Any, equality: Callable, psi: np.ndarray | None,
                      lb: np.ndarray, ub: np.ndarray, walk: Walk, p: PlannerParams,
                      unit: UnitTransition, groups: PerHorizon) -> float:
        """Move the next touchdown earlier where the solution ``sol`` needs it (:mod:`.timing`).

        ``lb``, ``ub``: the bounds it was solved within; one compiled call
        (:func:`~bipedplan_ros.fast.timing.timing_adaptation`). Returns by how much [s] (0: it did
        not; else the walk must be solved again).
        """
        if psi is None:
            psi = unit.boundedness_weights(t, hz.times)
        e_mat, beta = equality()
        shift = _timing_adaptation(t, bool(sol.feasible), np.ascontiguousarray(sol.a, float),
                                   psi, np.ascontiguousarray(e_mat, float),
                                   np.ascontiguousarray(beta, float), hz.qp.bmat, lb, ub,
                                   hz.times, groups.timing)
        if shift > 0.0:
            walk.shift_times(hz.first_free, shift)
        return shift

    def _retime(self, t: float, hz: Horizon, walk: Walk, p: PlannerParams, unit: UnitTransition,
                shift: float) -> None:
        """Make the horizon in use ``hz`` with the times :meth:`_adapt_timing` moved by ``shift``.

        Instead of building it again (:func:`.horizon.retimed`: the same QP, its factorisations and
        held limits), when the new times leave the same entries fixed, frozen and free; its layout
        keeps all but its times.
        """
        key = (p, *walk.key(t, p.foothold_freeze_time))
        old = hz.key
        if key[0] is not old[0] or key[2:] != old[2:] or hz is not self._horizon:
            return
        entries = hz.entries
        if [k for k in range(hz.first_free)
                if not entries[k].shift and entries[k].time > t] != hz.frozen_idx:
            return     # (a frozen foothold landed since the build: build_horizon lists it no more)
        new = retimed(hz, key, shift, unit.d)
        layout = hz.layout
        if layout is not None:
            new.layout = layout._replace(
                horizon=(new.times, *layout.horizon[1:]),
                template=retimed_template(layout.template, new.times, new.timing))
        self._horizon = new
        self.stats.retimed += 1

    def _held(self, t: float, state: StateRows, hz: Horizon, unit: UnitTransition,
              groups: PerHorizon) -> tuple | None:
        """The solve from the held limits fused with the plan's arithmetic (one compiled call).

        Where they are not the minimiser's, the limits it holds are settled in a second call; where
        no plan is bounded (or was last), :meth:`.ParametricBoxQP.exact`'s compiled solvers in a
        third (:meth:`.ParametricBoxQP.replan_closest`).

        ``(solution, its equality, rows, piece tables, clear, psi)``: the rows with the tail within
        reach (what :meth:`~.horizon.Horizon.keep_tail_reachable` does), ``clear`` whether the
        first step is clear of its ranges' edges (:func:`~.timing.timing_bounds` would keep the
        timing), the weights at ``t``. None when it does not apply (then the exact solver).
        """
        scratch_at, horizon, walk_group, rows_shape, sources_shape, _, pieces, _ = groups
        out = (np.empty(scratch_at[5]), np.empty(rows_shape), np.empty(sources_shape))
        qp = hz.qp
        done = qp.replan_held(t, state, horizon, walk_group, scratch_at, out)
        settled = False
        if done is None:        # (the limits changed: they are settled in one more compiled call)
            settled = qp.active is not None
            done = qp.replan_settled(t, state, horizon, walk_group, scratch_at, out)
        closest = False
        if done is None:        # (no plan bounded, or none since: the exact solve, compiled)
            done = qp.replan_closest(t, state, horizon, walk_group, scratch_at, out,
                                     settle=not settled)
            closest = done is not None
        if done is None:
            return None
        if closest:
            self.stats.exact_solves += 1
        else:
            self.stats.fast_solves += 1
        sol, status, clear = done
        scratch, rows, sources = out
        o_a, o_e, o_out, o_breaks, o_starts, n = *scratch_at[:5], qp.n
        tables = ((sources, scratch[o_breaks:o_starts], scratch[o_starts:], pieces, t)
                  if status == OK else False)

        def equality() -> tuple[np.ndarray, np.ndarray]:
            return scratch[o_e:o_out].reshape(2, n), scratch[o_out:o_out + 2]

        return sol, equality, rows, tables, clear, scratch[:o_a]

    def _solve_standing(self, t: float, state: StateRows, feet: dict[str, Footstep],
                        params: PlannerParams, unit: UnitTransition) -> Plan:
        """Standing balance (:mod:`.standing`)."""
        s = self._standing.solve(t, state[2], params, feet, unit)
        if s.fast:
            self.stats.fast_solves += 1
        else:
            self.stats.exact_solves += 1
        return make_plan(t, state[0], state[1], feet, False, s.result, given(s.e_mat, s.beta),
                         s.qp.lb, s.qp.ub, s.targets, s.times, unit,
                         swing_height=params.swing_height)


class PerHorizon(NamedTuple):
    """What the solver makes once per horizon (kept in its ``layout``).

    The replan kernel's arguments (:mod:`bipedplan_ros.fast.replan`): the walk group is what
    :meth:`~.horizon.Horizon.keep_tail_reachable` reads, and the first step's window.
    """

    scratch_at: tuple[int, ...]     # :func:`~bipedplan_ros.fast.replan.scratch_layout`
    horizon: tuple                  # the kernel's horizon group
    walk: tuple                     # ... and its walk group
    rows_shape: tuple[int, int]
    sources_shape: tuple[int, int, int]
    template: Template              # what its plans share (:func:`.solution.plan_template`)
    pieces: Any                     # the piece tables' maker (:attr:`UnitTransition.pieces`)
    timing: np.ndarray              # the timing check's constants (:func:`.adaptation_constants`)


def per_horizon(hz: Horizon, unit: UnitTransition, p: PlannerParams) -> PerHorizon:
    """:class:`PerHorizon` of ``hz`` planned with ``p``."""
    scratch_at = scratch_layout(hz.times.shape[0], hz.qp.n, unit.d > 0.0)
    rows_base, rows_map = hz.outputs
    n_listed = len(hz.frozen_idx) + len(hz.free_idx)
    frames, settled = hz.tail_frames
    walk_group = (hz.tail[0], frames,
                  walk_constants(hz.step_limits, hz.last_fixed, hz.first_step_window),
                  len(hz.entries) + 1 + n_listed, settled)
    return PerHorizon(scratch_at, (hz.times, unit.consts, rows_base, rows_map), walk_group,
                      rows_base.shape, (2, 4, scratch_at[4] - scratch_at[3] + 1),
                      plan_template(hz.times, unit, hz, p.swing_height), unit.pieces,
                      adaptation_constants(hz.first_step_window, len(hz.free_idx), hz.first_free,
                                           p, unit.d))
