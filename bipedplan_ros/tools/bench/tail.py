# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The tail section: CPU time per control cycle on realistic closed loops (issue 14).

Each method drives the :class:`~..robot.LipRobot` of :mod:`.closed_loops` at 500 Hz to the
goal 2 m ahead for 8 s, in six loops (:data:`SCENARIOS`): the ideal robot; seeded state
noise 2 mm / 2 cm/s; ω 5 % above the planner's; noise + ω 5 % + a 10 ms delay (compensated:
``control_delay`` 10 ms, the baselines predicting over it) + the push of the robustness
walk; a stuck robot (its measured state held still at the start while the goal is set);
and noise + a robot whose ZMP follows its reference through a 20 ms first-order lag
(bipedplan told it: ``zmp_lag`` 20 ms; the baselines have no model of a lag). The figure
is ``time.process_time_ns`` around each cycle's work, reduced to p50, p90, p99 and max
(with when the max came, and the garbage collector's pauses of 1 ms or more
in the loop: each loop starts after a ``gc.collect()``, the collector then runs as it
would in the node). The first cycle, the first command after the goal is set, is reported
apart ("first cycle"): there bipedplan's walk begins, which ``planner_node`` does in the
goal's callback (``set_goal`` and a replan from the latest state), not in a state's cycle;
the baselines' first solve starts cold:

