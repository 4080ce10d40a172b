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
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import time
from typing import Any, Callable, Sequence

import numpy as np

from .closed_loops import (BipedplanMethod, Compensation, drive, DURATION, GOAL,
                           GOAL_TOLERANCE, LAG_MODELS, METHODS, PUSH, REST_SPEED, REST_WINDOW,
                           ROBOT_DT, ROBUST)
from .settings import log
from ..robot import Imperfections
from ...online.timing import bisect_bracket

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
    compensate_lag: bool = False  # lag compensated (zmp_lag = the true lag; bipedplan)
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
    Axis('lag', 'first-order lag, not compensated', 'lag', _grid(0.0, 0.1, 11),
         _grid(0.0, 0.1, 3), target='50 ms'),
    Axis('lag_compensated', 'first-order lag, compensated (zmp_lag)', 'lag',
         _grid(0.0, 0.1, 11), _grid(0.0, 0.1, 3), compensate_lag=True, target='50 ms'),
    Axis('noise', 'state noise (σ, 10× in m/s)', 'noise', _grid(0.0, 0.005, 11),
         _grid(0.0, 0.005, 3), target='5 mm'),
    Axis('combined', 'all together, not compensated', 'combined', _grid(0.0, 1.0, 11),
         _grid(0.0, 1.0, 3)),
    Axis('combined_compensated', 'all together, compensated', 'combined', _grid(0.0, 1.0, 11),
         _grid(0.0, 1.0, 3), compensate=True, compensate_lag=True),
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


JITTER_NOISE = (0.0, 0.002, 0.005)   # [m] state noise sigma of the jitter walks (10x in m/s)
FREEZE_WINDOW = 0.1                  # [s] the final window before a touchdown reported alone
#: The bipedplan configurations whose footholds :func:`foothold_jitter` follows.
JITTER_METHODS = {'bipedplan': ROBUST, 'bipedplan (no estimator)': {}}


class _NextFoothold:
    """A bipedplan method that records the next foothold of every plan.

    ``(t, x, y, touchdown)`` per state, None when no step is planned.
    """

    def __init__(self, method: BipedplanMethod) -> None:
        self.method = method
        self.seen: list[tuple[float, float, float, float] | None] = []

    def start(self, t: float, position: np.ndarray, velocity: np.ndarray) -> None:
        self.method.start(t, position, velocity)

    def command(self, t: float, position: np.ndarray, velocity: np.ndarray) -> Any:
        plan = self.method.command(t, position, velocity)
        xy, _, touchdowns = plan.footstep_arrays()
        self.seen.append((t, float(xy[0, 0]), float(xy[0, 1]), float(touchdowns[0]))
                         if len(xy) else None)
        return plan


def _jitter_figures(seen: list) -> tuple[list[float], list[float], list[float]]:
    """Per-state moves [m], their speeds [m/s] and each step's motion in its final window [m].

    A move is between consecutive states planning the same step: its touchdown still ahead,
    moved earlier by less than 0.25 s (timing adaptation) and never later (a walk re-planned
    from standing at every state moves its first touchdown with the time: no step yet). The
    final window's motion is the largest distance of the foothold from where it was
    FREEZE_WINDOW before the touchdown.
    """
    moves, speeds, late = [], [], []
    anchor = None                 # (touchdown, x, y) at the start of the step's final window
    worst = 0.0
    for before, after in zip(seen[:-1], seen[1:]):
        same = (before is not None and after is not None and after[0] < before[3]
                and before[3] - 0.25 < after[3] <= before[3] + 1e-9)
        if not same:
            if anchor is not None:
                late.append(worst)
            anchor, worst = None, 0.0
            continue
        t0, x0, y0, _ = before
        t1, x1, y1, td1 = after
        move = float(np.hypot(x1 - x0, y1 - y0))
        moves.append(move)
        speeds.append(move / (t1 - t0))
        if td1 - t1 <= FREEZE_WINDOW:
            if anchor is None:
                anchor = (x0, y0)
            worst = max(worst, float(np.hypot(x1 - anchor[0], y1 - anchor[1])))
    if anchor is not None:
        late.append(worst)
    return moves, speeds, late


def foothold_jitter(quick: bool) -> dict[str, Any]:
    """How the next foothold bipedplan publishes moves between states under state noise.

    The walk of the section without its push (what moves the footholds is the noise), for
    each configuration of :data:`JITTER_METHODS` and each σ of :data:`JITTER_NOISE` (seeds 1,
    2, 3; ``--quick``: 1): the RMS, 99th percentile and largest move between consecutive
    states [mm], the largest speed a swing foot would need to follow it [m/s], and the
    largest motion in a step's final FREEZE_WINDOW before touchdown [mm].
    """
    seeds = (1,) if quick else (1, 2, 3)
    out: dict[str, Any] = {}
    for label, params in JITTER_METHODS.items():
        rows = []
        for noise in JITTER_NOISE:
            moves: list[float] = []
            speeds: list[float] = []
            late: list[float] = []
            ended = []
            for seed in seeds if noise else seeds[:1]:
                recorder = _NextFoothold(BipedplanMethod(**params))
                imp = Imperfections(position_noise=noise, velocity_noise=10.0 * noise,
                                    seed=seed)
                ended.append(drive(recorder, imp, DURATION, ()).success)
                m, v, w = _jitter_figures(recorder.seen)
                moves += m
                speeds += v
                late += w
            a = np.array(moves) if moves else np.zeros(1)
            rows.append({'noise': noise, 'rms_mm': 1e3 * float(np.sqrt(np.mean(a ** 2))),
                         'p99_mm': 1e3 * float(np.percentile(a, 99)),
                         'max_mm': 1e3 * float(a.max()),
                         'max_speed': float(max(speeds, default=0.0)),
                         'final_window_mm': 1e3 * float(max(late, default=0.0)),
                         'walks_at_rest': f'{sum(ended)}/{len(ended)}'})
        out[label] = rows
    return out


def jitter_table(jitter: dict[str, Any]) -> str:
    """Markdown: the next foothold's motion per configuration and noise."""
    lines = ['| bipedplan | noise σ | per-state move RMS / p99 / max [mm] | swing speed to '
             f'follow [m/s] | motion in the last {1e3 * FREEZE_WINDOW:g} ms [mm] | at rest |',
             '|---|---|---|---|---|---|']
    for label, rows in jitter.items():
        for r in rows:
            lines.append(f"| {label} | {1e3 * r['noise']:g} mm | {r['rms_mm']:.2f} / "
                         f"{r['p99_mm']:.2f} / {r['max_mm']:.1f} | {r['max_speed']:.2f} | "
                         f"{r['final_window_mm']:.1f} | {r['walks_at_rest']} |")
    return '\n'.join(lines)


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
    if res.get('jitter'):
        lines += ['', 'Next foothold under state noise (the walk without its push):', '',
                  jitter_table(res['jitter'])]
    return '\n'.join(lines)


#: Issue 13's targets per axis, in the axis' own values (drawn in the figure).
TARGETS = {'omega_high': 1.15, 'omega_low': 0.85, 'delay': 0.02, 'delay_compensated': 0.06,
           'lag': 0.05, 'lag_compensated': 0.05, 'noise': 0.005}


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
    rows = -(-len(AXES) // 3)
    fig, panels = plt.subplots(rows, 3, figsize=(14, 2.9 * rows))
    for panel in panels.ravel()[len(AXES):]:
        panel.set_visible(False)
    for panel, axis in zip(panels.ravel(), AXES):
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
