# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Measure 2: the largest recoverable forward push, per method and phase of a step.

Each method steps in place on an ideal LIP; a push is an impulse on the CoM velocity, and
the largest one after which the robot comes to rest is found by bisection
(:func:`bisect`, or :func:`scan_then_bisect` where recovery need not be monotone). The
analytic bounds of :func:`push_bounds` stand beside the figures.
"""

from __future__ import annotations

import copy
import math
from typing import Any, Callable

import numpy as np

from .loop import LipLoop
from .settings import (COM_HEIGHT, CONTROL_DT, FREEZE, log, MAX_STEP, MIN_STEP_DURATION,
                       MPC_PERIOD, MPC_STEPS, OMEGA, planner_params, PREVIEW, PUSH_PHASES,
                       REST_SPEED, STEP_DURATION, STEP_WIDTH)
from ...core.constants import FOOT_LENGTH, GRAVITY


def push_bounds(phase: float) -> dict[str, float]:
    r"""Analytic largest forward impulse [m/s] at an elapsed share ``phase`` of the step.

    Point feet stepping in place, step limit l_max, step time T: the capture point offset
    x_u - p may reach :math:`l_{max} e^{-\omega t_1} / (1 - e^{-\omega T})`, with t_1 the
    time to the next touchdown (fixed timing, the impulse is :math:`\omega` times it).
    When every touchdown may come earlier, down to ``min_step_duration`` T_min after the
    previous one (bipedplan's timing adaptation), the bound is
    :math:`l_{max} e^{-\omega t_1'} / (1 - e^{-\omega T_{min}})` with
    :math:`t_1' = \max(T_{min} - \text{elapsed}, 0)`. A fixed-foothold controller with
    feet of half-length a can hold x_u - p <= a (``ankle``).
    """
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
    from ...online.timing import bisect_boundary

    low = 0.0
    while recovers(high) and high < 20.0:
        low, high = high, 2.0 * high
    return bisect_boundary(recovers, low, high, iterations)


def scan_then_bisect(recovers: Callable[[float], bool], high: float, points: int,
                     iterations: int) -> float:
    """Largest impulse below the first failure of a grid on [0, high], then bisection.

    For controllers whose recovery need not be monotone in the impulse (an integrator
    winding up may settle by luck above a failure), the smallest failure counts.
    """
    from ...online.timing import bisect_boundary

    previous = 0.0
    for k in range(1, points + 1):
        dv = high * k / points
        if not recovers(dv):
            return bisect_boundary(recovers, previous, dv, iterations)
        previous = dv
    return high


def bipedplan_push_trials(phase: float, dt: float, settle: float,
                          freeze: float = 0.0) -> Callable[[float], bool]:
    """A ``recovers(dv)`` closure for bipedplan stepping in place (step basis, point feet).

    Eight steps in place; the push comes in the third step's single support. Recovered:
    the walk (lengthened by the planner as it needs) ends with the CoM at rest within
    ``settle`` [s]; diverged: the capture point 1.5 m from the ZMP. ``freeze``: its
    ``foothold_freeze_time`` (0: the foot is retargeted until it lands, as the analytic
    bound assumes).
    """
    from ...online.planner import Planner

    planner = Planner(planner_params(zmp_basis='step', foothold_freeze_time=freeze))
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


def _preview_push_trials(half: float, settle: float) -> Callable[[float], bool]:
    """``recovers(dv)`` for preview control with its ZMP clipped to the foot [-half, half]."""
    from .baselines.preview import preview_gains, track

    gains = preview_gains(CONTROL_DT, PREVIEW, COM_HEIGHT, GRAVITY)
    n = int(settle / CONTROL_DT) + gains.g_d.size + 1

    def recovers(dv: float) -> bool:
        ref = np.zeros(n)
        out = track(gains, ref, -half * np.ones(n), half * np.ones(n), pushes={0: dv})
        diverged = np.max(np.abs(out['com'])) > 1.0
        return bool(not diverged and abs(out['velocity'][-1]) < REST_SPEED
                    and abs(out['com'][-1]) < half)
    return recovers


def _mpc_push_trials(half: float, dt: float, settle: float) -> Callable[[float], bool]:
    """``recovers(dv)`` for the MPC (quadprog, in place) on a LIP whose ZMP is in the foot."""
    from .baselines.gait import lip_step, walk_gait
    from .baselines.lipm_mpc import LipmMpc, advance

    gait = walk_gait(12, 0.0, STEP_WIDTH, STEP_DURATION, 1.0, 0.0)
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


def fixed_push_trials(kind: str, dt: float, settle: float) -> Callable[[float], bool]:
    """``recovers(dv)`` for the MPC (quadprog, in place) or preview control, x axis only.

    Stepping in place: every foothold is at x = 0, so the support in x is the foot's
    [-a, a] whatever the phase; the ZMP is clipped into it (the robot cannot push
    outside its feet).
    """
    half = 0.5 * FOOT_LENGTH
    if kind == 'preview':
        return _preview_push_trials(half, settle)
    return _mpc_push_trials(half, dt, settle)


def _fixed_foothold_pushes(dt: float, settle: float, iterations: int) -> dict[str, Any]:
    """The baselines' largest impulses (the same at every phase), or why not measured."""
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
    return fixed


def measure_pushes(quick: bool) -> dict[str, Any]:
    """Bisection of the largest recoverable forward impulse per method and phase.

    The fixed-foothold baselines see the same support in x at every phase when stepping
    in place (all footholds at x = 0), so they are bisected once and reported per phase.
    bipedplan twice: with its foot retargeted until it lands (the default, and the analytic
    bound's assumption) and with ``foothold_freeze_time`` :data:`FREEZE` (what a swing foot
    can follow).
    """
    dt = CONTROL_DT
    iterations = 5 if quick else 9
    settle = 6.0
    out: dict[str, Any] = {'replan_period_s': dt, 'iterations': iterations,
                           'settle_s': settle, 'phases': []}
    fixed = _fixed_foothold_pushes(dt, settle, iterations)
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
        log(f'push, phase {phase:.1f}: bipedplan, footholds frozen {FREEZE * 1e3:g} ms')
        held = bipedplan_push_trials(phase, dt, settle, FREEZE)
        row['bipedplan_freeze'] = bisect(held, 1.3 * bounds['timing_adapted'], iterations)
        row['freeze_s'] = FREEZE
        out['phases'].append(row)
    return out
