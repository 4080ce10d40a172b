# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""``sim_node``: a 2-D linear-inverted-pendulum robot that follows the ZMP reference.

Contract section 3. Each tick (``rate`` Hz) integrates, in x and y,

.. math:: \ddot x = \omega^2 (x - p(t)),\qquad \omega = \sqrt{g / z_c}

exactly over the elapsed time, where the ZMP :math:`p` is the latest ``zmp_reference``
interpolated linearly between its poses at their stamps (held at the initial CoM before any
reference, at its ends outside it). It publishes the CoM as ``com_state``
(``nav_msgs/Odometry``) and adds the velocity of each ``push`` message
(``geometry_msgs/Vector3Stamped`` [m/s]) to the CoM at once.

Time: by default the robot runs on the node's clock (``use_sim_time`` makes it follow
``/clock``, e.g. a bag's; switched at run time, or when that clock jumps, the robot picks
up from the new time without integrating the jump). With ``lockstep`` it runs on its own
time instead, from ``initial_time``: it publishes the state and advances one period only
when the ``zmp_reference`` stamped with that state has arrived (:mod:`.lockstep`), so a
closed loop does the same on a loaded machine as on an idle one; a push acts at its
stamp (at once if that has passed). Waiting longer than ``lockstep_timeout`` it advances
anyway and says so on ``/diagnostics``. ``paused`` (settable at run time) holds its time:
a scripted run starts paused, sends its goal and pushes, then resumes, and goes the same
way every time. ``publish_clock`` publishes its time on ``/clock`` with each state, for
nodes on ``use_sim_time``.
"""

from __future__ import annotations

import math
import sys
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMessage

from .checks import set_stamp, stamp_to_ns, vector_problem
from .diagnostics import diagnostic_array
from .lockstep import LockstepGate
from .node_parameters import declare_sim_parameters
from .paths import PathArrays, read_path
from .qos import REFERENCE_QOS
from .simulated_robot import com_state_message, LOCKSTEP_CHECK, LOCKSTEP_RESEND, LockstepRobot
from .spin import run_node, ThrottledWarnings
from .table_check import verify_tables
from ..core.constants import NS_PER_S

__all__ = ['LOCKSTEP_CHECK', 'LOCKSTEP_RESEND', 'MAX_TICK_GAP', 'SimNode', 'ZmpReference',
           'lip_step', 'main']

#: A tick this far from the last one [s] (or before it) is a clock jump: not integrated.
#: (LOCKSTEP_CHECK and LOCKSTEP_RESEND, from .simulated_robot, stay importable from here.)
MAX_TICK_GAP = 5.0
#: In lockstep, a timeout keeps the status at WARN for this long [s, wall clock].
TIMEOUT_HOLD = 1.0


def lip_step(position: np.ndarray, velocity: np.ndarray, zmp_start: np.ndarray,
             zmp_end: np.ndarray, duration: float, omega: float) -> tuple[np.ndarray, np.ndarray]:
    r"""Exact LIP motion over ``duration`` [s] under a ZMP moving linearly.

    With :math:`p(s) = p_0 + \dot p s` the CoM relative to the ZMP, :math:`e = x - p`,
    obeys :math:`\ddot e = \omega^2 e`, so

    .. math::

        e(T) = e_0 \cosh \omega T + \frac{\dot e_0}{\omega} \sinh \omega T,\qquad
        \dot e(T) = e_0 \omega \sinh \omega T + \dot e_0 \cosh \omega T

    with :math:`\dot e = \dot x - \dot p`.

    Args:
        position: CoM position at the start [m], any shape.
        velocity: CoM velocity at the start [m/s].
        zmp_start: ZMP at the start [m].
        zmp_end: ZMP at the end [m].
        duration: Interval [s], > 0.
        omega: LIP natural frequency [1/s].

    Returns:
        (position, velocity) at the end.
    """
    slope = (zmp_end - zmp_start) / duration
    e0 = position - zmp_start
    de0 = velocity - slope
    c, s = math.cosh(omega * duration), math.sinh(omega * duration)
    e1 = e0 * c + de0 * s / omega
    de1 = e0 * omega * s + de0 * c
    return zmp_end + e1, slope + de1


class ZmpReference:
    """The latest ZMP reference, piecewise linear between pose stamps."""

    def __init__(self, hold: np.ndarray) -> None:
        self.times = np.zeros(1)
        self.points = np.asarray(hold, dtype=float).reshape(1, 2)
        self._t0_ns = 0

    def set(self, path: PathArrays) -> None:  # noqa: A003 - a method
        """Use the poses of a (read) ``zmp_reference`` from now on; ignore empty ones."""
        if len(path.times_ns) == 0 or not np.isfinite(path.positions).all():
            return
        self._t0_ns = int(path.times_ns[0])
        self.times = (path.times_ns - self._t0_ns) / NS_PER_S
        self.points = path.positions[:, :2].copy()

    def _relative(self, t_ns: int) -> float:
        """Seconds [s] from the reference's first pose to ``t_ns`` [ns]."""
        return (t_ns - self._t0_ns) / NS_PER_S

    def at(self, t_ns: int) -> np.ndarray:
        """ZMP (2,) at absolute time ``t_ns`` [ns]."""
        t = self._relative(t_ns)
        return np.array([np.interp(t, self.times, self.points[:, 0]),
                         np.interp(t, self.times, self.points[:, 1])])

    def breakpoints(self, start_ns: int, end_ns: int) -> list[int]:
        """Pose stamps strictly inside (start, end) [ns], in order."""
        lo, hi = self._relative(start_ns), self._relative(end_ns)
        inside = self.times[(self.times > lo) & (self.times < hi)]
        return [self._t0_ns + int(round(t * NS_PER_S)) for t in inside]


