# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``bringup``: the plain Python entry script that replaces a launch file (contract section 5).

::

    bringup [--duration S] [--push VX,VY@T ...] [--goal X,Y] [--bag DIR] [--plot FILE]

starts ``planner_node`` (with ``--ros-args --params-file`` the package's
``config/planner.yaml``), ``sim_node`` and, with ``--bag``, ``recorder -o DIR``, each as its
own process; runs the scenario (walk to the goal, pushed on the way) from a small
in-process node; prints a progress line per second; stops everything on Ctrl-C or at the
end (SIGINT, then SIGTERM and SIGKILL after timeouts); prints a summary (steps taken,
pushes recovered, final CoM error, solve-time and state -> reference latency percentiles)
and, with ``--plot``, plots the bag. If a process dies on the way, bringup says which and
how, stops the others and exits with status 1.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from ..online.params import params_file_values

#: Default scenario: walk 2 m forward, pushed sideways and forward mid-walk.
DEFAULT_GOAL = (2.0, 0.0)
DEFAULT_PUSHES = ('0.2,0.1@3.0',)
DEFAULT_DURATION = 16.0
#: The goal is sent this long after everything is up [s].
GOAL_DELAY = 0.5
#: A push counts as recovered if this long after it the planner reports a capturable plan
#: and the CoM moves slower than RECOVERED_SPEED [s], [m/s].
RECOVERY_WINDOW = 2.5
RECOVERED_SPEED = 1.0
#: The status the planner started here publishes on /diagnostics ('<node name>: planner').
PLANNER_STATUS = 'planner_node: planner'
#: Rate of the simulated robot (its com_state) [Hz].
SIM_RATE = 500.0
#: How long processes get to come up, and to stop after SIGINT / SIGTERM [s].
STARTUP_TIMEOUT = 30.0
SIGINT_TIMEOUT = 5.0
SIGTERM_TIMEOUT = 2.0
_NS = 1_000_000_000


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
    candidate = FilePath(__file__).resolve().parents[2] / 'config' / name
    if candidate.is_file():
        return candidate
    raise FileNotFoundError(f'config/{name} of bipedplan not found (not in the ament index '
                            f'and not at {candidate})')


