# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``bipedplan bench``: bipedplan against what a humanoid team would use instead, in one run.

Usage::

    bipedplan bench [--quick] [--json OUT] [--node-seconds S] [--memory-minutes M]

Same model everywhere (LIP, z_c = 0.8 m, g = 9.81 m/s^2, step 0.5 s), same footholds,
same horizon. Five measures, printed as one table (progress goes to stderr):

1. CPU time per replan (``time.process_time_ns``, medians and p99) of
   ``Planner.replan`` + ``Plan.evaluate`` (2 s at 100 samples, 6-step horizon) and of each
   baseline's solve: placo's walk pattern generator, a qpmpc LIPM MPC (1.6 s at 0.1 s;
   proxqp / quadprog / daqp; rebuilt per cycle or updated in place) and Kajita's preview
   control (1.6 s at 5 ms), with the ratio to bipedplan; cProfile's hot spots of bipedplan.
2. Largest recoverable forward push (bisection on the impulse) at three phases of a step
   while stepping in place, closed loop on an ideal LIP, next to the analytic bounds.
3. Tracking over a 10-step walk: ZMP deviation from the promised footholds, CoM at rest
   after the walk, and the preview controller's CoM lag.
4. Node latency / throughput at 200/500/1000 Hz through ``test/bench/node_latency.py``
   when it exists (else "not measured").
5. Peak RSS (VmHWM) of ``planner_node`` fed 500 Hz states for some minutes.

The baselines (:mod:`bipedplan_ros.tools.bench.baselines`) need the ``bench`` extra; a missing one is
reported in its row and the rest still runs.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

REPO = Path(__file__).resolve().parents[3]
NODE_LATENCY = REPO / 'test' / 'bench' / 'node_latency.py'
STEP_DURATION = 0.5     # [s]
COM_HEIGHT = 0.8        # [m]
GRAVITY = 9.81          # [m/s^2]
STEP_LENGTH = 0.2       # [m] nominal forward step of the walks
STEP_WIDTH = 0.2        # [m]
MAX_STEP = 0.4          # [m] bipedplan's max_step_length (the push comparison's l_max)
MIN_STEP_DURATION = 0.3  # [s]
HORIZON_STEPS = 6
EVAL_SAMPLES = 100      # samples of the evaluated plan
EVAL_HORIZON = 2.0      # [s]
CONTROL_DT = 0.005      # [s] replanning period of the closed loops
MPC_PERIOD = 0.1        # [s]
MPC_STEPS = 16          # 1.6 s
PREVIEW = 1.6           # [s]
PUSH_PHASES = (0.1, 0.5, 0.9)   # elapsed share of the single support at the push
REST_SPEED = 0.05       # [m/s] "at rest" at the end of a push trial
OMEGA = math.sqrt(GRAVITY / COM_HEIGHT)


def log(message: str) -> None:
    """Progress on stderr."""
    print(f'[bench {time.strftime("%H:%M:%S")}] {message}', file=sys.stderr, flush=True)


def stats_ms(samples_ns: Sequence[int]) -> dict[str, float]:
    """Median, p99 and count of CPU times given in ns, in ms."""
    arr = np.asarray(samples_ns, dtype=float) / 1e6
    if arr.size == 0:
        return {'median_ms': math.nan, 'p99_ms': math.nan, 'n': 0}
    return {'median_ms': float(np.median(arr)), 'p99_ms': float(np.percentile(arr, 99)),
            'n': int(arr.size)}


def _params(**changes: Any):
    from ...online.params import PlannerParams

    base = dict(step_duration=STEP_DURATION, com_height=COM_HEIGHT, gravity=GRAVITY,
                max_step_length=MAX_STEP, min_step_duration=MIN_STEP_DURATION,
                horizon_steps=HORIZON_STEPS, nominal_step_length=STEP_LENGTH,
                nominal_step_width=STEP_WIDTH)
    base.update(changes)
    return PlannerParams(**base)


class LipLoop:
    """bipedplan in closed loop with an ideal LIP robot: replan every ``dt`` from the state.

    Between replans the robot follows the plan exactly (its closed-form CoM), so the only
    disturbances are the pushes applied to :attr:`vel`.
    """

    def __init__(self, planner, dt: float = CONTROL_DT) -> None:
        self.planner = planner
        self.dt = dt
        self.t = 0.0
        self.pos = np.zeros(2)
        self.vel = np.zeros(2)
        self.plan = None
        self._next = np.zeros(1)

    def step(self, timed: Callable[[Any], None] | None = None) -> Any:
        """Replan from the state, advance the robot by ``dt``; return the plan."""
        if timed is None:
            plan = self.planner.replan(self.t, self.pos, self.vel)
        else:
            plan = timed(self)
        self._next[0] = self.t + self.dt
        out = plan.evaluate(self._next.copy())
        self.pos = np.array(out['com'][0])
        self.vel = np.array(out['com_velocity'][0])
        self.t += self.dt
        self.plan = plan
        return plan


