# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What ``bringup`` is asked to do: its command line, the default scenario, its files.

The default scenario walks 2 m forward and is pushed sideways and forward on the way; the
planner's parameters come from the package's ``config/planner.yaml`` unless
``--params-file`` names another file. Everything after ``--ros-args`` goes to every node
bringup starts (and its own), as ``ros2 launch`` passes ``ros_arguments``; ``--namespace``
puts them all in one namespace. ``--no-sim`` starts no simulated robot: the planner (and
recorder) run beside a real robot's ``com_state``, with no push, no goal unless ``--goal``
asks for one, until Ctrl-C unless ``--duration`` says otherwise.

``--robot`` picks the simulated robot: ``lip`` (``sim_node``, the default) or ``humanoid``
(``humanoid_sim``, the MuJoCo biped, which needs the ``humanoid`` extra). ``--lockstep``
runs the robot in lockstep on its own clock, the planner on that clock (``/clock``): the
scenario's times are then simulated seconds and a run goes the same way on a loaded
machine. ``--video FILE`` films the humanoid offscreen (.gif, or .mp4 with imageio).

The LIP stays the default because the humanoid walks reliably in lockstep only: in real
time, as two processes on a shared 2-core machine, the robot's 500 Hz timer ticks tens of
milliseconds apart, its clock slips and the planner answers a fraction of its states, and
it falls in most runs (test/bench/RESULTS.md), although in one process the closed loop
runs faster than real time; a default run is a real-time one. ``make demo`` runs the
humanoid in lockstep.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
import importlib.util
import math
from pathlib import Path as FilePath
import re
import shutil
import sys
import tempfile

#: Default scenario: walk 2 m forward, pushed sideways and forward mid-walk.
DEFAULT_GOAL = (2.0, 0.0)
DEFAULT_PUSHES = ('0.2,0.1@3.0',)
DEFAULT_DURATION = 16.0
#: The simulated robots: name -> the node bringup starts for it.
ROBOTS = {'humanoid': 'humanoid_sim', 'lip': 'sim_node'}
#: A ROS namespace: absolute, names of letters, digits and underscores.
_NAMESPACE = re.compile(r'(/[A-Za-z_][A-Za-z0-9_]*)+')


def package_config(name: str = 'planner.yaml') -> FilePath:
    """Path of a file of the package's ``config/``.

    From the ament index share directory when the package is installed by colcon, else
    from the source checkout this module lives in (a pip editable install).
    """
    try:
        from ament_index_python.packages import (PackageNotFoundError,
                                                 get_package_share_directory)
        try:
            candidate = FilePath(get_package_share_directory('bipedplan')) / 'config' / name
            if candidate.is_file():
                return candidate
        except (PackageNotFoundError, OSError, ValueError, LookupError):
            pass
    except ImportError:
        pass
    # The checkout holds bipedplan_ros/tools/bringup/, so it is three folders up.
    candidate = FilePath(__file__).resolve().parents[3] / 'config' / name
    if candidate.is_file():
        return candidate
    raise FileNotFoundError(f'config/{name} of bipedplan not found (not in the ament index '
                            f'and not at {candidate})')


