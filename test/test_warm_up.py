# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The node's start-up warm-up: it walks for any parameters; other planners' plans unchanged."""

import numpy as np
import pytest

from bipedplan_ros.online.params import PlannerParams
from bipedplan_ros.online.planner import Planner
from bipedplan_ros.ros import warm_up as warm


@pytest.mark.parametrize('params', [
    {},
    {'zmp_basis': 'step'},
    {'swing_compensation': True},
    {'control_delay': 0.01, 'zmp_lag': 0.02},
    {'state_filter_time': 0.03, 'omega_estimation_time': 1.0},
    {'world_frame': 'odom', 'step_duration': 0.5},
], ids=lambda p: ','.join(p) or 'defaults')
def test_warm_up_walks_the_state_path_for_any_parameters(params) -> None:
    """Standing, a goal, a noisy pushed walk: every plan finite, sampled and serialized."""
    assert warm.warm_up(PlannerParams(**params)) == warm.STATES


def test_warm_up_leaves_other_planners_alone() -> None:
    """A planner's plans are the same whether a warm-up ran before them or not."""
    def walk() -> list:
        planner = Planner(PlannerParams(state_filter_time=0.03))
        rng = np.random.default_rng(5)
        out = []
        for k in range(80):
            if k == 3:
                planner.set_goal(0.8, 0.0, 0.0)
            plan = planner.replan(10.0 + 0.01 * k, rng.normal(0, 0.002, 2),
                                  rng.normal(0, 0.02, 2))
            out.append(plan.evaluate(plan.t0 + np.arange(0.0, 1.0, 0.04))['zmp'])
        return out

    before = walk()
    warm.warm_up(PlannerParams(state_filter_time=0.03))
    for a, b in zip(before, walk()):
        np.testing.assert_array_equal(a, b)