# ------------------------------------------------------------------ 1. CPU time
def time_bipedplan(cycles: int, basis: str = 'cubic') -> dict[str, Any]:
    """Replan + evaluate (2 s, 100 samples) while walking to a far goal, 6-step horizon."""
    from ...online.planner import Planner

    loop = LipLoop(Planner(_params(zmp_basis=basis)))
    loop.step()
    loop.planner.set_goal(20.0, 0.0, 0.0)
    offsets = np.linspace(0.0, EVAL_HORIZON, EVAL_SAMPLES)
    samples: list[int] = []
    replans: list[int] = []

    def timed(lp: LipLoop):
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
        dcm = walk.trajectory.get_p_world_DCM(t + 0.02, walk.omega)
        if not walk.trajectory.support_is_both(t + 0.02):
            begin = time.process_time_ns()
            try:
                walk.update_supports(t + 0.02, dcm)
                update_ns.append(time.process_time_ns() - begin)
            except RuntimeError:
                pass
        t += 0.1
    settings = (f'{HORIZON_STEPS} footsteps, {PREVIEW:g} s at '
                f'{walk.parameters.dt() * 1e3:g} ms')
    return {'replan': {**stats_ms(replan_ns), 'settings': 'replan_supports + replan, '
                       + settings},
            'update_supports': {**stats_ms(update_ns), 'settings': 'DCM update of the '
                                'current step only'},
            'first_plan_ms': first}


# ------------------------------------------------------------------ 2. pushes
def push_bounds(phase: float) -> dict[str, float]:
    """Analytic largest forward impulse [m/s] at an elapsed share ``phase`` of the step.

    Point feet stepping in place, step limit l_max, step time T: the capture point offset
    x_u - p may reach :math:`l_{max} e^{-\\omega t_1} / (1 - e^{-\\omega T})`, with t_1 the
    time to the next touchdown (fixed timing, the impulse is :math:`\\omega` times it).
    When every touchdown may come earlier, down to ``min_step_duration`` T_min after the
    previous one (bipedplan's timing adaptation), the bound is
    :math:`l_{max} e^{-\\omega t_1'} / (1 - e^{-\\omega T_{min}})` with
    :math:`t_1' = \\max(T_{min} - \\text{elapsed}, 0)`. A fixed-foothold controller with
    feet of half-length a can hold x_u - p <= a (``ankle``).
    """
    from .baselines.gait import FOOT_LENGTH

    t_1 = (1.0 - phase) * STEP_DURATION
    t_early = max(MIN_STEP_DURATION - phase * STEP_DURATION, 0.0)
    geometric = 1.0 / (1.0 - math.exp(-OMEGA * STEP_DURATION))
    return {'t1_s': t_1,
            'fixed_timing': OMEGA * MAX_STEP * math.exp(-OMEGA * t_1) * geometric,
            'timing_adapted': OMEGA * MAX_STEP * math.exp(-OMEGA * t_early)
            / (1.0 - math.exp(-OMEGA * MIN_STEP_DURATION)),
            'ankle': OMEGA * 0.5 * FOOT_LENGTH}


def bisect(recovers: Callable[[float], bool], high: float, iterations: int) -> float:
    """Largest impulse in [0, high·2^k] that ``recovers`` (monotone), to high/2^iterations."""
    from ...online.planner import bisect_boundary

    low = 0.0
    while recovers(high) and high < 20.0:
        low, high = high, 2.0 * high
    return bisect_boundary(recovers, low, high, iterations)


def bipedplan_push_trials(phase: float, dt: float, settle: float) -> Callable[[float], bool]:
    """A ``recovers(dv)`` closure for bipedplan stepping in place (step basis, point feet).

    Eight steps in place; the push comes in the third step's single support. Recovered:
    the walk (lengthened by the planner as it needs) ends with the CoM at rest within
    ``settle`` [s]; diverged: the capture point 1.5 m from the ZMP.
    """
    from ...online.planner import Planner

    planner = Planner(_params(zmp_basis='step'))
    loop = LipLoop(planner, dt)
    loop.step()
    holds = np.array([[0.0, 0.5 * STEP_WIDTH * (1 if k % 2 == 0 else -1)] for k in range(8)])
    planner.set_footsteps(holds)
    loop.step()
    touchdowns = [f.touchdown_time for f in loop.plan.footsteps]
    t_push = touchdowns[2] + phase * STEP_DURATION
    while loop.t + 1e-9 < t_push:
        loop.step()
    saved = copy.deepcopy(loop)
    now = np.zeros(1)

    def recovers(dv: float) -> bool:
        trial = copy.deepcopy(saved)
        trial.vel = trial.vel + np.array([dv, 0.0])
        end = trial.t + settle
        while trial.t < end:
            plan = trial.step()
            now[0] = trial.t
            zmp = plan.evaluate(now.copy())['zmp'][0]
            if np.linalg.norm(trial.pos + trial.vel / OMEGA - zmp) > 1.5:
                return False
            if not plan.walking and np.linalg.norm(trial.vel) < REST_SPEED:
                return True
        return False

    return recovers


def scan_then_bisect(recovers: Callable[[float], bool], high: float, points: int,
                     iterations: int) -> float:
    """Largest impulse below the first failure of a grid on [0, high], then bisection.

    For controllers whose recovery need not be monotone in the impulse (an integrator
    winding up may settle by luck above a failure), the smallest failure counts.
    """
    from ...online.planner import bisect_boundary

    previous = 0.0
    for k in range(1, points + 1):
        dv = high * k / points
        if not recovers(dv):
            return bisect_boundary(recovers, previous, dv, iterations)
        previous = dv
    return high


