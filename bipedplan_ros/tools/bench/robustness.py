# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The robustness section: how far each imperfection of the robot may go (issue 13, item 4).

The walk of :mod:`.closed_loops` (goal 2 m ahead, a push of (0.1, 0.05) m/s at 1.3 s, the
robot at 500 Hz) is repeated along each axis alone — ω ratio above and below 1, pure ZMP
delay (with and without compensation: ``control_delay`` set to the true delay for
bipedplan, the state predicted under the ZMP in flight for the baselines), first-order
ZMP lag (with and without ``zmp_lag`` set to the true lag for bipedplan; the baselines have
no model of a lag), state noise (σ in mm with 10× that in m/s, several seeds) — along all
of them together (:data:`COMBINED`), and with the push itself scaled up on the ideal robot,
for bipedplan with its estimator (:data:`~.closed_loops.ROBUST`) and without (its defaults),
preview control and the LIPM MPC. :func:`foothold_jitter` measures how the next foothold
bipedplan publishes moves between consecutive states under noise.

The frontier of an axis (:func:`frontier`) is found by a **grid, then bisection**: the
grid is walked from the ideal robot outwards until its first failure, then the interval
between the last pass and that failure is bisected; the value reported is the largest at
which the walk (every seed of it) succeeded, every grid point before it passing. A walk
succeeds when it never diverges and, over its last 0.5 s, the CoM stays within 3 cm of the
goal and slower than 0.05 m/s.

This module holds that search and the section's entry point: :func:`frontier`, the walks
of one method (:class:`Trials`), :func:`sweep_method` and :func:`measure_robustness`. The
rest of the section is in modules of its own, their names re-exported here:

- :mod:`.robustness_axes`: what is swept, :class:`Axis`, :data:`AXES`, :data:`COMBINED`;
- :mod:`.robustness_jitter`: :func:`foothold_jitter` and its table;
- :mod:`.robustness_report`: :func:`frontier_table` and :func:`plot_frontier`.
"""

from __future__ import annotations

from dataclasses import replace
import time
from typing import Any, Callable, Sequence

# Trials looks drive and METHODS up here: the tests replace drive and add to METHODS here.
from .closed_loops import (Compensation, drive, DURATION, GOAL, GOAL_TOLERANCE, LAG_MODELS,
                           METHODS, PUSH, REST_SPEED, REST_WINDOW, ROBOT_DT)
from .robustness_axes import AXES, Axis, COMBINED
from .robustness_jitter import (foothold_jitter, FREEZE_WINDOW, JITTER_METHODS, JITTER_NOISE,
                                jitter_table)
from .robustness_report import frontier_table, plot_frontier, TARGETS
from .settings import log
from ..robot import Imperfections
from ...online.timing import bisect_bracket

#: The section's names, wherever they live (see the module docstring).
__all__ = ['AXES', 'Axis', 'COMBINED', 'FREEZE_WINDOW', 'JITTER_METHODS', 'JITTER_NOISE',
           'TARGETS', 'Trials', 'foothold_jitter', 'frontier', 'frontier_table',
           'jitter_table', 'measure_robustness', 'plot_frontier', 'sweep_method']


def frontier(passes: Callable[[float], bool], grid: Sequence[float],
             bisections: int) -> dict[str, Any]:
    """Walk ``grid`` (the ideal first) until ``passes`` fails, then bisect.

    Returns:
        ``value``: the largest passing value (None when the ideal already fails);
        ``failure``: the smallest failing value found (None when the whole grid passed:
        the frontier is beyond the range); ``beyond``: whether the whole grid passed.
    """
    good = None
    for value in grid:
        if passes(value):
            good = value
            continue
        if good is None:
            return {'value': None, 'failure': value, 'beyond': False}
        good, bad = bisect_bracket(passes, good, value, bisections)
        return {'value': good, 'failure': bad, 'beyond': False}
    return {'value': good, 'failure': None, 'beyond': True}


class Trials:
    """The walks of one method, each run once, their outcomes kept for the report.

    The ideal walk is shared by every axis.
    """

    def __init__(self, method: str, seeds: Sequence[int], duration: float = DURATION) -> None:
        self.factory = METHODS[method]
        self.lag_model = method in LAG_MODELS
        self.seeds = tuple(seeds)
        self.duration = duration
        self.cache: dict[tuple, Any] = {}
        self.log: list[dict[str, Any]] = []

    def outcome(self, imperfections: Imperfections, compensate: bool,
                pushes: tuple = (PUSH,), compensate_lag: bool = False) -> Any:
        """The walk with this robot (compensating its delay, its lag or not), run once.

        A lag is compensated only by a method that models one (the others' walk is the one
        not compensating it).
        """
        told = Compensation(bool(compensate and imperfections.delay > 0.0),
                            imperfections.lag if compensate_lag and self.lag_model else 0.0)
        if not (imperfections.position_noise or imperfections.velocity_noise):
            imperfections = replace(imperfections, seed=0)     # the seed does nothing
        key = (imperfections, told, pushes)
        if key not in self.cache:
            method = self.factory(imperfections.delay, told)
            self.cache[key] = drive(method, imperfections, self.duration, pushes)
        return self.cache[key]

    def passes(self, axis: Axis) -> Callable[[float], bool]:
        """The test of ``axis``: every seed's walk at a value succeeds (one without noise)."""
        def passes(value: float) -> bool:
            for seed in self.seeds if axis.seeded and value > 0.0 else self.seeds[:1]:
                result = self.outcome(axis.imperfections(value, seed), axis.compensate,
                                      axis.pushes(value), axis.compensate_lag)
                self.log.append({'axis': axis.key, 'value': value, 'seed': seed,
                                 'success': result.success, 'failure': result.failure})
                if not result.success:
                    return False
            return True
        return passes

    def why(self, axis: Axis, value: float | None) -> str:
        """Why the walk at ``value`` of ``axis`` failed (its first failing seed)."""
        for entry in self.log:
            if entry['axis'] == axis.key and entry['value'] == value and not entry['success']:
                return entry['failure']
        return ''