def _numbers(text: str, counts: tuple[int, ...], form: str) -> list[float]:
    """The finite numbers of comma-separated ``text``, as many as one of ``counts``."""
    parts = text.split(',')
    if len(parts) not in counts:
        raise argparse.ArgumentTypeError(f'expected {form}, got {text!r}')
    try:
        values = [float(part) for part in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected numbers {form}, got {text!r}') from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f'non-finite value in {text!r}')
    return values


def _pair(text: str) -> tuple[float, float]:
    """``'X,Y'`` -> (x, y), two finite numbers."""
    x, y = _numbers(text, (2,), 'X,Y')
    return x, y


def parse_goal(text: str) -> tuple[float, float, float]:
    """``'X,Y'`` or ``'X,Y,YAW'`` -> (x [m], y [m], yaw [rad]); YAW in degrees, 0 if left out."""
    x, y, *yaw = _numbers(text, (2, 3), 'X,Y or X,Y,YAW')
    return x, y, math.radians(yaw[0]) if yaw else 0.0


def humanoid_available() -> bool:
    """Whether MuJoCo and mink (the ``humanoid`` extra) are installed."""
    return all(importlib.util.find_spec(name) is not None for name in ('mujoco', 'mink'))


def parse_push(text: str) -> tuple[float, float, float]:
    """``'VX,VY@T'`` -> (vx [m/s], vy [m/s], t [s] after the start)."""
    velocity, at, when = text.partition('@')
    if not at:
        raise argparse.ArgumentTypeError(f'expected VX,VY@T, got {text!r}')
    vx, vy = _pair(velocity)
    try:
        t = float(when)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a time after @ in {text!r}') from None
    if not (math.isfinite(t) and t >= 0.0):
        raise argparse.ArgumentTypeError(f'push time must be >= 0 in {text!r}')
    return vx, vy, t


def _parser() -> argparse.ArgumentParser:
    """The argument parser of ``bringup``."""
    parser = argparse.ArgumentParser(
        prog='bringup', description='Run planner_node, a simulated robot (and the recorder) '
        'through a walk-and-push scenario and print a summary.')
    parser.add_argument('--robot', choices=sorted(ROBOTS), default='lip',
                        help='the simulated robot: the LIP (sim_node, the default) or the '
                        'MuJoCo humanoid (humanoid_sim; reliable with --lockstep)')
    parser.add_argument('--lockstep', action='store_true', help='robot in lockstep on its own '
                        'clock, planner on /clock: times in simulated seconds, deterministic')
    parser.add_argument('--video', metavar='FILE', help='film the humanoid offscreen into '
                        'this .gif or .mp4 (MUJOCO_GL=egl; without OpenGL it says so, goes on)')
    parser.add_argument('--duration', type=float, metavar='S', help='scenario length in '
                        f'seconds (default {DEFAULT_DURATION:g}; with --no-sim: until Ctrl-C)')
    parser.add_argument('--push', type=parse_push, action='append', metavar='VX,VY@T',
                        help='add VX,VY [m/s] to the CoM T seconds after the start; repeatable; '
                        'write --push=-0.2,0.1@5 when VX is negative '
                        f'(default {" ".join(DEFAULT_PUSHES)})')
    parser.add_argument('--no-push', action='store_true', help='no push at all')
    parser.add_argument('--goal', type=parse_goal, metavar='X,Y[,YAW]',
                        help='goal in the world frame [m], facing YAW [deg] (default %g,%g,0, '
                        'none with --no-sim; --goal=-1,0 for a negative X)' % DEFAULT_GOAL)
    parser.add_argument('--namespace', metavar='NS', help='start every node in this namespace '
                        '(as --ros-args -r __ns:=NS)')
    parser.add_argument('--no-sim', action='store_true', help='no simulated robot: planner '
                        "(and recorder) beside a real robot's com_state")
    parser.add_argument('--bag', metavar='DIR', help='record the run into this bag directory '
                        '(an existing bag there is replaced)')
    parser.add_argument('--plot', metavar='FILE', help='plot the bag into this PNG')
    parser.add_argument('--params-file', metavar='YAML', help='planner parameters '
                        '(default: the package config/planner.yaml)')
    parser.add_argument('--log-dir', metavar='DIR', help="where the processes' output goes "
                        '(default: a new temporary directory)')
    parser.add_argument('--summary-json', metavar='FILE', help='also write the summary as JSON')
    parser.add_argument('--quiet', action='store_true', help='no progress lines')
    parser.epilog = ('--ros-args ... (last): ROS arguments for every node started, e.g. '
                     '--ros-args -r com_state:=/robot/com -p use_sim_time:=true')
    return parser


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """bringup's own arguments, and the ROS arguments after ``--ros-args`` (without it)."""
    argv = list(argv)
    if '--ros-args' not in argv:
        return argv, []
    at = argv.index('--ros-args')
    return argv[:at], argv[at + 1:]


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The command line of ``bringup``.

    ``push`` is the list of (vx, vy, t) to send, ``ros_args`` the ROS arguments for every node
    (``--namespace`` first, as a remap).
    """
    parser = _parser()
    own, ros_args = split_ros_args(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(own)
    if args.namespace is not None:
        args.namespace = '/' + args.namespace.strip('/')
        if not _NAMESPACE.fullmatch(args.namespace):
            parser.error(f'--namespace {args.namespace!r} is not a ROS namespace')
        ros_args = ['-r', f'__ns:={args.namespace}', *ros_args]
    args.ros_args = ros_args
    if args.duration is None:
        args.duration = math.inf if args.no_sim else DEFAULT_DURATION
    elif args.duration <= 0 or not math.isfinite(args.duration):
        parser.error('--duration must be positive')
    if args.goal is None and not args.no_sim:
        args.goal = (*DEFAULT_GOAL, 0.0)
    args.goal, args.goal_yaw = (args.goal[:2], args.goal[2]) if args.goal else (None, 0.0)
    if args.no_sim and (args.push or args.lockstep or args.video):
        parser.error('--push, --lockstep and --video need the simulated robot '
                     '(not with --no-sim)')
    _check_robot(parser, args)
    if args.no_push or args.no_sim:
        args.push = []
    elif args.push is None:
        args.push = [parse_push(p) for p in DEFAULT_PUSHES]
    return args


def _check_robot(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """``args.robot`` None with --no-sim; the humanoid installed; a video file named right."""
    if args.no_sim:
        args.robot = None
        return
    if args.robot == 'humanoid' and not humanoid_available():
        parser.error("--robot humanoid needs MuJoCo and mink: pip install -e '.[humanoid]'")
    if args.video and not args.video.lower().endswith(('.gif', '.mp4')):
        parser.error(f'--video must name a .gif or .mp4 file, not {args.video!r}')


def prepare_files(args: argparse.Namespace,
                  log: Callable[[str], None]) -> tuple[FilePath, FilePath]:
    """The parameters file and the log directory of a run; room for its bag."""
    params_file = FilePath(args.params_file) if args.params_file else package_config()
    if args.bag:
        prepare_bag_dir(FilePath(args.bag), log)
    log_dir = FilePath(args.log_dir) if args.log_dir else FilePath(
        tempfile.mkdtemp(prefix='bipedplan_bringup_'))
    log_dir.mkdir(parents=True, exist_ok=True)
    return params_file, log_dir


def prepare_bag_dir(bag: FilePath, log: Callable[[str], None]) -> None:
    """Make room for the recorder: replace an earlier bag, never anything else."""
    if not bag.exists():
        bag.parent.mkdir(parents=True, exist_ok=True)
        return
    if (bag / 'metadata.yaml').exists() or any(bag.glob('*.mcap')):
        log(f'replacing the earlier bag {bag}')
        shutil.rmtree(bag)
    elif bag.is_dir() and not any(bag.iterdir()):
        bag.rmdir()
    else:
        raise SystemExit(f'bringup: {bag} exists and is not a bag; not touching it')
