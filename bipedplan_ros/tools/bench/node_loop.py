# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The node in a realistic closed loop, in wall time (issue 14's node benchmark).

Usage::

    python -m bipedplan_ros.tools.bench.node_loop [--seconds 5] [--rate 500] [--pairs 3]
        [--sequential]

This process is the robot: a :class:`~..robot.LipRobot` with ω 5 % above the planner's and
seeded state noise 2 mm / 2 cm/s, stepped in wall time at RATE on the latest
``zmp_reference`` it has received (the poses interpolated at its own time), pushed by
(0.1, 0.05) m/s every 2 s, walking to a goal 20 m ahead. Every period it publishes the
measured state on ``com_state`` (stamped with the time it is sent) to
``planner_node`` (the package's ``config/planner.yaml`` with the estimator of the in-process
benchmarks, :data:`~.closed_loops.ROBUST`: ``state_filter_time`` 0.03 s,
``omega_estimation_time`` 1 s), which re-plans from each one.
One loop without a pause: the robot stands 0.2 s, the goal is sent, it walks 2 s, then
the measured seconds. (Pauses there once had the node plan the walk from a state 0.36 s
old, whose first ZMP move was then over before the robot's next state, and left the robot
0.3 s unstepped when its first push came: it diverged in some runs.) Beside it runs
``planner_node --floor`` (republishing its last walking plan without planning): the floor
of receiving a state and publishing the four references. Each period, half a period after
the planner's state, the floor gets the same measured state (stamped when it is sent), so
that both are measured in the same seconds of the machine, taking turns state by state;
each has answered well before the other's next state comes (0.2-0.5 ms of 1 ms at 500 Hz).

Per state, the latency is the time from its stamp to the arrival here of the last of the
four references stamped with it; a state never answered counts as missed. Figures: the
share answered, p50 / p90 / p99 / max, and how many states waited more than 3 ms. Beside
them, what the node itself reports on ``/diagnostics`` once the states stopped, over every
state it answered since it started (the standing start and the warm-up walk too, so its max
may be one of those): the states' delay until its callback took them (transport, queueing,
waking up) and its response time until their references went out; the rest of a latency is
the way back to this process.

The machine's speed drifts by up to ~1.6x from one minute to the next, more than the node's
own share of a state's latency: one planner run and one floor run half a minute apart
compared two speeds (``--sequential``, the earlier method: the planner's run, then the
floor's on its recorded states replayed at the same times; pairs of them gave ratios of
0.8-1.6x at p50 for the same code). ``--pairs N`` runs N loops one after the other (new
nodes each): the rows pool every pair's states, and each pair's ratios are printed too.
"""

from __future__ import annotations

import argparse
from pathlib import Path as FilePath
import sys
import time
from typing import Any

import numpy as np

from .closed_loops import ROBUST
from .measured import run_measurement, write_figures
from .node_latency import (answered_latencies, bench_node, figures, latency_figures, Listener,
                           run, spin_for, start_planner, stop)
from .settings import OMEGA
from ..robot import Imperfections, LipRobot
from ...ros.diagnostics import TIME_FIGURES

GOAL_X = 20.0          # [m]
GOAL_AFTER = 0.2       # [s] standing in closed loop before the goal is sent
WARM_UP = 2.0          # [s] walking before the measurement starts
PUSH_EVERY = 2.0       # [s]
PUSH = (0.1, 0.05)     # [m/s]
WAIT_LIMIT = 3.0       # [ms] issue 14: no state waits longer
#: What the node reports of its own part in a latency (/diagnostics).
NODE_FIGURES = ('state_delay', 'response_time')
ROBOT = Imperfections(omega_ratio=1.05, position_noise=0.002, velocity_noise=0.02, seed=1)


class PathZmp:
    """The latest ``zmp_reference`` as a plan for :class:`LipRobot`.

    Its poses are interpolated linearly at the robot's times (held before the first and
    after the last).
    """

    def __init__(self, times: np.ndarray, xy: np.ndarray) -> None:
        self.times = times
        self.xy = xy

    def evaluate(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """``{'zmp': (N, 2)}`` [m] at ``times`` [s, the robot's clock]."""
        return {'zmp': np.stack([np.interp(times, self.times, self.xy[:, a])
                                 for a in range(2)], axis=1)}


class LoopListener(Listener):
    """node_latency's listener, whose states come from a source called per period."""

    def __init__(self, node: Any, namespace: str) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Path
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        super().__init__(node, namespace, None)
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.zmp_bytes: bytes | None = None
        node.create_subscription(Path, f'{namespace}/zmp_reference', self._on_zmp, qos,
                                 raw=True)
        self.source: Any = None
        self.status_name = f'{namespace}/planner_node: planner'
        self.reports: list[dict[str, str]] = []      # the node's /diagnostics values, in order
        node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)

    def _on_zmp(self, data: bytes) -> None:
        self.zmp_bytes = data

    def _on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            if status.name == self.status_name:
                self.reports.append({kv.key: kv.value for kv in status.values})

    def node_figures(self, executor: Any, reports: int = 2, timeout: float = 3.0) -> dict:
        """The node's own state delays and response times [ms], once the states stopped.

        ``{'state_delay': (p50, p99, max), 'response_time': (...)}``, from the ``reports``-th
        report after now (the first one after a report period without states has them over
        every state); empty if none came within ``timeout`` [s].
        """
        first = len(self.reports)
        end = time.monotonic() + timeout
        while len(self.reports) < first + reports and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        if len(self.reports) == first:
            return {}
        values = self.reports[-1]
        try:
            return {kind: tuple(float(values[f'{kind}_{q}_ms']) for q in TIME_FIGURES)
                    for kind in NODE_FIGURES}
        except (KeyError, ValueError):
            return {}

    def publish_state(self) -> None:
        """Publish the source's state now, stamped when it is sent.

        Standing at the origin before there is a source; nothing when it has no new state
        since the last. (The stamp, from which the latency counts, is taken once the source has
        made the state: the robot's own work, ~65 us per state here for :class:`RobotSource`
        and ~3 us for :class:`Replayed`, is not the node's.)
        """
        clock = self.node.get_clock()
        now = clock.now().nanoseconds
        state = (now, np.zeros(2), np.zeros(2)) if self.source is None else self.source(now)
        if state is None:
            return
        self.send_state(clock.now().nanoseconds, state[1], state[2])


