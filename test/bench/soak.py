# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Soak benchmark (not a test): planner_node fed 500 Hz state for minutes, with pushes.

Usage::

    .venv/bin/python test/bench/soak.py [--minutes 10] [--rate 500] [--push-period 3]

Starts ``planner_node`` (``config/planner.yaml``) and ``sim_node -p rate:=RATE`` as their
own processes in the namespace ``/soak`` (localhost discovery, a domain id of this run
unless ``ROS_DOMAIN_ID`` is set). The simulated robot publishes its CoM state at RATE and
follows the planner's ZMP reference; every ``--push-period`` seconds this process pushes it
(``push`` topic, alternating directions), and every ``--goal-period`` seconds sends a goal
alternately 1 m ahead and back, so the planner stands, steps to recover and walks.

This process listens with raw subscriptions (no deserialisation) and prints, per minute:
states and complete plans (all four references stamped with one state) per second, the
latency from a state's stamp to the arrival here of the last of its four references
(p50 / p90 / p99 / max), the planner's diagnostics level counts and worst solve time
(``solve_time_max_ms``), and the planner's and the robot's memory (``VmRSS`` and ``VmHWM``
from ``/proc/PID/status``). Memory should stay flat and the latency percentiles should not
drift from minute to minute.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path as FilePath
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np
from references import CompletePlans, REFERENCES

REPO = FilePath(__file__).resolve().parents[2]
CONFIG = REPO / 'config' / 'planner.yaml'
NAMESPACE = '/soak'
LEVELS = ('OK', 'WARN', 'ERROR', 'STALE')
#: A CoM this far from the mid-point of the feet means the robot fell [m]: the soak then
#: restarts sim_node between the feet and resets the planner (counted as "lost").
LOST_DISTANCE = 3.0


def start(module: str, args: list[str], log: FilePath) -> subprocess.Popen:
    """Run ``bipedplan_ros.<module>.main(args)`` as a process, output into ``log``."""
    code = f'import sys; from bipedplan_ros.{module} import main; sys.exit(main(sys.argv[1:]))'
    return subprocess.Popen([sys.executable, '-c', code, *args], stdin=subprocess.DEVNULL,
                            stdout=open(log, 'wb'), stderr=subprocess.STDOUT)


def memory_kb(pid: int) -> dict[str, int]:
    """VmRSS and VmHWM [kB] of a process (empty once it is gone)."""
    values = {}
    try:
        with open(f'/proc/{pid}/status') as status:
            for line in status:
                key, _, rest = line.partition(':')
                if key in ('VmRSS', 'VmHWM'):
                    values[key] = int(rest.split()[0])
    except OSError:
        pass
    return values