def sweep_method(method: str, quick: bool, axes: Sequence[Axis] = AXES) -> dict[str, Any]:
    """Every axis' frontier for one method (its error when its package is missing)."""
    seeds = (1,) if quick else (1, 2, 3)
    trials = Trials(method, seeds)
    out: dict[str, Any] = {}
    begin = time.process_time()
    for axis in axes:
        log(f'robustness: {method}, {axis.label}')
        try:
            found = frontier(trials.passes(axis), axis.quick if quick else axis.full,
                             0 if quick else 2)
        except ImportError as exc:
            return {'error': str(exc)}
        found['why'] = trials.why(axis, found['failure'])
        out[axis.key] = found
    out['walks'] = len(trials.cache)
    out['cpu_s'] = time.process_time() - begin
    out['trials'] = trials.log
    return out


def measure_robustness(quick: bool, methods: Sequence[str] | None = None) -> dict[str, Any]:
    """The robustness section: every method's frontier on every axis, same run.

    By default every method of :data:`METHODS` (``--quick``: but bipedplan without its
    estimator), then :func:`foothold_jitter`.
    """
    if methods is None:
        methods = tuple(m for m in METHODS if not (quick and m == 'bipedplan (no estimator)'))
    begin = time.monotonic()
    res: dict[str, Any] = {
        'scenario': f'goal {GOAL[0]:g} m ahead, push ({PUSH[1][0]:g}, {PUSH[1][1]:g}) m/s at '
                    f'{PUSH[0]:g} s, robot at {1 / ROBOT_DT:g} Hz, {DURATION:g} s; success: '
                    f'never diverged, the last {REST_WINDOW:g} s within '
                    f'{1e2 * GOAL_TOLERANCE:g} cm of the goal and slower than '
                    f'{REST_SPEED:g} m/s',
        'search': ('grid of 3 points per axis, no bisection, 1 seed' if quick else
                   'grid of 9-11 points per axis from the ideal outwards, then 2 bisections '
                   'at the first failure; noise: seeds 1, 2, 3 must all succeed'),
        'methods': {}}
    for method in methods:
        res['methods'][method] = sweep_method(method, quick)
    res['jitter'] = foothold_jitter(quick)
    res['wall_s'] = time.monotonic() - begin
    return res
