# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Measure 1: CPU time per replan of bipedplan and of each baseline, in this process.

Every figure is ``time.process_time_ns`` around one cycle's work (CPU time, so another
process on the machine does not count), reduced to median and p99 by :func:`stats_ms`.
"""

from __future__ import annotations

import math
from pathlib import Path
import time
from typing import Any, Sequence

import numpy as np

from .loop import LipLoop
from .settings import (COM_HEIGHT, CONTROL_DT, EVAL_HORIZON, EVAL_SAMPLES, HORIZON_STEPS, log,
                       MAX_STEP, MPC_PERIOD, MPC_STEPS, OMEGA, planner_params, PREVIEW,
                       STEP_DURATION, STEP_LENGTH, STEP_WIDTH)
from ...core.constants import GRAVITY


def stats_ms(samples_ns: Sequence[int]) -> dict[str, float]:
    """Median, p99 and count of CPU times given in ns, in ms."""
    arr = np.asarray(samples_ns, dtype=float) / 1e6
    if arr.size == 0:
        return {'median_ms': math.nan, 'p99_ms': math.nan, 'n': 0}
    return {'median_ms': float(np.median(arr)), 'p99_ms': float(np.percentile(arr, 99)),
            'n': int(arr.size)}


def time_bipedplan(cycles: int, basis: str = 'cubic') -> dict[str, Any]:
    """Replan + evaluate (2 s, 100 samples) while walking to a far goal, 6-step horizon."""
    from ...online.planner import Planner

    loop = LipLoop(Planner(planner_params(zmp_basis=basis)))
    loop.step()
    loop.planner.set_goal(20.0, 0.0, 0.0)
    offsets = np.linspace(0.0, EVAL_HORIZON, EVAL_SAMPLES)
    samples: list[int] = []
    replans: list[int] = []

    def timed(lp: LipLoop) -> Any:
        start = time.process_time_ns()
        plan = lp.planner.replan(lp.t, lp.pos, lp.vel)
        middle = time.process_time_ns()
        plan.evaluate(lp.t + offsets)
        end = time.process_time_ns()
        samples.append(end - start)
        replans.append(middle - start)
        return plan

    for _ in range(200):            # start walking first
        loop.step()
    for _ in range(cycles):
        loop.step(timed)
    evaluations = [a - b for a, b in zip(samples, replans)]
    return {**stats_ms(samples), 'replan_only': stats_ms(replans),
            'evaluate_only': stats_ms(evaluations),
            'settings': f'{basis} basis, {HORIZON_STEPS}-step horizon, '
                        f'evaluate {EVAL_SAMPLES} samples / {EVAL_HORIZON:g} s, x+y'}


def profile_bipedplan(cycles: int) -> list[dict[str, Any]]:
    """cProfile of the timed loop: the functions with the most own time."""
    import cProfile
    import pstats

    profiler = cProfile.Profile()
    profiler.enable()
    time_bipedplan(cycles)
    profiler.disable()
    stats = pstats.Stats(profiler)
    rows = []
    total = sum(v[2] for v in stats.stats.values())
    for (path, line, name), (_, calls, tottime, cumtime, _) in stats.stats.items():
        rows.append({'function': f'{Path(path).name}:{line}({name})', 'calls': calls,
                     'tottime_s': tottime, 'cumtime_s': cumtime,
                     'share': tottime / total if total else 0.0})
    rows.sort(key=lambda r: -r['tottime_s'])
    return rows[:12]


def time_preview(cycles: int) -> dict[str, Any]:
    """Per-cycle cost of the preview servo (x and y) and the one-off Riccati solve."""
    from .baselines.gait import walk_gait
    from .baselines.preview import PreviewController, preview_gains

    start = time.process_time_ns()
    gains = preview_gains(CONTROL_DT, PREVIEW, COM_HEIGHT, GRAVITY)
    riccati = (time.process_time_ns() - start) / 1e6
    gait = walk_gait(10, STEP_LENGTH, STEP_WIDTH, STEP_DURATION, 1.0, 0.1)
    n_l = gains.g_d.size
    times = CONTROL_DT * np.arange(int(8.0 / CONTROL_DT) + n_l + 1)
    ref, _, _ = gait.support(times)
    ctl = [PreviewController(gains), PreviewController(gains)]
    state = [np.zeros(3), np.zeros(3)]
    samples: list[int] = []
    k = 0
    for _ in range(cycles):
        if k + n_l + 1 >= len(times):
            k = 0
            ctl = [PreviewController(gains), PreviewController(gains)]
            state = [np.zeros(3), np.zeros(3)]
        begin = time.process_time_ns()
        for axis in range(2):
            zmp = float(gains.c @ state[axis])
            u = ctl[axis].jerk(state[axis], zmp, ref[k:k + n_l + 1, axis])
            state[axis] = gains.a @ state[axis] + gains.b * u
        samples.append(time.process_time_ns() - begin)
        k += 1
    return {**stats_ms(samples), 'riccati_ms': riccati,
            'settings': f'preview {PREVIEW:g} s at {CONTROL_DT * 1e3:g} ms ({n_l} taps), '
                        'x+y, gains once'}


def time_mpc(cycles: int, solver_name: str, mode: str) -> dict[str, Any]:
    """One solve (x and y) per 5 ms cycle while walking the 10-step gait.

    The figure is qpmpc's update (or rebuild) plus the qpsolvers call; ``solver_call`` is
    the qpsolvers call alone.
    """
    from .baselines.gait import walk_gait
    from .baselines.lipm_mpc import LipmMpc, advance

    gait = walk_gait(10, STEP_LENGTH, STEP_WIDTH, STEP_DURATION, 1.0, 0.1)
    mpcs = [LipmMpc(gait, axis, OMEGA, MPC_PERIOD, MPC_STEPS, solver_name, mode)
            for axis in range(2)]
    state = [np.zeros(3), np.zeros(3)]
    samples: list[int] = []
    solver: list[int] = []
    t = 0.0
    for _ in range(cycles):
        if t > gait.end_time + 1.0:
            t = 0.0
            state = [np.zeros(3), np.zeros(3)]
        begin = time.process_time_ns()
        jerks = [m.solve(t, s) for m, s in zip(mpcs, state)]
        samples.append(time.process_time_ns() - begin)
        solver.append(sum(m.solver_ns for m in mpcs))
        state = [advance(s, j[0], CONTROL_DT) for s, j in zip(state, jerks)]
        t += CONTROL_DT
    note = ', e re-stacked (qpmpc 3.3.0 fix)' if mode == 'inplace' else ''
    return {**stats_ms(samples), 'solver_call': stats_ms(solver),
            'settings': f'{solver_name}, {mode}{note}, 5 ms + {MPC_STEPS} x {MPC_PERIOD:g} s, '
                        'jerk input, x+y'}


def _time_placo_update(walk: Any, t: float, update_ns: list[int]) -> None:
    """Time placo's DCM update of the step in progress at ``t`` + 20 ms, if single support."""
    dcm = walk.trajectory.get_p_world_DCM(t + 0.02, walk.omega)
    if not walk.trajectory.support_is_both(t + 0.02):
        begin = time.process_time_ns()
        try:
            walk.update_supports(t + 0.02, dcm)
            update_ns.append(time.process_time_ns() - begin)
        except RuntimeError:
            pass