class RobotSource:
    """The robot, stepped to the wall time on the latest ZMP reference.

    It records its measured states (offset from the walk's start [ns], position,
    velocity).
    """

    def __init__(self, listener: LoopListener, start_ns: int, rate: float) -> None:
        self.listener, self.start_ns = listener, start_ns
        self.robot = LipRobot(OMEGA, 1.0 / rate, ROBOT)
        self.record: list[tuple[int, np.ndarray, np.ndarray]] = []
        self.next_push = PUSH_EVERY
        self.diverged = False

    def _reference(self) -> PathZmp | None:
        from ...ros.paths import read_path

        data = self.listener.zmp_bytes
        if data is None:
            return None
        path = read_path(data)
        return PathZmp((path.times_ns - self.start_ns) / 1e9, path.positions[:, :2])

    def __call__(self, now: int) -> tuple[int, np.ndarray, np.ndarray] | None:
        """Step to the last period before ``now`` [ns]; ``(now, measured position, velocity)``.

        None when no period has passed since the last state. (The state is up to a period
        older than its stamp, which the listener takes when it sends it: the latency counts
        from that moment.)
        """
        robot, dt = self.robot, self.robot.dt
        due = int((now - self.start_ns) / 1e9 / dt)
        reference = self._reference()
        if reference is None or robot.t / dt > due - 0.5:
            return None
        while robot.t / dt < due - 0.5:
            if robot.t >= self.next_push - 1e-9:
                robot.push(np.array(PUSH))
                self.next_push += PUSH_EVERY
            robot.step(reference)
        self.diverged |= bool(np.linalg.norm(robot.velocity) > 5.0)
        _, position, velocity = robot.measure()
        self.record.append((now - self.start_ns, position, velocity))
        return now, position, velocity


class Replayed:
    """A recording replayed: at each period the latest state recorded by then."""

    def __init__(self, record: list[tuple[int, np.ndarray, np.ndarray]], start_ns: int) -> None:
        self.record, self.start_ns = record, start_ns
        self.offsets = np.array([r[0] for r in record])
        self.last = -1

    def __call__(self, now: int) -> tuple[int, np.ndarray, np.ndarray] | None:
        """``(now, the state recorded by now)``: the state due at ``now`` [ns].

        None when it is the same as the last.
        """
        k = int(np.searchsorted(self.offsets, now - self.start_ns, 'right')) - 1
        k = min(k, len(self.record) - 1)
        if k <= self.last:
            return None
        self.last = k
        _, position, velocity = self.record[k]
        return now, position, velocity


