# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``bipedplan bench``: bipedplan against what a humanoid team would use instead, in one run.

Usage::

    bipedplan bench [--quick] [--json OUT] [--node-seconds S] [--memory-minutes M]
                    [--robustness] [--tail] [--humanoid] [--robustness-plot PNG]

Same model everywhere (:mod:`.settings`: LIP, z_c = 0.8 m, step 0.5 s), same footholds,
same horizon. Five measures, each a module, printed as one table (progress goes to
stderr), then two sections with tables of their own:

1. :mod:`.timing`: CPU time per replan (``time.process_time_ns``, medians and p99) of
   ``Planner.replan`` + ``Plan.evaluate`` (2 s at 100 samples, 6-step horizon) and of each
   baseline's solve: placo's walk pattern generator, a qpmpc LIPM MPC (1.6 s at 0.1 s;
   proxqp / quadprog / daqp; rebuilt per cycle or updated in place) and Kajita's preview
   control (1.6 s at 5 ms), with the ratio to bipedplan; cProfile's hot spots of bipedplan.
2. :mod:`.push`: largest recoverable forward push (bisection on the impulse) at three
   phases of a step while stepping in place, closed loop on an ideal LIP
   (:mod:`.loop`), next to the analytic bounds.
3. :mod:`.tracking`: over a 10-step walk, ZMP deviation from the promised footholds, CoM
   at rest after the walk, and the preview controller's CoM lag.
4. :mod:`.node_latency`: node latency / throughput at 200/500/1000 Hz, run as its own
   process (``python -m bipedplan_ros.tools.bench.node_latency``); :mod:`.node_loop`: the
   same at 500 Hz in a realistic closed loop (a noisy robot, ω 5 % off, pushed) in wall
   time, against the no-planning floor on the same states (three planner / floor pairs in
   turn, pooled).
5. :mod:`.memory`: peak RSS (VmHWM) of ``planner_node`` fed 500 Hz states for some minutes.

- :mod:`.robustness` (``--robustness`` runs it alone): the largest ω error, ZMP delay, lag
  and state noise at which a pushed walk still ends at rest on its goal, per method, on
  the imperfect robot of :mod:`..robot` (:mod:`.closed_loops`); ``--robustness-plot``
  draws the frontier.
- :mod:`.tail` (``--tail`` alone): p50 / p90 / p99 / max CPU time per control cycle on
  realistic 500 Hz closed loops (noise, ω error, delay, a push, a stuck robot).
- :mod:`bipedplan_ros.humanoid.bench` (``--humanoid`` alone; needs the ``humanoid``
  extra, reported as missing otherwise): the MuJoCo humanoid on the planner, a pushed walk
  (CoP tracking, real-time factor of the closed loop) and, outside ``--quick`` (~15 min),
  its push frontier beside the LIP robot's, the fixed-foothold baseline's and the ankle
  bound.

:mod:`.report` makes the table, :mod:`.machine` names what was measured. The baselines
(:mod:`bipedplan_ros.tools.bench.baselines`) need the ``bench`` extra; a missing one is
reported in its row and the rest still runs.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Any, Sequence

from .machine import machine, revision
from .memory import measure_memory
from .node_latency import measure_node_latency
from .node_loop import measure_node_loop
from .push import bisect, measure_pushes, scan_then_bisect
from .report import render, summary, table_rows
from .robustness import frontier_table, measure_robustness, plot_frontier
from .settings import log
from .tail import measure_tail, tail_summary, tail_table
from .timing import measure_timing, profile_bipedplan
from .tracking import measure_tracking

#: ``bisect`` and ``scan_then_bisect`` stay importable from here (their 0.1 home).
__all__ = ['bisect', 'main', 'run', 'scan_then_bisect']


def run(args: argparse.Namespace) -> dict[str, Any]:
    """All measures (or only the sections asked for); the raw figures."""
    res: dict[str, Any] = {'quick': args.quick, 'machine': machine(), 'revision': revision(),
                           'openblas_env': {k: os.environ.get(k) for k in
                                            ('OPENBLAS_CORETYPE', 'OPENBLAS_L2_SIZE')},
                           'load_average': os.getloadavg()}
    only = args.robustness or args.tail or args.humanoid
    if not only:
        _run_measures(args, res)
    if args.robustness or not only:
        res['robustness'] = measure_robustness(args.quick)
    if args.tail or not only:
        res['tail'] = measure_tail(args.quick)
    if args.humanoid or not only:
        res['humanoid'] = _measure_humanoid(args.quick)
    return res