def _pair(text: str) -> tuple[float, float]:
    parts = text.split(',')
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f'expected X,Y, got {text!r}')
    try:
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected two numbers X,Y, got {text!r}') from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f'non-finite value in {text!r}')
    return x, y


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


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The command line of ``bringup``."""
    parser = argparse.ArgumentParser(
        prog='bringup', description='Run planner_node, sim_node (and the recorder) through '
        'a walk-and-push scenario and print a summary.')
    parser.add_argument('--duration', type=float, default=DEFAULT_DURATION, metavar='S',
                        help=f'scenario length in seconds (default {DEFAULT_DURATION:g})')
    parser.add_argument('--push', type=parse_push, action='append', metavar='VX,VY@T',
                        help='add VX,VY [m/s] to the CoM T seconds after the start; repeatable; '
                        'write --push=-0.2,0.1@5 when VX is negative '
                        f'(default {" ".join(DEFAULT_PUSHES)})')
    parser.add_argument('--no-push', action='store_true', help='no push at all')
    parser.add_argument('--goal', type=_pair, default=DEFAULT_GOAL, metavar='X,Y',
                        help='goal in the world frame [m] (default %g,%g; --goal=-1,0 for a '
                        'negative X)' % DEFAULT_GOAL)
    parser.add_argument('--bag', metavar='DIR', help='record the run into this bag directory '
                        '(an existing bag there is replaced)')
    parser.add_argument('--plot', metavar='FILE', help='plot the bag into this PNG')
    parser.add_argument('--params-file', metavar='YAML', help='planner parameters '
                        '(default: the package config/planner.yaml)')
    parser.add_argument('--log-dir', metavar='DIR', help='where the processes\' output goes '
                        '(default: a new temporary directory)')
    parser.add_argument('--summary-json', metavar='FILE', help='also write the summary as JSON')
    parser.add_argument('--quiet', action='store_true', help='no progress lines')
    args = parser.parse_args(argv)
    if args.duration <= 0 or not math.isfinite(args.duration):
        parser.error('--duration must be positive')
    if args.no_push:
        args.push = []
    elif args.push is None:
        args.push = [parse_push(p) for p in DEFAULT_PUSHES]
    return args


# --------------------------------------------------------------------------------------------
# processes
# --------------------------------------------------------------------------------------------

@dataclass
class Child:
    """A started process and where its output goes."""

    name: str
    process: subprocess.Popen
    log_path: FilePath

    def tail(self, lines: int = 15) -> str:
        """The last lines of its output."""
        try:
            text = self.log_path.read_text(errors='replace').rstrip().splitlines()
        except OSError:
            return ''
        return '\n'.join(f'    {line}' for line in text[-lines:])


def _module_command(module: str, *args: str) -> list[str]:
    """Run ``bipedplan_ros.<module>.main`` with this interpreter (pip or colcon install)."""
    code = f'import sys; from bipedplan_ros.{module} import main; sys.exit(main(sys.argv[1:]))'
    return [sys.executable, '-c', code, *args]


def start_child(name: str, command: list[str], log_dir: FilePath) -> Child:
    """Start ``command`` in its own session (Ctrl-C reaches bringup only), output to a log."""
    log_path = log_dir / f'{name}.log'
    with open(log_path, 'wb') as log:
        process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=log,
                                   stderr=subprocess.STDOUT, start_new_session=True)
    return Child(name, process, log_path)


def stop_children(children: list[Child]) -> dict[str, str]:
    """SIGINT, then SIGTERM, then SIGKILL after timeouts; return how each one ended."""
    ended: dict[str, str] = {}
    for stage, timeout in ((signal.SIGINT, SIGINT_TIMEOUT), (signal.SIGTERM, SIGTERM_TIMEOUT),
                           (signal.SIGKILL, 5.0)):
        running = [c for c in children if c.process.poll() is None]
        if not running:
            break
        for child in running:
            try:
                child.process.send_signal(stage)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + timeout
        for child in running:
            try:
                child.process.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                continue
            ended[child.name] = f'{stage.name} -> exit {child.process.returncode}'
    for child in children:
        ended.setdefault(child.name, f'exit {child.process.returncode}')
    return ended


# --------------------------------------------------------------------------------------------
# the in-process scenario node
# --------------------------------------------------------------------------------------------

@dataclass
class Observations:
    """What the scenario node saw."""

    com: np.ndarray | None = None
    velocity: np.ndarray | None = None
    steps: int = 0
    next_touchdown_ns: int | None = None
    footholds_left: int = 0
    latencies_ns: list[int] = field(default_factory=list)
    references: int = 0
    first_state_ns: int | None = None
    last_state_ns: int | None = None
    markers: int = 0
    status: Any = None
    values: dict[str, str] = field(default_factory=dict)


def _make_scenario_node(observed: Observations) -> Any:
    """The node that sends the goal and the pushes and watches the robot."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, Vector3Stamped
    from nav_msgs.msg import Odometry, Path
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from visualization_msgs.msg import MarkerArray

    from ..ros import conversions

    class ScenarioNode(Node):
        """Sends the goal and pushes; records CoM, steps, latency and planner status."""

        def __init__(self) -> None:
            super().__init__('bringup')
            references = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                    durability=DurabilityPolicy.TRANSIENT_LOCAL)
            latest = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
            self.goal_pub = self.create_publisher(PoseStamped, 'goal_pose', 10)
            self.push_pub = self.create_publisher(Vector3Stamped, 'push', 10)
            self.create_subscription(Odometry, 'com_state', self._on_state, latest)
            # footsteps is the last of the four references the planner publishes per state.
            self.create_subscription(Path, 'footsteps', self._on_footsteps, references,
                                     raw=True)
            self.create_subscription(MarkerArray, 'plan_markers', self._on_markers,
                                     references, raw=True)
            self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)

        def now_ns(self) -> int:
            return self.get_clock().now().nanoseconds

        def _on_state(self, msg: Any) -> None:
            stamp = conversions.stamp_to_ns(msg.header.stamp)
            if observed.first_state_ns is None:
                observed.first_state_ns = stamp
            observed.last_state_ns = stamp
            observed.com = np.array([msg.pose.pose.position.x, msg.pose.pose.position.y])
            observed.velocity = np.array([msg.twist.twist.linear.x, msg.twist.twist.linear.y])

        def _on_footsteps(self, data: bytes) -> None:
            stamp = conversions.header_stamp_ns(data)
            observed.latencies_ns.append(self.now_ns() - stamp)
            observed.references += 1
            self._count_steps(stamp, conversions.read_path(data))

        def _count_steps(self, stamp_ns: int, footsteps: Any) -> None:
            if observed.next_touchdown_ns is not None and stamp_ns >= observed.next_touchdown_ns:
                observed.steps += 1
            times = footsteps.times_ns
            observed.next_touchdown_ns = int(times[0]) if len(times) else None
            observed.footholds_left = len(times)

        def _on_markers(self, data: bytes) -> None:
            observed.markers += 1

        def _on_diagnostics(self, msg: Any) -> None:
            for status in msg.status:
                if status.name == PLANNER_STATUS:
                    observed.status = status
                    observed.values = {kv.key: kv.value for kv in status.values}

        def send_goal(self, x: float, y: float, frame: str) -> None:
            goal = PoseStamped()
            goal.header.frame_id = frame
            conversions.set_stamp(goal.header.stamp, self.now_ns())
            goal.pose.position.x, goal.pose.position.y = x, y
            goal.pose.orientation.w = 1.0
            self.goal_pub.publish(goal)

        def send_push(self, vx: float, vy: float, frame: str) -> None:
            push = Vector3Stamped()
            push.header.frame_id = frame
            conversions.set_stamp(push.header.stamp, self.now_ns())
            push.vector.x, push.vector.y = vx, vy
            self.push_pub.publish(push)

    return ScenarioNode()


