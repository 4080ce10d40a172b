# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Helpers of the node tests: processes of the package's nodes and an in-process probe.

The probe is a real rclpy node in a private ``Context`` with its own executor; it talks to
the node processes over DDS (the domain and localhost discovery come from conftest.py).
Nothing of ROS is mocked.
"""

from __future__ import annotations

import math
import os
from pathlib import Path as FilePath
import signal
import subprocess
import sys
import time
from typing import Any, Callable

import numpy as np

REPO = FilePath(__file__).resolve().parent.parent
CONFIG = REPO / 'config' / 'planner.yaml'


def module_command(module: str, *args: str) -> list[str]:
    """Command running ``bipedplan_ros.<module>.main`` with this interpreter."""
    code = f'import sys; from bipedplan_ros.{module} import main; sys.exit(main(sys.argv[1:]))'
    return [sys.executable, '-c', code, *args]


class NodeProcess:
    """A node started as its own process, output captured to a file."""

    def __init__(self, command: list[str], log_path: FilePath,
                 env: dict[str, str] | None = None, cwd: FilePath | None = None) -> None:
        self.log_path = log_path
        self._log = open(log_path, 'wb')
        self.process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=self._log,
                                        stderr=subprocess.STDOUT, env=env, cwd=cwd)

    def output(self) -> str:
        """Everything the process printed so far."""
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors='replace')

    def stop(self, timeout: float = 5.0) -> int:
        """SIGINT, then SIGKILL after ``timeout``; return the exit status."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(5.0)
        self._log.close()
        return self.process.returncode


def descendants(pid: int) -> list[int]:
    """Process ids of every descendant of ``pid`` (in their own sessions too), from /proc."""
    children: dict[int, list[int]] = {}
    for stat in FilePath('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
        except (OSError, IndexError):
            continue                     # (gone meanwhile)
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    out, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def kill_tree(process: subprocess.Popen) -> None:
    """SIGKILL ``process`` and every process it started (a test that ran out of time)."""
    for pid in [process.pid, *descendants(process.pid)]:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    process.wait(10.0)


def run_or_kill(command: list[str], timeout: float, **kwargs: Any) -> subprocess.CompletedProcess:
    """subprocess.run(command, capture_output=True, text=True), killing the tree on timeout.

    subprocess.run kills only the process itself; here every process it started goes too,
    before the TimeoutExpired is raised.
    """
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, **kwargs)
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        kill_tree(process)
        process.communicate()
        raise
    return subprocess.CompletedProcess(command, process.returncode, out, err)


def read_lines_until(process: subprocess.Popen, done: Callable[[str], bool],
                     timeout: float) -> list[str]:
    """Lines of ``process``'s stdout (a text pipe) until one satisfies ``done``.

    Never blocks past ``timeout``: select() with a deadline, then TimeoutError (with what was
    read); also RuntimeError if the output ends first.
    """
    import select

    lines: list[str] = []
    deadline = time.monotonic() + timeout
    while True:
        left = deadline - time.monotonic()
        if left <= 0.0:
            raise TimeoutError(f'no such line within {timeout} s; read:\n' + ''.join(lines))
        ready, _, _ = select.select([process.stdout], [], [], min(left, 0.1))
        if not ready:
            continue
        line = process.stdout.readline()
        if not line:
            raise RuntimeError('the output ended first; read:\n' + ''.join(lines))
        lines.append(line)
        if done(line):
            return lines


def planner_process(tmp_path: FilePath, *ros_args: str, name: str = 'planner') -> NodeProcess:
    """``planner_node --ros-args --params-file config/planner.yaml ROS_ARGS``."""
    return NodeProcess(module_command('ros.planner_node', '--ros-args', '--params-file',
                                      str(CONFIG), *ros_args), tmp_path / f'{name}.log')


def sim_process(tmp_path: FilePath, *ros_args: str, name: str = 'sim') -> NodeProcess:
    """``sim_node --ros-args ROS_ARGS``."""
    return NodeProcess(module_command('ros.sim_node', '--ros-args', *ros_args),
                       tmp_path / f'{name}.log')