class Mirror:
    """The floor's states when it runs beside the planner: the robot's latest measured one."""

    def __init__(self, robot: RobotSource) -> None:
        self.robot = robot
        self.last: Any = None

    def __call__(self, now: int) -> tuple[int, np.ndarray, np.ndarray] | None:
        """``(now, the robot's latest measured state)``; None when it is the one sent last."""
        record = self.robot.record
        if not record or record[-1] is self.last:
            return None
        self.last = record[-1]
        return now, self.last[1], self.last[2]


def run_closed_loop(executor: Any, listeners: list[LoopListener], rate: float,
                    seconds: float) -> None:
    """The states at ``rate``, without a pause, then 0.3 s for the last answers.

    Each listener in turn, spaced evenly in a period (the first is the robot's). It stands
    :data:`GOAL_AFTER` s, the goal is sent to each (its node's goal callback plans the walk
    from a state just sent), it walks :data:`WARM_UP` s, then ``seconds`` are measured.
    """
    period = 1.0 / rate
    begin = time.perf_counter()
    due = [begin + k * period / len(listeners) for k in range(len(listeners))]
    goal_sent = False
    while (elapsed := (now := time.perf_counter()) - begin) < GOAL_AFTER + WARM_UP + seconds:
        for k, listener in enumerate(listeners):
            if now >= due[k]:
                listener.measuring = elapsed >= GOAL_AFTER + WARM_UP
                listener.publish_state()
                due[k] = max(due[k] + period, now - period)
        if not goal_sent and elapsed >= GOAL_AFTER:
            for listener in listeners:
                listener.send_goal()
            goal_sent = True
        executor.spin_once(timeout_sec=max(0.0, min(min(due) - time.perf_counter(), 0.01)))
    for listener in listeners:
        listener.measuring = False
    spin_for(executor, 0.3)


def run_node(node: Any, executor: Any, kind: str, rate: float, seconds: float,
             log_dir: FilePath, record: list | None,
             pair: int = 0) -> tuple[dict[str, Any], list, tuple[int, np.ndarray]]:
    """One node's row, the planner's robot recording and the states' latencies.

    ``record`` is replayed to the floor. The latencies: (states sent, the answered ones' [ms]).
    """
    namespace = f'/loop_{kind}_{int(rate)}_{pair}'
    processes = start_planner(kind, namespace, log_dir, ROBUST if kind == 'planner' else None)
    listener = LoopListener(node, namespace)
    source = None
    try:
        listener.wait_matched(executor)
        run(executor, listener, 20.0, 0.5, measure=False)       # a first plan, standing
        start_ns = node.get_clock().now().nanoseconds
        source = RobotSource(listener, start_ns, rate) if record is None else \
            Replayed(record, start_ns)
        listener.source = source
        run_closed_loop(executor, [listener], rate, seconds)
        in_node = listener.node_figures(executor)
    finally:
        stop(processes)
    row = summarise(listener, source)
    row['in_node'] = in_node
    return row, getattr(source, 'record', []), (len(listener.states), answered_latencies(listener))


def run_pair(node: Any, executor: Any, rate: float, seconds: float, log_dir: FilePath,
             pair: int = 0) -> dict[str, tuple[dict[str, Any], tuple[int, np.ndarray]]]:
    """The planner and the floor in the same loop, taking turns: each one's row and latencies.

    The floor gets the robot's latest measured state half a period after the planner.
    """
    kinds = ('planner', 'floor')
    spaces = {kind: f'/loop_{kind}_{int(rate)}_{pair}' for kind in kinds}
    processes: list = []
    out = {}
    try:
        for kind in kinds:
            processes += start_planner(kind, spaces[kind], log_dir,
                                       ROBUST if kind == 'planner' else None)
        listeners = {kind: LoopListener(node, spaces[kind]) for kind in kinds}
        for listener in listeners.values():
            listener.wait_matched(executor)
        for listener in listeners.values():
            run(executor, listener, 20.0, 0.5, measure=False)   # a first plan, standing
        robot = RobotSource(listeners['planner'], node.get_clock().now().nanoseconds, rate)
        listeners['planner'].source, listeners['floor'].source = robot, Mirror(robot)
        run_closed_loop(executor, [listeners[kind] for kind in kinds], rate, seconds)
        in_node = {kind: listeners[kind].node_figures(executor) for kind in kinds}
    finally:
        stop(processes)
    for kind in kinds:
        row = summarise(listeners[kind], robot if kind == 'planner' else None)
        row['in_node'] = in_node[kind]
        out[kind] = (row, (len(listeners[kind].states), answered_latencies(listeners[kind])))
    return out