def fixed_push_trials(kind: str, dt: float, settle: float) -> Callable[[float], bool]:
    """``recovers(dv)`` for the MPC (quadprog, in place) or preview control, x axis only.

    Stepping in place: every foothold is at x = 0, so the support in x is the foot's
    [-a, a] whatever the phase; the ZMP is clipped into it (the robot cannot push
    outside its feet).
    """
    from .baselines.gait import FOOT_LENGTH, lip_step, walk_gait

    gait = walk_gait(12, 0.0, STEP_WIDTH, STEP_DURATION, 1.0, 0.0)
    half = 0.5 * FOOT_LENGTH
    if kind == 'preview':
        from .baselines.preview import preview_gains, track

        gains = preview_gains(CONTROL_DT, PREVIEW, COM_HEIGHT, GRAVITY)
        n = int(settle / CONTROL_DT) + gains.g_d.size + 1

        def recovers(dv: float) -> bool:
            ref = np.zeros(n)
            out = track(gains, ref, -half * np.ones(n), half * np.ones(n),
                        pushes={0: dv})
            diverged = np.max(np.abs(out['com'])) > 1.0
            return bool(not diverged and abs(out['velocity'][-1]) < REST_SPEED
                        and abs(out['com'][-1]) < half)
        return recovers

    from .baselines.lipm_mpc import LipmMpc, advance

    mpc = LipmMpc(gait, 0, OMEGA, MPC_PERIOD, MPC_STEPS, 'quadprog', 'inplace',
                  control_dt=dt)

    def recovers(dv: float) -> bool:
        state = np.array([0.0, dv, 0.0])
        t = 2.0
        end = t + settle
        while t < end:
            try:
                jerk = mpc.solve(t, state)[0]
            except RuntimeError:
                return False        # no ZMP inside the feet keeps the CoM: infeasible
            nxt = advance(state, jerk, dt)
            zmp = float(np.clip(mpc.zmp_row @ nxt, -half, half))
            pos, vel = lip_step(OMEGA, np.array([state[0]]), np.array([state[1]]),
                                np.array([zmp]), dt)
            state = np.array([pos[0], vel[0], OMEGA ** 2 * (pos[0] - zmp)])
            if abs(state[0]) > 1.0:
                return False
            t += dt
        return bool(abs(state[1]) < REST_SPEED and abs(state[0]) < half)
    return recovers


def measure_pushes(quick: bool) -> dict[str, Any]:
    """Bisection of the largest recoverable forward impulse per method and phase.

    The fixed-foothold baselines see the same support in x at every phase when stepping
    in place (all footholds at x = 0), so they are bisected once and reported per phase.
    """
    dt = CONTROL_DT
    iterations = 5 if quick else 9
    settle = 6.0
    out: dict[str, Any] = {'replan_period_s': dt, 'iterations': iterations,
                           'settle_s': settle, 'phases': []}
    fixed: dict[str, Any] = {}
    ankle = push_bounds(0.5)['ankle']
    for kind in ('mpc', 'preview'):
        log(f'push: {kind} (fixed footholds)')
        try:
            fixed[kind] = scan_then_bisect(fixed_push_trials(kind, dt, settle), 2.0 * ankle,
                                           20, iterations - 3)
        except ImportError as exc:
            fixed[kind] = None
            fixed[f'{kind}_error'] = str(exc)
    for phase in PUSH_PHASES:
        bounds = push_bounds(phase)
        row: dict[str, Any] = {'phase': phase, **bounds, **fixed}
        log(f'push, phase {phase:.1f}: bipedplan (replan every {dt * 1e3:g} ms)')
        recovers = bipedplan_push_trials(phase, dt, settle)
        row['bipedplan'] = bisect(recovers, 1.3 * bounds['timing_adapted'], iterations)
        if not quick:
            # The same at 50 Hz replanning: how much the planner depends on its rate.
            log(f'push, phase {phase:.1f}: bipedplan replanning every 20 ms')
            slow = bipedplan_push_trials(phase, 0.02, settle)
            row['bipedplan_20ms'] = bisect(slow, 1.3 * bounds['timing_adapted'], iterations)
        out['phases'].append(row)
    return out


# ------------------------------------------------------------------ 3. tracking
def bounded_com(zmp: np.ndarray, dt: float) -> np.ndarray:
    """CoM of the bounded LIP solution for a sampled ZMP (held before and after) [m].

    :math:`x_u(t) = \\omega\\int_t^\\infty e^{-\\omega(s-t)}p(s)ds`,
    :math:`x_s(t) = \\omega\\int_{-\\infty}^t e^{-\\omega(t-s)}p(s)ds`, c = (x_u + x_s)/2,
    with p linear between samples (exact recursions).
    """
    n = zmp.shape[0]
    e = math.exp(-OMEGA * dt)
    # Exact weights of a linear segment for the one-sided exponential filters.
    w_near = (1.0 - e) / (OMEGA * dt) - e
    w_far = 1.0 - (1.0 - e) / (OMEGA * dt)
    x_u = np.empty_like(zmp)
    x_s = np.empty_like(zmp)
    x_u[-1] = zmp[-1]
    for k in range(n - 2, -1, -1):
        x_u[k] = e * x_u[k + 1] + w_far * zmp[k] + w_near * zmp[k + 1]
    x_s[0] = zmp[0]
    for k in range(1, n):
        x_s[k] = e * x_s[k - 1] + w_far * zmp[k] + w_near * zmp[k - 1]
    return 0.5 * (x_u + x_s)


def _single_support_deviation(times, zmp, gait) -> float:
    """Largest |ZMP - foothold| [m] in the single supports (after the double support)."""
    worst = 0.0
    for k in range(1, len(gait.touchdowns)):
        begin = gait.touchdowns[k] + gait.double_support
        end = gait.touchdowns[k + 1] if k + 1 < len(gait.touchdowns) else gait.end_time
        mask = (times >= begin + 1e-9) & (times < end - 1e-9)
        if np.any(mask):
            worst = max(worst, float(np.max(np.linalg.norm(zmp[mask] - gait.footholds[k],
                                                           axis=1))))
    return worst