class Probe:
    """A test-side node in its own context, with bounded spinning helpers."""

    def __init__(self, name: str = 'probe', namespace: str = '/') -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, namespace=namespace, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._trigger_clients: dict[str, Any] = {}

    def close(self) -> None:
        """Destroy the node and shut the context down."""
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.context.try_shutdown()

    def now_ns(self) -> int:
        """The probe's clock [ns]."""
        return self.node.get_clock().now().nanoseconds

    def spin_for(self, seconds: float) -> None:
        """Process callbacks for ``seconds``."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.02, max(0.0, end - time.monotonic())))

    def spin_until(self, predicate: Callable[[], Any], timeout: float,
                   every: Callable[[], None] | None = None, period: float = 0.02) -> Any:
        """Spin until ``predicate()`` is truthy (return it) or ``timeout`` (return None).

        ``every`` is called every ``period`` seconds meanwhile (e.g. to publish a state).
        """
        end = time.monotonic() + timeout
        next_call = 0.0
        while time.monotonic() < end:
            if every is not None and time.monotonic() >= next_call:
                every()
                next_call = time.monotonic() + period
            value = predicate()
            if value:
                return value
            self.executor.spin_once(timeout_sec=0.005)
        return predicate() or None

    def request(self, send: Callable[[], Any], timeout: float = 10.0,
                resend_after: float = 2.0) -> Any:
        """The answer to a service request: ``send()`` makes the call and returns its future.

        Unanswered after ``resend_after`` seconds, it is sent again (until ``timeout``), and the
        first answer to any of the calls is returned.

        A client that has just matched a service can lose its first answer: the server's
        response writer may not have matched the client's response reader yet (Fast DDS
        waits 100 ms for it, then drops the response; on 2 loaded cores that happens). Only
        for requests that may be repeated, such as Trigger calls and parameter reads/sets.
        """
        end = time.monotonic() + timeout
        futures = [send()]
        resend = time.monotonic() + resend_after
        while time.monotonic() < end:
            done = next((f for f in futures if f.done()), None)
            if done is not None:
                return done.result()
            if time.monotonic() >= resend:
                futures.append(send())
                resend = time.monotonic() + resend_after
            self.executor.spin_once(timeout_sec=0.02)
        done = next((f for f in futures if f.done()), None)
        assert done is not None, f'no answer within {timeout} s ({len(futures)} requests)'
        return done.result()

    def trigger(self, service: str, timeout: float = 10.0) -> Any:
        """Call a std_srvs/Trigger service (one client per service, kept); return the response.

        A kept client that does not see the service within half the timeout is replaced by a
        new one (CI once saw a client stay unmatched for 10 s while the server was up); the
        failure names what the probe's graph held.
        """
        from std_srvs.srv import Trigger

        end = time.monotonic() + timeout
        client = self._trigger_clients.get(service)
        for attempt in range(2):
            if client is None:
                client = self._trigger_clients[service] = self.node.create_client(Trigger, service)
            wait_until = end if attempt else time.monotonic() + max(3.0, timeout / 2)
            while not client.service_is_ready() and time.monotonic() < wait_until:
                self.executor.spin_once(timeout_sec=0.05)
            if client.service_is_ready():
                break
            if attempt == 0:
                self.node.destroy_client(client)
                client = None
        assert client.service_is_ready(), (
            f'service {service} not available within {timeout} s (two clients); the graph: '
            f'services {sorted(n for n, _ in self.node.get_service_names_and_types())}, '
            f'nodes {self.node.get_node_names_and_namespaces()}')
        return self.request(lambda: client.call_async(Trigger.Request()),
                            max(1.0, end - time.monotonic()))


class Latest:
    """Keeps the latest raw message of a topic and every header stamp seen."""

    def __init__(self, probe: Probe, msg_type: Any, topic: str, qos: Any,
                 raw: bool = True) -> None:
        self.data: Any = None
        self.stamps: list[int] = []
        self.by_stamp: dict[int, Any] = {}
        self.count = 0
        self._raw = raw
        probe.node.create_subscription(msg_type, topic, self._on_message, qos, raw=raw)

    def _on_message(self, data: Any) -> None:
        from bipedplan_ros.ros.checks import header_stamp_ns, stamp_to_ns

        self.data = data
        self.count += 1
        stamp = header_stamp_ns(data) if self._raw else stamp_to_ns(data.header.stamp)
        self.stamps.append(stamp)
        self.by_stamp[stamp] = data
        if len(self.by_stamp) > 500:
            self.by_stamp.pop(next(iter(self.by_stamp)))

    def path(self, stamp: int | None = None) -> Any:
        """The latest message (or the one stamped ``stamp``) as ``PathArrays``."""
        from bipedplan_ros.ros.paths import read_path

        data = self.data if stamp is None else self.by_stamp.get(stamp)
        return read_path(data) if data is not None else None


def reference_qos() -> Any:
    """Reliable, transient-local, depth 1 (how the planner publishes its references)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def odometry(stamp_ns: int, position: tuple = (0.0, 0.0), velocity: tuple = (0.0, 0.0),
             frame: str = 'world', orientation: tuple = (0.0, 0.0, 0.0, 1.0),
             height: float = 0.8) -> Any:
    """A ``nav_msgs/Odometry`` com_state."""
    from nav_msgs.msg import Odometry

    from bipedplan_ros.ros.checks import set_stamp

    msg = Odometry()
    msg.header.frame_id = frame
    msg.child_frame_id = 'base_link'
    set_stamp(msg.header.stamp, stamp_ns)
    p = msg.pose.pose
    p.position.x, p.position.y, p.position.z = float(position[0]), float(position[1]), height
    q = p.orientation
    q.x, q.y, q.z, q.w = (float(v) for v in orientation)
    t = msg.twist.twist.linear
    t.x, t.y = float(velocity[0]), float(velocity[1])
    return msg


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` about z."""
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


def diagnostics_values(status: Any) -> dict[str, str]:
    """The key/values of a DiagnosticStatus as a dict."""
    return {kv.key: kv.value for kv in status.values}


def level_name(status: Any) -> str:
    """'OK', 'WARN', 'ERROR' or 'STALE'."""
    level = status.level[0] if isinstance(status.level, bytes) else int(status.level)
    return ['OK', 'WARN', 'ERROR', 'STALE'][level]


def environment(**extra: str) -> dict[str, str]:
    """This process's environment, with its domain id and localhost discovery, and ``extra``."""
    env = dict(os.environ)
    env.update(extra)
    return env


def finite(array: Any) -> bool:
    """True when every number is finite."""
    return bool(np.isfinite(np.asarray(array, dtype=float)).all())


#: The four references the planner publishes for every state it plans from.
REFERENCES = ('zmp_reference', 'com_reference', 'dcm_reference', 'footsteps')


class PlannerSession:
    """A planner process under test and the probe that talks to it over DDS.

    The probe publishes states (best effort, on ``state_topic``), goals and footstep lists,
    keeps the latest message and the stamps of each reference, and every status of the
    planner named ``node_name`` seen on /diagnostics.
    """

    def __init__(self, planner: NodeProcess, namespace: str, node_name: str,
                 probe_name: str, state_topic: str = 'com_state') -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Path
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from visualization_msgs.msg import MarkerArray

        self.planner = planner
        self.namespace, self.node_name = namespace, node_name
        self._parameter_client: Any = None
        self.probe = Probe(probe_name, namespace=namespace)
        node = self.probe.node
        best_effort = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.state_pub = node.create_publisher(type(odometry(0)), state_topic, best_effort)
        self.goal_pub = node.create_publisher(PoseStamped, 'goal_pose', 10)
        self.footsteps_pub = node.create_publisher(Path, 'footstep_plan', 10)
        self.refs = {name: Latest(self.probe, Path, name, reference_qos())
                     for name in REFERENCES}
        self.statuses: list = []
        node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 50)
        self.markers: list = []
        node.create_subscription(MarkerArray, 'plan_markers', self.markers.append,
                                 reference_qos())
        self.position = np.zeros(2)

    def wait_connected(self, timeout: float = 30.0) -> None:
        """Until the planner subscribes to the probe's state, goal and footstep topics."""
        assert self.probe.spin_until(
            lambda: self.state_pub.get_subscription_count() > 0
            and self.goal_pub.get_subscription_count() > 0
            and self.footsteps_pub.get_subscription_count() > 0, timeout), \
            self.planner.output()

    def _on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            if status.name == f'{self.namespace.rstrip("/")}/{self.node_name}: planner':
                self.statuses.append(status)

    def publish_state(self, position: Any = None, velocity: tuple = (0.0, 0.0),
                      stamp: int | None = None, **kwargs: Any) -> int:
        """Publish a com_state; return its stamp.

        Stamped now unless ``stamp``; at :attr:`position` unless ``position``.
        """
        stamp = self.probe.now_ns() if stamp is None else stamp
        position = self.position if position is None else position
        self.state_pub.publish(odometry(stamp, position, velocity, **kwargs))
        return stamp

    def answered(self, stamp: int) -> bool:
        """True once every reference stamped ``stamp`` has arrived."""
        return all(stamp in self.refs[name].stamps for name in REFERENCES)

    def plan_from_state(self, position: Any = None, velocity: tuple = (0.0, 0.0),
                        timeout: float = 15.0) -> int:
        """Publish states until one is answered by all four references; return its stamp."""
        stamps: list[int] = []

        def publish() -> None:
            stamps.append(self.publish_state(position, velocity))

        found = self.probe.spin_until(lambda: any(self.answered(s) for s in stamps),
                                      timeout, every=publish, period=0.05)
        assert found, f'no references for good states; planner said:\n{self.planner.output()}'
        return next(s for s in reversed(stamps) if self.answered(s))

    def stance_feet(self, stamp: int, timeout: float = 3.0) -> np.ndarray | None:
        """(x, y) of the feet on the ground in the markers of a plan from ``stamp`` on."""
        from bipedplan_ros.ros.checks import stamp_to_ns

        def find() -> list | None:
            for array in reversed(self.markers):
                feet = [m for m in array.markers if m.ns == 'footsteps'
                        and stamp_to_ns(m.header.stamp) >= stamp and m.color.a == 1.0]
                if feet:
                    return [[m.pose.position.x, m.pose.position.y] for m in feet]
            return None

        feet = self.probe.spin_until(find, timeout)
        return None if feet is None else np.array(feet)

    def settle(self) -> None:
        """Reset the planner and stand still, the CoM between the feet on the ground.

        Wherever earlier tests walked the feet to: a test that starts from here does not
        depend on which ran before.
        """
        try:
            for _ in range(3):
                self.probe.trigger('reset')
                feet = self.stance_feet(self.plan_from_state())
                if feet is not None and len(feet) == 2:
                    self.position = feet.mean(axis=0)
                self.probe.trigger('reset')
                stamp = self.plan_from_state()
                if len(self.refs['footsteps'].path(stamp).times_ns) == 0:
                    return
            raise AssertionError(f'cannot stand still at {self.position}')
        except AssertionError as exc:  # with what the planner printed (its last 3000 chars)
            raise AssertionError(f'{exc}\nthe planner printed:\n{self.planner.output()[-3000:]}')

    def parameters(self) -> Any:
        """An AsyncParameterClient for the planner."""
        from rclpy.parameter_client import AsyncParameterClient

        if self._parameter_client is None:  # one client: a new one can lose its first answer
            self._parameter_client = AsyncParameterClient(
                self.probe.node, f'{self.namespace}/{self.node_name}')
        assert self._parameter_client.wait_for_services(timeout_sec=10.0)
        return self._parameter_client

    def close(self) -> int:
        """Close the probe and stop the planner; its exit status."""
        self.probe.close()
        return self.planner.stop()
