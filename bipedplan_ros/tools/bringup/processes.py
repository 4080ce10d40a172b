# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The processes ``bringup`` runs: planner, simulated robot and recorder, and their end.

Each runs in its own session with its output in a log file, so that Ctrl-C reaches
bringup alone and bringup decides how the others stop: SIGINT first, then SIGTERM, then
SIGKILL, each after a timeout.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path as FilePath
import signal
import subprocess
import sys
import time
from typing import Any

from .options import ROBOTS
from ...humanoid import SWING_FOOT_ACCELERATION as HUMANOID_SWING_FOOT_ACCELERATION

#: How long processes get to stop after SIGINT, after SIGTERM and after SIGKILL [s].
SIGINT_TIMEOUT = 5.0
SIGTERM_TIMEOUT = 2.0
SIGKILL_TIMEOUT = 5.0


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


@dataclass(frozen=True)
class RobotSetup:
    """The simulated robot bringup starts.

    Attributes:
        kind: ``'humanoid'`` (``humanoid_sim``) or ``'lip'`` (``sim_node``).
        lockstep: In lockstep on its own clock, publishing ``/clock``, started paused
            (bringup resumes it once the goal and the pushes are in).
        video: The humanoid films itself into this file; None: no video.
    """

    kind: str = 'lip'
    lockstep: bool = False
    video: str | None = None

    @property
    def node(self) -> str:
        """The name of the robot's ROS node, and of its process."""
        return ROBOTS[self.kind]


#: What the recorder records of the humanoid beyond its default topics.
HUMANOID_TOPICS = ('measured_zmp', 'left_foot_reference', 'right_foot_reference',
                   'joint_states')


def child_commands(params_file: FilePath, ros_params: Mapping[str, Any], frame: str,
                   sim_rate: float, bag: str | None, ros_args: Sequence[str] = (),
                   sim: bool = True, robot: RobotSetup = RobotSetup()
                   ) -> list[tuple[str, list[str]]]:
    """The ``(name, command)`` of each process to start.

    :param ros_params: the planner's parameters from ``params_file``; the robot takes the
        same CoM height and gravity.
    :param frame: the world frame of planner and robot.
    :param sim_rate: rate of the robot's ``com_state`` [Hz].
    :param bag: bag directory for the recorder; None for no recorder.
    :param ros_args: ROS arguments for every node (after theirs, so they take precedence).
    :param sim: start the simulated robot (False: a real robot publishes ``com_state``).
    :param robot: which robot, and how it runs; in lockstep the planner is on
        ``use_sim_time``.
    """
    sim_args = ['--ros-args', '-p', f'rate:={sim_rate}']
    for name in ('com_height', 'gravity'):
        if name in ros_params:
            sim_args += ['-p', f'{name}:={float(ros_params[name])!r}']
    sim_args += ['-p', f'world_frame:={frame}']
    planner_args = ['--ros-args', '--params-file', str(params_file)]
    if sim and robot.lockstep:
        sim_args += ['-p', 'lockstep:=true', '-p', 'publish_clock:=true', '-p', 'paused:=true']
        planner_args += ['-p', 'use_sim_time:=true']
    if sim and robot.kind == 'humanoid':
        if robot.video:
            sim_args += ['-p', f'video:={robot.video}']
        if 'swing_foot_acceleration' not in ros_params:
            # A body's swing foot follows a late foothold move only this fast (what the
            # humanoid is planned with in process too); a parameters file that sets it wins.
            planner_args += ['-p', 'swing_foot_acceleration:='
                             f'{HUMANOID_SWING_FOOT_ACCELERATION!r}']
    commands = [('planner_node', _module_command('ros.planner_node', *planner_args,
                                                 *ros_args))]
    if sim:
        commands.append((robot.node, _module_command(f'ros.{robot.node}', *sim_args,
                                                     *ros_args)))
    if bag:
        from ...ros.recorder import DEFAULT_TOPICS

        topics = ([*DEFAULT_TOPICS, *HUMANOID_TOPICS] if sim and robot.kind == 'humanoid'
                  else [])
        commands.append(('recorder', _module_command(
            'ros.recorder', '-o', bag, *topics,
            *(['--ros-args', *ros_args] if ros_args else []))))
    return commands


def start_child(name: str, command: list[str], log_dir: FilePath) -> Child:
    """Start ``command`` in its own session (Ctrl-C reaches bringup only), output to a log."""
    log_path = log_dir / f'{name}.log'
    with open(log_path, 'wb') as log:
        process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=log,
                                   stderr=subprocess.STDOUT, start_new_session=True)
    return Child(name, process, log_path)


def ended_by_itself(child: Child) -> str | None:
    """How ``child`` ended (``'exited with status 1'``, ``'killed by SIGSEGV'``), if it has."""
    code = child.process.poll()
    if code is None:
        return None
    return f'killed by {signal.Signals(-code).name}' if code < 0 else f'exited with status {code}'


def stop_children(children: list[Child],
                  grace: Mapping[str, float] | None = None) -> dict[str, str]:
    """SIGINT, then SIGTERM, then SIGKILL after timeouts; return how each one ended.

    :param grace: more seconds after SIGINT for the processes named (a robot writing its
        video).
    """
    ended: dict[str, str] = {}
    grace = grace or {}
    for stage, timeout in ((signal.SIGINT, SIGINT_TIMEOUT), (signal.SIGTERM, SIGTERM_TIMEOUT),
                           (signal.SIGKILL, SIGKILL_TIMEOUT)):
        running = [c for c in children if c.process.poll() is None]
        if not running:
            break
        for child in running:
            try:
                child.process.send_signal(stage)
            except ProcessLookupError:
                pass
        start = time.monotonic()
        for child in running:
            extra = grace.get(child.name, 0.0) if stage == signal.SIGINT else 0.0
            try:
                child.process.wait(max(0.0, start + timeout + extra - time.monotonic()))
            except subprocess.TimeoutExpired:
                continue
            ended[child.name] = f'{stage.name} -> exit {child.process.returncode}'
    for child in children:
        ended.setdefault(child.name, f'exit {child.process.returncode}')
    return ended
