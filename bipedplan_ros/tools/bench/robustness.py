# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The robustness section: how far each imperfection of the robot may go (issue 13, item 4).

The walk of :mod:`.closed_loops` (goal 2 m ahead, a push of (0.1, 0.05) m/s at 1.3 s, the
robot at 500 Hz) is repeated along each axis alone — ω ratio above and below 1, pure ZMP
delay (with and without compensation: ``control_delay`` set to the true delay for
bipedplan, the state predicted under the ZMP in flight for the baselines), first-order
ZMP lag, state noise (σ in mm with 10× that in m/s, several seeds) — along all of them
together (:data:`COMBINED`), and with the push itself scaled up on the ideal robot, for
bipedplan, preview control and the LIPM MPC.

The frontier of an axis (:func:`frontier`) is found by a **grid, then bisection**: the
grid is walked from the ideal robot outwards until its first failure, then the interval
between the last pass and that failure is bisected; the value reported is the largest at
which the walk (every seed of it) succeeded, every grid point before it passing. A walk
succeeds when it never diverges and, over its last 0.5 s, the CoM stays within 3 cm of the
goal and slower than 0.05 m/s.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import time
from typing import Any, Callable, Sequence

import numpy as np

from .closed_loops import (drive, DURATION, GOAL, GOAL_TOLERANCE, METHODS, PUSH, REST_SPEED,
                           REST_WINDOW, ROBOT_DT)
from .settings import log
from ..robot import Imperfections

#: The combined axis at s = 1: every single axis at the end of its range.
COMBINED = {'omega_ratio': 0.2, 'delay': 0.1, 'lag': 0.1, 'noise': 0.005}


@dataclass(frozen=True)
class Axis:
    """One direction of the sweep: a grid from the ideal robot (first value) outwards."""

    key: str
    label: str
    kind: str                    # omega, delay, lag, noise, combined or push
    full: tuple[float, ...]      # grid of the full run
    quick: tuple[float, ...]     # grid of --quick
    compensate: bool = False     # delay compensated (control_delay = the true delay)
    target: str = ''             # issue 13's target for bipedplan

    def imperfections(self, value: float, seed: int) -> Imperfections:
        """The robot at ``value`` of this axis (delays on the robot's period)."""
        def on_period(delay: float) -> float:
            return round(delay / ROBOT_DT) * ROBOT_DT

        if self.kind == 'omega':
            return Imperfections(omega_ratio=value)
        if self.kind == 'push':
            return Imperfections()
        if self.kind == 'delay':
            return Imperfections(delay=on_period(value))
        if self.kind == 'lag':
            return Imperfections(lag=value)
        if self.kind == 'noise':
            return Imperfections(position_noise=value, velocity_noise=10.0 * value, seed=seed)
        c = COMBINED
        return Imperfections(omega_ratio=1.0 + c['omega_ratio'] * value,
                             delay=on_period(c['delay'] * value), lag=c['lag'] * value,
                             position_noise=c['noise'] * value,
                             velocity_noise=10.0 * c['noise'] * value, seed=seed)

    def pushes(self, value: float) -> tuple:
        """The walk's push; on the push axis (dv_x, dv_x / 2) with dv_x = ``value``."""
        if self.kind == 'push':
            return ((PUSH[0], (value, 0.5 * value)),)
        return (PUSH,)

    @property
    def seeded(self) -> bool:
        """Whether the robot's noise (and so the seed) matters on this axis."""
        return self.kind in ('noise', 'combined')

    def show(self, value: float | None) -> str:
        """``value`` in this axis' unit."""
        if value is None:
            return 'n/a'
        if self.kind == 'omega':
            return f'{value:.3f}'
        if self.kind in ('delay', 'lag'):
            return f'{1e3 * value:.0f} ms'
        if self.kind == 'noise':
            return f'{1e3 * value:.2f} mm'
        if self.kind == 'push':
            return f'{value:.2f} m/s'
        return f's = {value:.2f}'


def _grid(start: float, stop: float, count: int) -> tuple[float, ...]:
    return tuple(float(v) for v in np.linspace(start, stop, count))


AXES = (
    Axis('omega_high', 'ω ratio above 1', 'omega', _grid(1.0, 1.2, 9), _grid(1.0, 1.2, 3),
         target='1.15'),
    Axis('omega_low', 'ω ratio below 1', 'omega', _grid(1.0, 0.8, 9), _grid(1.0, 0.8, 3),
         target='0.85'),
    Axis('delay', 'pure delay, not compensated', 'delay', _grid(0.0, 0.1, 11),
         _grid(0.0, 0.1, 3), target='20 ms'),
    Axis('delay_compensated', 'pure delay, compensated', 'delay', _grid(0.0, 0.1, 11),
         _grid(0.0, 0.1, 3), compensate=True, target='60 ms'),
    Axis('lag', 'first-order lag', 'lag', _grid(0.0, 0.1, 11), _grid(0.0, 0.1, 3),
         target='50 ms'),
    Axis('noise', 'state noise (σ, 10× in m/s)', 'noise', _grid(0.0, 0.005, 11),
         _grid(0.0, 0.005, 3), target='5 mm'),
    Axis('combined', 'all together, not compensated', 'combined', _grid(0.0, 1.0, 11),
         _grid(0.0, 1.0, 3)),
    Axis('combined_compensated', 'all together, compensated', 'combined', _grid(0.0, 1.0, 11),
         _grid(0.0, 1.0, 3), compensate=True),
    Axis('push', 'push at 1.3 s (dv_x, dv_x / 2), ideal robot', 'push', _grid(0.1, 0.8, 8),
         _grid(0.1, 0.7, 3)),
)
"""The axes swept; ``combined`` at s: ω × (1 + 0.2 s), delay 100 s ms, lag 100 s ms, noise
5 s mm (and 50 s mm/s); ``push``: the walk's push scaled (its first value is the walk's)."""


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
        bad = value
        for _ in range(bisections):
            middle = 0.5 * (good + bad)
            if passes(middle):
                good = middle
            else:
                bad = middle
        return {'value': good, 'failure': bad, 'beyond': False}
    return {'value': good, 'failure': None, 'beyond': True}