def time_placo(replans: int) -> dict[str, Any]:
    """placo: ``replan_supports`` + ``replan`` every 0.1 s, and ``update_supports``."""
    from .baselines.placo_wpg import PlacoWalk

    walk = PlacoWalk(STEP_DURATION, COM_HEIGHT, STEP_LENGTH, STEP_WIDTH, HORIZON_STEPS,
                     10, PREVIEW, MAX_STEP)
    begin = time.process_time_ns()
    walk.plan()
    first = (time.process_time_ns() - begin) / 1e6
    replan_ns: list[int] = []
    update_ns: list[int] = []
    t, last = 0.6, 0.0
    while len(replan_ns) < replans:
        if t > walk.trajectory.t_end - 1.0 or not walk.can_replan(t):
            t += 0.1
            if t > walk.trajectory.t_end - 1.0:
                walk.plan()
                t, last = 0.6, 0.0
            continue
        begin = time.process_time_ns()
        walk.replan(t, last)
        replan_ns.append(time.process_time_ns() - begin)
        last = t
        _time_placo_update(walk, t, update_ns)
        t += 0.1
    settings = (f'{HORIZON_STEPS} footsteps, {PREVIEW:g} s at '
                f'{walk.parameters.dt() * 1e3:g} ms')
    return {'replan': {**stats_ms(replan_ns), 'settings': 'replan_supports + replan, '
                       + settings},
            'update_supports': {**stats_ms(update_ns), 'settings': 'DCM update of the '
                                'current step only'},
            'first_plan_ms': first}


def _time_baselines(quick: bool, timing: dict[str, Any], res: dict[str, Any]) -> None:
    """Each baseline's row into ``timing`` (a missing package or solver: its error)."""
    log('CPU time: preview control')
    try:
        timing['preview control'] = time_preview(2000 if quick else 20000)
    except ImportError as exc:
        timing['preview control'] = {'error': str(exc)}
    mpc_cycles = 100 if quick else 600
    for solver in ('proxqp', 'quadprog', 'daqp'):
        for mode in ('rebuild', 'inplace'):
            log(f'CPU time: LIPM MPC {solver} {mode}, {mpc_cycles} solves')
            try:
                timing[f'LIPM MPC {solver} {mode}'] = time_mpc(mpc_cycles, solver, mode)
            except Exception as exc:   # a missing solver or package: report it
                timing[f'LIPM MPC {solver} {mode}'] = {'error': f'{type(exc).__name__}: {exc}'}
    log('CPU time: placo')
    try:
        placo = time_placo(10 if quick else 60)
        timing['placo replan'] = placo['replan']
        timing['placo update_supports'] = placo['update_supports']
        res['placo_first_plan_ms'] = placo['first_plan_ms']
    except Exception as exc:
        timing['placo replan'] = {'error': f'{type(exc).__name__}: {exc}'}


def measure_timing(quick: bool, res: dict[str, Any]) -> dict[str, Any]:
    """Measure 1 for every method: the ``timing`` section (placo's first plan into ``res``)."""
    cycles = 300 if quick else 3000
    timing: dict[str, Any] = {}
    log(f'CPU time: bipedplan, {cycles} replans')
    timing['bipedplan'] = time_bipedplan(cycles)
    timing['bipedplan_step'] = time_bipedplan(cycles // 2, 'step')
    _time_baselines(quick, timing, res)
    return timing