class Listener:
    """Matches reference stamps to state stamps; keeps one minute of figures at a time."""

    def __init__(self, node) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped, Vector3Stamped
        from nav_msgs.msg import Odometry, Path
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from std_srvs.srv import Trigger
        from visualization_msgs.msg import MarkerArray

        self.node = node
        references = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for topic in REFERENCES:
            node.create_subscription(Path, f'{NAMESPACE}/{topic}', self._on_reference,
                                     references, raw=True)
        node.create_subscription(Odometry, f'{NAMESPACE}/com_state', self._on_state,
                                 QoSProfile(depth=100), raw=True)
        node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 50)
        node.create_subscription(MarkerArray, f'{NAMESPACE}/plan_markers', self._on_markers,
                                 references)
        self.reset_client = node.create_client(Trigger, f'{NAMESPACE}/reset')
        self.stance: np.ndarray | None = None   # mid-point of the feet on the ground [m]
        self.push_pub = node.create_publisher(Vector3Stamped, f'{NAMESPACE}/push', 10)
        self.goal_pub = node.create_publisher(PoseStamped, f'{NAMESPACE}/goal_pose', 10)
        self.plans = CompletePlans(1000)
        self.last_state = None
        self.reset()

    def reset(self) -> None:
        """Start a new minute."""
        self.latencies: list[int] = []
        self.states = 0
        self.levels = dict.fromkeys(LEVELS, 0)
        self.max_solve_ms = 0.0
        self.lost = 0

    def _on_state(self, data: bytes) -> None:
        self.states += 1
        self.last_state = data

    def _on_reference(self, data: bytes) -> None:
        received = self.node.get_clock().now().nanoseconds
        stamp = self.plans.add(data)
        if stamp is not None:
            self.latencies.append(received - stamp)

    def _on_markers(self, msg) -> None:
        feet = [(m.pose.position.x, m.pose.position.y) for m in msg.markers
                if m.ns == 'footsteps' and m.color.a == 1.0]
        if len(feet) == 2:
            self.stance = np.mean(feet, axis=0)

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            if status.name.endswith('planner_node: planner'):
                level = status.level[0] if isinstance(status.level, bytes) else status.level
                self.levels[LEVELS[int(level)]] += 1
                for kv in status.values:
                    if kv.key == 'solve_time_max_ms' and kv.value:
                        self.max_solve_ms = max(self.max_solve_ms, float(kv.value))

    def push(self, vx: float, vy: float) -> None:
        from geometry_msgs.msg import Vector3Stamped

        from bipedplan_ros.ros.checks import set_stamp

        msg = Vector3Stamped()
        set_stamp(msg.header.stamp, self.node.get_clock().now().nanoseconds)
        msg.vector.x, msg.vector.y = vx, vy
        self.push_pub.publish(msg)

    def goal(self, x: float, y: float) -> None:
        from geometry_msgs.msg import PoseStamped

        msg = PoseStamped()
        msg.header.frame_id = 'world'
        msg.pose.position.x, msg.pose.position.y = x, y
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)

    def lost_robot(self) -> bool:
        """The robot's CoM is non-finite or more than LOST_DISTANCE from its feet."""
        com = self.com()
        if com is None or self.stance is None:
            return False
        return not (np.isfinite(com).all()
                    and np.hypot(*(np.subtract(com, self.stance))) <= LOST_DISTANCE)

    def com(self) -> tuple[float, float] | None:
        """The robot's latest CoM (x, y) [m]."""
        if self.last_state is None:
            return None
        from nav_msgs.msg import Odometry
        from rclpy.serialization import deserialize_message

        p = deserialize_message(self.last_state, Odometry).pose.pose.position
        return p.x, p.y


def restart_robot(executor, listener: Listener, sim: subprocess.Popen, rate: float,
                  logs: FilePath, count: int) -> subprocess.Popen:
    """The robot fell: SIGKILL sim_node, reset the planner, start sim_node between the feet."""
    from std_srvs.srv import Trigger

    sim.send_signal(signal.SIGKILL)
    sim.wait(10.0)
    future = listener.reset_client.call_async(Trigger.Request())
    deadline = time.monotonic() + 5.0
    while not future.done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
    x, y = listener.stance if listener.stance is not None else (0.0, 0.0)
    return start('ros.sim_node', ['--ros-args', '-r', f'__ns:={NAMESPACE}', '-p',
                                  f'rate:={float(rate)!r}', '-p', f'initial_x:={float(x)!r}',
                                  '-p', f'initial_y:={float(y)!r}'], logs / f'sim_{count}.log')


def print_row(listener: Listener, planner: subprocess.Popen, sim: subprocess.Popen,
              begin: float, line_time: float, interval: float) -> int:
    """Print one interval's figures; return the planner's VmRSS [kB]."""
    lat = np.array(listener.latencies, dtype=float) / 1e6
    planner_mem, sim_mem = memory_kb(planner.pid), memory_kb(sim.pid)
    p50, p90, p99 = np.percentile(lat, [50, 90, 99]) if lat.size else (np.nan,) * 3
    worst = lat.max() if lat.size else np.nan
    levels = '/'.join(str(listener.levels[k]) for k in LEVELS)
    com = listener.com()
    com_text = f'({com[0]:+.2f}, {com[1]:+.2f})' if com else '-'
    print(f'{(line_time - begin) / 60.0:5.1f} {listener.states / interval:8.0f} '
          f'{lat.size / interval:7.1f} {p50:6.1f} {p90:6.1f} {p99:6.1f} {worst:7.1f}      '
          f'{levels:>17} {listener.max_solve_ms:6.1f} '
          f'{planner_mem.get("VmRSS", 0) / 1024:10.1f} {planner_mem.get("VmHWM", 0) / 1024:6.1f} '
          f'{sim_mem.get("VmRSS", 0) / 1024:6.1f}      {listener.lost:4d}  {com_text}',
          flush=True)
    return planner_mem.get('VmRSS', 0)


