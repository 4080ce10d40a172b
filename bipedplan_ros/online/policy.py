# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The recovery policy of the online planner: which walk to solve for.

The request of the user (:mod:`.requests`) once it can start, a longer walk when the one
planned ends too soon to absorb a push, steps in place when the ankles alone cannot hold a
standing robot — over the walk (:mod:`.walk`) and the feet on the ground.
"""

from __future__ import annotations

import numpy as np

from .plan import Plan
from .requests import requested_steps
from .solver import StateRows
from .walk import mid_point, stance_for, Walk
from ..core.footsteps import Footstep, in_place_footsteps
from ..fast.unit import UnitTransition

RECOVERY_STEPS = 4       # steps in place taken to recover from a push while standing
RECOVERY_PREP = 0.1      # [step durations] shortest first ZMP move of a recovery
PREP_TIMES = (0.5, 1.0, 2.0)  # [step durations] first ZMP move of a walk from standing
MAX_EXTENSIONS = 3       # times a walk is lengthened by two steps to absorb a push
# A standing robot steps only when the capture point is clearly beyond what the ankles hold —
# by STEP_MARGIN, or for STEP_PERSIST — not on the millimetres of noise or model error.
STEP_MARGIN = 0.005      # [m] a capture point this far beyond the support steps at once
STEP_PERSIST = 0.05      # [s] ... and one beyond it for this long


class WalkPolicy:
    """The policy part of :class:`~.planner.Planner`.

    Uses the planner's ``_solver``, ``_walk``, ``_feet``, ``_requests``, ``_model``,
    ``_last_plan``, ``_beyond_since``, ``_unseen``, ``_repeated``, ``_warmed`` and
    :meth:`~.planner.Planner.unit`.
    """

    def _solve(self, t: float, state: StateRows) -> Plan:
        """One solve for the walk as it is."""
        return self._solver.solve(t, state, self._walk, self._feet, self._model, self.unit(),
                                  self._last_plan)

    def _solve_extending(self, t: float, state: StateRows,
                         unit: UnitTransition | None = None) -> Plan:
        """Solve; lengthen a walk that ends too soon to absorb the state (two steps at a time)."""
        plan = self._solver.solve(t, state, self._walk, self._feet, self._model,
                                  unit or self.unit(), self._last_plan)
        extensions = 0
        while (not plan.capturable and self._walk.entries and self._walk.entries[-1].final
               and extensions < MAX_EXTENSIONS
               and self._walk.steps_ahead(t) < self._model.horizon_steps):
            self._walk.extend(self._feet, self._model.step_duration)
            extensions += 1
            plan = self._solve(t, state)
        return plan

    def _from_standing(self, t: float, state: StateRows, plan: Plan, pending: bool) -> Plan:
        """Standing: start a walk or a step, or stand and start later.

        Start the requested walk (or walk on to a goal a push carried the feet away from), or step
        when the ankles cannot hold the capture point; stand and start later when starting now
        would not keep the CoM bounded.
        """
        requests = self._requests
        goal_far = not pending and requests.goal_far(self._feet)
        if plan.capturable:
            self._beyond_since = None
        elif self._beyond_since is None:
            self._beyond_since = t
        if not (pending or goal_far or not plan.capturable):
            return plan
        if pending or goal_far:
            backup = (requests.pending_goal, requests.pending_steps)
            walk_plan = self._start_request(t, state, backup, goal_far)
            if walk_plan.capturable or not plan.capturable:
                if goal_far:
                    requests.goal_retries += 1
                return walk_plan
            # Starting now would not keep the CoM bounded: stand, start later.
            self._walk.clear()
            requests.put_back(backup)
            return plan
        if -plan.margin <= STEP_MARGIN and t - self._beyond_since < STEP_PERSIST:
            return plan          # (not clearly beyond the support: the ankles, for now)
        return self._recover(t, state)

    def _start_request(self, t: float, state: StateRows, backup: tuple,
                       goal_far: bool) -> Plan:
        """The request as the walk from standing.

        With a longer first ZMP move if needed (from an off-centre rest).
        """
        for prep in PREP_TIMES:
            self._requests.put_back(backup)
            if goal_far:
                self._requests.pending_goal = self._requests.goal
            self._walk.clear()
            self._start_walk(t, state[2], prep * self._model.step_duration)
            plan = self._solve_extending(t, state)
            if plan.capturable:
                break
        return plan

    def _warm_retry(self, t: float, feet: dict[str, Footstep], plan: Plan,
                    unit: UnitTransition) -> bool:
        """When the walk ends at ``t`` on ``feet`` away from its goal: warm the walk begun again.

        The first one :meth:`_start_request` tries, begun on a scratch walk from the capture
        point ``plan`` predicts at ``t`` (:meth:`.Solver.warm`); the planner's walk and requests
        stay as they are (once per walk's end). Returns whether it warmed.
        """
        requests = self._requests
        if self._warmed == (t, self._walk.revision) or not requests.would_retry(feet):
            return False
        self._warmed = (t, self._walk.revision)
        p = self._model
        x_u = plan.evaluate(np.array([t]))['dcm'][0]
        scratch = Walk(self._walk.prep_open)
        stance, swing, nominal = requested_steps(requests.goal, None, scratch, t, feet, x_u, p)
        self._begin(t, stance, swing, nominal, PREP_TIMES[0] * p.step_duration, scratch)
        return self._solver.warm(t, scratch, feet, p, unit, x_u)

    def _recover(self, t: float, state: StateRows) -> Plan:
        """Standing, and the ankles cannot hold the capture point.

        Step, with the foot that can catch it (the one on its side first); the best try when none
        can.
        """
        tried = []
        for toward in (True, False):
            self._walk.clear()
            self._start_recovery(t, state[2], toward)
            plan = self._solve_extending(t, state)
            if plan.capturable:
                return plan
            tried.append((plan.margin, list(self._walk.entries), self._walk.zmp_start, plan))
        _, entries, zmp_start, plan = max(tried, key=lambda c: c[0])
        self._walk.replace(entries, zmp_start)
        return plan

    def _start_walk(self, t: float, x_u: np.ndarray, prep_time: float | None = None) -> None:
        """Make the pending request the walk."""
        goal, steps = self._requests.take()
        stance, swing, nominal = requested_steps(goal, steps, self._walk, t, self._feet, x_u,
                                                 self._model)
        self._begin(t, stance, swing, nominal, prep_time)
        first = self._walk.entries[0] if self._walk.entries else None
        if self._repeated and first is not None and first.prep and first.time == t:
            self._unseen = (first, (goal, steps))     # (:meth:`_restart_unseen`)

    def _restart_unseen(self, t: float, x_u: np.ndarray) -> None:
        """Start the walk begun from standing at the last replan again, from the state at ``t``.

        If that replan's state was one planned from already (a node replans from its latest state
        when a goal comes, and that state may be old), the state at ``t`` comes after the weight
        shift onto the stance foot began, and its capture point ``x_u`` is nearer where it was
        than where the walk would have taken it: no state came during the whole first ZMP move,
        which is there to absorb what the state the walk was planned from got wrong, and the
        robot did not follow it (the walk began in the past); its first move and weight shift
        would be fixed all the same. Once per request (the walk begun again is planned from a
        new state).
        """
        entry, request = self._unseen
        self._unseen = None
        entries, last = self._walk.entries, self._last_plan
        if not (len(entries) > 1 and entries[0] is entry and t >= entries[1].time
                and not self._requests.pending and last is not None):
            return
        then, planned = last.evaluate(np.array([last.t0, t]))['dcm']
        if np.linalg.norm(x_u - then) < np.linalg.norm(x_u - planned):
            self._walk.clear()
            self._requests.put_back(request)

    def _start_recovery(self, t: float, x_u: np.ndarray, toward: bool = True) -> None:
        """Step in place after a push while standing.

        The weight goes onto the stance foot quickly, so the first touchdown can come early.
        ``toward``: the foot on the side of the capture point swings first (else the other one).
        """
        stance, swing = stance_for(self._feet, x_u - mid_point(self._feet))
        if not toward:
            stance, swing = swing, stance
        prep = max(self.unit().d, RECOVERY_PREP * self._model.step_duration)
        self._begin(t, stance, swing, in_place_footsteps(stance, swing, RECOVERY_STEPS), prep)

    def _begin(self, t: float, stance: Footstep, swing: Footstep, steps: list[Footstep],
               prep_time: float | None, walk: Walk | None = None) -> None:
        """Begin ``steps`` on the planner's walk (or on ``walk``) with the model's step times."""
        p = self._model
        walk = self._walk if walk is None else walk
        walk.begin(t, stance, swing, steps, p.step_duration, p.min_step_duration, prep_time)