# --------------------------------------------------------------------------------------------
# the run
# --------------------------------------------------------------------------------------------

_LEVELS = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}


def _level(status: Any) -> str:
    if status is None:
        return '-'
    return _LEVELS.get(status.level[0] if isinstance(status.level, bytes) else status.level,
                       '?')


def _percentiles(values: list[float] | np.ndarray) -> dict[str, float]:
    if len(values) == 0:
        return {}
    p50, p90, p99 = np.percentile(values, [50, 90, 99])
    return {'p50': float(p50), 'p90': float(p90), 'p99': float(p99),
            'max': float(np.max(values)), 'n': int(len(values))}


class Bringup:
    """One run of the scenario."""

    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.children: list[Child] = []
        self.stop_signal: int | None = None
        self.crashed: list[str] = []
        self.observed = Observations()
        self.push_checks: list[dict[str, Any]] = []
        self.sim_rate = SIM_RATE

    def log(self, text: str) -> None:
        print(f'[bringup] {text}', flush=True)

    # ---------------------------------------------------------------- processes

    def start(self, params_file: FilePath, log_dir: FilePath) -> None:
        """Start planner, robot and recorder."""
        ros_params = params_file_values(params_file)
        self.frame = str(ros_params.get('world_frame', 'world'))
        sim_args = ['--ros-args', '-p', f'rate:={self.sim_rate}']
        for name in ('com_height', 'gravity'):
            if name in ros_params:
                sim_args += ['-p', f'{name}:={float(ros_params[name])!r}']
        sim_args += ['-p', f'world_frame:={self.frame}']
        commands = [
            ('planner_node', _module_command('planner_node', '--ros-args', '--params-file',
                                             str(params_file))),
            ('sim_node', _module_command('sim_node', *sim_args)),
        ]
        if self.args.bag:
            commands.append(('recorder', _module_command('recorder', '-o', self.args.bag)))
        for name, command in commands:
            self.children.append(start_child(name, command, log_dir))
        self.log('started ' + ', '.join(f'{c.name} (pid {c.process.pid})'
                                        for c in self.children) + f'; output in {log_dir}')

    def check_children(self) -> bool:
        """False (and a report) if a process has ended on its own."""
        for child in self.children:
            code = child.process.poll()
            if code is not None and child.name not in self.crashed:
                self.crashed.append(child.name)
                how = (f'killed by {signal.Signals(-code).name}' if code < 0
                       else f'exited with status {code}')
                self.log(f'ERROR: {child.name} {how}; its last output:\n{child.tail()}')
        return not self.crashed

    # ---------------------------------------------------------------- scenario

    def run(self) -> int:
        """Run everything; return the exit status."""
        import rclpy
        from rclpy.experimental import EventsExecutor
        from rclpy.signals import SignalHandlerOptions

        args = self.args
        params_file = FilePath(args.params_file) if args.params_file else package_config()
        if args.bag:
            _prepare_bag_dir(FilePath(args.bag), self.log)
        log_dir = FilePath(args.log_dir) if args.log_dir else FilePath(
            tempfile.mkdtemp(prefix='bipedplan_bringup_'))
        log_dir.mkdir(parents=True, exist_ok=True)
        self.log_dir = log_dir

        def on_signal(signum: int, _frame: Any) -> None:
            if self.stop_signal is None:
                self.stop_signal = signum
                print(f'\n[bringup] {signal.Signals(signum).name}: stopping', flush=True)

        signal.signal(signal.SIGINT, on_signal)
        signal.signal(signal.SIGTERM, on_signal)
        rclpy.init(args=['bringup'], signal_handler_options=SignalHandlerOptions.NO)
        node = _make_scenario_node(self.observed)
        executor = EventsExecutor(context=node.context)
        executor.add_node(node)
        self.node = node
        self.executor = executor
        self.log(f'parameters {params_file}')
        try:
            self.start(params_file, log_dir)
            ready = self._wait_ready()
            if ready:
                self._scenario()
        finally:
            ended = stop_children(self.children)
            self.log('stopped: ' + ', '.join(f'{k} {v}' for k, v in ended.items()))
            executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
            rclpy.try_shutdown()
        summary = self.summary(ended)
        self._print_summary(summary)
        if args.summary_json:
            FilePath(args.summary_json).write_text(json.dumps(summary, indent=2))
        if self.crashed or not ready:
            return 1
        if args.plot and args.bag and self.stop_signal is None:
            from .plotting import plot_bag
            try:
                out = plot_bag(args.bag, args.plot)
            except Exception as error:  # noqa: BLE001 - the run itself went fine
                self.log(f'ERROR: plotting {args.bag} failed: {type(error).__name__}: {error}')
                return 1
            self.log(f'plot {out or args.plot}')
        if args.bag:
            self.log(f'bag {args.bag}')
        return 130 if self.stop_signal == signal.SIGINT else 0

    def _spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=max(0.0, min(0.05, end - time.monotonic())))

    def _wait_ready(self) -> bool:
        """Wait until the robot publishes, the planner answers and the goal/push topics match."""
        observed, node = self.observed, self.node
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while time.monotonic() < deadline:
            if self.stop_signal is not None or not self.check_children():
                return False
            if (observed.com is not None and observed.references > 0
                    and node.goal_pub.get_subscription_count() > 0
                    and node.push_pub.get_subscription_count() > 0):
                return True
            self._spin(0.05)
        self.log(f'ERROR: not up after {STARTUP_TIMEOUT:g} s (com_state: '
                 f'{observed.com is not None}, references: {observed.references})')
        return False

    def _scenario(self) -> None:
        """Send the goal and the pushes on time, print progress, check recoveries."""
        args, node = self.args, self.node
        events = [(GOAL_DELAY, 'goal', args.goal)]
        events += [(t, 'push', (vx, vy)) for vx, vy, t in args.push]
        events.sort(key=lambda e: e[0])
        start = time.monotonic()
        next_progress = 1.0
        self.goal_sent = False
        while self.stop_signal is None and self.check_children():
            elapsed = time.monotonic() - start
            if elapsed >= args.duration:
                break
            while events and events[0][0] <= elapsed:
                _, kind, data = events.pop(0)
                if kind == 'goal':
                    node.send_goal(*data, self.frame)
                    self.goal_sent = True
                    self.log(f'{elapsed:5.1f} s  goal ({data[0]:.2f}, {data[1]:.2f}) m')
                elif kind == 'push':
                    node.send_push(*data, self.frame)
                    self.log(f'{elapsed:5.1f} s  push ({data[0]:+.2f}, {data[1]:+.2f}) m/s')
                    events.append((elapsed + RECOVERY_WINDOW, 'check', (*data, elapsed)))
                    events.sort(key=lambda e: e[0])
                else:
                    self.push_checks.append(self._recovery(*data))
            if elapsed >= next_progress:
                next_progress += 1.0
                if not args.quiet:
                    self.log(self._progress(elapsed))
            self._spin(0.02)
        # Pushes sent whose recovery window did not end before the run: judge them now
        # (pushes never sent, because the run ended first, are not counted).
        for _, kind, data in events:
            if kind == 'check':
                self.push_checks.append(self._recovery(*data, early=True))

    def _recovery(self, vx: float, vy: float, t: float, early: bool = False) -> dict[str, Any]:
        observed = self.observed
        speed = float(np.hypot(*observed.velocity)) if observed.velocity is not None else math.nan
        capturable = observed.values.get('capturable') == 'true'
        recovered = capturable and speed < RECOVERED_SPEED
        return {'push': [vx, vy], 'time': t, 'recovered': bool(recovered),
                'capturable': capturable, 'speed': speed, 'judged_early': early}

    def _progress(self, elapsed: float) -> str:
        o = self.observed
        com = f'({o.com[0]:6.3f}, {o.com[1]:6.3f})' if o.com is not None else '(-, -)'
        message = o.status.message if o.status is not None else ''
        return (f'{elapsed:5.1f} s  CoM {com} m  steps {o.steps:2d} (+{o.footholds_left} planned)'
                f'  {_level(o.status)} {message}')

    # ---------------------------------------------------------------- summary

    def summary(self, ended: dict[str, str]) -> dict[str, Any]:
        """The results of the run as plain data."""
        o = self.observed
        goal = np.asarray(self.args.goal, dtype=float)
        error = float(np.linalg.norm(o.com - goal)) if o.com is not None else None
        values = o.values

        def number(key: str) -> float | None:
            try:
                return float(values[key])
            except (KeyError, ValueError):
                return None

        received = number('states_received')
        # The robot publishes at sim_rate on a fixed timer: count the states by their stamps.
        states = (round((o.last_state_ns - o.first_state_ns) / _NS * self.sim_rate) + 1
                  if o.first_state_ns is not None else 0)
        published = number('plans_published')
        return {
            'goal': goal.tolist(),
            'final_com': o.com.tolist() if o.com is not None else None,
            'final_com_error_m': error,
            'steps_taken': o.steps,
            'pushes': self.push_checks,
            'pushes_planned': len(self.args.push),
            'pushes_recovered': sum(p['recovered'] for p in self.push_checks),
            'latency_ms': _percentiles(np.array(o.latencies_ns) / 1e6),
            'solve_time_ms': {'p50': number('solve_time_p50_ms'),
                              'p99': number('solve_time_p99_ms'),
                              'max': number('solve_time_max_ms')},
            'states_received': received,
            'states_rejected': number('states_rejected'),
            'plans_published': published,
            'states_published': states,
            'states_answered': (o.references / states) if states else None,
            'markers_received': o.markers,
            'last_status': ({'level': _level(o.status), 'message': o.status.message}
                            if o.status is not None else None),
            'crashed': self.crashed,
            'stopped': ended,
            'interrupted': self.stop_signal is not None,
            'log_dir': str(self.log_dir),
        }

    def _print_summary(self, s: dict[str, Any]) -> None:
        o_refs = s['latency_ms'].get('n', 0)
        lines = ['summary']
        if s['final_com'] is not None:
            lines.append(f'  final CoM ({s["final_com"][0]:.3f}, {s["final_com"][1]:.3f}) m, '
                         f'goal ({s["goal"][0]:.2f}, {s["goal"][1]:.2f}) m: error '
                         f'{s["final_com_error_m"]:.3f} m')
        lines.append(f'  steps taken {s["steps_taken"]}')
        unsent = s['pushes_planned'] - len(s['pushes'])
        lines.append(f'  pushes recovered {s["pushes_recovered"]}/{len(s["pushes"])}'
                     + (f' ({unsent} not sent: the run ended first)' if unsent else '') + ''.join(
            f'\n    ({p["push"][0]:+.2f}, {p["push"][1]:+.2f}) m/s at {p["time"]:.1f} s: '
            f'{"recovered" if p["recovered"] else "NOT recovered"} (capturable '
            f'{p["capturable"]}, speed {p["speed"]:.2f} m/s'
            f'{", judged at the end of the run" if p["judged_early"] else ""})'
            for p in s['pushes']))
        solve = s['solve_time_ms']
        if solve['p50'] is not None:
            lines.append(f'  solve time p50 {solve["p50"]:.2f} ms, p99 {solve["p99"]:.2f} ms, '
                         f'max {solve["max"] or 0:.2f} ms (planner, last 10000 solves)')
        lat = s['latency_ms']
        if lat:
            lines.append(f'  state -> references latency p50 {lat["p50"]:.2f} ms, p90 '
                         f'{lat["p90"]:.2f} ms, p99 {lat["p99"]:.2f} ms, max {lat["max"]:.2f} ms '
                         f'({lat["n"]} plans)')
        if s['states_answered'] is not None:
            lines.append(f'  states answered {s["states_answered"]:.1%} ({o_refs} plans for '
                         f'~{s["states_published"]} states at {self.sim_rate:g} Hz; the planner '
                         f'took {s["states_received"] or 0:.0f}, rejected '
                         f'{s["states_rejected"] or 0:.0f})')
        if s['last_status']:
            lines.append(f'  planner status {s["last_status"]["level"]} '
                         f'{s["last_status"]["message"]}; {s["markers_received"]} marker arrays')
        if s['crashed']:
            lines.append(f'  CRASHED: {", ".join(s["crashed"])} (output in {s["log_dir"]})')
        self.log('\n'.join(lines))


def _prepare_bag_dir(bag: FilePath, log: Any) -> None:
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


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``bringup``; returns the exit status."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.plot and not args.bag:
        args.bag = os.path.join(tempfile.mkdtemp(prefix='bipedplan_bag_'), 'bag')
    return Bringup(args).run()


if __name__ == '__main__':
    sys.exit(main())
