# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""One ``bringup`` run: start the processes, wait until they are up, play the scenario.

The scenario is a timeline: the goal ``GOAL_DELAY`` after everything is up, each push at
its time, and ``RECOVERY_WINDOW`` after each push the judgement whether it was
recovered. A process that ends by itself stops the run (exit status 1); SIGINT (Ctrl-C)
or SIGTERM stop it with the summary of the run so far (status 130 after SIGINT).

With ``--lockstep`` the timeline is the robot's simulated time: the robot starts paused,
the goal goes to the planner (and is known to be in: a ``replan`` answered after it),
each push goes to the robot stamped with its time on the robot's clock (the robot applies
it then), and only then is the robot resumed; the run ends ``--duration`` simulated
seconds later, the robot paused again. What the run does then depends on the states and
plans alone, not on the machine's load.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path as FilePath
import signal
import sys
import tempfile
import time
from typing import Any

from .filming import stop_grace, video_problem
from .lockstep import start_lockstep
from .observations import Observations
from .options import parse_args, prepare_files
from .processes import (Child, child_commands, ended_by_itself, RobotSetup, start_child,
                        stop_children)
from .summary import format_summary, judge_push, make_summary, progress_line, RunOutcome
from ...online.params import params_file_values

#: The goal is sent this long after everything is up [s].
GOAL_DELAY = 0.5
#: A push is judged (``summary.judge_push``) this long after it was sent [s].
RECOVERY_WINDOW = 2.5
#: Rate of the simulated robot (its com_state) [Hz].
SIM_RATE = 500.0
#: How long processes get to come up [s].
STARTUP_TIMEOUT = 30.0
#: The longest one spin of the scenario loop waits, so that events go out on time [s].
SCENARIO_SPIN = 0.02
#: How long a service of the planner or the robot gets to answer [s].
SERVICE_TIMEOUT = 10.0