def summarise(listener: LoopListener, source: Any) -> dict[str, Any]:
    """Answered share, latency percentiles [ms] and states waiting over 3 ms."""
    row = latency_figures(listener, WAIT_LIMIT)
    row['over_3ms'] = row.pop('over_limit')
    if isinstance(source, RobotSource):
        row['robot'] = 'diverged' if source.diverged else \
            f'walked to x = {source.robot.position[0]:.2f} m'
    return row


def pooled(runs: list[tuple[int, np.ndarray]]) -> dict[str, Any]:
    """The figures of :func:`summarise` over several runs' latencies, pooled."""
    lat = np.concatenate([a for _, a in runs]) if runs else np.zeros(0)
    row = figures(sum(n for n, _ in runs), lat, WAIT_LIMIT)
    row['over_3ms'] = row.pop('over_limit')
    return row


def worst_in_node(reports: list[dict]) -> dict:
    """The largest of each of several runs' in-node figures (empty if a run had none)."""
    if not reports or not all(reports):
        return {}
    return {kind: tuple(max(r[kind][i] for r in reports) for i in range(3))
            for kind in NODE_FIGURES}


def in_node_line(row: dict[str, Any]) -> str:
    """The node's own figures of a row, as printed (or why there are none)."""
    figures = row.get('in_node')
    if not figures:
        return 'no /diagnostics from the node after the run'
    delay, response = figures['state_delay'], figures['response_time']
    return ('state delay p50 {:.2f} p99 {:.2f} max {:.2f} ms, response p50 {:.2f} p99 {:.2f} '
            'max {:.2f} ms').format(*delay, *response)


def measure_loop(seconds: float, rate: float, pairs: int = 1,
                 sequential: bool = False) -> dict[str, Any]:
    """The planner in closed loop with the robot, the floor beside it (:func:`run_pair`).

    Or, ``sequential``, the floor after it on its recorded states. ``pairs`` times, one pair
    after the other: the rows pool them, ``pairs`` lists each pair's planner and floor rows.
    """
    runs: dict[str, list] = {'planner': [], 'floor': []}
    rows = []
    with bench_node('bench_robot', 'bipedplan_loop_') as (node, executor, log_dir):
        for k in range(pairs):
            if not sequential:
                both = run_pair(node, executor, rate, seconds, log_dir, k)
                for kind in runs:
                    runs[kind].append(both[kind][1])
                rows.append({kind: both[kind][0] for kind in runs})
                continue
            planner, record, lat = run_node(node, executor, 'planner', rate, seconds, log_dir,
                                            None, k)
            runs['planner'].append(lat)
            floor, _, lat = run_node(node, executor, 'floor', rate, seconds, log_dir, record, k)
            runs['floor'].append(lat)
            rows.append({'planner': planner, 'floor': floor})
    out = {kind: pooled(runs[kind]) for kind in runs}
    for kind in runs:
        out[kind]['in_node'] = worst_in_node([r[kind]['in_node'] for r in rows])
    robots = [r['planner'].get('robot', '?') for r in rows]
    out['planner']['robot'] = '; '.join(robots)
    out.update(pairs=rows, log_dir=str(log_dir), rate_hz=rate, seconds=seconds,
               sequential=sequential)
    return out


def table(res: dict[str, Any]) -> str:
    """The printed rows: planner and floor, then their ratios."""
    pairs = res.get('pairs') or []
    lines = [f'realistic closed loop at {res["rate_hz"]:g} Hz in wall time ({ROBOT.describe()}, '
             f'a push every {PUSH_EVERY:g} s), {res["seconds"]:g} s'
             + (f' x {len(pairs)} pairs (pooled)' if len(pairs) > 1 else '')
             + ('; the floor after the planner, on its states' if res.get('sequential') else
                '; the floor beside the planner, taking turns state by state')
             + f'; logs in {res["log_dir"]}',
             f'{"node":<8} {"states":>7} {"answered":>9} {"p50 ms":>7} {"p90 ms":>7} '
             f'{"p99 ms":>7} {"max ms":>7} {">3 ms":>6}']
    for kind in ('planner', 'floor'):
        r = res[kind]
        lines.append(f'{kind:<8} {r["states"]:7d} {r["answered"]:9.1%} {r["p50"]:7.2f} '
                     f'{r["p90"]:7.2f} {r["p99"]:7.2f} {r["max"]:7.2f} {r["over_3ms"]:6d}')
    p, f = res['planner'], res['floor']
    lines.append(f'planner / floor: p50 {p["p50"] / f["p50"]:.2f}x, p99 '
                 f'{p["p99"] / f["p99"]:.2f}x; robot {p.get("robot", "?")}')
    for kind in ('planner', 'floor'):
        lines.append(f'in {kind} (its /diagnostics, every state since it started'
                     f'{"; the largest of the pairs" if len(pairs) > 1 else ""}): '
                     f'{in_node_line(res[kind])}')
    if len(pairs) > 1:
        lines.append('each pair, planner / floor: ' + ', '.join(
            f'p50 {r["planner"]["p50"] / r["floor"]["p50"]:.2f}x p99 '
            f'{r["planner"]["p99"] / r["floor"]["p99"]:.2f}x' for r in pairs))
    return '\n'.join(lines)


