# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Node latency: state -> all references published, across processes (bench measure 4).

Usage::

    python -m bipedplan_ros.tools.bench.node_latency [--seconds 5] [--rates 200 500]

For each state rate, in the same run, this process publishes the same ``com_state``
sequence at RATE to

- **planner**: ``planner_node`` (the package's ``config/planner.yaml``), walking toward a
  goal 20 m ahead — the real load: every state is re-planned from (push recovery);
- **floor**: ``planner_node --floor``, which answers every state by re-stamping and
  republishing its last walking plan through the same message code without calling the
  planner — the bare cost of receiving a state and building, serialising and publishing
  the same four messages.

The states are those of an ideal LIP robot walking to the goal under the same planner,
computed here before the run and replayed at the times of their stamps: the two nodes
get the same input from the same two-process set-up (a robot simulator in only one of
them would load the cores only there). This process listens (raw subscriptions: no
deserialisation) and measures, per state stamp, the time from the stamp to the arrival
here of the last of the four references stamped with it (``zmp_reference``,
``com_reference``, ``dcm_reference``, ``footsteps``), and the share of states so answered.
Each (node, rate) runs in a fresh node process. ``bipedplan bench`` runs this module as a
process (:func:`measure_node_latency`) and reads back the rows it writes (:mod:`.measured`).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
from pathlib import Path as FilePath
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any, Iterator, Sequence

import numpy as np

from .measured import run_measurement, write_figures
from .references import CompletePlans, REFERENCES

GOAL_X = 20.0   # [m] far enough to keep walking through every measurement
WARM_UP = 2.0   # [s] walking before a measurement starts
MODULE = 'bipedplan_ros.tools.bench.node_latency'


def config() -> FilePath:
    """The package's ``config/planner.yaml``, which both nodes and the replay use."""
    from ..bringup import package_config

    return package_config('planner.yaml')


def start(module: str, args: list[str], log_path: FilePath) -> subprocess.Popen:
    """Run ``bipedplan_ros.<module>.main(args)`` as a process, output into ``log_path``."""
    code = f'import sys; from bipedplan_ros.{module} import main; sys.exit(main(sys.argv[1:]))'
    return subprocess.Popen([sys.executable, '-c', code, *args], stdin=subprocess.DEVNULL,
                            stdout=open(log_path, 'wb'), stderr=subprocess.STDOUT)


def stop(processes: list[subprocess.Popen]) -> None:
    """SIGINT, then SIGKILL after 5 s."""
    for process in processes:
        process.send_signal(signal.SIGINT)
    for process in processes:
        try:
            process.wait(5.0)
        except subprocess.TimeoutExpired:
            process.kill()


class Replay:
    """An ideal LIP robot walking to the goal under a Planner with the node's configuration.

    Computed before the run: standing at the origin, then (from the first replan on) walking,
    following its plans exactly; :meth:`state` gives its CoM at any time since the walk began
    (exact, from the plan in force then).
    """

    def __init__(self, rate: float, seconds: float) -> None:
        from ...online.params import from_mapping, params_file_values
        from ...online.planner import Planner

        planner = Planner(from_mapping(params_file_values(config())))
        self.dt = dt = 1.0 / rate
        x, v = np.zeros(2), np.zeros(2)
        planner.replan(0.0, x, v)
        planner.set_goal(GOAL_X, 0.0, 0.0)
        self.steps = []                  # (time, position, velocity, plan) every dt
        for i in range(1, int(seconds * rate) + 2):
            plan = planner.replan(i * dt, x, v)
            self.steps.append((i * dt, x, v, plan))
            x, v = plan.propagate(i * dt, x, v, (i + 1) * dt)

    def state(self, since_start: float) -> tuple[np.ndarray, np.ndarray]:
        """CoM position and velocity ``since_start`` seconds after the walk began."""
        t = self.dt + max(since_start, 0.0)
        i = min(int(t / self.dt) - 1, len(self.steps) - 1)
        t_i, x, v, plan = self.steps[i]
        return plan.propagate(t_i, x, v, t)


class Listener:
    """Publishes the replayed states and matches reference stamps to them, in one namespace."""

    def __init__(self, node: Any, namespace: str, replay: Replay) -> None:
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry, Path
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        self.node = node
        references = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.goal_pub = node.create_publisher(PoseStamped, f'{namespace}/goal_pose', 10)
        state_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.state_pub = node.create_publisher(Odometry, f'{namespace}/com_state', state_qos)
        for topic in REFERENCES:
            node.create_subscription(Path, f'{namespace}/{topic}', self._on_reference,
                                     references, raw=True)
        self.plans = CompletePlans(None)
        self.replay = replay
        self.last_stamp = 0                  # [ns] of the latest state sent
        self.walk_start: int | None = None   # [ns] stamp of the state the walk began from
        self.states: list[int] = []
        self.latencies: dict[int, int] = {}
        self.measuring = False
        self.msg = Odometry()
        self.msg.header.frame_id = 'world'
        self.msg.child_frame_id = 'base_link'
        self.msg.pose.pose.orientation.w = 1.0
        self.msg.pose.pose.position.z = 0.8

    def _on_reference(self, data: bytes) -> None:
        """Count a reference's bytes; the latency when it is the last of its state's four."""
        received = self.node.get_clock().now().nanoseconds
        stamp = self.plans.add(data)
        if stamp is not None:
            self.latencies[stamp] = received - stamp

    def publish_state(self) -> None:
        """The replayed robot's state now (standing until the goal is sent), stamped now."""
        now = self.node.get_clock().now().nanoseconds
        position = velocity = (0.0, 0.0)
        if self.walk_start is not None:
            position, velocity = self.replay.state((now - self.walk_start) / 1e9)
        self.send_state(now, position, velocity)

    def send_state(self, stamp: int, position: Any, velocity: Any) -> None:
        """Publish the CoM state (position, velocity) stamped ``stamp`` [ns]; count it."""
        from ...ros.checks import set_stamp

        p = self.msg.pose.pose.position
        p.x, p.y = float(position[0]), float(position[1])
        t = self.msg.twist.twist.linear
        t.x, t.y = float(velocity[0]), float(velocity[1])
        set_stamp(self.msg.header.stamp, stamp)
        self.state_pub.publish(self.msg)
        self.last_stamp = stamp
        if self.measuring:
            self.states.append(stamp)

    def send_goal(self) -> None:
        """Send the goal 20 m ahead; the replayed walk starts at the latest state sent."""
        from geometry_msgs.msg import PoseStamped

        goal = PoseStamped()
        goal.header.frame_id = 'world'
        goal.pose.position.x = GOAL_X
        goal.pose.orientation.w = 1.0
        self.goal_pub.publish(goal)
        # The node replans from its latest state when the goal comes: the walk begins at
        # that state (no state is sent until the goal has arrived).
        self.walk_start = self.last_stamp

    def wait_matched(self, executor: Any, timeout: float = 30.0) -> None:
        """Spin until the node subscribes to the goal and the states (at most ``timeout``)."""
        deadline = time.monotonic() + timeout
        while (self.goal_pub.get_subscription_count() == 0
               or self.state_pub.get_subscription_count() == 0):
            assert time.monotonic() < deadline, 'the node did not come up'
            executor.spin_once(timeout_sec=0.05)


def run(executor: Any, listener: Any, rate: float, seconds: float, measure: bool) -> None:
    """Spin for ``seconds``, the listener publishing a state at ``rate`` (then 0.3 s more)."""
    listener.measuring = measure
    period = 1.0 / rate
    begin = time.perf_counter()
    next_t = begin
    while (now := time.perf_counter()) - begin < seconds:
        if now >= next_t:
            listener.publish_state()
            next_t = max(next_t + period, now - period)
        executor.spin_once(timeout_sec=max(0.0, min(next_t - time.perf_counter(), 0.01)))
    listener.measuring = False
    spin_for(executor, 0.3)


def measure(node: Any, executor: Any, kind: str, rate: float, seconds: float, log_dir: FilePath,
            replay: Replay) -> dict:
    """One (node, rate) row."""
    namespace = f'/bench_{kind}_{int(rate)}'
    processes = start_planner(kind, namespace, log_dir)
    listener = Listener(node, namespace, replay)
    try:
        listener.wait_matched(executor)
        run(executor, listener, 20.0, 0.5, measure=False)   # a first plan, standing
        listener.send_goal()
        spin_for(executor, 0.1)               # the goal arrives before any other state
        run(executor, listener, rate, WARM_UP, measure=False)
        run(executor, listener, rate, seconds, measure=True)
    finally:
        stop(processes)
    return latency_figures(listener)


def start_planner(kind: str, namespace: str, log_dir: FilePath,
                  parameters: dict[str, float] | None = None) -> list[subprocess.Popen]:
    """``planner_node`` (``--floor`` for the floor) in ``namespace``, the package's config.

    ``parameters``: set over the config (``-p name:=value``).
    """
    params = ['--ros-args', '--params-file', str(config()), '-r', f'__ns:={namespace}']
    for name, value in (parameters or {}).items():
        params += ['-p', f'{name}:={value}']
    extra = ['--floor'] if kind == 'floor' else []
    return [start('ros.planner_node', [*extra, *params], log_dir / f'{namespace[1:]}.log')]


def spin_for(executor: Any, seconds: float) -> None:
    """Let ``executor`` work for ``seconds`` of wall time."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)


def answered_latencies(listener: Any) -> np.ndarray:
    """[ms] The latencies of the measured states that were answered, in the order sent."""
    return np.array([listener.latencies[s] for s in listener.states
                     if s in listener.latencies], dtype=float) / 1e6


def figures(states: int, lat: np.ndarray, limit_ms: float = math.inf) -> dict[str, Any]:
    """States, share answered, latency p50, p90, p99, max [ms] and how many waited > limit.

    ``lat``: the answered states' latencies [ms] (of ``states`` sent).
    """
    p50, p90, p99 = np.percentile(lat, [50, 90, 99]) if len(lat) else (math.nan,) * 3
    return {'states': states, 'answered': len(lat) / states if states else 0.0,
            'p50': float(p50), 'p90': float(p90), 'p99': float(p99),
            'max': float(lat.max()) if len(lat) else math.nan,
            'over_limit': int(np.sum(lat > limit_ms))}


def latency_figures(listener: Any, limit_ms: float = math.inf) -> dict[str, Any]:
    """:func:`figures` of the states ``listener`` sent while measuring."""
    return figures(len(listener.states), answered_latencies(listener), limit_ms)


@contextlib.contextmanager
def bench_node(name: str, prefix: str) -> Iterator[tuple[Any, Any, FilePath]]:
    """An rclpy node of this process on an events executor, and a folder for the nodes' logs.

    DDS kept on this machine (and a domain of this process unless one is set).
    """
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 101))

    import rclpy
    from rclpy.experimental import EventsExecutor

    log_dir = FilePath(tempfile.mkdtemp(prefix=prefix))
    rclpy.init()
    node = rclpy.create_node(name)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        yield node, executor, log_dir
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()


def _run_all(seconds: float, rates: Sequence[float]) -> tuple[dict, FilePath]:
    """Every (node, rate) row in one listener process; the rows and the nodes' log folder."""
    results = {}
    with bench_node('bench_listener', 'bipedplan_bench_') as (node, executor, log_dir):
        for rate in rates:
            replay = Replay(rate, WARM_UP + seconds + 2.0)
            for kind in ('planner', 'floor'):
                results[(kind, rate)] = measure(node, executor, kind, rate, seconds,
                                                log_dir, replay)
    return results, log_dir


def table(results: dict, seconds: float, rates: Sequence[float], log_dir: FilePath) -> str:
    """The printed table: a row per (node, rate), then planner / floor per rate."""
    lines = [f'state -> all four references, cross-process, {seconds:g} s per row, '
             f'{os.cpu_count()} cores, default config; logs in {log_dir}',
             f'{"node":<8} {"rate Hz":>7} {"states":>7} {"answered":>9} {"p50 ms":>7} '
             f'{"p90 ms":>7} {"p99 ms":>7} {"max ms":>7}']
    for (kind, rate), r in results.items():
        lines.append(f'{kind:<8} {rate:7.0f} {r["states"]:7d} {r["answered"]:9.1%} '
                     f'{r["p50"]:7.2f} {r["p90"]:7.2f} {r["p99"]:7.2f} {r["max"]:7.2f}')
    for rate in rates:
        p, f = results[('planner', rate)], results[('floor', rate)]
        lines.append(f'{rate:.0f} Hz: planner / floor  p50 {p["p50"] / f["p50"]:.2f}x, '
                     f'p99 {p["p99"] / f["p99"]:.2f}x')
    return '\n'.join(lines)


def figure_rows(results: dict[tuple[str, float], dict[str, Any]]) -> list[dict[str, Any]]:
    """The (node, rate) rows of the results, as the bench reads them back."""
    return [{'node': kind, 'rate_hz': float(rate), 'states': int(r['states']),
             'answered': float(r['answered']), 'p50_ms': float(r['p50']),
             'p90_ms': float(r['p90']), 'p99_ms': float(r['p99']), 'max_ms': float(r['max'])}
            for (kind, rate), r in results.items()]


def measure_node_latency(seconds: float, rates: Sequence[float]) -> dict[str, Any]:
    """Run this module as a process (its own DDS participants) and read its rows back."""
    arguments = ['--seconds', f'{seconds:g}', '--rates', *[f'{r:g}' for r in rates]]
    return run_measurement(MODULE, arguments, 120 + 20 * seconds * len(rates), 'node latency')


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=5.0, help='per measurement')
    parser.add_argument('--rates', type=float, nargs='+', default=[200.0, 500.0])
    parser.add_argument('--json', metavar='FILE', help='also write the rows as JSON')
    args = parser.parse_args(argv)
    results, log_dir = _run_all(args.seconds, args.rates)
    print(table(results, args.seconds, args.rates, log_dir))
    write_figures(args.json, {'rows': figure_rows(results)})
    return 0


if __name__ == '__main__':  # pragma: no cover
    sys.exit(main())
