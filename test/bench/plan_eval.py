# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Plan.evaluate timing (not a test): the (N, K) superposition against the per-piece form.

Usage::

    .venv/bin/python test/bench/plan_eval.py [--calls 2000]

For a plan of a walk (Planner, 6-step horizon) and 100 samples over 2 s, prints the median
CPU time (``time.process_time_ns``) of ``Plan._closed_form_reference`` (the former
evaluation), of a plan's first ``evaluate`` (its per-piece tables built, as after every
replan) and of a further ``evaluate`` (tables cached), for both ZMP bases.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bipedplan_ros import Planner, PlannerParams


def median_us(fn, calls: int) -> float:
    samples = []
    for _ in range(calls):
        start = time.process_time_ns()
        fn()
        samples.append(time.process_time_ns() - start)
    return float(np.median(samples)) / 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--calls', type=int, default=2000)
    args = parser.parse_args()
    for basis in ('cubic', 'step'):
        planner = Planner(PlannerParams(zmp_basis=basis))
        planner.replan(0.0, [0.0, 0.0], [0.0, 0.0])
        planner.set_goal(2.0, 0.0, 0.0)
        plan = planner.replan(0.01, [0.0, 0.0], [0.0, 0.0])
        t = plan.t0 + np.linspace(0.0, 2.0, 100)

        def first():
            plan._pieces = plan._cache = None
            plan.evaluate(t)

        def again():
            plan._cache = None
            plan.evaluate(t)

        old = median_us(lambda: plan._closed_form_reference(t), args.calls)
        new_first = median_us(first, args.calls)
        new_again = median_us(again, args.calls)
        print(f'{basis:5s} basis, K = {len(plan.transition_times)}, N = {len(t)}: '
              f'(N, K) form {old:6.1f} us; per piece: first evaluate {new_first:5.1f} us '
              f'({old / new_first:.1f}x), again {new_again:5.1f} us ({old / new_again:.1f}x)')


if __name__ == '__main__':
    main()
