# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Measure 3: tracking over a 10-step walk, each method's ZMP against the footholds.

bipedplan walks in closed loop first; the baselines then walk the very footholds and
touchdowns bipedplan promised (placo, which plans its own footsteps, the same 10 steps).
The figures: the ZMP's largest distance from the foothold in the single supports, where
the CoM comes to rest, and how far the CoM is from the bounded LIP solution of its ZMP.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from .loop import LipLoop
from .settings import (COM_HEIGHT, CONTROL_DT, log, MAX_STEP, MPC_PERIOD, MPC_STEPS, OMEGA,
                       planner_params, PREVIEW, STEP_DURATION, STEP_LENGTH, STEP_WIDTH)
from ...core.constants import GRAVITY


def bounded_com(zmp: np.ndarray, dt: float) -> np.ndarray:
    r"""CoM of the bounded LIP solution for a sampled ZMP (held before and after) [m].

    :math:`x_u(t) = \omega\int_t^\infty e^{-\omega(s-t)}p(s)ds`,
    :math:`x_s(t) = \omega\int_{-\infty}^t e^{-\omega(t-s)}p(s)ds`, c = (x_u + x_s)/2,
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


def _single_support_deviation(times: np.ndarray, zmp: np.ndarray, gait: Any) -> float:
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


def _lag(times: np.ndarray, com: np.ndarray, ideal: np.ndarray,
         dt: float) -> tuple[float, float]:
    """Time shift [s] best aligning ``com`` with ``ideal`` (x axis), and the max gap [m]."""
    best, best_err = 0.0, math.inf
    for shift in range(-40, 41):
        a = com[max(shift, 0):len(com) + min(shift, 0), 0]
        b = ideal[max(-shift, 0):len(ideal) + min(-shift, 0), 0]
        err = float(np.mean((a - b) ** 2))
        if err < best_err:
            best, best_err = shift * dt, err
    return best, float(np.max(np.linalg.norm(com - ideal, axis=1)))


@dataclass
class Walk:
    """bipedplan's closed-loop walk: what the baselines are then given and compared on."""

    holds: np.ndarray        # [m] (10, 2) footholds asked for
    gait: Any                # those footholds at the first plan's touchdowns
    mid: np.ndarray          # [m] (2,) mid-point of the last two feet
    times: np.ndarray        # [s] (N,) control instants
    figures: dict[str, Any]  # bipedplan's tracking row


def _walk_footholds() -> np.ndarray:
    """The 10 footholds of the walk: 0.2 m steps, the last one beside the other foot."""
    holds = []
    x = 0.0
    for k in range(10):
        x = x + STEP_LENGTH if k < 9 else x
        holds.append([x, 0.5 * STEP_WIDTH * (1 if k % 2 == 0 else -1)])
    return np.array(holds)


def _closed_loop(loop: LipLoop, end: float) -> tuple[np.ndarray, ...]:
    """Replan every control period until ``end`` [s]: times, ZMP, CoM and its velocity."""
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
    return tuple(map(np.array, (times, zmp, com, vel)))


def track_bipedplan() -> Walk:
    """bipedplan asked for the 10 footholds, replanning every 5 ms on an ideal LIP."""
    from ...online.planner import Planner
    from .baselines.gait import Gait

    log('tracking: bipedplan')
    planner = Planner(planner_params())
    loop = LipLoop(planner)
    loop.step()
    holds = _walk_footholds()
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
    times, zmp, com, vel = _closed_loop(loop, gait.end_time + 2.0)
    mid = holds[-2:].mean(axis=0)
    ideal = np.stack([bounded_com(zmp[:, a], CONTROL_DT) for a in range(2)], axis=1)
    figures = {
        'zmp_deviation_m': _single_support_deviation(times, zmp, gait),
        'zmp_vs_first_plan_m': _single_support_deviation(times, zmp, promised_gait),
        'first_plan_moved_m': float(np.max(np.linalg.norm(promised - holds, axis=1))),
        'final_com_offset_m': float(np.linalg.norm(com[-1] - mid)),
        'final_speed_mps': float(np.linalg.norm(vel[-1])),
        'com_vs_bounded_m': float(np.max(np.linalg.norm(com - ideal, axis=1)[50:-50])),
        'settings': f'cubic basis, {window * 1e3:g} ms transitions, replan every '
                    f'{CONTROL_DT * 1e3:g} ms'}
    return Walk(holds, gait, mid, times, figures)