def _measure_humanoid(quick: bool) -> dict[str, Any]:
    """The humanoid section, or why it could not run (no MuJoCo or mink)."""
    try:
        from ...humanoid.bench import measure_humanoid
    except ImportError as error:
        return {'error': f'not run: {error} (pip install -e .[humanoid])'}
    return measure_humanoid(quick, log)


def _run_measures(args: argparse.Namespace, res: dict[str, Any]) -> None:
    """Measures 1-5 into ``res``."""
    quick = args.quick
    res['timing'] = measure_timing(quick, res)
    log('profile of bipedplan')
    res['profile'] = profile_bipedplan(150 if quick else 800)
    res['push'] = measure_pushes(quick)
    res['tracking'] = measure_tracking()
    if quick and not args.node_seconds:
        res['node'] = {'error': 'skipped in --quick (give --node-seconds S to run it)'}
    else:
        res['node'] = measure_node_latency(args.node_seconds or 5.0, (200.0, 500.0, 1000.0))
        res['node_loop'] = measure_node_loop(args.node_seconds or 5.0)
    minutes = args.memory_minutes if args.memory_minutes is not None else (
        0.15 if quick else 10.0)
    if minutes > 0:
        log(f'memory: planner_node at 500 Hz for {minutes:g} min')
        res['memory'] = measure_memory(minutes)
    else:
        res['memory'] = {'error': 'skipped (--memory-minutes 0)'}


def build_parser() -> argparse.ArgumentParser:
    """The options of ``bipedplan bench``."""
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
    parser.add_argument('--robustness', action='store_true',
                        help='only the robustness section (with --tail: both sections)')
    parser.add_argument('--tail', action='store_true',
                        help='only the tail section (CPU per cycle on realistic loops)')
    parser.add_argument('--humanoid', action='store_true',
                        help='only the humanoid section (the MuJoCo biped on the planner)')
    parser.add_argument('--robustness-plot', metavar='PNG',
                        help='draw the robustness frontier into this PNG file')
    return parser


def print_sections(res: dict[str, Any], plot: str | None) -> None:
    """The robustness and tail sections' tables, when they ran."""
    if 'robustness' in res:
        rob = res['robustness']
        print(f'\nRobustness ({rob["scenario"]}; {rob["search"]}; {rob["wall_s"]:.0f} s):\n')
        print(frontier_table(rob))
        if plot:
            plot_frontier(rob, plot)
            print(f'\n- frontier figure: {plot}')
    if 'tail' in res:
        tail = res['tail']
        print(f'\nCPU per control cycle on {tail["rate_hz"]:g} Hz closed loops '
              f'({tail["duration_s"]:g} s each, time.process_time_ns, per cycle the smallest of '
              f'{tail.get("repeats", 1)} identical runs; {tail["wall_s"]:.0f} s):\n')
        print(tail_table(tail))
        print()
        for line in tail_summary(tail):
            print('- ' + line)
    if 'humanoid' in res:
        _print_humanoid(res['humanoid'])


def _print_humanoid(hum: dict[str, Any]) -> None:
    """The humanoid section's lines."""
    if 'error' in hum:
        print(f'\nHumanoid: {hum["error"]}')
        return
    from ...humanoid.bench import humanoid_lines

    print(f'\nHumanoid (MuJoCo biped, whole-body controller on mink; {hum["wall_s"]:.0f} s):\n')
    for line in humanoid_lines(hum):
        print(line if line.startswith('|') or not line else '- ' + line)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``bipedplan bench``."""
    args = build_parser().parse_args(list(argv) if argv is not None else None)
    begin = time.monotonic()
    res = run(args)
    res['wall_s'] = time.monotonic() - begin
    load = ', '.join(f'{v:.1f}' for v in res['load_average'])
    print(f'bipedplan bench{" --quick" if args.quick else ""} at {res["revision"]} on '
          f'{res["machine"]}; '
          f'OPENBLAS_CORETYPE/L2_SIZE: {res["openblas_env"]}; CPU times from '
          f'time.process_time_ns; load average at the start {load}')
    if 'timing' in res:
        print(render(table_rows(res)))
        print()
        for line in summary(res):
            print('- ' + line)
        print('- bipedplan hot spots (cProfile, own time): ' + '; '.join(
            f'{r["function"]} {r["share"]:.0%}' for r in res['profile'][:6]))
    print_sections(res, args.robustness_plot)
    print(f'- wall time {res["wall_s"]:.0f} s')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(res, stream, indent=1, default=float)
    return 0


if __name__ == '__main__':  # pragma: no cover
    sys.exit(main())
