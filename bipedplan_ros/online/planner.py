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
from .policy import WalkPolicy
from .requests import GOAL_TOLERANCE, IDENTIFIED_GOAL_TOLERANCE, Requests
from .solver import Solver, SolveStats
from .state import checked_state
from .walk import initial_feet, Walk
from ..core.footsteps import Footstep, LEFT, RIGHT
from ..exceptions import InvalidInput
from ..fast.unit import MIN_WINDOW, UnitTransition

#: A caller prepares (:meth:`Planner.prepare`) for a touchdown within this many state intervals.
PREPARE_MARGIN = 1.5
ADAPT_STEP = 0.02        # [-] plans take up the estimated omega in steps of this share


class Planner(WalkPolicy):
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
        # The first entry and the request of a walk begun from standing at the last replan from
        # a state planned from before, and whether this replan's is one (_restart_unseen).
        self._unseen: tuple | None = None
        self._repeated = False
        self._warmed: tuple | None = None      # (the end, the walk) of the last retry warmed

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
        # (A plan acting control_delay late has committed its ZMP up to then: a first ZMP move
        # begun before then is no longer free.)
        self._walk.prep_open = self._estimator is not None and self._model.control_delay == 0.0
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
        self._unseen = None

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
        self._repeated = last is not None and t == last.t0
        if self._model.control_delay > 0.0 and last is not None:
            t, pos, vel, x_u = predicted_state(last, t, pos, vel,
                                               self._model.control_delay, unit.w)
        state = (pos, vel, x_u)
        if self._feet is None:
            self._feet = initial_feet(pos, self._model.nominal_step_width)
        if self._unseen is not None:
            self._restart_unseen(t, x_u)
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
        touchdown comes within ``within`` seconds of the last replan. Or, when the walk ends by
        then, the standing QP of the feet it ends on.

        For idle time: a node calls it after publishing a plan, so that the replan at the
        touchdown is as cheap as the others. The work is used only by the next replan, and
        only if nothing changed in between (the plans are the same with or without it).
        Returns whether it prepared.

        First, with ``omega_estimation_time``: when the natural frequency estimated has moved
        far enough from the one planned with that the next replan would plan with it
        (:meth:`_adapt`), take it now and build the horizon of the walk as it is for it (or the
        standing QP): the model changes only here or there, on the same estimate.
        """
        plan = self._last_plan
        if plan is None:
            return False
        self._solver.factor_held()
        # (With control_delay the plan is the measured state's (from_state) but was solved
        # from the state it acts at, delay later: the horizons' times are those.)
        after = plan.t0 + self._model.control_delay
        estimator = self._estimator
        if estimator is not None and estimator.memory > 0.0 and self._adapt(estimator.ratio):
            return self._solver.prepare(after, self._walk, self._feet, self._model, self.unit(),
                                        plan)
        if not self._walk or not within > 0.0:
            return False
        unit = self.unit()
        t_next = self._walk.next_touchdown(after, self._params.foothold_freeze_time)
        last = self._walk.entries[-1]
        end = last.time + unit.d            # (the walk ends: the standing QP of its last feet)
        if last.final and after < end and (t_next is None or end < t_next):
            t_next = end
        if t_next is None or t_next - after > within:
            return False
        walk, feet = self._walk.copy(), dict(self._feet)     # (as the touchdown will see
        walk.land(t_next, feet, unit.d)                       # them; the planner's own
        prepared = self._solver.prepare(t_next, walk, feet, self._model, unit, plan)
        if not walk.entries:            # (the walk ends: begun again if off its goal)
            prepared = self._warm_retry(t_next, feet, plan, unit) or prepared
        return prepared

    # ---------------------------------------------------------------- the policy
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
