# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The results of a ``bringup`` run: whether each push was recovered, the summary, its text.

The summary is plain data (what ``--summary-json`` writes): the final CoM, its velocity
and its error to the goal, steps taken, each push and whether it was recovered, whether
the robot fell, the measured centre of pressure against the planned ZMP, the real-time
factor, the planner's solve times and the state -> references latency percentiles, and
how each process ended.

For the LIP robot (``sim_node``) some of these hold by construction: it integrates its
CoM under the planned ZMP itself, so ``zmp_tracking_rms`` is 0 (it publishes no
``measured_zmp``), and a point mass has no body to fall: ``fell`` is false unless its CoM
height sank (it never does). With ``--no-sim`` they are what the real robot's topics
show: no ``measured_zmp``, no tracking figure (None). ``real_time_factor`` is the robot's
own figure where it reports one on /diagnostics (humanoid_sim: simulated over wall time,
below 1 in real time when it falls behind, and ``robot_clock_slips`` how often its clock
then slipped forward), else simulated (state-stamp) seconds over wall seconds from the
start of the scenario: the speed of the whole closed loop in lockstep.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from .observations import Observations
from ...core.constants import NS_PER_S
from ...ros.diagnostics import TIME_FIGURES, TIME_WINDOWS

#: A push counts as recovered if, when it is judged, the planner reports a capturable plan
#: and the CoM moves slower than this [m/s].
RECOVERED_SPEED = 1.0

_LEVELS = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}


@dataclass
class RunOutcome:
    """What bringup itself knows at the end of a run; the node's view is ``Observations``."""

    goal: tuple[float, float] | None   # [m]; None: no goal was sent
    sim_rate: float | None             # simulated com_state rate [Hz]; None: a real robot
    pushes: list[dict[str, Any]]       # ``judge_push`` of each push sent, in that order
    pushes_planned: int
    crashed: list[str]                 # names of the processes that ended by themselves
    stopped: dict[str, str]            # name -> how it was stopped
    interrupted: bool                  # by SIGINT or SIGTERM
    log_dir: str
    robot: str | None = 'lip'          # 'humanoid' | 'lip'; None: a real robot
    lockstep: bool = False
    video: str | None = None           # the video file asked for (None: none)
    goal_yaw: float = 0.0              # [rad]


def judge_push(observed: Observations, vx: float, vy: float, t: float,
               early: bool = False) -> dict[str, Any]:
    """Whether the push (vx, vy) [m/s] sent at ``t`` [s] is recovered from, judged now.

    :param early: the run ended before the push's recovery window did.
    """
    speed = float(np.hypot(*observed.velocity)) if observed.velocity is not None else math.nan
    capturable = observed.values.get('capturable') == 'true'
    fell = observed.fell
    recovered = capturable and speed < RECOVERED_SPEED and not fell
    return {'push': [vx, vy], 'velocity': [vx, vy], 'time': t, 'recovered': bool(recovered),
            'capturable': capturable, 'speed': speed, 'fell': fell, 'judged_early': early}


def level_name(status: Any) -> str:
    """The name of a ``DiagnosticStatus`` level ('OK', 'WARN', ...); '-' without a status."""
    if status is None:
        return '-'
    return _LEVELS.get(status.level[0] if isinstance(status.level, bytes) else status.level,
                       '?')


def progress_line(o: Observations, elapsed: float) -> str:
    """The progress line: time, CoM, steps taken and planned, the planner's and robot's status."""
    com = f'({o.com[0]:6.3f}, {o.com[1]:6.3f})' if o.com is not None else '(-, -)'
    message = o.status.message if o.status is not None else ''
    robot = f'; robot {o.robot_message}' if o.robot_message else ''
    return (f'{elapsed:5.1f} s  CoM {com} m  steps {o.steps:2d} (+{o.footholds_left} planned)'
            f'  {level_name(o.status)} {message}{robot}')