def _lag(times, com, ideal, dt) -> tuple[float, float]:
    """Time shift [s] best aligning ``com`` with ``ideal`` (x axis), and the max gap [m]."""
    best, best_err = 0.0, math.inf
    for shift in range(-40, 41):
        a = com[max(shift, 0):len(com) + min(shift, 0), 0]
        b = ideal[max(-shift, 0):len(ideal) + min(-shift, 0), 0]
        err = float(np.mean((a - b) ** 2))
        if err < best_err:
            best, best_err = shift * dt, err
    return best, float(np.max(np.linalg.norm(com - ideal, axis=1)))


def measure_tracking() -> dict[str, Any]:
    """A 10-step walk (0.2 m steps): each method's ZMP vs the footholds, CoM at the end."""
    from .baselines.gait import Gait
    from ...online.planner import Planner

    out: dict[str, Any] = {}
    log('tracking: bipedplan')
    planner = Planner(_params())
    loop = LipLoop(planner)
    loop.step()
    holds = []
    x = 0.0
    for k in range(10):
        x = x + STEP_LENGTH if k < 9 else x
        holds.append([x, 0.5 * STEP_WIDTH * (1 if k % 2 == 0 else -1)])
    holds = np.array(holds)
    planner.set_footsteps(holds)
    first = loop.step()
    promised = np.array([f.position for f in first.footsteps])
    touchdowns = np.array([f.touchdown_time for f in first.footsteps])
    feet = np.array([[0.0, 0.5 * STEP_WIDTH], [0.0, -0.5 * STEP_WIDTH]])
    window = planner.params.double_support_ratio * STEP_DURATION
    # Stance (right) foot from the weight shift on, then the steps.
    shift = touchdowns[0] - STEP_DURATION
    gait = Gait(np.vstack([feet[1], holds]), np.concatenate([[shift], touchdowns]), feet,
                STEP_DURATION, window)
    promised_gait = Gait(np.vstack([feet[1], promised]), gait.touchdowns, feet, STEP_DURATION,
                         window)
    end = gait.end_time + 2.0
    times, zmp, com, vel = [], [], [], []
    while loop.t < end:
        plan = loop.planner.replan(loop.t, loop.pos, loop.vel)
        now = plan.evaluate(np.array([loop.t, loop.t + CONTROL_DT]))
        times.append(loop.t)
        zmp.append(now['zmp'][0])
        com.append(loop.pos.copy())
        vel.append(loop.vel.copy())
        loop.pos, loop.vel = np.array(now['com'][1]), np.array(now['com_velocity'][1])
        loop.t += CONTROL_DT
    times, zmp, com, vel = map(np.array, (times, zmp, com, vel))
    mid = holds[-2:].mean(axis=0)
    ideal = np.stack([bounded_com(zmp[:, a], CONTROL_DT) for a in range(2)], axis=1)
    out['bipedplan'] = {
        'zmp_deviation_m': _single_support_deviation(times, zmp, gait),
        'zmp_vs_first_plan_m': _single_support_deviation(times, zmp, promised_gait),
        'first_plan_moved_m': float(np.max(np.linalg.norm(promised - holds, axis=1))),
        'final_com_offset_m': float(np.linalg.norm(com[-1] - mid)),
        'final_speed_mps': float(np.linalg.norm(vel[-1])),
        'com_vs_bounded_m': float(np.max(np.linalg.norm(com - ideal, axis=1)[50:-50])),
        'settings': f'cubic basis, {window * 1e3:g} ms transitions, replan every '
                    f'{CONTROL_DT * 1e3:g} ms'}
    # The baselines walk the very footholds and touchdowns bipedplan promised.
    try:
        from .baselines.preview import preview_gains, track

        log('tracking: preview control')
        gains = preview_gains(CONTROL_DT, PREVIEW, COM_HEIGHT, GRAVITY)
        n = len(times) + gains.g_d.size + 1
        ptimes = CONTROL_DT * np.arange(n)
        ref, _, _ = gait.support(ptimes)
        res = [track(gains, ref[:, a], x0=np.array([ref[0, a], 0.0, 0.0])) for a in range(2)]
        pz = np.stack([r['zmp'] for r in res], axis=1)
        pc = np.stack([r['com'] for r in res], axis=1)
        pv = np.stack([r['velocity'] for r in res], axis=1)
        pt = ptimes[:len(pz)]
        ideal_ref = np.stack([bounded_com(ref[:len(pz), a], CONTROL_DT) for a in range(2)],
                             axis=1)
        lag, gap = _lag(pt, pc, ideal_ref, CONTROL_DT)
        out['preview'] = {
            'zmp_deviation_m': _single_support_deviation(pt, pz, gait),
            'final_com_offset_m': float(np.linalg.norm(pc[-1] - mid)),
            'final_speed_mps': float(np.linalg.norm(pv[-1])),
            'com_lag_s': lag, 'com_vs_bounded_m': gap,
            'settings': f'{PREVIEW:g} s preview at {CONTROL_DT * 1e3:g} ms, Qe=1, R=1e-6, '
                        'linear ZMP reference in the double supports'}
    except ImportError as exc:
        out['preview'] = {'error': str(exc)}
    try:
        from .baselines.lipm_mpc import LipmMpc, advance

        log('tracking: LIPM MPC')
        mpcs = [LipmMpc(gait, a, OMEGA, MPC_PERIOD, MPC_STEPS, 'quadprog', 'inplace')
                for a in range(2)]
        state = [np.array([gait.support(np.zeros(1))[0][0, a], 0.0, 0.0]) for a in range(2)]
        mz, mc, mv, out_of = [], [], [], 0.0
        for t in times:
            jerks = [m.solve(t, s) for m, s in zip(mpcs, state)]
            z = np.array([mpcs[a].zmp_row @ state[a] for a in range(2)])
            # Against the bounds the MPC was given (its 1 ms table): at a support switch
            # the float time decides which side of it a sample is.
            bounds = [mpcs[a]._rows(np.array([t]))[0] for a in range(2)]
            out_of = max(out_of, max(max(z[a] - b[0], -b[1] - z[a]) for a, b in
                                     enumerate(bounds)))
            mz.append(z)
            mc.append([s[0] for s in state])
            mv.append([s[1] for s in state])
            state = [advance(s, j[0], CONTROL_DT) for s, j in zip(state, jerks)]
        mz, mc, mv = map(np.array, (mz, mc, mv))
        out['mpc'] = {
            'zmp_deviation_m': _single_support_deviation(times, mz, gait),
            'zmp_outside_support_m': max(out_of, 0.0),
            'final_com_offset_m': float(np.linalg.norm(mc[-1] - mid)),
            'final_speed_mps': float(np.linalg.norm(mv[-1])),
            'settings': f'quadprog in place, {MPC_STEPS} x {MPC_PERIOD:g} s, resolved every '
                        f'{CONTROL_DT * 1e3:g} ms'}
    except ImportError as exc:
        out['mpc'] = {'error': str(exc)}
    try:
        from .baselines.placo_wpg import PlacoWalk

        log('tracking: placo')
        walk = PlacoWalk(STEP_DURATION, COM_HEIGHT, STEP_LENGTH, STEP_WIDTH, 10, 10, PREVIEW,
                         MAX_STEP)
        traj = walk.plan()
        st = np.arange(traj.t_start, traj.t_end, CONTROL_DT)
        sampled = walk.sample(st)
        worst = 0.0
        for t, z in zip(st, sampled['zmp']):
            support = traj.get_support(t)
            # placo's ZMP is piecewise over its dt: it reaches a new foot one dt late.
            if not traj.support_is_both(t) and t >= support.t_start + walk.parameters.dt():
                foot = support.frame()[:2, 3]
                worst = max(worst, float(np.linalg.norm(z - foot)))
        last = traj.get_supports()[-1].frame()[:2, 3]
        vel_end = traj.get_v_world_CoM(traj.t_end - 1e-3)[:2]
        out['placo'] = {
            'zmp_deviation_m': worst,
            'final_com_offset_m': float(np.linalg.norm(sampled['com'][-1] - last)),
            'final_speed_mps': float(np.linalg.norm(vel_end)),
            'settings': f'its own 10 footsteps (0.2 m), {walk.parameters.dt() * 1e3:g} ms, '
                        f'{PREVIEW:g} s planned'}
    except ImportError as exc:
        out['placo'] = {'error': str(exc)}
    return out