def track_preview(walk: Walk) -> dict[str, Any]:
    """Preview control on the walk's support centres, from rest on the first foot."""
    from .baselines.preview import preview_gains, track

    log('tracking: preview control')
    gains = preview_gains(CONTROL_DT, PREVIEW, COM_HEIGHT, GRAVITY)
    n = len(walk.times) + gains.g_d.size + 1
    ptimes = CONTROL_DT * np.arange(n)
    ref, _, _ = walk.gait.support(ptimes)
    res = [track(gains, ref[:, a], x0=np.array([ref[0, a], 0.0, 0.0])) for a in range(2)]
    pz = np.stack([r['zmp'] for r in res], axis=1)
    pc = np.stack([r['com'] for r in res], axis=1)
    pv = np.stack([r['velocity'] for r in res], axis=1)
    pt = ptimes[:len(pz)]
    ideal_ref = np.stack([bounded_com(ref[:len(pz), a], CONTROL_DT) for a in range(2)],
                         axis=1)
    lag, gap = _lag(pt, pc, ideal_ref, CONTROL_DT)
    return {'zmp_deviation_m': _single_support_deviation(pt, pz, walk.gait),
            'final_com_offset_m': float(np.linalg.norm(pc[-1] - walk.mid)),
            'final_speed_mps': float(np.linalg.norm(pv[-1])),
            'com_lag_s': lag, 'com_vs_bounded_m': gap,
            'settings': f'{PREVIEW:g} s preview at {CONTROL_DT * 1e3:g} ms, Qe=1, R=1e-6, '
                        'linear ZMP reference in the double supports'}


def track_mpc(walk: Walk) -> dict[str, Any]:
    """The LIPM MPC (quadprog, in place) on the walk's supports, resolved every 5 ms."""
    from .baselines.lipm_mpc import LipmMpc, advance

    log('tracking: LIPM MPC')
    gait = walk.gait
    mpcs = [LipmMpc(gait, a, OMEGA, MPC_PERIOD, MPC_STEPS, 'quadprog', 'inplace')
            for a in range(2)]
    state = [np.array([gait.support(np.zeros(1))[0][0, a], 0.0, 0.0]) for a in range(2)]
    mz, mc, mv, out_of = [], [], [], 0.0
    for t in walk.times:
        jerks = [m.solve(t, s) for m, s in zip(mpcs, state)]
        z = np.array([mpcs[a].zmp_row @ state[a] for a in range(2)])
        # Against the bounds the MPC was given, not the gait's (see LipmMpc.support_rows).
        bounds = [mpcs[a].support_rows(np.array([t]))[0] for a in range(2)]
        out_of = max(out_of, max(max(z[a] - b[0], -b[1] - z[a]) for a, b in
                                 enumerate(bounds)))
        mz.append(z)
        mc.append([s[0] for s in state])
        mv.append([s[1] for s in state])
        state = [advance(s, j[0], CONTROL_DT) for s, j in zip(state, jerks)]
    mz, mc, mv = map(np.array, (mz, mc, mv))
    return {'zmp_deviation_m': _single_support_deviation(walk.times, mz, gait),
            'zmp_outside_support_m': max(out_of, 0.0),
            'final_com_offset_m': float(np.linalg.norm(mc[-1] - walk.mid)),
            'final_speed_mps': float(np.linalg.norm(mv[-1])),
            'settings': f'quadprog in place, {MPC_STEPS} x {MPC_PERIOD:g} s, resolved every '
                        f'{CONTROL_DT * 1e3:g} ms'}


def track_placo() -> dict[str, Any]:
    """placo's walk pattern generator on its own 10 footsteps of the same length."""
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
    return {'zmp_deviation_m': worst,
            'final_com_offset_m': float(np.linalg.norm(sampled['com'][-1] - last)),
            'final_speed_mps': float(np.linalg.norm(vel_end)),
            'settings': f'its own 10 footsteps (0.2 m), {walk.parameters.dt() * 1e3:g} ms, '
                        f'{PREVIEW:g} s planned'}


def measure_tracking() -> dict[str, Any]:
    """A 10-step walk (0.2 m steps): each method's ZMP vs the footholds, CoM at the end."""
    walk = track_bipedplan()
    out: dict[str, Any] = {'bipedplan': walk.figures}
    for name, method in (('preview', lambda: track_preview(walk)),
                         ('mpc', lambda: track_mpc(walk)), ('placo', track_placo)):
        try:
            out[name] = method()
        except ImportError as exc:      # a baseline's package missing: say so in its row
            out[name] = {'error': str(exc)}
    return out