class Trials:
    """The walks of one method, each run once, their outcomes kept for the report.

    The ideal walk is shared by every axis.
    """

    def __init__(self, method: str, seeds: Sequence[int], duration: float = DURATION) -> None:
        self.factory = METHODS[method]
        self.seeds = tuple(seeds)
        self.duration = duration
        self.cache: dict[tuple, Any] = {}
        self.log: list[dict[str, Any]] = []

    def outcome(self, imperfections: Imperfections, compensate: bool,
                pushes: tuple = (PUSH,)) -> Any:
        """The walk with this robot (compensating its delay or not), run once."""
        compensate = compensate and imperfections.delay > 0.0
        if not (imperfections.position_noise or imperfections.velocity_noise):
            imperfections = replace(imperfections, seed=0)     # the seed does nothing
        key = (imperfections, compensate, pushes)
        if key not in self.cache:
            method = self.factory(imperfections.delay, compensate)
            self.cache[key] = drive(method, imperfections, self.duration, pushes)
        return self.cache[key]

    def passes(self, axis: Axis) -> Callable[[float], bool]:
        """The test of ``axis``: every seed's walk at a value succeeds (one without noise)."""
        def passes(value: float) -> bool:
            for seed in self.seeds if axis.seeded and value > 0.0 else self.seeds[:1]:
                result = self.outcome(axis.imperfections(value, seed), axis.compensate,
                                      axis.pushes(value))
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


def measure_robustness(quick: bool, methods: Sequence[str] = tuple(METHODS)) -> dict[str, Any]:
    """The robustness section: every method's frontier on every axis, same run."""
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
    res['wall_s'] = time.monotonic() - begin
    return res


def _cell(axis: Axis, found: dict[str, Any]) -> str:
    """A table cell: the frontier, and the first failure beyond it."""
    if 'error' in found:
        return 'not measured'
    if found['beyond']:
        return f'≥ {axis.show(found["value"])} (whole range)'
    if found['value'] is None:
        return f'fails at ideal ({found["why"]})'
    return f'{axis.show(found["value"])} (fails at {axis.show(found["failure"])}: ' \
           f'{found["why"]})'


def frontier_table(res: dict[str, Any]) -> str:
    """Markdown: one row per axis, one column per method, and issue 13's target."""
    methods = list(res['methods'])
    lines = ['| axis | ' + ' | '.join(methods) + ' | target (bipedplan) |',
             '|---|' + '---|' * (len(methods) + 1)]
    for axis in AXES:
        cells = []
        for method in methods:
            found = res['methods'][method]
            cells.append(_cell(axis, found.get(axis.key, found)))
        lines.append(f'| {axis.label} | ' + ' | '.join(cells) + f' | {axis.target or "—"} |')
    return '\n'.join(lines)


#: Issue 13's targets per axis, in the axis' own values (drawn in the figure).
TARGETS = {'omega_high': 1.15, 'omega_low': 0.85, 'delay': 0.02, 'delay_compensated': 0.06,
           'lag': 0.05, 'noise': 0.005}


def plot_frontier(res: dict[str, Any], path: str) -> None:
    """Draw the frontier into the PNG file ``path``.

    Per axis a bar per method from the ideal robot to its frontier, its value under the
    method's name (``≥``: the whole range passed; a cross: even the ideal walk failed),
    issue 13's target dashed.
    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    methods = list(res['methods'])
    colours = ('tab:blue', 'tab:orange', 'tab:green', 'tab:red')
    fig, panels = plt.subplots(3, 3, figsize=(13, 8.5))
    for panel, axis in zip(panels.ravel(), AXES, strict=True):
        start, end = axis.full[0], axis.full[-1]
        scale = 1e3 if axis.kind in ('delay', 'lag', 'noise') else 1.0
        labels = list(methods)
        for row, method in enumerate(methods):
            found = res['methods'][method].get(axis.key, {})
            value = found.get('value')
            if value is None:
                panel.plot([start * scale], [row], 'x', color='k', markersize=9)
                labels[row] += '\nfails ideal'
                continue
            colour = colours[row % len(colours)]
            panel.barh(row, (value - start) * scale, left=start * scale, color=colour,
                       height=0.6)
            panel.plot([value * scale], [row], 'o', color=colour)
            labels[row] += ('\n≥ ' if found.get('beyond') else '\n') + axis.show(value)
        if axis.key in TARGETS:
            panel.axvline(TARGETS[axis.key] * scale, color='k', linestyle='--', linewidth=1)
        unit = {'delay': ' [ms]', 'lag': ' [ms]', 'noise': ' [mm]', 'omega': ' ratio',
                'combined': ' s', 'push': ' dv_x [m/s]'}[axis.kind]
        panel.set_title(axis.label, fontsize=9)
        panel.set_xlim(sorted((start * scale, end * scale)))
        panel.set_xlabel(axis.kind + unit, fontsize=8)
        panel.set_yticks(range(len(methods)))
        panel.set_yticklabels(labels, fontsize=7)
        panel.invert_yaxis()
    fig.suptitle('bipedplan bench --robustness: largest imperfection still ending at rest '
                 'on the goal (x: even the ideal walk failed; dashed: issue 13 target)',
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
