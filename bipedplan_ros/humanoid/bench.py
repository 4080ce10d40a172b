# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The humanoid's push frontier beside the ideal LIP robot's, on the same planner.

Both robots step in place (eight footholds at x = 0, feet ``nominal_step_width`` apart,
the planner's default parameters) and are pushed in the third step's single support, at
an elapsed share ``phase`` of the step after its touchdown; the push is a CoM velocity
change ``dv`` forward (+x), backward (-x) or sideways (+y). Recovered: no fall (the
humanoid) or no divergence (the LIP: capture point 1.5 m from the ZMP), and the CoM at rest
(< :data:`REST_SPEED`) with the walk over within :data:`SETTLE` seconds. The largest
recovered push is found on a grid, then by bisection below the first failure (recovery
need not be monotone); the humanoid's grid reaches the LIP robot's figure, at least
:data:`MIN_CEILING`. Beside them, the humanoid on a fixed-foothold baseline: the plan
made before the walk, never replanned, stabilized by the controller's capture-point
feedback alone.

``python -m bipedplan_ros.humanoid.bench [--quick]`` prints the table; the rows are also
:func:`push_frontier`'s. :func:`measure_humanoid` is the humanoid section of ``bipedplan
bench``: a pushed walk (its CoP tracking and the real-time factor of the closed loop with
the planner in it) and, outside ``--quick``, the frontier beside the ankle bound.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Callable

import numpy as np

from .controller import ControllerGains
from .robot import Push
from .sim import HumanoidSimulation
from ..core.constants import FOOT_LENGTH
from ..online.params import PlannerParams
from ..online.planner import Planner

DIRECTIONS = {'forward': (1.0, 0.0), 'backward': (-1.0, 0.0), 'lateral': (0.0, 1.0)}
PHASES = (0.1, 0.5, 0.9)   # elapsed share of the step at the push
SETTLE = 6.0               # [s] time after the push to come to rest
REST_SPEED = 0.05          # [m/s]
STEPS = 8                  # footholds stepped in place
PUSH_STEP = 2              # the step whose single support is pushed
FIXED_DCM_FEEDBACK = 2.0   # [-] k_xi of the fixed-foothold baseline (1: neutral)
# The humanoid's and the baseline's scans reach the LIP robot's figure, within these: where
# the LIP robot recovers little (a push outward over the stance foot early in its support:
# the swing foot may not cross, so the ankles act alone) a body can do more than the point
# mass, and a scan that stopped at the LIP's figure would show the baseline equal to it.
MIN_CEILING = 0.5          # [m/s]
MAX_CEILING = 1.2          # [m/s] (the trials take longer the larger the push)


def _in_place(params: PlannerParams) -> np.ndarray:
    half = 0.5 * params.nominal_step_width
    return np.array([[0.0, half if k % 2 == 0 else -half] for k in range(STEPS)])


def humanoid_trial(direction: str, phase: float,
                   fixed: bool = False) -> Callable[[float], bool]:
    """``recovers(dv)`` for the humanoid (each trial simulated from the start).

    With ``fixed`` the humanoid tracks the plan made before the walk, never replanned
    (:meth:`~.sim.HumanoidSimulation.hold_plan`: fixed footholds and timing, the whole
    walk in its horizon), the capture-point feedback :data:`FIXED_DCM_FEEDBACK` of the
    controller its only stabilizer: the fixed-foothold baseline.
    """
    def recovers(dv: float) -> bool:
        if fixed:
            sim = HumanoidSimulation(PlannerParams(horizon_steps=STEPS + 2),
                                     gains=ControllerGains(dcm_feedback=FIXED_DCM_FEEDBACK))
        else:
            sim = HumanoidSimulation()
        sim.planner.set_footsteps(_in_place(sim.params))
        sim.step()
        if fixed:
            sim.hold_plan()
        touchdowns = [f.touchdown_time for f in sim.plan.footsteps]
        t_push = touchdowns[PUSH_STEP] + phase * sim.params.step_duration
        sim.add_push(Push(t_push, tuple(dv * np.array(DIRECTIONS[direction]))))
        end = t_push + SETTLE
        while sim.time < end and not sim.fallen:
            sim.step()
            done = not sim.plan.walking or (fixed and sim.time > touchdowns[-1] + 0.5)
            if (sim.time > t_push + 0.2 and done
                    and np.linalg.norm(sim.robot.measured.com_velocity[:2]) < REST_SPEED):
                return True
        return False
    return recovers


def lip_trial(direction: str, phase: float, dt: float = 0.002) -> Callable[[float], bool]:
    """``recovers(dv)`` for the ideal LIP robot (its CoM follows each plan exactly)."""
    params = PlannerParams()

    def recovers(dv: float) -> bool:
        planner = Planner(params)
        t, pos, vel = 0.0, np.zeros(2), np.zeros(2)
        planner.replan(t, pos, vel)
        planner.set_footsteps(_in_place(params))
        plan = planner.replan(t, pos, vel)
        t_push = plan.footsteps[PUSH_STEP].touchdown_time + phase * params.step_duration
        pushed = False
        while t < t_push + SETTLE:
            if not pushed and t + 1e-9 >= t_push:
                vel, pushed = vel + dv * np.array(DIRECTIONS[direction]), True
            plan = planner.replan(t, pos, vel)
            pos, vel = plan.propagate(t, pos, vel, t + dt)
            t += dt
            zmp = plan.evaluate(np.array([t]))['zmp'][0]
            if np.linalg.norm(pos + vel / params.omega - zmp) > 1.5:
                return False
            if pushed and not plan.walking and np.linalg.norm(vel) < REST_SPEED:
                return True
        return False
    return recovers


def largest(recovers: Callable[[float], bool], high: float, points: int,
            iterations: int) -> float:
    """Largest push [m/s] below the first failure of a grid on (0, high], then bisected."""
    previous = 0.0
    for k in range(1, points + 1):
        dv = high * k / points
        if not recovers(dv):
            low, bad = previous, dv
            for _ in range(iterations):
                middle = 0.5 * (low + bad)
                low, bad = (middle, bad) if recovers(middle) else (low, middle)
            return low
        previous = dv
    return high


def push_frontier(quick: bool = False,
                  on_row: Callable[[dict], None] | None = None) -> list[dict[str, float | str]]:
    """Per direction and phase: the largest push the humanoid and the LIP robot recover.

    Args:
        quick: A coarser grid and bisection.
        on_row: Called with each row as soon as it is measured.

    Returns:
        Rows with ``direction``, ``phase``, ``humanoid``, ``lip`` and ``fixed`` (the
        humanoid on the fixed-foothold baseline) [m/s], ``ratio`` (humanoid over LIP) and
        ``seconds`` (the humanoid's wall time).
    """
    points, iterations = (4, 2) if quick else (8, 4)
    rows = []
    for direction in DIRECTIONS:
        for phase in PHASES:
            lip = largest(lip_trial(direction, phase), 2.0, points, iterations + 2)
            start = time.perf_counter()
            high = min(max(lip, MIN_CEILING), MAX_CEILING)
            humanoid = largest(humanoid_trial(direction, phase), high, points, iterations)
            seconds = time.perf_counter() - start
            fixed = largest(humanoid_trial(direction, phase, fixed=True), high, points,
                            iterations)
            rows.append({'direction': direction, 'phase': phase, 'humanoid': humanoid,
                         'lip': lip, 'fixed': fixed,
                         'ratio': humanoid / lip if lip > 0 else math.nan,
                         'seconds': seconds})
            if on_row is not None:
                on_row(rows[-1])
    return rows


def _finite(value: float) -> float | None:
    """``value`` as a float, None where it is NaN (JSON has no NaN)."""
    return None if math.isnan(value) else float(value)


def pushed_walk(quick: bool = False) -> dict[str, float | bool | None]:
    """A walk to a goal, pushed forward on the way, in process: what it shows.

    The goal 2 m ahead (1 m with ``quick``), a 0.3 m/s forward push 2 s (1.5 s) in.

    Returns:
        ``fell``, ``final_error_m`` (CoM to the goal), ``zmp_tracking_rms_m`` (whole run)
        and ``zmp_tracking_rms_walking_m``, ``real_time_factor`` and
        ``cpu_real_time_factor`` (simulated time over wall time, and over CPU time: what
        a core of its own would give; the planner replanning every 2 ms control period
        in the loop), ``simulated_s``.
    """
    goal, push_at, duration = ((1.0, 0.0), 1.5, 6.0) if quick else ((2.0, 0.0), 2.0, 8.0)
    sim = HumanoidSimulation()
    sim.set_goal(*goal)
    sim.add_push(Push(push_at, (0.3, 0.0)))
    summary = sim.run(duration)
    return {'goal': list(goal), 'push': [0.3, 0.0, push_at], 'fell': summary.fell,
            'final_error_m': float(np.linalg.norm(summary.final_com - np.asarray(goal))),
            'zmp_tracking_rms_m': _finite(summary.zmp_tracking_rms),
            'zmp_tracking_rms_walking_m': _finite(summary.zmp_tracking_rms_walking),
            'real_time_factor': _finite(summary.real_time_factor),
            'cpu_real_time_factor': _finite(summary.cpu_real_time_factor),
            'simulated_s': float(summary.duration)}


def measure_humanoid(quick: bool = False,
                     log: Callable[[str], None] = lambda _: None) -> dict:
    """The humanoid section of ``bipedplan bench``.

    The pushed walk (:func:`pushed_walk`) and, without ``quick``, the push frontier on its
    coarse grid (:func:`push_frontier`, ~15 min here) beside the ankle bound
    omega * FOOT_LENGTH / 2, what a fixed-foothold robot can absorb with its ankles alone.
    """
    start = time.perf_counter()
    log('humanoid: a pushed walk')
    result: dict = {'walk': pushed_walk(quick)}
    params = PlannerParams()
    result['ankle_bound_m_s'] = params.omega * FOOT_LENGTH / 2
    if quick:
        result['frontier'] = {'error': 'skipped in --quick'}
    else:
        log('humanoid: push frontier (coarse grid)')
        rows = push_frontier(quick=True, on_row=lambda row: log(
            f"humanoid frontier {row['direction']} {row['phase']:.1f}: "
            f"{row['humanoid']:.2f} m/s"))
        result['frontier'] = [{k: _finite(v) if isinstance(v, float) else v
                               for k, v in row.items()} for row in rows]
    result['wall_s'] = time.perf_counter() - start
    return result


def humanoid_lines(res: dict) -> list[str]:
    """The section's lines for ``bipedplan bench``: the walk, then the frontier table."""
    walk = res['walk']
    rms = walk['zmp_tracking_rms_walking_m']
    lines = [f"pushed walk to ({walk['goal'][0]:g}, {walk['goal'][1]:g}) m, "
             f"{walk['push'][0]:g} m/s forward at {walk['push'][2]:g} s: "
             + ('FELL' if walk['fell'] else f"arrived within {100 * walk['final_error_m']:.1f} cm")
             + (f'; CoP - planned ZMP RMS {100 * rms:.2f} cm while walking' if rms else '')
             + f"; real-time factor {walk['real_time_factor'] or 0:.2f}, "
             f"{walk.get('cpu_real_time_factor') or 0:.2f} on its CPU time (controller, "
             'physics and a replan every 2 ms, one process)']
    frontier = res['frontier']
    if isinstance(frontier, dict):
        lines.append(f"push frontier: {frontier['error']}")
        return lines
    lines += ['', 'largest push recovered stepping in place [m/s] (humanoid / LIP robot / '
              'humanoid on fixed footholds; ankle bound '
              f"{res['ankle_bound_m_s']:.2f}):", '',
              '| push | phase | humanoid | LIP | ratio | fixed footholds |',
              '|---|---|---|---|---|---|']
    for row in frontier:
        lines.append(f"| {row['direction']} | {row['phase']:.1f} | {row['humanoid']:.2f} | "
                     f"{row['lip']:.2f} | {row['ratio'] or 0:.2f} | {row['fixed']:.2f} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    """Print the push frontier table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='coarser grid and bisection')
    args = parser.parse_args(argv)
    print('direction  phase  humanoid [m/s]  LIP [m/s]  ratio  fixed footholds [m/s]  '
          'wall [s]', flush=True)

    def show(row: dict) -> None:
        print(f"{row['direction']:9s}  {row['phase']:5.1f}  {row['humanoid']:14.3f}  "
              f"{row['lip']:9.3f}  {row['ratio']:5.2f}  {row['fixed']:21.3f}  "
              f"{row['seconds']:8.1f}", flush=True)

    push_frontier(args.quick, show)
    return 0


if __name__ == '__main__':
    sys.exit(main())
