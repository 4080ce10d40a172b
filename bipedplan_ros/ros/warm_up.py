# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The state path run once at node start, on a scratch planner, before any state comes.

The first call of each compiled kernel loads it from numba's cache, and Python's first pass
through a code path costs more than the next ones. Measured in process (four starts each),
a node's first state cost 1.5-3.1 ms without this and 0.8-1.7 ms with it (the later ones
~0.12-0.2 ms), its first goal 2.0-3.2 ms against 1.5-2.2; live, the first state's response
was 3.0-4.6 ms without it. :func:`warm_up` walks a scratch
:class:`~bipedplan_ros.online.planner.Planner` with the node's parameters through what a
node does: standing, a goal, a noisy walk with its touchdowns and a push, each plan sampled,
serialized as the references and, twice, as markers and as a status report. Nothing is
published and the node's own planner is not touched (its plans are the same with or without
this).
"""

from __future__ import annotations

import numpy as np

from .checks import time_of
from .diagnostics import PlannerStatus
from .markers import MarkerBuilder
from .paths import ReferenceMessages, sample_plan
from ..core.constants import NS_PER_S
from ..online.params import PlannerParams
from ..online.planner import Planner

__all__ = ['warm_up']

#: The scratch walk: states every PERIOD [s], the goal after GOAL_AFTER states, a push of
#: PUSH [m/s] after PUSH_AFTER, STATES states in all (the walk's first touchdowns included).
PERIOD = 0.01
STATES = 120
GOAL_AFTER = 5
PUSH_AFTER = 70
PUSH = (0.15, 0.1)
GOAL = (0.6, 0.05, 0.1)     # [m, m, rad] ahead of the start


def warm_up(params: PlannerParams, seed: int = 0) -> int:
    """Run the state path on a scratch planner with ``params``; the number of plans made.

    The walk starts at the origin at t = 1000 s (the planner's time is relative; nothing
    depends on it).
    """
    planner = Planner(params)
    messages = ReferenceMessages(params.world_frame)
    markers = MarkerBuilder(params.world_frame)
    status = PlannerStatus()
    rng = np.random.default_rng(seed)
    t, position, velocity = 1000.0, np.zeros(2), np.zeros(2)
    for k in range(STATES):
        if k == GOAL_AFTER:
            planner.set_goal(*GOAL)
        if k == PUSH_AFTER:
            velocity = velocity + np.array(PUSH)
        plan = planner.replan(t, position + rng.normal(0.0, 0.002, 2),
                              velocity + rng.normal(0.0, 0.02, 2))
        refs = sample_plan(plan, params.sample_period)
        stamp_ns = int(round(t * NS_PER_S))
        messages.write(stamp_ns, refs, params.com_height)
        planner.prepare(PERIOD)
        status.record_solve(plan.solve_time)
        status.record_state(0.0, plan.solve_time)
        if k in (0, STATES // 2):
            markers.build(plan, refs, time_of(stamp_ns), params.com_height)
            status.report(stamp_ns, 'warm-up', plan, stamp_ns, params.state_timeout)
        position, velocity = plan.propagate(t, position, velocity, t + PERIOD)
        t += PERIOD
    return STATES
