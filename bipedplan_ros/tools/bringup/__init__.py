# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``bringup``: the plain Python entry script that replaces a launch file (contract section 5).

::

    bringup [--duration S] [--push VX,VY@T ...] [--goal X,Y] [--bag DIR] [--plot FILE]
            [--namespace NS] [--no-sim] [--ros-args ...]

starts ``planner_node`` (with ``--ros-args --params-file`` the package's
``config/planner.yaml``), ``sim_node`` and, with ``--bag``, ``recorder -o DIR``, each as its
own process; runs the scenario (walk to the goal, pushed on the way) from a small
in-process node; prints a progress line per second; stops everything on Ctrl-C or at the
end (SIGINT, then SIGTERM and SIGKILL after timeouts); prints a summary (steps taken,
pushes recovered, final CoM error, solve-time and state -> reference latency percentiles)
and, with ``--plot``, plots the bag. If a process dies on the way, bringup says which and
how, stops the others and exits with status 1. ``--namespace`` and ``--ros-args ...`` apply
to every node it starts; ``--no-sim`` leaves out the simulated robot, for a real one.

The parts, in the order a run uses them:

- ``options``: the command line, the default scenario, ``package_config``, the bag folder;
- ``processes``: the planner, robot and recorder processes, started and stopped;
- ``node``: the in-process node that sends the goal and the pushes and watches the run;
- ``observations``: what that node saw, as plain numbers;
- ``run``: ``Bringup``, one run from start-up through the scenario's timeline to the end;
- ``summary``: whether each push was recovered, the summary and its printed lines.
"""

from __future__ import annotations

from .observations import Observations, PLANNER_STATUS
from .options import (DEFAULT_DURATION, DEFAULT_GOAL, DEFAULT_PUSHES, package_config,
                      parse_args, parse_push, prepare_bag_dir)
from .processes import (Child, SIGINT_TIMEOUT, SIGKILL_TIMEOUT, SIGTERM_TIMEOUT, start_child,
                        stop_children)
from .run import Bringup, GOAL_DELAY, main, RECOVERY_WINDOW, SIM_RATE, STARTUP_TIMEOUT
from .summary import (format_summary, judge_push, make_summary, RECOVERED_SPEED,
                      RunOutcome)

__all__ = [
    'Bringup', 'Child', 'DEFAULT_DURATION', 'DEFAULT_GOAL', 'DEFAULT_PUSHES',
    'format_summary', 'GOAL_DELAY', 'judge_push', 'main', 'make_summary', 'Observations',
    'package_config', 'parse_args', 'parse_push', 'PLANNER_STATUS', 'prepare_bag_dir',
    'RECOVERED_SPEED', 'RECOVERY_WINDOW', 'RunOutcome', 'SIGINT_TIMEOUT', 'SIGKILL_TIMEOUT',
    'SIGTERM_TIMEOUT', 'SIM_RATE', 'start_child', 'STARTUP_TIMEOUT', 'stop_children',
]
