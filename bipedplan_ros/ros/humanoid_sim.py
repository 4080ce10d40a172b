# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``humanoid_sim``: the MuJoCo biped with its whole-body controller on the planner topics.

Contract section 3, the full-body counterpart of ``sim_node``. Every control period
(``rate`` Hz, 500 by default; physics at the model's 1 ms) the controller
(:class:`~bipedplan_ros.humanoid.controller.WholeBodyController`) tracks the latest
``zmp_reference``, ``com_reference`` and ``left_foot_reference`` / ``right_foot_reference``
(interpolated between their poses, :mod:`bipedplan_ros.humanoid.path_references`), and the
node publishes

- ``com_state`` (nav_msgs/Odometry in ``world_frame``): the whole-body CoM; its velocity
  plus, with ``momentum_correction``, what the centroidal angular momentum lends it
  (:func:`~bipedplan_ros.humanoid.measure.momentum_velocity`: the velocity that obeys the
  LIP, so the planner does not read a swinging leg as a push);
- ``measured_zmp`` (geometry_msgs/PointStamped): the centre of pressure of the soles'
  contact forces (none while both feet are off the floor);
- ``joint_states`` (sensor_msgs/JointState, ``joint_state_rate`` Hz);
- ``/clock`` with each state when ``publish_clock``;
- ``/diagnostics`` once a second: OK "standing" or ERROR "fallen" (the torso below its
  height or a body other than a sole on the floor), the real-time factor, lockstep counts.

``push`` (geometry_msgs/Vector3Stamped [m/s]) is an impulse on the torso changing the CoM
velocity by that amount over ``push_duration``. ``footsteps`` is not read (the sole
references carry the footholds), nor ``com_reference`` while the controller has no
capture-point feedback (its default: the planner replans from every state): each Path
read is a wake-up and a parse per plan, 500 times a second, which a loaded machine cannot
spare.

Time as in ``sim_node``: in real time the robot follows the node's clock, catching up by
several periods per tick when late, and slipping forward when further behind than the
planner's patience allows (the real-time factor and the slips say how it keeps up); with
``lockstep`` it runs on its own time from ``initial_time`` and advances a control period only
when the ZMP and both sole references stamped with its last state have arrived
(:class:`~bipedplan_ros.ros.lockstep.LockstepGate`), or after ``lockstep_timeout``.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
import numpy as np
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import JointState

from .checks import set_stamp, stamp_to_ns, vector_problem
from .diagnostics import diagnostic_array
from .lockstep import LockstepGate
from .paths import read_path
from .qos import REFERENCE_QOS
from .simulated_robot import com_state_message, LOCKSTEP_CHECK, LOCKSTEP_RESEND, LockstepRobot
from .spin import run_node, ThrottledWarnings
from .table_check import verify_tables
from ..core.constants import GRAVITY, NS_PER_S

__all__ = ['HUMANOID_PARAMETERS', 'HumanoidSimNode', 'main']

#: humanoid_sim's parameters: name -> (default, description, (low, high) or None).
HUMANOID_PARAMETERS = {
    'rate': (500.0, 'Control and com_state rate [Hz]; physics runs at 1 kHz.', (1.0, 1000.0)),
    'com_height': (0.8, 'CoM height z_c the controller holds [m].', (0.3, 1.2)),
    'gravity': (GRAVITY, 'Gravity of the LIP the controller assumes [m/s^2].', (1.0, 30.0)),
    'world_frame': ('world', 'Frame of com_state and of the references.', None),
    'publish_clock': (False, 'Publish the simulated time on /clock with every com_state.',
                      None),
    'lockstep': (False, 'Advance a control period only when the references stamped with '
                 'the last com_state have arrived, on its own time.', None),
    'lockstep_timeout': (1.0, 'In lockstep, advance anyway after waiting this long [s, wall '
                         'clock]; reported on /diagnostics.', (1e-3, 3600.0)),
    'initial_time': (0.0, 'In lockstep, the simulated time at start [s]; 0: the node clock '
                     'at start.', (0.0, 4e9)),
    'paused': (False, 'In lockstep, hold the time (the state still goes out); settable at '
               'run time.', None),
    'push_duration': (0.1, 'Duration of the torso impulse of a push [s].', (1e-3, 10.0)),
    'joint_state_rate': (50.0, 'joint_states rate [Hz].', (1.0, 1000.0)),
    'video': ('', 'Film the run offscreen to this .gif or .mp4 file, written at shutdown '
              '(MUJOCO_GL=egl; without OpenGL it says so and runs on); empty: none.', None),
    'momentum_correction': (True, 'com_state velocity plus L/(m z_c) of the centroidal '
                            'angular momentum (the velocity that obeys the LIP).', None),
}
SOLE_TOPICS = {'left_foot_reference': 'left', 'right_foot_reference': 'right'}
GATE_TOPICS = ('zmp_reference', *SOLE_TOPICS)
MAX_CATCH_UP = 10        # control periods one real-time tick may take when late
MAX_LAG = 0.1            # [s] a real-time robot further behind its clock slips forward


def declare_humanoid_parameters(node: Any) -> dict[str, Any]:
    """Declare the node's parameters and return their values (numbers as float).

    All are read-only but ``paused``.

    Raises:
        ValueError: A value of the wrong type or outside its range.
    """
    values = {}
    for name, (default, description, bounds) in HUMANOID_PARAMETERS.items():
        node.declare_parameter(name, default, ParameterDescriptor(
            description=description, read_only=name != 'paused',
            dynamic_typing=bounds is not None))
        value = node.get_parameter(name).value
        if isinstance(default, bool):
            ok = isinstance(value, bool)
        elif bounds is None:
            ok = isinstance(value, str) and (bool(value) or name == 'video')
        else:
            ok = (isinstance(value, (int, float)) and not isinstance(value, bool)
                  and math.isfinite(value) and bounds[0] <= value <= bounds[1])
        if not ok:
            raise ValueError(f'parameter {name}={value!r} is not valid: {description}')
        values[name] = float(value) if bounds is not None else value
    return values


def fill_joint_state(joints: JointState, robot: Any, stamp_ns: int) -> JointState:
    """``joints`` stamped ``stamp_ns`` with the positions, velocities and efforts of ``robot``."""
    biped, data = robot.biped, robot.data
    set_stamp(joints.header.stamp, stamp_ns)
    joints.position = biped.joint_positions(data.qpos).tolist()
    joints.velocity = biped.joint_velocities(data.qvel).tolist()
    joints.effort = data.actuator_force.tolist()
    return joints


class HumanoidSimNode(LockstepRobot, Node):
    """The simulated biped: tracks the planner's references, publishes its state."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('humanoid_sim', **kwargs)
        verify_tables()
        from ..humanoid.path_references import PathReferences
        from ..humanoid.robot import HumanoidRobot

        self._warn = ThrottledWarnings(self.get_logger())
        value = declare_humanoid_parameters(self)
        self._value = value
        self._frame = value['world_frame']
        self._robot = HumanoidRobot(value['com_height'], value['gravity'],
                                    control_period=1.0 / value['rate'])
        self._period_ns = round(self._robot.control_period * NS_PER_S)
        feet = self._robot.feet_on_floor()
        omega = math.sqrt(value['gravity'] / value['com_height'])
        self._refs = PathReferences(omega, self._robot.measured.com[:2], {
            side: (np.array([*foot.position, 0.0]), foot.yaw) for side, foot in feet.items()})
        self._joint_every = max(1, round(value['rate'] / value['joint_state_rate']))
        self._counts = {'steps': 0, 'pushes': 0, 'ignored': 0, 'slips': 0}
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._busy_s = 0.0
        self._make_topics(value)
        self._recorder = None
        if value['video']:
            from ..humanoid.video import NodeVideo

            self._recorder = NodeVideo.start(value['video'], self._robot.biped,
                                             self.get_logger().warning)
        self._t0_ns = self.get_clock().now().nanoseconds
        self._gate: LockstepGate | None = None
        if value['lockstep']:
            if value['initial_time'] > 0.0:
                self._t0_ns = round(value['initial_time'] * NS_PER_S)
            self._gate = LockstepGate(GATE_TOPICS, int(value['lockstep_timeout'] * NS_PER_S),
                                      int(LOCKSTEP_RESEND * NS_PER_S), held=value['paused'])
            self.add_post_set_parameters_callback(self._after_set_parameters)
            self.create_timer(LOCKSTEP_CHECK, self._on_lockstep_timer, clock=self._wall)
            self._send_state()
        elif value['paused']:
            raise ValueError('paused needs lockstep')
        else:
            self.create_timer(self._period_ns / NS_PER_S, self._on_tick)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._rtf_origin = (self._wall.now().nanoseconds, 0.0)   # (wall [ns], sim [s])
        self.create_timer(1.0, self._publish_diagnostics, clock=self._wall)
        self.get_logger().info(
            f'humanoid ({self._robot.biped.total_mass:.0f} kg) in {self._frame!r}, control '
            f'{value["rate"]:g} Hz' + (', lockstep' if self._gate else '')
            + (', publishing /clock' if self._clock_pub else ''))

    def destroy_node(self) -> None:
        """Write the video, if filming, then destroy the node."""
        if self._recorder is not None:
            self.get_logger().info(self._recorder.finish())
            self._recorder = None
        super().destroy_node()

    def _make_topics(self, value: dict[str, Any]) -> None:
        """Publishers and subscriptions of contract section 3."""
        self._state_pub = self.create_publisher(Odometry, 'com_state', 10)
        self._zmp_pub = self.create_publisher(PointStamped, 'measured_zmp', 10)
        self._joint_pub = self.create_publisher(JointState, 'joint_states', 10)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._clock_pub = (self.create_publisher(ClockMessage, '/clock', 10)
                           if value['publish_clock'] else None)
        topics = ['zmp_reference', *SOLE_TOPICS]
        if self._robot.controller.gains.dcm_feedback != 0.0:
            topics.append('com_reference')       # (its capture point is used only there)
        for topic in topics:
            self.create_subscription(Path, topic, self._path_callback(topic), REFERENCE_QOS,
                                     raw=True)
        self.create_subscription(Vector3Stamped, 'push', self._on_push, 10)
        self._state = com_state_message(self._frame)
        self._joints = JointState()
        self._joints.name = list(self._robot.biped.joint_names)

    def _paused(self, paused: bool) -> None:
        """Paused or resumed: the real-time factor counts from a resume."""
        super()._paused(paused)
        if not paused:
            self._rtf_origin = (self._wall.now().nanoseconds, self._robot.time)

    # ------------------------------------------------------------------ time
    def _now_ns(self) -> int:
        """The robot's time [ns]: the start time plus the simulated time."""
        return self._t0_ns + round(self._robot.time * NS_PER_S)

    def _seconds(self, stamps_ns: np.ndarray) -> np.ndarray:
        """Stamps [ns] as the robot's simulated time [s]."""
        return (np.asarray(stamps_ns, dtype=np.int64) - self._t0_ns) / NS_PER_S

    # ------------------------------------------------------------------ inputs
    def _path_callback(self, topic: str) -> Any:
        def on_path(data: bytes) -> None:
            self._on_path(topic, data)
        return on_path

    def _on_path(self, topic: str, data: bytes) -> None:
        """Take a reference path; in lockstep, step once the state's references are in."""
        try:
            path = read_path(data)
            if path.frame_id != self._frame:
                raise ValueError(f"frame '{path.frame_id}' is not '{self._frame}'")
            if len(path.times_ns) == 0 or not np.isfinite(path.positions).all():
                raise ValueError('empty or not finite')
            self._use_path(topic, path)
        except ValueError as error:
            self._counts['ignored'] += 1
            self._warn(topic, f'ignored {topic}: {error}')
            return
        gate = self._gate
        if gate is not None and gate.see(topic, path.stamp_ns) and not gate.held:
            gate.stepped()
            self._step()

    def _use_path(self, topic: str, path: Any) -> None:
        times = self._seconds(path.times_ns)
        if topic == 'zmp_reference':
            self._refs.set_zmp(times, path.positions)
        elif topic == 'com_reference':
            self._refs.set_com(times, path.positions)
        else:
            self._refs.set_sole(SOLE_TOPICS[topic], times, path.positions, path.yaws)

    def _on_push(self, msg: Vector3Stamped) -> None:
        """An impulse on the torso: at its stamp in lockstep (now if that has passed)."""
        from ..humanoid.robot import Push

        problem = vector_problem(msg)
        if problem:
            self.get_logger().warning(f'ignored push: {problem}')
            return
        start = self._robot.time
        if self._gate is not None:
            start = max(start, (stamp_to_ns(msg.header.stamp) - self._t0_ns) / NS_PER_S)
        velocity = (float(msg.vector.x), float(msg.vector.y))
        self._robot.add_push(Push(start, velocity, self._value['push_duration']))
        self._counts['pushes'] += 1
        self.get_logger().info(f'push {velocity[0]:+.3f}, {velocity[1]:+.3f} m/s at '
                               f't={self._t0_ns / NS_PER_S + start:.3f} s')

    # ------------------------------------------------------------------ stepping
    def _on_tick(self) -> None:
        """Real time: advance to the node's clock, at most MAX_CATCH_UP periods at once.

        More than MAX_LAG behind, the robot's time slips forward to the clock (counted on
        /diagnostics) rather than stamping states the planner would refuse as stale.
        """
        behind_ns = self.get_clock().now().nanoseconds - self._now_ns()
        if behind_ns > MAX_LAG * NS_PER_S:
            self._t0_ns += behind_ns
            self._counts['slips'] += 1
            self._warn('slip', f'{behind_ns / NS_PER_S:.3f} s behind the clock: slipped '
                       'forward (lockstep keeps a loaded machine on time)')
            behind_ns = 0
        for _ in range(min(MAX_CATCH_UP, behind_ns // self._period_ns)):
            self._step()

    def _step(self) -> None:
        """One control period on the latest references, then publish the state."""
        start = time.perf_counter()
        t = self._robot.time
        self._robot.step(self._refs.at(t, t + self._robot.control_period))
        self._counts['steps'] += 1
        self._busy_s += time.perf_counter() - start
        if self._recorder is not None:
            self._recorder.capture(self._robot.data)
        if self._gate is not None:
            self._send_state()
        else:
            self._publish(self._now_ns())

    def _on_lockstep_timer(self) -> None:
        """Lockstep: resend a state that may have been lost; advance after the timeout.

        A period taken without its references is reported.
        """
        due = self._gate.due(self._wall.now().nanoseconds)
        if due == 'resend':
            self._publish(self._now_ns())
        elif due == 'timeout':
            self._warn('lockstep timeout', 'lockstep: no references for the state of '
                       f't={self._now_ns() / NS_PER_S:.3f} s; advancing without them')
            self._step()

    # ------------------------------------------------------------------ outputs
    def _publish(self, stamp_ns: int) -> None:
        """Publish the robot's outputs stamped ``stamp_ns``.

        /clock (if asked), com_state, measured_zmp and, now and then, joint_states.
        """
        robot = self._robot
        self._publish_clock(stamp_ns)
        measured = robot.measured
        velocity = np.array(measured.com_velocity, dtype=float)
        if self._value['momentum_correction']:
            velocity[:2] = robot.planner_velocity()
        state = self._state
        set_stamp(state.header.stamp, stamp_ns)
        position = state.pose.pose.position
        position.x, position.y, position.z = (float(v) for v in measured.com)
        linear = state.twist.twist.linear
        linear.x, linear.y, linear.z = (float(v) for v in velocity)
        self._state_pub.publish(state)
        if robot.cop is not None:
            point = PointStamped()
            point.header.frame_id = self._frame
            set_stamp(point.header.stamp, stamp_ns)
            point.point.x, point.point.y = (float(v) for v in robot.cop)
            self._zmp_pub.publish(point)
        if self._counts['steps'] % self._joint_every == 0:
            self._joint_pub.publish(fill_joint_state(self._joints, robot, stamp_ns))

    def real_time_factor(self) -> float:
        """Simulated time over wall time since the start or the last resume [-].

        In lockstep this includes the planner's time in the loop.
        """
        wall_ns, sim = self._rtf_origin
        wall = (self._wall.now().nanoseconds - wall_ns) / NS_PER_S
        return (self._robot.time - sim) / wall if wall > 0 else math.nan

    def _publish_diagnostics(self) -> None:
        """/diagnostics: standing (OK) or fallen (ERROR), with the run's figures."""
        robot = self._robot
        fallen = robot.fallen
        message = f'fallen at t={robot.fall_time:.3f} s' if fallen else 'standing'
        values = {'sim_time_s': f'{self._now_ns() / NS_PER_S:.6f}',
                  'real_time_factor': f'{self.real_time_factor():.3f}',
                  'controller_time_per_period_ms':
                      f'{1e3 * self._busy_s / max(1, self._counts["steps"]):.3f}',
                  'mode': 'lockstep' if self._gate else 'real time',
                  **{k: str(v) for k, v in self._counts.items()}}
        if self._gate is not None:
            values['lockstep_timeouts'] = str(self._gate.timeouts)
        name = self.get_fully_qualified_name()
        self._diagnostics_pub.publish(diagnostic_array(
            self._now_ns(), f'{name}: humanoid', 'ERROR' if fallen else 'OK', message,
            values, hardware_id=name))


def main(argv: list[str] | None = None) -> int:
    """Run ``humanoid_sim [--ros-args ...]`` until SIGINT/SIGTERM; return the exit status."""
    return run_node('humanoid_sim', HumanoidSimNode, argv)


if __name__ == '__main__':
    sys.exit(main())