def percentiles(values: list[float] | np.ndarray) -> dict[str, float]:
    """p50, p90, p99, max and count of ``values``; empty without values."""
    if len(values) == 0:
        return {}
    p50, p90, p99 = np.percentile(values, [50, 90, 99])
    return {'p50': float(p50), 'p90': float(p90), 'p99': float(p99),
            'max': float(np.max(values)), 'n': int(len(values))}


def make_summary(observed: Observations, run: RunOutcome) -> dict[str, Any]:
    """The results of the run as plain data."""
    o = observed
    goal = np.asarray(run.goal, dtype=float) if run.goal is not None else None
    error = (float(np.linalg.norm(o.com - goal)) if o.com is not None and goal is not None
             else None)

    def number(key: str) -> float | None:
        """The planner's diagnostics value ``key`` as a number, if it reported one."""
        try:
            return float(o.values[key])
        except (KeyError, ValueError):
            return None

    o.zmp.finish()
    tracking = o.zmp.rms() if o.zmp.squares else (0.0 if run.robot == 'lip' else None)
    walking = o.zmp.rms(walking_only=True) if o.zmp.squares else tracking
    # The robot publishes at sim_rate on a fixed timer: count the states by their stamps.
    states = (round((o.last_state_ns - o.first_state_ns) / NS_PER_S * run.sim_rate) + 1
              if o.first_state_ns is not None and run.sim_rate else 0)
    return {
        'goal': goal.tolist() if goal is not None else None,
        'goal_yaw': run.goal_yaw if goal is not None else None,
        'final_com': o.com.tolist() if o.com is not None else None,
        'final_com_velocity': o.velocity.tolist() if o.velocity is not None else None,
        'final_com_error_m': error,
        'robot': run.robot,
        'lockstep': run.lockstep,
        'fell': o.fell,
        'zmp_tracking_rms': _finite(tracking),
        'zmp_tracking_rms_walking': _finite(walking),
        'zmp_tracking_samples': len(o.zmp.squares),
        'real_time_factor': o.real_time_factor(),
        'robot_clock_slips': o.robot_slips(),
        'video': run.video,
        'steps_taken': o.steps,
        'pushes': run.pushes,
        'pushes_planned': run.pushes_planned,
        'pushes_recovered': sum(p['recovered'] for p in run.pushes),
        'latency_ms': percentiles(np.array(o.latencies_ns) / 1e6),
        **{f'{kind}_ms': {label: number(f'{kind}_{label}_ms') for label in TIME_FIGURES}
           for kind in TIME_WINDOWS},
        'states_received': number('states_received'),
        'states_rejected': number('states_rejected'),
        'plans_published': number('plans_published'),
        'states_published': states,
        'states_answered': (o.references / states) if states else None,
        'markers_received': o.markers,
        'last_status': ({'level': level_name(o.status), 'message': o.status.message}
                        if o.status is not None else None),
        'crashed': run.crashed,
        'stopped': run.stopped,
        'interrupted': run.interrupted,
        'log_dir': run.log_dir,
    }


def _finite(value: float | None) -> float | None:
    """``value``, or None where it is NaN (JSON has no NaN)."""
    return None if value is None or math.isnan(value) else float(value)


def _robot_lines(s: dict[str, Any]) -> list[str]:
    """The summary's lines on the robot: fallen or not, CoP tracking, real-time factor."""
    if s['robot'] is None:
        return []
    lines = [f'  robot {s["robot"]}{" (lockstep)" if s["lockstep"] else ""}: '
             + ('FELL' if s['fell'] else 'did not fall')
             + (f', real-time factor {s["real_time_factor"]:.2f}'
                if s['real_time_factor'] is not None else '')
             + (f', its clock slipped {s["robot_clock_slips"]} times'
                if s.get('robot_clock_slips') else '')]
    if s['zmp_tracking_samples']:
        walking = s['zmp_tracking_rms_walking']
        lines.append(f'  measured CoP - planned ZMP RMS {1e3 * s["zmp_tracking_rms"]:.1f} mm'
                     + (f' ({1e3 * walking:.1f} mm while walking)' if walking is not None
                        else '') + f', {s["zmp_tracking_samples"]} CoPs')
    return lines