# ------------------------------------------------------------------ 4. node latency
def measure_node_latency(seconds: float, rates: Sequence[float]) -> dict[str, Any]:
    """Run ``test/bench/node_latency.py`` (the node issue's benchmark) and parse its rows."""
    if not NODE_LATENCY.exists():
        return {'error': f'{NODE_LATENCY.relative_to(REPO)} not found: not measured'}
    cmd = [sys.executable, str(NODE_LATENCY), '--seconds', f'{seconds:g}', '--rates',
           *[f'{r:g}' for r in rates]]
    log('node latency: ' + ' '.join(cmd[1:]))
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True,
                              timeout=120 + 20 * seconds * len(rates), cwd=REPO)
    except subprocess.TimeoutExpired:
        return {'error': 'node_latency.py timed out: not measured', 'command': cmd}
    rows = []
    for line in proc.stdout.splitlines():
        parts = line.split()
        if len(parts) == 8 and parts[0] in ('planner', 'floor'):
            try:
                rows.append({'node': parts[0], 'rate_hz': float(parts[1]),
                             'states': int(parts[2]),
                             'answered': float(parts[3].rstrip('%')) / 100.0,
                             'p50_ms': float(parts[4]), 'p90_ms': float(parts[5]),
                             'p99_ms': float(parts[6]), 'max_ms': float(parts[7])})
            except ValueError:
                continue
    result: dict[str, Any] = {'command': ' '.join(cmd[1:]), 'rows': rows,
                              'returncode': proc.returncode}
    if not rows:
        result['error'] = ('node_latency.py printed no rows: not measured; stderr tail: '
                           + proc.stderr[-300:])
    return result


# ------------------------------------------------------------------ 5. memory
_PUBLISHER = r'''
import math, sys, time
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile, ReliabilityPolicy
rate, seconds, ns = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
rclpy.init()
node = rclpy.create_node('bench_state_publisher', namespace=ns)
pub = node.create_publisher(Odometry, 'com_state',
                            QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
goal_pub = node.create_publisher(PoseStamped, 'goal_pose', 10)
msg = Odometry()
msg.header.frame_id = 'world'
msg.child_frame_id = 'base_link'
msg.pose.pose.orientation.w = 1.0
msg.pose.pose.position.z = 0.8
goal = PoseStamped()
goal.header.frame_id = 'world'
goal.pose.position.x = 50.0
goal.pose.orientation.w = 1.0
period = 1.0 / rate
start = time.monotonic()
next_t = start
sent = 0
goal_sent = False
while (now := time.monotonic()) - start < seconds:
    if now < next_t:
        time.sleep(min(next_t - now, 0.001))
        continue
    t = now - start
    stamp = node.get_clock().now().to_msg()
    msg.header.stamp = stamp
    # A CoM swaying over the feet and moving on at 0.3 m/s once walking (after 1 s).
    speed = 0.3 if t > 1.0 else 0.0
    msg.pose.pose.position.x = speed * (t - 1.0) if t > 1.0 else 0.0
    msg.pose.pose.position.y = 0.03 * math.sin(2.0 * math.pi * t)
    msg.twist.twist.linear.x = speed
    msg.twist.twist.linear.y = 0.06 * math.pi * math.cos(2.0 * math.pi * t)
    pub.publish(msg)
    sent += 1
    if not goal_sent and t > 0.5:
        goal.header.stamp = stamp
        goal_pub.publish(goal)
        goal_sent = True
    next_t = max(next_t + period, now - period)
print(sent, flush=True)
node.destroy_node()
rclpy.shutdown()
'''