- bipedplan: ``Planner.replan`` + ``Plan.evaluate`` at the node's references (every
  0.04 s from the state to 0.5 s past the plan's last ZMP change); after each cycle, as
  ``planner_node`` does once the references are out, ``Planner.prepare`` builds the horizon
  of a touchdown coming before the next state (timed apart: the summary's "prepared"). With
  the estimator of the robustness benchmark (:data:`~.closed_loops.ROBUST`: ``state_filter_time``
  0.03 s, ``omega_estimation_time`` 1 s), as the README sets it for a robot that is not the
  ideal LIP, in every loop (one configuration: a robot does not know which loop it is in);
  the targets are judged on it. ``bipedplan (no estimator)``, its defaults, beside it: under
  state noise its footholds follow the noise and its walks end off the goal;
- the LIPM MPC (quadprog, updated in place; x and y) and preview control: their command
  from the measured state (the MPC's figure is qpmpc's update plus the solve, as in
  measure 1);
- placo: open loop (its replans start from its own trajectory, never from a measured
  state, so the robot's imperfections cannot change its cost; measured once, on its own
  walk): per cycle the trajectory's CoM and ZMP now, and ``replan_supports`` + ``replan``
  every 0.1 s.

Every method first runs 1.5 s of every loop, not counted: its caches (and numba's kernels,
loaded from disk at their first call) warm up. Then each loop runs :data:`REPEATS` times (the
loops are seeded: the same states, the same cycles), the methods taking turns run by run (so
that each method's figures come from the same stretches of time), and each cycle's figure is
its smallest over the runs. On this virtual machine a process's CPU clock also counts the host's
preemptions: a run of the 16 us preview servo has a 4 ms cycle in nearly every loop, at a
different cycle each run. The largest cycle of any single run is reported too ("max of one
run").
"""

from __future__ import annotations

import gc
import math
import time
from typing import Any

import numpy as np

from .closed_loops import (BipedplanMethod, drive, MpcMethod, PreviewMethod, PUSH, ROBOT_DT,
                           ROBUST)
from .settings import (COM_HEIGHT, HORIZON_STEPS, log, MAX_STEP, PREVIEW, STEP_DURATION,
                       STEP_LENGTH, STEP_WIDTH)
from ..robot import Imperfections

TAIL_DURATION = 8.0       # [s] per loop: the walk (6.25 s) and standing on the goal
NOISE = {'position_noise': 0.002, 'velocity_noise': 0.02, 'seed': 1}
REPEATS = 3               # runs of each loop; per cycle, the smallest CPU time

NO_ESTIMATOR = 'bipedplan (no estimator)'
#: The methods timed in every loop (:func:`_method`)
METHODS = ('bipedplan', NO_ESTIMATOR, 'LIPM MPC', 'preview control')

#: (label, robot, pushes, stuck): the robot's delay and lag are told to the methods that model them
SCENARIOS = (
    ('ideal', Imperfections(), (), False),
    ('noise 2 mm / 2 cm/s', Imperfections(**NOISE), (), False),
    ('ω 5 % off', Imperfections(omega_ratio=1.05), (), False),
    ('noise + ω 5 % + 10 ms delay + push', Imperfections(omega_ratio=1.05, delay=0.01,
                                                         **NOISE), (PUSH,), False),
    ('stuck (state held, goal set)', Imperfections(), (), True),
    ('noise + ZMP lag 20 ms', Imperfections(lag=0.02, **NOISE), (), False),
)


def distribution(samples_ns: list[int]) -> dict[str, float]:
    """p50, p90, p99, max [ms] and the count of CPU times given in ns."""
    arr = np.asarray(samples_ns, dtype=float) / 1e6
    if arr.size == 0:
        return {'n': 0}
    p50, p90, p99 = np.percentile(arr, (50, 90, 99))
    return {'p50_ms': float(p50), 'p90_ms': float(p90), 'p99_ms': float(p99),
            'max_ms': float(arr.max()), 'n': int(arr.size)}


def _method(name: str, robot: Imperfections) -> Any:
    """A fresh method for ``robot``, compensating its delay.

    bipedplan: ``control_delay``, and ``zmp_lag`` its ZMP lag; the baselines predict over the
    delay and have no model of a lag.
    """
    if name in ('bipedplan', NO_ESTIMATOR):
        return BipedplanMethod(robot.delay, references=True, prepare=True, zmp_lag=robot.lag,
                               **(ROBUST if name == 'bipedplan' else {}))
    if name == 'preview control':
        return PreviewMethod(robot.delay, compensate=True)
    return MpcMethod(robot.delay, compensate=True)


class GcPauses:
    """The garbage collector's pauses of 1 ms or more while it is entered (gc.callbacks).

    A full (generation 2) collection walks every object of the process, numba's and the
    planner's included: in a process this size it is the largest single pause there is.
    """

    def __init__(self) -> None:
        self.pauses: list[tuple[int, float]] = []     # (generation, [ms])
        self._begin = 0

    def _record(self, phase: str, info: dict[str, Any]) -> None:
        if phase == 'start':
            self._begin = time.process_time_ns()
            return
        pause = (time.process_time_ns() - self._begin) / 1e6
        if pause >= 1.0:
            self.pauses.append((int(info['generation']), pause))

    def __enter__(self) -> GcPauses:
        gc.collect()                    # the same start for every loop
        gc.callbacks.append(self._record)
        return self

    def __exit__(self, *exc: object) -> None:
        gc.callbacks.remove(self._record)

    def describe(self) -> str:
        """E.g. ``gen 2: 1 (80.3 ms)``, or ``none``."""
        out = []
        for generation in (0, 1, 2):
            times = [p for g, p in self.pauses if g == generation]
            if times:
                out.append(f'gen {generation}: {len(times)} (max {max(times):.1f} ms)')
        return ', '.join(out) or 'none'


def smallest(runs: list[list[int]]) -> list[int]:
    """Per cycle, the smallest of the runs' figures (the first run's when their lengths differ)."""
    if len(runs) < 2 or any(len(r) != len(runs[0]) for r in runs):
        return list(runs[0]) if runs else []
    return np.minimum.reduce([np.asarray(r, dtype=np.int64) for r in runs]).tolist()


def run_loop(name: str, scenario: tuple, duration: float, pauses: GcPauses) -> Any:
    """One run of one method in one loop (the outcome of :func:`.closed_loops.drive`).

    Its GC pauses are added to ``pauses``.
    """
    _, robot, pushes, stuck = scenario
    with GcPauses() as run_pauses:
        outcome = drive(_method(name, robot), robot, duration, pushes, stuck=stuck,
                        timed=True)
    pauses.pauses += run_pauses.pauses
    return outcome


def time_loop(name: str, scenario: tuple, duration: float = TAIL_DURATION,
              repeats: int = 1) -> dict[str, Any]:
    """One method's cycle times in one loop, how its walk ended and its GC pauses.

    ``repeats`` runs of the same loop, per cycle the smallest (:func:`loop_row`).
    """
    pauses = GcPauses()
    runs = [run_loop(name, scenario, duration, pauses) for _ in range(repeats)]
    return loop_row(runs, pauses, scenario, duration)


def loop_row(runs: list, pauses: GcPauses, scenario: tuple,
             duration: float = TAIL_DURATION) -> dict[str, Any]:
    """The figures of one method's ``runs`` of one loop: per cycle the smallest.

    (:func:`smallest`; the walk's end as the first run's.)
    """
    stuck = scenario[3]
    outcome = runs[0]
    cycles = smallest([o.cycle_ns for o in runs])
    # The first command after the goal is set (bipedplan: the walk begins; the baselines: the
    # first solve) apart: planner_node makes it in the goal's callback, from the latest state,
    # not in a state's cycle.
    row = distribution(cycles[1:])
    row['runs'] = len(runs) if all(len(o.cycle_ns) == len(cycles) for o in runs) else 1
    row['max_one_run_ms'] = max((max(o.cycle_ns[1:]) for o in runs if len(o.cycle_ns) > 1),
                                default=0) / 1e6
    if cycles:
        row['first_ms'] = cycles[0] / 1e6
    idle_ns = smallest([o.idle_ns for o in runs])
    if idle_ns:
        idle = distribution(idle_ns)
        row['idle_p99_ms'], row['idle_max_ms'] = idle['p99_ms'], idle['max_ms']
    row['gc'] = pauses.describe()
    if cycles:
        row['max_at_s'] = float(1 + np.argmax(cycles[1:])) * ROBOT_DT
    if stuck or duration < TAIL_DURATION:
        row['walk'] = 'stuck' if stuck else f'not judged ({duration:g} s loop)'
    else:
        row['walk'] = 'at rest on the goal' if outcome.success else outcome.failure
    if outcome.diverged:
        row['walk'] += f' (timed {row["n"]} cycles)'
    return row


def time_placo(duration: float = TAIL_DURATION) -> dict[str, Any]:
    """Time placo open loop at 500 Hz: sampled every cycle, replanned every 0.1 s."""
    from .baselines.placo_wpg import PlacoWalk

    walk = PlacoWalk(STEP_DURATION, COM_HEIGHT, STEP_LENGTH, STEP_WIDTH, HORIZON_STEPS, 10,
                     PREVIEW, MAX_STEP)
    walk.plan()
    clock = time.process_time_ns
    samples: list[int] = []
    t, last, due = 0.6, 0.0, 0.6
    for _ in range(int(round(duration / ROBOT_DT))):
        if t > walk.trajectory.t_end - 1.0:     # its walk ends: the next one (not timed)
            walk.plan()
            t, last, due = 0.6, 0.0, 0.6
        begin = clock()
        if t >= due - 1e-9:
            due += 0.1
            if walk.can_replan(t):
                walk.replan(t, last)
                last = t
        walk.trajectory.get_p_world_CoM(t)
        walk.trajectory.get_p_world_ZMP(t, walk.omega)
        samples.append(clock() - begin)
        t += ROBOT_DT
    row = distribution(samples)
    row['walk'] = 'open loop, its own walk'
    row['max_at_s'] = float(np.argmax(samples)) * ROBOT_DT
    return row


def measure_tail(quick: bool) -> dict[str, Any]:
    """Every method in every loop, same run: the ``tail`` section."""
    begin = time.monotonic()
    duration = 3.0 if quick else TAIL_DURATION
    res: dict[str, Any] = {'duration_s': duration, 'rate_hz': 1.0 / ROBOT_DT, 'loops': {},
                           'repeats': REPEATS}
    names = METHODS if not quick else tuple(m for m in METHODS if m != NO_ESTIMATOR)
    log('tail: warm-up (every method in every loop for 1.5 s, not counted)')
    for name in names:
        for scenario in SCENARIOS:
            try:
                time_loop(name, scenario, 1.5)
            except ImportError:
                break
    for scenario in SCENARIOS:
        # (The methods take turns, run by run: each method's smallest figures come from the same
        # stretches of time, whatever this machine's speed does between them.)
        log(f'tail: {scenario[0]}: {", ".join(names)}, {REPEATS} runs in turn')
        runs: dict[str, list] = {name: [] for name in names}
        pauses = {name: GcPauses() for name in names}
        errors: dict[str, str] = {}
        for _ in range(REPEATS):
            for name in names:
                if name in errors:
                    continue
                try:
                    runs[name].append(run_loop(name, scenario, duration, pauses[name]))
                except ImportError as exc:
                    errors[name] = str(exc)
        res['loops'][scenario[0]] = {
            name: ({'error': errors[name]} if name in errors
                   else loop_row(runs[name], pauses[name], scenario, duration))
            for name in names}
    log('tail: placo (open loop)')
    try:
        res['placo'] = time_placo(duration)
    except Exception as exc:       # a missing package, or placo refusing a replan
        res['placo'] = {'error': f'{type(exc).__name__}: {exc}'[:80]}
    res['wall_s'] = time.monotonic() - begin
    return res


def _cells(row: dict[str, Any]) -> str:
    if 'error' in row:
        return 'not measured | | | | | | | | ' + row['error'][:50]
    first = f'{row["first_ms"]:.2f}' if 'first_ms' in row else '-'
    return (f'{row["p50_ms"]:.3f} | {row["p90_ms"]:.3f} | {row["p99_ms"]:.3f} | '
            f'{row["max_ms"]:.2f} | {row.get("max_at_s", math.nan):.2f} | '
            f'{first} | {row.get("gc", "")} | {row["n"]} | {row["walk"]}')


def tail_table(res: dict[str, Any]) -> str:
    """Markdown: per loop, each method's p50, p90, p99, max [ms] side by side."""
    lines = ['| loop | method | p50 [ms] | p90 | p99 | max | max at [s] | first cycle | '
             'GC pauses >= 1 ms | cycles | how the walk ended |',
             '|---|---|---|---|---|---|---|---|---|---|---|']
    for loop, rows in res['loops'].items():
        for name, row in rows.items():
            lines.append(f'| {loop} | {name} | {_cells(row)} |')
    if 'placo' in res:
        lines.append(f'| any (open loop) | placo | {_cells(res["placo"])} |')
    return '\n'.join(lines)


def tail_summary(res: dict[str, Any]) -> list[str]:
    """Issue 14's in-process targets, met or not, per loop."""
    lines = []
    for loop, rows in res['loops'].items():
        ours, mpc = rows.get('bipedplan', {}), rows.get('LIPM MPC', {})
        if 'p99_ms' not in ours:
            continue
        checks = [f'p99 {ours["p99_ms"]:.3f} ms (<= 0.1: '
                  f'{"met" if ours["p99_ms"] <= 0.1 else "MISSED"})',
                  f'max {ours["max_ms"]:.2f} ms (<= 0.5: '
                  f'{"met" if ours["max_ms"] <= 0.5 else "MISSED"}'
                  + (f'; of one run {ours["max_one_run_ms"]:.2f}'
                     if ours.get('runs', 1) > 1 else '') + ')']
        if 'p50_ms' in mpc:
            ratio = mpc['p50_ms'] / ours['p99_ms']
            checks.append(f'MPC p50 / bipedplan p99 = {ratio:.1f}x (>= 3: '
                          f'{"met" if ratio >= 3 else "MISSED"})')
        if 'first_ms' in ours:
            checks.append('the first replan after the goal (the walk begins: planner_node makes '
                          f"it in the goal's callback) apart: {ours['first_ms']:.2f} ms")
        if 'idle_max_ms' in ours:
            checks.append(f'after each cycle, the next touchdown prepared as planner_node does: '
                          f'p99 {ours["idle_p99_ms"]:.3f} ms, max {ours["idle_max_ms"]:.2f} ms')
        plain = rows.get(NO_ESTIMATOR, {})
        if 'p99_ms' in plain:
            checks.append(f'without the estimator p50 / p99 / max {plain["p50_ms"]:.3f} / '
                          f'{plain["p99_ms"]:.3f} / {plain["max_ms"]:.2f} ms, {plain["walk"]}')
        lines.append(f'tail, {loop}: bipedplan ' + ', '.join(checks))
    return lines