class SimNode(LockstepRobot, Node):
    """The simulated LIP robot: follows ``zmp_reference``, publishes ``com_state``."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('sim_node', **kwargs)
        verify_tables()                  # a changed Path layout stops the node here
        self._warn = ThrottledWarnings(self.get_logger())
        value = declare_sim_parameters(self)
        self._omega = math.sqrt(value['gravity'] / value['com_height'])
        self._period_ns = int(NS_PER_S / value['rate'])
        self._frame = value['world_frame']
        self._position = np.array([value['initial_x'], value['initial_y']], dtype=float)
        self._velocity = np.zeros(2)
        self._zmp = ZmpReference(self._position)
        self._state = com_state_message(self._frame)
        self._state.pose.pose.position.z = value['com_height']
        self._pushes = 0
        self._ignored = 0
        self._pending_pushes: list[tuple[int, np.ndarray]] = []   # lockstep: (stamp, dv)
        self._gate: LockstepGate | None = None

        self._state_pub = self.create_publisher(Odometry, 'com_state', 10)
        self._clock_pub = self._clock_publisher(value['publish_clock'], value['lockstep'])
        self.create_subscription(Path, 'zmp_reference', self._on_zmp, REFERENCE_QOS, raw=True)
        self.create_subscription(Vector3Stamped, 'push', self._on_push, 10)
        self._t_ns = self._now_ns()
        if value['lockstep']:
            self._start_lockstep(value['lockstep_timeout'], value['initial_time'])
        elif value['paused']:
            raise ValueError('paused needs lockstep')
        else:
            self.create_timer(self._period_ns / NS_PER_S, self._on_tick)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.get_logger().info(
            f'LIP at ({self._position[0]:.3f}, {self._position[1]:.3f}) m in '
            f'{self._frame!r}, omega {self._omega:.3f} 1/s, {value["rate"]:g} Hz'
            + (', lockstep' if value['lockstep'] else '')
            + (', publishing /clock' if self._clock_pub else ''))

    def _clock_publisher(self, publish_clock: bool, lockstep: bool) -> Any:
        """The /clock publisher if asked for, else None.

        Raises:
            ValueError: Asked for on ``use_sim_time`` in real time (the robot would follow
                its own clock).
        """
        if not publish_clock:
            return None
        if not lockstep and self.get_parameter('use_sim_time').value:
            raise ValueError('publish_clock with use_sim_time needs lockstep: in real time '
                             'the robot would follow the clock it publishes')
        return self.create_publisher(ClockMessage, '/clock', 10)

    def _start_lockstep(self, timeout: float, initial_time: float) -> None:
        """Run on the robot's own time from ``initial_time`` [s] (0: now), in lockstep."""
        if initial_time > 0.0:
            self._t_ns = int(round(initial_time * NS_PER_S))
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._gate = LockstepGate(('zmp_reference',), int(timeout * NS_PER_S),
                                  int(LOCKSTEP_RESEND * NS_PER_S),
                                  held=self.get_parameter('paused').value)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self._timeout_wall_ns: int | None = None
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(LOCKSTEP_CHECK, self._on_lockstep_timer, clock=self._wall)
        self.create_timer(1.0, self._publish_diagnostics, clock=self._wall)
        self._send_state()

    def _now_ns(self) -> int:
        """The robot's time [ns]: its own in lockstep, else the node's clock."""
        if self._gate is not None:
            return self._t_ns
        return self.get_clock().now().nanoseconds

    def _on_zmp(self, data: bytes) -> None:
        """Follow the newest ZMP reference (read straight from its CDR bytes)."""
        try:
            path = read_path(data)
        except Exception as error:  # noqa: BLE001 - a malformed reference is ignored
            self._ignored += 1
            self._warn('bad reference', f'ignored zmp_reference: {error}')
            return
        if path.frame_id != self._frame:
            self._ignored += 1
            self._warn('frame', f"ignored zmp_reference in frame '{path.frame_id}'")
            return
        self._zmp.set(path)
        gate = self._gate
        if gate is not None and gate.see('zmp_reference', path.stamp_ns) and not gate.held:
            gate.stepped()
            self._step()

    def _on_push(self, msg: Vector3Stamped) -> None:
        """Add the push velocity [m/s] to the CoM at once."""
        problem = vector_problem(msg)
        if problem:
            self.get_logger().warning(f'ignored push: {problem}')
            return
        velocity = np.array([msg.vector.x, msg.vector.y])
        stamp_ns = stamp_to_ns(msg.header.stamp)
        if self._gate is not None and stamp_ns > self._t_ns:   # lockstep: at its stamp
            self._pending_pushes.append((stamp_ns, velocity))
            self._pending_pushes.sort(key=lambda push: push[0])
            return
        self.advance(self._now_ns())  # the push acts now, not at the last tick
        self._add_push(velocity)

    def _add_push(self, velocity: np.ndarray) -> None:
        """Add ``velocity`` [m/s] to the CoM."""
        self._velocity = self._velocity + velocity
        self._pushes += 1
        self.get_logger().info(f'push {velocity[0]:+.3f}, {velocity[1]:+.3f} m/s at '
                               f't={self._t_ns / NS_PER_S:.3f} s')

    def _on_tick(self) -> None:
        """Integrate up to now and publish the CoM state (a clock jump is not integrated)."""
        now_ns = self._now_ns()
        if not 0 <= now_ns - self._t_ns <= MAX_TICK_GAP * NS_PER_S:
            self._warn('clock jump', f'the clock jumped by {(now_ns - self._t_ns) / NS_PER_S:.3f}'
                       ' s; going on from the new time')
            self._t_ns = now_ns
        self.advance(now_ns)
        self._publish(now_ns)

    # ---------------------------------------------------------------- lockstep

    def _step(self) -> None:
        """Lockstep: advance one period (through the pushes due in it) and send the state."""
        end_ns = self._t_ns + self._period_ns
        while self._pending_pushes and self._pending_pushes[0][0] <= end_ns:
            stamp_ns, velocity = self._pending_pushes.pop(0)
            self.advance(stamp_ns)
            self._add_push(velocity)
        self.advance(end_ns)
        self._send_state()

    def _on_lockstep_timer(self) -> None:
        """Lockstep: send the state again if it may have been lost.

        After the timeout, advance without its references and report it.
        """
        wall_ns = self._wall.now().nanoseconds
        due = self._gate.due(wall_ns)
        if due == 'resend':
            self._publish(self._t_ns)
        elif due == 'timeout':
            self._timeout_wall_ns = wall_ns
            self._warn('lockstep timeout', f'lockstep: no zmp_reference for the state of '
                       f't={self._t_ns / NS_PER_S:.3f} s; advancing without it')
            self._publish_diagnostics()
            self._step()

    def _publish_diagnostics(self) -> None:
        """Lockstep: the robot's status on /diagnostics (WARN just after a timeout)."""
        gate = self._gate
        recent = (self._timeout_wall_ns is not None and self._wall.now().nanoseconds
                  - self._timeout_wall_ns <= TIMEOUT_HOLD * NS_PER_S)
        message = (f'lockstep timeout: advanced without the zmp_reference of '
                   f't={gate.last_timeout_stamp_ns / NS_PER_S:.3f} s' if recent else 'ok')
        name = self.get_fully_qualified_name()
        self._diagnostics_pub.publish(diagnostic_array(
            self._t_ns, f'{name}: simulation', 'WARN' if recent else 'OK', message,
            {'mode': 'lockstep', 'paused': str(gate.held).lower(),
             'sim_time_s': f'{self._t_ns / NS_PER_S:.6f}',
             'steps': str(gate.steps), 'lockstep_timeouts': str(gate.timeouts),
             'pushes': str(self._pushes), 'references_ignored': str(self._ignored)},
            hardware_id=name))

    def advance(self, end_ns: int) -> None:
        """Integrate exactly from the last tick to ``end_ns`` [ns].

        The interval is split at the reference's pose stamps (where the ZMP's slope changes)
        and into pieces no longer than two periods, so a late tick is integrated like the
        others.
        """
        start_ns = self._t_ns
        if end_ns <= start_ns:
            return
        cuts = self._zmp.breakpoints(start_ns, end_ns)
        pieces = max(1, -(-(end_ns - start_ns) // (2 * self._period_ns)))
        cuts += [start_ns + (end_ns - start_ns) * k // pieces for k in range(1, pieces)]
        position, velocity = self._position, self._velocity
        t = start_ns
        zmp = self._zmp.at(t)
        for cut in sorted(set(cuts)) + [end_ns]:
            zmp_end = self._zmp.at(cut)
            position, velocity = lip_step(position, velocity, zmp, zmp_end,
                                          (cut - t) / NS_PER_S, self._omega)
            t, zmp = cut, zmp_end
        if np.isfinite(position).all() and np.isfinite(velocity).all():
            self._position, self._velocity = position, velocity
        self._t_ns = end_ns

    def _publish(self, stamp_ns: int) -> None:
        """Publish the CoM state stamped ``stamp_ns`` [ns] (after the clock, if asked)."""
        self._publish_clock(stamp_ns)
        state = self._state
        set_stamp(state.header.stamp, stamp_ns)
        state.pose.pose.position.x, state.pose.pose.position.y = self._position.tolist()
        state.twist.twist.linear.x, state.twist.twist.linear.y = self._velocity.tolist()
        self._state_pub.publish(state)


def main(argv: list[str] | None = None) -> int:
    """Run ``sim_node [--ros-args ...]`` until SIGINT/SIGTERM; return the exit status."""
    return run_node('sim_node', SimNode, argv)


if __name__ == '__main__':
    sys.exit(main())