def _status_kb(pid: int) -> dict[str, int]:
    out = {}
    with open(f'/proc/{pid}/status', encoding='ascii') as stream:
        for line in stream:
            key, _, value = line.partition(':')
            if key in ('VmHWM', 'VmRSS'):
                out[key] = int(value.split()[0])
    return out


def measure_memory(minutes: float, rate: float = 500.0) -> dict[str, Any]:
    """Peak RSS of ``planner_node`` fed ``rate`` Hz states for ``minutes``."""
    exe = Path(sys.executable).with_name('planner_node')
    if not exe.exists():
        return {'error': f'{exe} not found: not measured'}
    seconds = 60.0 * minutes
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(1 + (os.getpid() + 7) % 101))
    ns = f'/bench_mem_{os.getpid()}'
    logs = Path(tempfile.mkdtemp(prefix='bipedplan_bench_mem_'))
    node = subprocess.Popen([str(exe), '--ros-args', '--params-file',
                             str(REPO / 'config' / 'planner.yaml'), '-r', f'__ns:={ns}'],
                            stdin=subprocess.DEVNULL, stdout=open(logs / 'node.log', 'wb'),
                            stderr=subprocess.STDOUT, env=env)
    samples = []
    try:
        time.sleep(3.0)
        if node.poll() is not None:
            return {'error': f'planner_node exited ({node.returncode}); log in {logs}'}
        start_kb = _status_kb(node.pid)
        pub = subprocess.Popen([sys.executable, '-c', _PUBLISHER, f'{rate:g}', f'{seconds:g}',
                                ns], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                               stderr=open(logs / 'publisher.log', 'wb'), env=env, text=True)
        begin = time.monotonic()
        while pub.poll() is None:
            time.sleep(min(5.0, max(seconds / 20.0, 0.5)))
            if node.poll() is not None:
                break
            samples.append((time.monotonic() - begin, _status_kb(node.pid)))
        sent = pub.communicate(timeout=30)[0].strip()
        end_kb = _status_kb(node.pid) if node.poll() is None else {}
    finally:
        if node.poll() is None:
            node.send_signal(2)
            try:
                node.wait(10)
            except subprocess.TimeoutExpired:
                node.kill()
    if not end_kb:
        return {'error': f'planner_node died during the run; log in {logs}'}
    half = [s for t, s in samples if t >= seconds / 2.0]
    return {'minutes': minutes, 'rate_hz': rate, 'states_sent': int(sent or 0),
            'start_rss_kb': start_kb.get('VmRSS'), 'peak_rss_kb': end_kb.get('VmHWM'),
            'end_rss_kb': end_kb.get('VmRSS'),
            'rss_half_kb': half[0].get('VmRSS') if half else None,
            'settings': f'planner_node (config/planner.yaml), {rate:g} Hz states, goal 50 m'}


