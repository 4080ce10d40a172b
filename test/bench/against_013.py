# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Replan timing of this checkout against release 0.1.3 (not a test), interleaved.

Usage::

    git archive 8816faa | tar -x -C /tmp/v013      # 0.1.3, beside its own venv
    .venv/bin/python test/bench/against_013.py /tmp/v013 --python /tmp/v013venv/bin/python
        [--also NAME=PATH ...] [--runs 7] [--cycles 1500]      (one line)

Each run is a fresh process of one version on the same protocol: an undisturbed walk to
a goal 20 m ahead (6-step horizon, default parameters otherwise), the state propagated
exactly 2 ms per cycle by the plan itself, every cycle a replan and an evaluation of 100
samples over 2 s, ``time.process_time_ns`` around each; a run's figure is the median of
cycles 200 to the end. The versions alternate within each round (the order turned every
round), so the machine's load falls on all alike; a version's figure is its best run.
``--python`` runs 0.1.3 (its own venv: default this interpreter); ``--also`` adds other
checkouts of bipedplan run with this interpreter (e.g. main before a change).

Every version is called the same way (``from bipedplan_ros import Planner, PlannerParams``;
``replan``, ``set_goal``, ``evaluate``). The last column is how far each version's planned
CoM 2 s ahead ever is from this checkout's over the run: 0 for the same plans; 0.1.3's
differ by centimetres (0.2.0 changed how a walk from rest starts).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import statistics
import subprocess
import sys

HERE = Path(__file__).resolve().parents[2]     # this checkout
DT = 0.002                # [s] control period
GOAL = 20.0               # [m] ahead
SAMPLES, SPAN = 100, 2.0  # samples evaluated per cycle, over [s]
FIRST = 200               # cycles before this one are left out of the median
PARAMS = {'horizon_steps': 6, 'step_duration': 0.5, 'com_height': 0.8, 'gravity': 9.81,
          'max_step_length': 0.4, 'min_step_duration': 0.3, 'nominal_step_length': 0.2,
          'nominal_step_width': 0.2}


def child(checkout: str, cycles: int) -> dict:
    """One run of the protocol on the bipedplan of ``checkout``, in this process."""
    sys.path.insert(0, checkout)
    import time

    import numpy as np

    import bipedplan_ros
    from bipedplan_ros import Planner, PlannerParams

    where = Path(bipedplan_ros.__file__).resolve()
    if Path(checkout).resolve() not in where.parents:
        raise SystemExit(f'{where} is not in {checkout}')
    clock = time.process_time_ns
    planner = Planner(PlannerParams(**PARAMS))
    t, pos, vel = 0.0, np.zeros(2), np.zeros(2)
    planner.replan(t, pos, vel)
    planner.set_goal(GOAL, 0.0, 0.0)
    offsets = np.linspace(0.0, SPAN, SAMPLES)
    after = np.zeros(1)
    both, alone, ahead = [], [], []
    for _ in range(cycles):
        start = clock()
        plan = planner.replan(t, pos, vel)
        middle = clock()
        out = plan.evaluate(t + offsets)
        end = clock()
        both.append(end - start)
        alone.append(middle - start)
        ahead.append(out['com'][-1].tolist())
        after[0] = t + DT
        state = plan.evaluate(after.copy())
        pos, vel = np.array(state['com'][0]), np.array(state['com_velocity'][0])
        t += DT
    return {'both_us': statistics.median(both[FIRST:]) / 1e3,
            'alone_us': statistics.median(alone[FIRST:]) / 1e3, 'ahead': ahead,
            'numpy': np.__version__}


def run(python: str, checkout: str, cycles: int) -> dict:
    """:func:`child` in a fresh process of ``python``."""
    env = dict(os.environ)
    env.pop('PYTHONPATH', None)
    done = subprocess.run([python, __file__, '--child', checkout, '--cycles', str(cycles)],
                          capture_output=True, text=True, env=env, check=True)
    return json.loads(done.stdout.splitlines()[-1])


def report(versions: list[tuple[str, str, str]], results: dict[str, list[dict]],
           cycles: int) -> None:
    """The table: each version's best run, and its plans against this checkout's."""
    ref = results['this'][0]['ahead']
    load = os.getloadavg()
    print(f'load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, numpy '
          f'{results["this"][0]["numpy"]}, {len(results["this"])} runs of {cycles} '
          f'cycles (median of cycles {FIRST}-{cycles}, best run)')
    print(f'{"version":<12} {"replan+evaluate [us]":>21} {"replan alone [us]":>18} '
          f'{"max |CoM - this| [m]":>21}')
    for name, _, _ in versions:
        rows = results[name]
        diff = max(abs(a - b) for p, q in zip(rows[0]['ahead'], ref) for a, b in zip(p, q))
        print(f'{name:<12} {min(r["both_us"] for r in rows):>21.1f} '
              f'{min(r["alone_us"] for r in rows):>18.1f} {diff:>21.2e}')


def main() -> None:
    """Run the versions interleaved and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('v013', nargs='?', help='a checkout of 0.1.3 (8816faa)')
    parser.add_argument('--python', default=sys.executable, help="0.1.3's interpreter")
    parser.add_argument('--also', action='append', default=[], metavar='NAME=PATH')
    parser.add_argument('--this', default=str(HERE), help='the checkout measured as "this" '
                        "(default: this script's)")
    parser.add_argument('--runs', type=int, default=7)
    parser.add_argument('--cycles', type=int, default=1500)
    parser.add_argument('--child', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(child(args.child, args.cycles)))
        return
    if args.v013 is None:
        parser.error('the 0.1.3 checkout is required')
    versions = [('0.1.3', args.python, args.v013), ('this', sys.executable, args.this)]
    versions += [(name, sys.executable, path)
                 for name, path in (a.split('=', 1) for a in args.also)]
    results: dict[str, list[dict]] = {name: [] for name, _, _ in versions}
    for r in range(args.runs):
        for name, python, path in (versions if r % 2 == 0 else versions[::-1]):
            results[name].append(run(python, path, args.cycles))
        print(f'round {r + 1}: ' + ', '.join(
            f'{n} {results[n][-1]["both_us"]:.1f} / {results[n][-1]["alone_us"]:.1f}'
            for n, _, _ in versions), flush=True)
    report(versions, results, args.cycles)


if __name__ == '__main__':
    main()