def main(argv: list[str] | None = None) -> int:
    """Run the soak and print one line per minute; exit status 1 if a process died."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--minutes', type=float, default=10.0)
    parser.add_argument('--rate', type=float, default=500.0, help='state rate [Hz]')
    parser.add_argument('--push-period', type=float, default=3.0, help='[s]')
    parser.add_argument('--push', type=float, default=0.12, help='push speed [m/s]')
    parser.add_argument('--goal-period', type=float, default=20.0, help='[s]')
    parser.add_argument('--interval', type=float, default=60.0,
                        help='seconds per printed line (default one minute)')
    args = parser.parse_args(argv)

    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 101))
    import rclpy
    from rclpy.experimental import EventsExecutor

    logs = FilePath(tempfile.mkdtemp(prefix='bipedplan-soak-'))
    planner = sim = None
    planner = start('ros.planner_node', ['--ros-args', '--params-file', str(CONFIG), '-r',
                                         f'__ns:={NAMESPACE}'], logs / 'planner.log')
    sim = start('ros.sim_node', ['--ros-args', '-r', f'__ns:={NAMESPACE}', '-p',
                                 f'rate:={float(args.rate)!r}'], logs / 'sim.log')
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('soak_listener', context=context)
    executor = EventsExecutor(context=context)  # FIFO: no subscription starves
    executor.add_node(node)
    listener = Listener(node)
    status = 0
    try:
        deadline = time.monotonic() + 60.0
        while (listener.push_pub.get_subscription_count() == 0
               or listener.goal_pub.get_subscription_count() == 0 or not listener.latencies):
            assert time.monotonic() < deadline, f'the nodes did not come up; logs in {logs}'
            executor.spin_once(timeout_sec=0.05)
        print(f'soak: {args.minutes:g} min of {args.rate:g} Hz state, push '
              f'{args.push:g} m/s every {args.push_period:g} s, goal every '
              f'{args.goal_period:g} s; planner pid {planner.pid}, sim pid {sim.pid}; '
              f'logs in {logs}', flush=True)
        print(f'{"min":>5} {"states/s":>8} {"plans/s":>7} {"p50":>6} {"p90":>6} {"p99":>6} '
              f'{"max":>7} [ms] {"OK/WARN/ERR/STALE":>17} {"solve":>6} '
              f'{"plannerRSS":>10} {"HWM":>6} {"simRSS":>6} [MB] {"lost":>4}  CoM', flush=True)
        listener.reset()
        begin = time.monotonic()
        end = begin + 60.0 * args.minutes
        next_push, next_goal, next_line = begin + 1.0, begin, begin + args.interval
        next_check = begin + 1.0
        pushes, goals, lost = 0, 0, 0
        rows = []
        while True:
            now = time.monotonic()
            if now >= next_goal:
                listener.goal(1.0 if goals % 2 == 0 else 0.0, 0.0)
                goals += 1
                next_goal += args.goal_period
            if now >= next_push:
                angle = pushes * 2.4  # a new direction each time
                listener.push(args.push * np.cos(angle), args.push * np.sin(angle))
                pushes += 1
                next_push += args.push_period
            if now >= next_check:
                next_check = now + 0.5
                if listener.lost_robot():
                    lost += 1
                    listener.lost += 1
                    sim = restart_robot(executor, listener, sim, args.rate, logs, lost)
                    listener.last_state = None
                    listener.stance = None
                    next_check = time.monotonic() + 3.0   # the new robot comes up
            if now >= next_line:
                rows.append(print_row(listener, planner, sim, begin, next_line,
                                      args.interval))
                listener.reset()
                next_line += args.interval
                if next_line > end + 1e-6:
                    break
            if planner.poll() is not None or sim.poll() is not None:
                print(f'a process died: planner {planner.poll()}, sim {sim.poll()}; '
                      f'logs in {logs}', flush=True)
                status = 1
                break
            executor.spin_once(timeout_sec=0.002)
        if len(rows) >= 2:
            growth = (rows[-1] - rows[0]) / 1024
            print(f'planner VmRSS first -> last interval: {rows[0] / 1024:.1f} -> '
                  f'{rows[-1] / 1024:.1f} MB ({growth:+.1f} MB); pushes {pushes}, '
                  f'goals {goals}, robot lost {lost} times', flush=True)
    finally:
        for process in (planner, sim):
            if process is not None and process.poll() is None:
                process.send_signal(signal.SIGINT)
        for process in (planner, sim):
            if process is None:
                continue
            try:
                process.wait(5.0)
            except subprocess.TimeoutExpired:
                process.kill()
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        context.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