def timeline(args: argparse.Namespace) -> list[tuple[float, str, tuple[float, ...]]]:
    """The scenario's events ``(time [s], kind, data)``: goal, pushes and their checks.

    In lockstep the goal and the pushes have gone out before the start: only the checks.
    """
    if args.lockstep:
        return sorted((t + RECOVERY_WINDOW, 'check', (vx, vy, t)) for vx, vy, t in args.push)
    events = [(GOAL_DELAY, 'goal', args.goal)] if args.goal is not None else []
    events += [(t, 'push', (vx, vy)) for vx, vy, t in args.push]
    return sorted(events, key=lambda e: e[0])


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
        self.video: str | None = None
        if args.video and not args.no_sim:
            problem = video_problem(args.video, args.robot)
            if problem:
                self.log(f'no video: {problem}; going on without')
            else:
                self.video = os.path.abspath(args.video)
        self.robot = (RobotSetup(args.robot, args.lockstep, self.video)
                      if not args.no_sim else None)
        if args.robot == 'humanoid' and not args.lockstep:
            self.log('note: in real time the humanoid needs about a free core for itself and '
                     'one for the planner, or it may fall; --lockstep is reliable anywhere')

    def log(self, text: str) -> None:
        """Print ``text`` on stdout, prefixed."""
        print(f'[bringup] {text}', flush=True)

    # ---------------------------------------------------------------- processes

    def start(self, params_file: FilePath, log_dir: FilePath) -> None:
        """Start planner, robot and recorder."""
        ros_params = params_file_values(params_file)
        self.frame = str(ros_params.get('world_frame', 'world'))
        for name, command in child_commands(params_file, ros_params, self.frame,
                                            self.sim_rate, self.args.bag, self.args.ros_args,
                                            sim=self.robot is not None,
                                            robot=self.robot or RobotSetup()):
            self.children.append(start_child(name, command, log_dir))
        self.log('started ' + ', '.join(f'{c.name} (pid {c.process.pid})'
                                        for c in self.children) + f'; output in {log_dir}')

    def check_children(self) -> bool:
        """False (and a report) if a process has ended on its own."""
        for child in self.children:
            how = ended_by_itself(child)
            if how is not None and child.name not in self.crashed:
                self.crashed.append(child.name)
                self.log(f'ERROR: {child.name} {how}; its last output:\n{child.tail()}')
        return not self.crashed

    # ---------------------------------------------------------------- the run

    def run(self) -> int:
        """Run everything; return the exit status."""
        import rclpy
        from rclpy.experimental import EventsExecutor
        from rclpy.signals import SignalHandlerOptions

        from .node import ScenarioNode

        params_file, self.log_dir = prepare_files(self.args, self.log)
        self._catch_signals()
        # The scenario node gets the same ROS arguments (namespace, remaps) as the others.
        ros_args = ['--ros-args', *self.args.ros_args] if self.args.ros_args else []
        rclpy.init(args=['bringup', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
        node = ScenarioNode(self.observed, self.robot.node if self.robot else None,
                            lockstep=self.args.lockstep)
        self.observed.planner_status = f'{node.get_namespace().rstrip("/")}/planner_node: planner'
        executor = EventsExecutor(context=node.context)
        executor.add_node(node)
        self.node = node
        self.executor = executor
        self.log(f'parameters {params_file}')
        try:
            self.start(params_file, self.log_dir)
            ready = self._wait_ready()
            if ready and self.args.lockstep:
                ready = self._start_lockstep()
            if ready:
                self._scenario()
                if self.args.lockstep and self.check_children():
                    self._call(self.node.set_paused(True), 'pause the robot')
        finally:
            grace = ({self.robot.node: stop_grace(self.args.duration)} if self.video else {})
            ended = stop_children(self.children, grace)
            self.log('stopped: ' + ', '.join(f'{k} {v}' for k, v in ended.items()))
            executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
            rclpy.try_shutdown()
        summary = self.summary(ended)
        self.log(format_summary(summary, self.sim_rate))
        if self.args.summary_json:
            FilePath(self.args.summary_json).write_text(json.dumps(summary, indent=2))
        if self.crashed or not ready:
            return 1
        return self._finish()

    def _catch_signals(self) -> None:
        """SIGINT and SIGTERM end the run (the first one counts), not the process."""
        def on_signal(signum: int, _frame: Any) -> None:
            """Remember the first signal; the loops stop at their next turn."""
            if self.stop_signal is None:
                self.stop_signal = signum
                print(f'\n[bringup] {signal.Signals(signum).name}: stopping', flush=True)

        signal.signal(signal.SIGINT, on_signal)
        signal.signal(signal.SIGTERM, on_signal)

    def _finish(self) -> int:
        """Plot the bag if asked; return the exit status of a run that went through."""
        args = self.args
        if self.video:
            self.log(f'video {self.video}' if os.path.exists(self.video) else
                     f'no video written (see {self.robot.node}.log in {self.log_dir})')
        if args.plot and args.bag and self.stop_signal is None:
            from ..plotting import plot_bag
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
        """Handle the node's messages for ``seconds``."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=max(0.0, min(0.05, end - time.monotonic())))

    def _up(self) -> bool:
        """Whether the robot publishes, the planner answers and goal and push are matched.

        A paused lockstep robot sends its state until the planner answers it: the plan, which
        bears the state's stamp, tells that the robot is up, and its service must be there.
        """
        observed, node = self.observed, self.node
        if not (observed.references > 0 and node.goal_pub.get_subscription_count() > 0):
            return False
        if self.args.no_sim:
            return True
        robot_up = (node.robot_parameters.service_is_ready() if self.args.lockstep
                    else observed.com is not None)
        # The pushes go to the robot and, with a bag, to the recorder.
        return robot_up and node.push_pub.get_subscription_count() >= 1 + bool(self.args.bag)

    def _wait_ready(self) -> bool:
        """Wait until everything is up (``_up``)."""
        observed = self.observed
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while time.monotonic() < deadline:
            if self.stop_signal is not None or not self.check_children():
                return False
            if self._up():
                return True
            self._spin(0.05)
        self.log(f'ERROR: not up after {STARTUP_TIMEOUT:g} s (com_state: '
                 f'{observed.com is not None}, references: {observed.references})')
        return False

    # ---------------------------------------------------------------- scenario

    def _call(self, future: Any, what: str) -> Any:
        """Wait for a service's answer (None, and said, after SERVICE_TIMEOUT)."""
        deadline = time.monotonic() + SERVICE_TIMEOUT
        while not future.done() and time.monotonic() < deadline and self.check_children():
            self.executor.spin_once(timeout_sec=0.05)
        if not future.done():
            self.log(f'ERROR: no answer to {what} after {SERVICE_TIMEOUT:g} s')
            return None
        return future.result()

    def _start_lockstep(self) -> bool:
        """Goal and pushes in, then the paused robot resumed (:func:`.lockstep.start`)."""
        problem = start_lockstep(self.node, self.args, self.frame, self.observed.last_plan_ns,
                                 self._call, self.log)
        if problem:
            self.log(f'ERROR: {problem}')
        return problem is None

    def _elapsed(self, start: float) -> float:
        """Seconds of the scenario: simulated in lockstep (the state stamps), else wall."""
        if not self.args.lockstep:
            return time.monotonic() - start
        origin = self.observed.clock_origin
        return (self.observed.last_state_ns - origin[0]) / 1e9 if origin else 0.0

    def _scenario(self) -> None:
        """Send the goal and the pushes on time, print progress, check recoveries."""
        args = self.args
        events = timeline(self.args)
        self.observed.start_clock()
        start = time.monotonic()
        next_progress = 1.0
        while self.stop_signal is None and self.check_children():
            elapsed = self._elapsed(start)
            if elapsed >= args.duration:
                break
            while events and events[0][0] <= elapsed:
                _, kind, data = events.pop(0)
                self._play(kind, data, elapsed, events)
            if elapsed >= next_progress:
                next_progress += 1.0
                if not args.quiet:
                    self.log(progress_line(self.observed, elapsed))
            self._spin(SCENARIO_SPIN)
        # Pushes sent whose recovery window did not end before the run: judge them now
        # (pushes never sent, because the run ended first, are not counted).
        for _, kind, data in events:
            if kind == 'check':
                self.push_checks.append(judge_push(self.observed, *data, early=True))

    def _play(self, kind: str, data: tuple[float, ...], elapsed: float,
              events: list[tuple[float, str, tuple[float, ...]]]) -> None:
        """Send a goal or a push (and schedule its check), or judge a push, at ``elapsed``."""
        if kind == 'goal':
            self.node.send_goal(*data, self.frame, self.args.goal_yaw)
            self.log(f'{elapsed:5.1f} s  goal ({data[0]:.2f}, {data[1]:.2f}) m')
        elif kind == 'push':
            self.node.send_push(*data, self.frame)
            self.log(f'{elapsed:5.1f} s  push ({data[0]:+.2f}, {data[1]:+.2f}) m/s')
            events.append((elapsed + RECOVERY_WINDOW, 'check', (*data, elapsed)))
            events.sort(key=lambda e: e[0])
        else:
            self.push_checks.append(judge_push(self.observed, *data))
            if not self.args.quiet:
                check = self.push_checks[-1]
                self.log(f'{elapsed:5.1f} s  push at {data[2]:.1f} s '
                         f'{"recovered" if check["recovered"] else "NOT recovered"}')

    # ---------------------------------------------------------------- summary

    def summary(self, ended: dict[str, str]) -> dict[str, Any]:
        """The results of the run as plain data (``summary.make_summary``)."""
        return make_summary(self.observed, RunOutcome(
            goal=self.args.goal, sim_rate=None if self.args.no_sim else self.sim_rate,
            pushes=self.push_checks,
            pushes_planned=len(self.args.push), crashed=self.crashed, stopped=ended,
            interrupted=self.stop_signal is not None, log_dir=str(self.log_dir),
            robot=self.args.robot, lockstep=self.args.lockstep, video=self.video,
            goal_yaw=self.args.goal_yaw))


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``bringup``; returns the exit status."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.plot and not args.bag:
        args.bag = os.path.join(tempfile.mkdtemp(prefix='bipedplan_bag_'), 'bag')
    return Bringup(args).run()
