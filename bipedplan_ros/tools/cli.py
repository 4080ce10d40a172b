# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The ``bipedplan`` command line: ``plan``, ``plot`` and ``bench`` (contract section 6).

``bipedplan plan SCENARIO.yaml [--json OUT|-] [--plot FILE.png]`` solves a scenario file
(:mod:`bipedplan_ros.tools.scenario`), prints a summary, and writes the sampled plan as JSON and
the paper's figure, creating the folder of either file when it is missing (as ``bipedplan
plot --out`` does). Errors of the project are printed as ``bipedplan: error: ...`` on stderr
with exit status 2, never as a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
from pathlib import Path
import sys
from types import ModuleType
from typing import Callable, Sequence

from ..exceptions import BipedplanError


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='bipedplan', description='CoM/ZMP planning with the LIP boundedness constraint.')
    sub = parser.add_subparsers(dest='command', required=True)
    plan = sub.add_parser('plan', help="solve a scenario file (the paper's design problem)")
    plan.add_argument('scenario', help='scenario YAML file (see config/scenarios/README.md)')
    plan.add_argument('--json', metavar='OUT', help="write the plan as JSON ('-' for stdout)")
    plan.add_argument('--plot', metavar='FILE.png', help="draw the paper's figure")
    plot = sub.add_parser('plot', help='plot a bag directory or a plan JSON')
    plot.add_argument('input', help='rosbag2 directory or `bipedplan plan` JSON file')
    plot.add_argument('--out', required=True, metavar='FILE.png', help='output image')
    sub.add_parser('bench', help='print the benchmark table', add_help=False)
    return parser


def _json_safe(value: object) -> object:
    """``value`` with non-finite floats as None (JSON has no NaN or infinity)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json_safe(v) for v in value]
    return value


def _write_text(path: str, text: str) -> None:
    """Write ``text`` to ``path``, creating its folder as ``--plot`` does; else BipedplanError."""
    folder = Path(path).parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with open(path, 'w', encoding='utf-8') as stream:
            stream.write(text)
    except FileExistsError:
        raise BipedplanError(f'cannot write {path!r}: {str(folder)!r} is not a folder') from None
    except OSError as exc:
        raise BipedplanError(f'cannot write {path!r}: {exc.strerror}') from None


def _plan(args: argparse.Namespace) -> int:
    """``bipedplan plan``: solve, summarise, write the JSON and the figure."""
    from .scenario import load_scenario, plan_scenario

    scenario = load_scenario(args.scenario)
    plan = plan_scenario(scenario)
    data = _json_safe(plan.sample())
    text = json.dumps(data, indent=1)
    if args.json == '-':
        sys.stdout.write(text + '\n')
        for note in plan.notes:        # stdout holds only the JSON
            print(f'bipedplan: note: {note}', file=sys.stderr)
    else:
        lengths = ', '.join(f'{a:.4f}' for a in plan.alpha)
        times = ', '.join(f'{t:.4f}' for t in plan.step_times)
        print(f'{scenario.name}: omega = {plan.com.omega:.4f} 1/s, alpha = [{lengths}] m, '
              f'step times = [{times}] s, residual = {plan.residual:.3g}, '
              f'capturable = {plan.capturable}')
        for note in plan.notes:
            print(f'  note: {note}')
        if args.json:
            _write_text(args.json, text + '\n')
    if args.plot:
        from .figures import plot_plan

        try:
            plot_plan(plan, args.plot)
        except OSError as exc:
            raise BipedplanError(f'cannot write {args.plot!r}: {exc.strerror}') from None
    return 0


def _delegate(module: str, call: Callable[[ModuleType], object]) -> object:
    """``call`` on ``bipedplan_ros.<module>``, or BipedplanError if it cannot import."""
    try:
        target = importlib.import_module(f'bipedplan_ros.{module}')
    except ImportError as exc:
        raise BipedplanError(f'the {module!r} command is not available: {exc}') from None
    return call(target)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``bipedplan`` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = _parser()
    if argv and argv[0] == 'bench':
        args, rest = parser.parse_args(argv[:1]), argv[1:]
    else:
        args, rest = parser.parse_args(argv), []
    try:
        if args.command == 'plan':
            return _plan(args)
        if args.command == 'plot':
            try:
                return int(_delegate('tools.plotting', lambda m: m.main(args)) or 0)
            except (OSError, KeyError, ValueError) as exc:
                raise BipedplanError(f'cannot plot {args.input!r}: {exc}') from None
        try:
            return int(_delegate('tools.bench.cli', lambda m: m.main(rest)) or 0)
        except SystemExit as exc:          # argparse inside the benchmark: keep its status
            return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    except BipedplanError as exc:
        print(f'bipedplan: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':  # pragma: no cover
    sys.exit(main())
