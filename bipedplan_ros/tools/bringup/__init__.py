# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``bringup``: the plain Python entry script that replaces a launch file (contract section 5).

::

    bringup [--robot lip|humanoid] [--lockstep] [--duration S] [--push VX,VY@T ...]
            [--goal X,Y[,YAW]] [--bag DIR] [--plot FILE] [--video FILE] [--summary-json FILE]
            [--namespace NS] [--no-sim] [--ros-args ...]

starts ``planner_node`` (with ``--ros-args --params-file`` the package's
``config/planner.yaml``), the simulated robot (``sim_node``, or ``humanoid_sim`` with
``--robot humanoid``) and, with ``--bag``, ``recorder -o DIR``, each as its own process;
runs the scenario (walk to the goal, pushed on the way) from a small in-process node, in
lockstep on the robot's clock with ``--lockstep``; prints a progress line per second;
stops everything on Ctrl-C or at the end (SIGINT, then SIGTERM and SIGKILL after
timeouts); prints a summary (steps taken, pushes recovered, whether the robot fell, final
CoM error, CoP tracking, real-time factor, solve-time and state -> reference latency
percentiles; ``--summary-json`` writes it) and, with ``--plot``, plots the bag. If a
process dies on the way, bringup says which and how, stops the others and exits with
status 1. ``--namespace`` and ``--ros-args ...`` apply
to every node it starts; ``--no-sim`` leaves out the simulated robot, for a real one.

The parts, in the order a run uses them:

- ``options``: the command line, the default scenario, ``package_config``, the bag folder;
- ``processes``: the planner, robot and recorder processes, started and stopped;
- ``node``: the in-process node that sends the goal and the pushes and watches the run;
- ``observations``: what that node saw, as plain numbers; ``tracking``: the measured CoP
  against the planned ZMP;
- ``filming``: whether ``--video`` can film here;
- ``run``: ``Bringup``, one run from start-up through the scenario's timeline to the end;
- ``summary``: whether each push was recovered, the summary and its printed lines.
"""

from __future__ import annotations

from .observations import Observations, PLANNER_STATUS
from .options import (DEFAULT_DURATION, DEFAULT_GOAL, DEFAULT_PUSHES, package_config,
                      parse_args, parse_push, prepare_bag_dir)
from .processes import (Child, RobotSetup, SIGINT_TIMEOUT, SIGKILL_TIMEOUT, SIGTERM_TIMEOUT,
                        start_child, stop_children)
from .run import Bringup, GOAL_DELAY, main, RECOVERY_WINDOW, SIM_RATE, STARTUP_TIMEOUT
from .summary import (format_summary, judge_push, make_summary, RECOVERED_SPEED,
                      RunOutcome)

__all__ = [
    'Bringup', 'Child', 'DEFAULT_DURATION', 'DEFAULT_GOAL', 'DEFAULT_PUSHES',
    'format_summary', 'GOAL_DELAY', 'judge_push', 'main', 'make_summary', 'Observations',
    'package_config', 'parse_args', 'parse_push', 'PLANNER_STATUS', 'prepare_bag_dir',
    'RECOVERED_SPEED', 'RECOVERY_WINDOW', 'RobotSetup', 'RunOutcome', 'SIGINT_TIMEOUT',
    'SIGKILL_TIMEOUT', 'SIGTERM_TIMEOUT', 'SIM_RATE', 'start_child', 'STARTUP_TIMEOUT',
    'stop_children',
]
