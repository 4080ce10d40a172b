# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""A solve's result as a :class:`~bipedplan_ros.online.plan.Plan`.

With its capturability margin and the message a person reads (both made when first read).
"""

from __future__ import annotations

from functools import partial
import math
import operator
from typing import Callable

import numpy as np

from .horizon import Horizon, horizon_timing
from .plan import Plan, plan_fields, plan_like
from .swing_terms import equivalent_zmp, SwingTerm
from ..core.footsteps import Footstep, LEFT, RIGHT
from ..core.qp import BoxQPResult
from ..fast.unit import UnitTransition

Equality = Callable[[], tuple[np.ndarray, np.ndarray]]


def given(e_mat: np.ndarray, beta: np.ndarray) -> Equality:
    """``() -> (e_mat, beta)``: the boundedness equality, for :func:`make_plan`."""
    return lambda: (e_mat, beta)


def margin(e_mat: np.ndarray, lb: np.ndarray, ub: np.ndarray, beta: np.ndarray,
           feasible: bool, residual: np.ndarray) -> float:
    """Spare capture-point capacity along the needed correction [m] (< 0: shortfall).

    The support function of the zonotope {E a : lb <= a <= ub} along the direction from
    its centre to ``beta``, minus how far ``beta`` already is (on floats: a tiny problem).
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


MOVED_TOLERANCE = 1e-3   # [m] a foothold farther than this from the one asked for is "moved"


def moved_footholds(hz: Horizon | None, footholds: np.ndarray | None) -> str:
    """What the solve moved of the footholds asked for.

    ``'; moved from the request: foothold k by X mm, ...'`` for the free footholds the solve put
    away from the ones asked for ('' when none).
    """
    if hz is None or footholds is None or not hz.free_idx:
        return ''
    first = len(hz.frozen_idx)                 # (the frozen ones come first)
    moved = np.linalg.norm(footholds[first:first + len(hz.free_idx)] - hz.nominal_free, axis=1)
    far = [f'foothold {k} by {1e3 * d:.0f} mm' for k, d in enumerate(moved.tolist())
           if d > MOVED_TOLERANCE]
    return '; moved from the request: ' + ', '.join(far) if far else ''


def summary(sol: BoxQPResult, equality: Equality, lb: np.ndarray, ub: np.ndarray,
            lengths: np.ndarray, walking: bool, hz: Horizon | None,
            footholds: np.ndarray | None) -> tuple[float, str]:
    """``(margin, message)`` of a solve: what diagnostics and the replan service read.

    Not every state: a plan holds it as ``functools.partial(summary, ...)`` until first read.
    """
    e_mat, beta = equality()
    spare = margin(e_mat, lb, ub, beta, sol.feasible, sol.residual)
    if not sol.feasible:
        return spare, (f'not capturable: capture point {np.linalg.norm(sol.residual):.4f}'
                       f' m beyond what the step limits can absorb')
    if len(lengths):
        return spare, ('step lengths ' + ', '.join(f'({x:+.3f}, {y:+.3f})'
                                                   for x, y in lengths.tolist())
                       + moved_footholds(hz, footholds))
    return spare, 'final transition' if walking else 'standing'


#: What the plans of one horizon share (:func:`plan_template`).
Template = tuple[dict, float | None, float, str | None]


def plan_template(times: np.ndarray, unit: UnitTransition, hz: Horizon | None,
                  swing_height: float) -> Template:
    """What every plan of the horizon ``hz`` (None: standing) shares, whatever its solve.

    ``(fields, horizon end, first lift-off, its side)``: the plan fields that do not depend on
    the solve (:func:`~.plan.plan_fields`; with a horizon the Footstep records are made from its
    arrays when read), when the ZMP stops (None: no transition left, then the plan's t0) and
    when and which swing foot lifts off next (:func:`~.horizon.horizon_timing`). Made once per
    horizon by the solver (:func:`make_plan` makes it when not given).
    """
    if hz is not None:
        sides = hz.feet_meta[2]
        horizon_end, lift_off, swing_side = hz.timing
    else:
        sides = None
        horizon_end, lift_off, swing_side = horizon_timing([], [], times, unit.d)
    fields = plan_fields(omega=unit.w, zmp_x=None, zmp_y=None, transition_times=times,
                         unit=unit, _sides=sides, first_lift=lift_off,
                         swing_height=swing_height)
    return fields, horizon_end, lift_off, swing_side


def retimed_template(template: Template, times: np.ndarray, timing: tuple) -> Template:
    """:func:`plan_template` of a horizon whose times moved (:func:`~.horizon.retimed`).

    From the one before: only the times and the horizon's ``timing`` (its end, first lift-off
    and side) change.
    """
    horizon_end, lift_off, swing_side = timing
    fields = dict(template[0])
    fields['transition_times'] = times
    fields['first_lift'] = lift_off
    return fields, horizon_end, lift_off, swing_side


def make_plan(t: float, pos: np.ndarray, vel: np.ndarray, feet: dict[str, Footstep],
              walking: bool, sol: BoxQPResult, equality: Equality, lb: np.ndarray,
              ub: np.ndarray, targets: np.ndarray, times: np.ndarray, unit: UnitTransition,
              hz: Horizon | None = None, footholds: np.ndarray | None = None,
              swings: list[list[SwingTerm]] = (), tables: object = None,
              swing_height: float = 0.0, template: Template | None = None) -> Plan:
    """The plan of solution ``sol``: ZMP ``targets`` (K + 1, 2) at transition ``times``.

    The footholds still to touch down from the horizon ``hz`` (``footholds``: its free ones then
    its tail), none when standing (``hz`` None); ``tables``: the plan's piece tables when the solve
    made them; ``template``: :func:`plan_template` of these arguments, when the caller has it.
    """
    if template is None:
        template = plan_template(times, unit, hz, swing_height)
    fields, horizon_end, lift_off, swing_side = template
    n_free = len(hz.free_idx) if hz is not None else 0
    lengths = sol.a[:2 * n_free].reshape(n_free, 2)
    left, right = feet[LEFT], feet[RIGHT]
    if t < lift_off:
        stance = [left, right]
    else:
        stance = [right] if swing_side == LEFT else [left]
    # (A plan is made at every replan: the fields of the horizon are copied, these are set.)
    plan = plan_like(fields)
    plan.t0, plan.position, plan.velocity = t, pos, vel
    plan.stance, plan.capturable, plan.step_lengths = stance, sol.feasible, lengths
    plan.horizon_end = t if horizon_end is None else horizon_end
    plan.zmp_values, plan._pieces, plan.ground = targets, tables, dict(feet)
    plan._summary = partial(summary, sol, equality, lb, ub, lengths, walking, hz, footholds)
    if hz is not None:            # (the Footstep records are made from the arrays when read)
        yaws, touchdowns, _ = hz.feet_meta
        plan._feet = (footholds, yaws, touchdowns)
    else:
        plan.footsteps = []
    if swings:
        plan.equivalent_zmp_x, plan.equivalent_zmp_y = equivalent_zmp(
            plan.zmp_polynomials(), swings, sol.a)
    return plan