def figure_rows(res: dict[str, Any]) -> list[dict[str, Any]]:
    """The planner and floor rows of the loop's result (the planner's with the robot's fate)."""
    rows = []
    for kind in ('planner', 'floor'):
        r = res[kind]
        row = {'node': kind, 'states': int(r['states']), 'answered': float(r['answered']),
               'p50_ms': float(r['p50']), 'p90_ms': float(r['p90']), 'p99_ms': float(r['p99']),
               'max_ms': float(r['max']), 'over_3ms': int(r['over_3ms'])}
        if kind == 'planner' and r.get('robot'):
            row['robot'] = str(r['robot'])
        for name, values in (r.get('in_node') or {}).items():
            row.update({f'node_{name}_{q}_ms': float(v)
                        for q, v in zip(TIME_FIGURES, values)})
        rows.append(row)
    return rows


def measure_node_loop(seconds: float, rate: float = 500.0, pairs: int = 3) -> dict[str, Any]:
    """Run this module as a process (its own DDS participants) and read its rows back."""
    result = run_measurement('bipedplan_ros.tools.bench.node_loop',
                             ['--seconds', f'{seconds:g}', '--rate', f'{rate:g}',
                              '--pairs', str(pairs)],
                             pairs * (120 + 4 * seconds), 'node closed loop')
    result['rate_hz'] = rate
    if 'error' not in result and len(result.get('rows', ())) != 2:
        result['error'] = 'node_loop wrote no rows: not measured'
    return result


def loop_rows(res: dict[str, Any]) -> list[tuple[str, str, str, str, str]]:
    """The bench table's rows of the node closed loop (measure 4b)."""
    if 'error' in res or not res.get('rows'):
        return [('4b node loop', 'realistic closed loop', '', res.get('error', 'not run'), '')]
    settings = (f'node_loop, {res["rate_hz"]:g} Hz wall time, {ROBOT.describe()}, push every '
                f'{PUSH_EVERY:g} s, {res["arguments"]}')
    planner, floor = res['rows']
    out = []
    for r in (planner, floor):
        ratio = '' if r is floor else (f'{r["p50_ms"] / floor["p50_ms"]:.2f}x / '
                                       f'{r["p99_ms"] / floor["p99_ms"]:.2f}x floor p50 / p99')
        out.append(('4b node loop', f'{r["node"]} {res["rate_hz"]:g} Hz', settings,
                    f'{r["answered"]:.1%} answered, p50 {r["p50_ms"]:.2f} ms, p90 '
                    f'{r["p90_ms"]:.2f}, p99 {r["p99_ms"]:.2f}, max {r["max_ms"]:.2f}; '
                    f'{r["over_3ms"]} states waited > 3 ms'
                    + (f'; in the node: response p99 {r["node_response_time_p99_ms"]:.2f} max '
                       f'{r["node_response_time_max_ms"]:.2f}, state delay max '
                       f'{r["node_state_delay_max_ms"]:.2f}'
                       if 'node_response_time_max_ms' in r else '')
                    + (f'; robot {r["robot"]}' if 'robot' in r else ''), ratio))
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the loop and print its rows."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=5.0, help='measured per node')
    parser.add_argument('--rate', type=float, default=500.0, help='states per second')
    parser.add_argument('--pairs', type=int, default=3,
                        help='loops of the planner and its floor, one after the other '
                             '(pooled)')
    parser.add_argument('--sequential', action='store_true',
                        help='the floor after the planner, on its recorded states (was the '
                             'method before: compares two minutes of the machine)')
    parser.add_argument('--json', metavar='FILE', help='also write the rows as JSON')
    args = parser.parse_args(argv)
    if args.pairs < 1:
        parser.error(f'--pairs must be at least 1, not {args.pairs}')
    res = measure_loop(args.seconds, args.rate, args.pairs, args.sequential)
    print(table(res))
    write_figures(args.json, {'rows': figure_rows(res),
                              'pairs': [figure_rows(r) for r in res['pairs']]})
    return 0


if __name__ == '__main__':  # pragma: no cover
    sys.exit(main())
