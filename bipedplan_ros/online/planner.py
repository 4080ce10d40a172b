# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The online planner: footholds adapted from every measured CoM state (push recovery).

At every :meth:`Planner.replan` the boundedness constraint (4) is re-solved in x and y from
the measured state (:mod:`.solver`). This module is the façade and the recovery policy:
which walk to solve for — the request of the user (:mod:`.requests`) once it can start,
a longer walk when the one planned ends too soon to absorb a push, steps in place when
the ankles alone cannot hold a standing robot — over the walk (:mod:`.walk`) and the feet
on the ground.
"""

from __future__ import annotations

import time
from typing import Any, Mapping

import numpy as np

from .estimator import StateEstimator
from .params import from_mapping, PARAMETER_INFO, PlannerParams
from .plan import Plan
from .requests import GOAL_TOLERANCE, IDENTIFIED_GOAL_TOLERANCE, requested_steps, Requests
from .solver import Solver, SolveStats, StateRows
from .state import checked_state
from .walk import initial_feet, mid_point, stance_for, Walk
from ..core.footsteps import Footstep, in_place_footsteps, LEFT, RIGHT
from ..exceptions import InvalidInput
from ..fast.unit import MIN_WINDOW, UnitTransition

RECOVERY_STEPS = 4       # steps in place taken to recover from a push while standing
RECOVERY_PREP = 0.1      # [step durations] shortest first ZMP move of a recovery
PREP_TIMES = (0.5, 1.0, 2.0)  # [step durations] first ZMP move of a walk from standing
MAX_EXTENSIONS = 3       # times a walk is lengthened by two steps to absorb a push
#: A caller prepares (:meth:`Planner.prepare`) for a touchdown within this many state intervals.
PREPARE_MARGIN = 1.5
# A standing robot steps only when the capture point is clearly beyond what the ankles hold —
# by STEP_MARGIN, or for STEP_PERSIST — not on the millimetres of noise or model error.
ADAPT_STEP = 0.02        # [-] plans take up the estimated omega in steps of this share
STEP_MARGIN = 0.005      # [m] a capture point this far beyond the support steps at once
STEP_PERSIST = 0.05      # [s] ... and one beyond it for this long


class Planner:
    """Online CoM/ZMP planner with footstep and timing adaptation (contract section 7).

    Args:
        params: :class:`PlannerParams`, or a mapping of parameter names to values.
        left, right: Initial footholds; by default they are placed around the first
            measured CoM at ``nominal_step_width``, heading +x.
        reuse: Reuse between replans what did not change (the horizon's QP and its
            factorisation, the walk's later footholds, the standing QP). The plans are the
            same either way (to rounding); False is for checking exactly that.
    """

    def __init__(self, params: PlannerParams | Mapping[str, Any] | None = None,
                 left: Footstep | None = None, right: Footstep | None = None, *,
                 reuse: bool = True) -> None:
        if params is None:
            params = PlannerParams()
        elif not isinstance(params, PlannerParams):
            params = from_mapping(params)
        else:
            params.validate()
        self._params = params
        self._model = params          # the parameters solved with (omega as estimated)
        self._feet: dict[str, Footstep] | None = None
        if left is not None and right is not None:
            self._feet = {LEFT: left, RIGHT: right}
        self._walk = Walk()
        self._requests = Requests()
        self._solver = Solver(reuse)
        self._last_plan: Plan | None = None
        self._unit: tuple[PlannerParams, UnitTransition] | None = None
        self._estimator = StateEstimator(params) if StateEstimator.wanted(params) else None
        self._estimated()
        self._beyond_since: float | None = None   # standing, not capturable since [s]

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

    @property
    def stats(self) -> SolveStats:
        """What the solves did so far (horizons built, fast and exact solves, ...)."""
        return self._solver.stats

    @property
    def prepared_used(self) -> int:
        """Horizons :meth:`prepare` built that a replan then used."""
        return self._solver.stats.prepared_used

    @property
    def reuse(self) -> bool:
        """Whether replans reuse what did not change (see the constructor)."""
        return self._solver.reuse

    def set_params(self, params: PlannerParams | Mapping[str, Any]) -> None:
        """Replace the parameters (validated first; on error nothing changes)."""
        if not isinstance(params, PlannerParams):
            params = from_mapping(params, base=self._params)
        else:
            params.validate()
        self._params = params
        self._model = params
        if not StateEstimator.wanted(params):
            self._estimator = None
        elif self._estimator is None or not self._estimator.carries_over(params):
            self._estimator = StateEstimator(params)
        self._estimated()

    def _estimated(self) -> None:
        """What the estimator in use changes in the walk and the requests (see each)."""
        self._walk.prep_open = self._estimator is not None
        identified = self._estimator is not None and self._estimator.memory > 0.0
        self._requests.tolerance = IDENTIFIED_GOAL_TOLERANCE if identified else GOAL_TOLERANCE

    @property
    def estimator(self) -> StateEstimator | None:
        """What estimates the states planned from (None: planned from as measured)."""
        return self._estimator

    def unit(self) -> UnitTransition:
        """The unit ZMP transition of the parameters in force (made once per parameters)."""
        if self._unit is None or self._unit[0] is not self._model:
            p = self._model
            window = (p.double_support_ratio * p.step_duration if p.zmp_basis == 'cubic'
                      else 0.0)
            window = window if window >= MIN_WINDOW else 0.0  # a vanishing window: the step
            self._unit = (p, UnitTransition(window, p.omega))
        return self._unit[1]

    # ---------------------------------------------------------------------- requests
    def set_goal(self, x: float, y: float, yaw: float = 0.0) -> None:
        """Walk to the goal pose (mid-point of the feet) ``(x, y, yaw)`` [m, m, rad]."""
        self._requests.set_goal(x, y, yaw, self._feet)

    def set_footsteps(self, positions: Any, yaws: Any = None) -> list[str]:
        """Walk on explicit footholds, ``positions`` (N, 2) [m], first = the next step.

        Sides alternate, starting with the foot on the side of the first foothold; after
        the last one the ZMP settles between the last two feet.

        Returns:
            One sentence per foothold outside the step limits (length, width, crossing):
            the planner will move those within the limits. Empty when all are reachable.
        """
        return self._requests.set_footsteps(positions, yaws, self._feet, self._params)

    def reset(self) -> None:
        """Drop goal and plan; stand still on the feet now on the ground."""
        self._walk.clear()
        self._solver.forget()
        self._requests.clear()

    # ------------------------------------------------------------------------ replan
    def replan(self, t: float, com_position: Any, com_velocity: Any) -> Plan:
        """Plan from the CoM state measured at time ``t`` [s].

        Args:
            t: Time of the measurement [s].
            com_position: Measured CoM (x, y) [m].
            com_velocity: Measured CoM velocity (x, y) [m/s].

        With ``zmp_lag``, ``state_filter_time`` or ``omega_estimation_time`` set, the plan starts
        from the equivalent state of the measured one (:mod:`.estimator`): the estimate of the
        position, and the velocity whose capture point on the LIP planned with is the one the
        robot's ZMP has to hold; with ``omega_estimation_time`` the LIP planned with has the
        natural frequency identified (its ``com_height`` is ``g / omega^2``).

        Raises:
            InvalidInput: non-finite or malformed input, or a state older than the last
                one (states come in time order); the planner's state is unchanged.
        """
        start = time.perf_counter()
        unit = self.unit()
        t, pos, vel, x_u = checked_state(t, com_position, com_velocity, unit.w)
        last = self._last_plan
        if last is not None and t < last.t0:
            raise InvalidInput(f'state at t={t!r} s is older than the last one, t={last.t0!r} '
                               f's: states must come in time order')
        estimator = self._estimator
        if estimator is not None:       # (the equivalent state: :mod:`.estimator`)
            if estimator.memory > 0.0 and self._adapt(estimator.ratio):
                unit = self.unit()
            pos, vel, x_u = estimator.update(t, pos, vel, last, unit.w)
        measured = (t, pos, vel)
        if self._model.control_delay > 0.0 and last is not None:
            t, pos, vel, x_u = predicted_state(last, t, pos, vel,
                                               self._model.control_delay, unit.w)
        state = (pos, vel, x_u)
        if self._feet is None:
            self._feet = initial_feet(pos, self._model.nominal_step_width)
        self._walk.land(t, self._feet, unit.d)
        pending = self._requests.pending
        if pending and self._walk.entries:
            self._start_walk(t, x_u)        # replace the steps not yet on the ground
        plan = self._solve_extending(t, state, unit)
        if not self._walk.entries:
            plan = self._from_standing(t, state, plan, pending)
        else:
            self._beyond_since = None
        if measured[0] != t:
            plan = plan.from_state(*measured)
        plan.solve_time = time.perf_counter() - start
        self._last_plan = plan
        return plan

    def prepare(self, within: float) -> bool:
        """Do now what the first replan after the next touchdown would have to.

        Build the QP of its horizon and factorise it for the limits it will start from — if that
        touchdown comes within ``within`` seconds of the last replan.

        For idle time: a node calls it after publishing a plan, so that the replan at the
        touchdown is as cheap as the others. The work is used only by the next replan, and
        only if nothing changed in between (the plans are the same with or without it).
        Returns whether it prepared.
        """
        plan = self._last_plan
        if plan is None or not self._walk or not within > 0.0:
            return False
        t_next = self._walk.next_touchdown(plan.t0, self._params.foothold_freeze_time)
        if t_next is None or t_next - plan.t0 > within:
            return False
        walk, feet = self._walk.copy(), dict(self._feet)     # (as the touchdown will see
        walk.land(t_next, feet, self.unit().d)                # them; the planner's own
        return self._solver.prepare(t_next, walk, feet, self._model, self.unit().d, plan)

    # ---------------------------------------------------------------- the policy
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

    def _adapt(self, ratio: float) -> bool:
        """Plan with the natural frequency estimated, once it is ADAPT_STEP off the one in use.

        ``ratio``: the robot's natural frequency over the parameters'. Returns whether the
        parameters solved with changed.
        """
        omega = self._params.omega * ratio
        if abs(omega / self._model.omega - 1.0) <= ADAPT_STEP:
            return False
        lo, hi = PARAMETER_INFO['com_height']['range']
        height = min(max(self._params.gravity / omega ** 2, lo), hi)
        self._model = self._params.replace(com_height=height)
        return True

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
               prep_time: float | None) -> None:
        p = self._model
        self._walk.begin(t, stance, swing, steps, p.step_duration, p.min_step_duration,
                         prep_time)


def predicted_state(last: Plan, t: float, pos: np.ndarray, vel: np.ndarray, delay: float,
                    omega: float) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """``(t + delay, position, velocity, capture point)``.

    The state ``delay`` [s] after the measured one under the ZMP already committed (``last``'s;
    exact, closed form). The plan made from it keeps that ZMP until then (the transitions begun by
    then are fixed).
    """
    t_act = t + delay
    pos, vel = last.propagate(t, pos, vel, t_act)
    return t_act, pos, vel, pos + vel / omega