def _pushes_line(s: dict[str, Any]) -> str:
    """The summary's line on the pushes, with one line below it per push."""
    unsent = s['pushes_planned'] - len(s['pushes'])
    pushes = ''.join(
        f'\n    ({p["push"][0]:+.2f}, {p["push"][1]:+.2f}) m/s at {p["time"]:.1f} s: '
        f'{"recovered" if p["recovered"] else "NOT recovered"} (capturable '
        f'{p["capturable"]}, speed {p["speed"]:.2f} m/s'
        f'{", judged at the end of the run" if p["judged_early"] else ""})'
        for p in s['pushes'])
    return (f'  pushes recovered {s["pushes_recovered"]}/{len(s["pushes"])}'
            + (f' ({unsent} not sent: the run ended first)' if unsent else '') + pushes)


def _timing_lines(s: dict[str, Any], sim_rate: float) -> list[str]:
    """The summary's lines on solve times, latency and the share of states answered."""
    lines = []
    solve = s['solve_time_ms']
    if solve['p50'] is not None:
        lines.append(f'  solve time p50 {solve["p50"]:.2f} ms, p99 {solve["p99"]:.2f} ms, '
                     f'max {solve["max"] or 0:.2f} ms (planner, last 10000 solves)')
    lat = s['latency_ms']
    if lat:
        lines.append(f'  state -> references latency p50 {lat["p50"]:.2f} ms, p90 '
                     f'{lat["p90"]:.2f} ms, p99 {lat["p99"]:.2f} ms, max {lat["max"]:.2f} ms '
                     f'({lat["n"]} plans)')
    delay, response = s.get('state_delay_ms') or {}, s.get('response_time_ms') or {}
    if delay.get('p50') is not None and response.get('p50') is not None:
        lines.append(f'  in planner_node: state delay (stamp -> its callback) p50 '
                     f'{delay["p50"]:.2f} ms, p99 {delay["p99"]:.2f} ms, max {delay["max"]:.2f} '
                     f'ms; response (-> references out) p50 {response["p50"]:.2f} ms, p99 '
                     f'{response["p99"]:.2f} ms, max {response["max"]:.2f} ms (last 10000 '
                     'states)')
    if s['states_answered'] is not None:
        lines.append(f'  states answered {s["states_answered"]:.1%} ({lat.get("n", 0)} plans '
                     f'for ~{s["states_published"]} states at {sim_rate:g} Hz; the planner '
                     f'took {s["states_received"] or 0:.0f}, rejected '
                     f'{s["states_rejected"] or 0:.0f})')
    return lines


def format_summary(s: dict[str, Any], sim_rate: float) -> str:
    """The summary ``s`` (``make_summary``) as the lines bringup prints."""
    lines = ['summary']
    if s['final_com'] is not None:
        lines.append(f'  final CoM ({s["final_com"][0]:.3f}, {s["final_com"][1]:.3f}) m'
                     + (f', goal ({s["goal"][0]:.2f}, {s["goal"][1]:.2f}) m: error '
                        f'{s["final_com_error_m"]:.3f} m' if s['goal'] is not None else ''))
    lines.append(f'  steps taken {s["steps_taken"]}')
    lines += _robot_lines(s)
    lines.append(_pushes_line(s))
    lines += _timing_lines(s, sim_rate)
    if s['last_status']:
        lines.append(f'  planner status {s["last_status"]["level"]} '
                     f'{s["last_status"]["message"]}; {s["markers_received"]} marker arrays')
    if s['crashed']:
        lines.append(f'  CRASHED: {", ".join(s["crashed"])} (output in {s["log_dir"]})')
    return '\n'.join(lines)