# ------------------------------------------------------------------ table
def _fmt(value: float | None, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return 'n/a'
    return f'{value:.{digits}g}'


def table_rows(res: dict[str, Any]) -> list[tuple[str, str, str, str, str]]:
    """(measure, method, settings, figure, ratio) rows of the one table."""
    rows: list[tuple[str, str, str, str, str]] = []
    timing = res.get('timing', {})
    ref = timing.get('bipedplan', {}).get('median_ms', math.nan)
    for key, label in (('bipedplan', 'bipedplan Planner.replan+evaluate'),
                       ('bipedplan_step', 'bipedplan (step basis)')):
        r = timing.get(key)
        if r:
            rows.append(('1 CPU/replan', label, r['settings'],
                         f'{_fmt(r["median_ms"])} ms (p99 {_fmt(r["p99_ms"])}); replan '
                         f'{_fmt(r["replan_only"]["median_ms"])} + evaluate '
                         f'{_fmt(r["evaluate_only"]["median_ms"])}',
                         f'{r["median_ms"] / ref:.2f}x' if key != 'bipedplan' else '1x'))
    for key, r in timing.items():
        if key in ('bipedplan', 'bipedplan_step') or not isinstance(r, dict):
            continue
        if 'error' in r:
            rows.append(('1 CPU/replan', key, '', 'not measured: ' + r['error'][:60], ''))
            continue
        ratio = r['median_ms'] / ref if ref and math.isfinite(ref) else math.nan
        figure = f'{_fmt(r["median_ms"])} ms (p99 {_fmt(r["p99_ms"])})'
        text = f'{ratio:.2f}x bipedplan'
        if 'solver_call' in r:
            sc = r['solver_call']['median_ms']
            figure += f'; QP solver call alone {_fmt(sc)} ms'
            text += f' ({sc / ref:.2f}x solver alone)'
        rows.append(('1 CPU/replan', key, r['settings'], figure, text))
    pushes = res.get('push', {})
    for row in pushes.get('phases', []):
        phase = f'phase {row["phase"]:.1f} (t1 {row["t1_s"]:.2f} s)'
        bound = row['fixed_timing']
        rows.append(('2 push dv', f'analytic bound, {phase}',
                     f'point feet, l_max {MAX_STEP:g} m, T {STEP_DURATION:g} s, in place',
                     f'{bound:.3f} m/s fixed timing; {row["timing_adapted"]:.3f} with '
                     f'T_min {MIN_STEP_DURATION:g} s; ankle {row["ankle"]:.3f}', ''))
        settings = (f'step basis, replan every {pushes["replan_period_s"] * 1e3:g} ms, '
                    f'{pushes["iterations"]} bisections, rest < {REST_SPEED:g} m/s in '
                    f'{pushes["settle_s"]:g} s')
        rows.append(('2 push dv', f'bipedplan, {phase}', settings,
                     f'{row["bipedplan"]:.3f} m/s',
                     f'{row["bipedplan"] / bound:.3f} of fixed-timing bound, '
                     f'{row["bipedplan"] / row["timing_adapted"]:.3f} of timing-adapted'))
        if 'bipedplan_20ms' in row:
            slow = row['bipedplan_20ms']
            rows.append(('2 push dv', f'bipedplan, {phase}', settings.replace(
                f'every {pushes["replan_period_s"] * 1e3:g} ms', 'every 20 ms'),
                f'{slow:.3f} m/s', f'{slow / bound:.3f} of fixed-timing bound, '
                f'{slow / row["timing_adapted"]:.3f} of timing-adapted'))
        for kind, label in (('mpc', 'LIPM MPC fixed footholds'), ('preview', 'preview control')):
            value = row.get(kind)
            if value is None:
                rows.append(('2 push dv', f'{label}, {phase}', '',
                             'not measured: ' + row.get(f'{kind}_error', '')[:50], ''))
                continue
            rows.append(('2 push dv', f'{label}, {phase}',
                         'feet 0.2 m long, ZMP clipped to the foot, x axis, '
                         f'{pushes["replan_period_s"] * 1e3:g} ms',
                         f'{value:.3f} m/s',
                         f'{value / row["ankle"]:.3f} of ankle bound; bipedplan '
                         f'{row["bipedplan"] / value:.2f}x' if value else ''))
    for key, r in res.get('tracking', {}).items():
        if 'error' in r:
            rows.append(('3 tracking', key, '', 'not measured: ' + r['error'][:60], ''))
            continue
        figure = f'ZMP-foothold {r["zmp_deviation_m"] * 1e3:.1f} mm'
        if 'zmp_vs_first_plan_m' in r:
            figure += (f' (vs first plan {r["zmp_vs_first_plan_m"] * 1e3:.1f} mm; first plan '
                       f'moved steps {r["first_plan_moved_m"] * 1e3:.0f} mm)')
        if 'zmp_outside_support_m' in r:
            figure += f', outside support {r["zmp_outside_support_m"] * 1e3:.1f} mm'
        figure += (f'; CoM at end {r["final_com_offset_m"] * 1e3:.2f} mm from the feet, '
                   f'{r["final_speed_mps"] * 1e3:.2f} mm/s')
        if 'com_lag_s' in r:
            figure += (f'; CoM lag {r["com_lag_s"] * 1e3:.0f} ms, max gap to bounded LIP '
                       f'{r["com_vs_bounded_m"] * 1e3:.1f} mm')
        elif 'com_vs_bounded_m' in r:
            figure += f'; CoM vs bounded LIP {r["com_vs_bounded_m"] * 1e3:.2f} mm'
        rows.append(('3 tracking', key, r['settings'], figure, ''))
    node = res.get('node', {})
    if node.get('rows'):
        for r in node['rows']:
            rows.append(('4 node', f'{r["node"]} {r["rate_hz"]:.0f} Hz',
                         'node_latency.py, cross-process, ' + node['command'].split(' ', 1)[1],
                         f'p50 {r["p50_ms"]:.2f} ms, p99 {r["p99_ms"]:.2f} ms',
                         f'{r["answered"]:.0%} answered'))
    else:
        rows.append(('4 node', 'latency/throughput 200/500/1000 Hz', '',
                     node.get('error', 'not measured'), ''))
    mem = res.get('memory', {})
    if 'peak_rss_kb' in mem:
        rows.append(('5 memory', 'planner_node VmHWM', mem['settings'] +
                     f', {mem["minutes"]:g} min',
                     f'{mem["peak_rss_kb"] / 1024:.1f} MiB peak (start '
                     f'{mem["start_rss_kb"] / 1024:.1f}, end {mem["end_rss_kb"] / 1024:.1f})',
                     f'{mem["states_sent"]} states sent'))
    else:
        rows.append(('5 memory', 'planner_node VmHWM', '', mem.get('error', 'not measured'),
                     ''))
    return rows


def render(rows: list[tuple[str, str, str, str, str]]) -> str:
    """A Markdown table."""
    head = ('measure', 'method', 'settings', 'figure', 'ratio')
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for row in rows:
        lines.append('| ' + ' | '.join(cell.replace('|', '/') for cell in row) + ' |')
    return '\n'.join(lines)


def machine() -> str:
    """One line naming the machine and the libraries."""
    import scipy

    blas = ''
    try:
        from threadpoolctl import threadpool_info

        info = [i for i in threadpool_info() if i.get('user_api') == 'blas']
        if info:
            blas = f', BLAS {info[0].get("internal_api")} {info[0].get("architecture")}'
    except ImportError:
        pass
    cpu = platform.processor() or platform.machine()
    try:
        with open('/proc/cpuinfo', encoding='ascii', errors='replace') as stream:
            for line in stream:
                if line.startswith('model name'):
                    cpu = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return (f'{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy '
            f'{np.__version__}, scipy {scipy.__version__}{blas}')


# ------------------------------------------------------------------ main
def revision() -> str:
    """The git commit measured (``+dirty`` when bipedplan_ros/ has local changes).

    ``BIPEDPLAN_BENCH_REVISION`` overrides it (a run from an exported tree).
    """
    if os.environ.get('BIPEDPLAN_BENCH_REVISION'):
        return os.environ['BIPEDPLAN_BENCH_REVISION']
    try:
        head = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], cwd=REPO,
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(['git', 'status', '--porcelain', '--', 'bipedplan_ros'],
                               cwd=REPO, capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return 'unknown'
    return (head or 'unknown') + ('+dirty' if dirty.strip() else '')


def run(args) -> dict[str, Any]:
    """All measures; the raw figures."""
    quick = args.quick
    res: dict[str, Any] = {'quick': quick, 'machine': machine(), 'revision': revision(),
                           'openblas_env': {k: os.environ.get(k) for k in
                                            ('OPENBLAS_CORETYPE', 'OPENBLAS_L2_SIZE')}}
    cycles = 300 if quick else 3000
    timing: dict[str, Any] = {}
    log(f'CPU time: bipedplan, {cycles} replans')
    timing['bipedplan'] = time_bipedplan(cycles)
    timing['bipedplan_step'] = time_bipedplan(cycles // 2, 'step')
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
    res['timing'] = timing
    log('profile of bipedplan')
    res['profile'] = profile_bipedplan(150 if quick else 800)
    res['push'] = measure_pushes(quick)
    res['tracking'] = measure_tracking()
    if quick and not args.node_seconds:
        res['node'] = {'error': 'skipped in --quick (give --node-seconds S to run it)'}
    else:
        res['node'] = measure_node_latency(args.node_seconds or 5.0, (200.0, 500.0, 1000.0))
    minutes = args.memory_minutes if args.memory_minutes is not None else (
        0.15 if quick else 10.0)
    if minutes > 0:
        log(f'memory: planner_node at 500 Hz for {minutes:g} min')
        res['memory'] = measure_memory(minutes)
    else:
        res['memory'] = {'error': 'skipped (--memory-minutes 0)'}
    return res


def summary(res: dict[str, Any]) -> list[str]:
    """The targets, met or not, in words."""
    lines = []
    timing = res['timing']
    ref = timing['bipedplan']['median_ms']
    qp = {k: v['median_ms'] for k, v in timing.items()
          if k not in ('bipedplan', 'bipedplan_step', 'preview control',
                       'placo update_supports') and 'median_ms' in v}
    if qp:
        name = min(qp, key=qp.get)
        ratio = qp[name] / ref
        lines.append(f'target per-replan >= 10x faster than the fastest re-planning baseline '
                     f'({name}, {qp[name]:.3g} ms): {ratio:.2f}x -> '
                     + ('met' if ratio >= 10 else f'MISSED by {10 / ratio:.1f}x'))
    if 'median_ms' in timing.get('preview control', {}):
        pv = timing['preview control']['median_ms']
        lines.append(f'preview control per cycle ({pv:.3g} ms) is a dot product with '
                     f'precomputed gains, not a re-plan: bipedplan takes {ref / pv:.0f}x as long')
    for row in res['push']['phases']:
        rel = row['bipedplan'] / row['fixed_timing']
        others = [row[k] for k in ('mpc', 'preview') if row.get(k) is not None]
        adapted = row['bipedplan'] / row['timing_adapted']
        lines.append(f'push phase {row["phase"]:.1f}: bipedplan {row["bipedplan"]:.3f} m/s = '
                     f'{rel:.3f} x fixed-timing bound, {adapted:.3f} x timing-adapted bound; '
                     + ('>= every baseline' if all(row['bipedplan'] >= o for o in others)
                        else 'BELOW a baseline'))
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``bipedplan bench``."""
    parser = argparse.ArgumentParser(
        prog='bipedplan bench',
        description='bipedplan against placo, a qpmpc LIPM MPC and preview control, one table.')
    parser.add_argument('--quick', action='store_true', help='about a minute, fewer repetitions')
    parser.add_argument('--json', metavar='OUT', help='write the raw figures as JSON')
    parser.add_argument('--node-seconds', type=float, default=None,
                        help='seconds per node latency row (default 5; skipped in --quick)')
    parser.add_argument('--memory-minutes', type=float, default=None,
                        help='minutes of 500 Hz states for the RSS figure (default 10, '
                             '--quick 0.15; 0 skips)')
    args = parser.parse_args(list(argv) if argv is not None else None)
    begin = time.monotonic()
    res = run(args)
    res['wall_s'] = time.monotonic() - begin
    rows = table_rows(res)
    print(f'bipedplan bench{" --quick" if args.quick else ""} at {res["revision"]} on '
          f'{res["machine"]}; '
          f'OPENBLAS_CORETYPE/L2_SIZE: {res["openblas_env"]}; CPU times from '
          'time.process_time_ns')
    print(render(rows))
    print()
    for line in summary(res):
        print('- ' + line)
    print('- bipedplan hot spots (cProfile, own time): ' + '; '.join(
        f'{r["function"]} {r["share"]:.0%}' for r in res['profile'][:6]))
    print(f'- wall time {res["wall_s"]:.0f} s')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(res, stream, indent=1, default=float)
    return 0


if __name__ == '__main__':  # pragma: no cover
    sys.exit(main())
