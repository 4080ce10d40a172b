# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``sim_node``: a 2-D linear-inverted-pendulum robot that follows the ZMP reference.

Contract section 3. Each tick (``rate`` Hz) integrates, in x and y,

.. math:: \\ddot x = \\omega^2 (x - p(t)),\\qquad \\omega = \\sqrt{g / z_c}

exactly over the elapsed time, where the ZMP :math:`p` is the latest ``zmp_reference``
interpolated linearly between its poses at their stamps (held at the initial CoM before any
reference, at its ends outside it). It publishes the CoM as ``com_state``
(``nav_msgs/Odometry``) and adds the velocity of each ``push`` message
(``geometry_msgs/Vector3Stamped`` [m/s]) to the CoM at once.
"""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry, Path
from rclpy.node import Node

from ..core.constants import NS_PER_S
from .checks import set_stamp, vector_problem
from .node_parameters import declare_sim_parameters
from .paths import PathArrays, read_path
from .qos import REFERENCE_QOS
from .spin import run_node, ThrottledWarnings
from .table_check import verify_tables

__all__ = ['SimNode', 'ZmpReference', 'lip_step', 'main']


def lip_step(position: np.ndarray, velocity: np.ndarray, zmp_start: np.ndarray,
             zmp_end: np.ndarray, duration: float, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact LIP motion over ``duration`` [s] under a ZMP moving linearly.

    With :math:`p(s) = p_0 + \\dot p s` the CoM relative to the ZMP, :math:`e = x - p`,
    obeys :math:`\\ddot e = \\omega^2 e`, so

    .. math::

        e(T) = e_0 \\cosh \\omega T + \\frac{\\dot e_0}{\\omega} \\sinh \\omega T,\\qquad
        \\dot e(T) = e_0 \\omega \\sinh \\omega T + \\dot e_0 \\cosh \\omega T

    with :math:`\\dot e = \\dot x - \\dot p`.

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

    def set(self, path: PathArrays) -> None:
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


class SimNode(Node):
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
        self._state = Odometry()
        self._state.header.frame_id = self._frame
        self._state.child_frame_id = 'base_link'
        self._state.pose.pose.orientation.w = 1.0
        self._state.pose.pose.position.z = value['com_height']
        self._pushes = 0
        self._ignored = 0

        self._state_pub = self.create_publisher(Odometry, 'com_state', 10)
        self.create_subscription(Path, 'zmp_reference', self._on_zmp, REFERENCE_QOS, raw=True)
        self.create_subscription(Vector3Stamped, 'push', self._on_push, 10)
        self._t_ns = self._now_ns()
        self.create_timer(self._period_ns / NS_PER_S, self._on_tick)
        self.get_logger().info(
            f'LIP at ({self._position[0]:.3f}, {self._position[1]:.3f}) m in '
            f'{self._frame!r}, omega {self._omega:.3f} 1/s, {value["rate"]:g} Hz')

    def _now_ns(self) -> int:
        """The node's clock [ns]."""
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

    def _on_push(self, msg: Vector3Stamped) -> None:
        """Add the push velocity [m/s] to the CoM at once."""
        problem = vector_problem(msg)
        if problem:
            self.get_logger().warning(f'ignored push: {problem}')
            return
        self.advance(self._now_ns())  # the push acts now, not at the last tick
        self._velocity = self._velocity + np.array([msg.vector.x, msg.vector.y])
        self._pushes += 1
        self.get_logger().info(f'push {msg.vector.x:+.3f}, {msg.vector.y:+.3f} m/s')

    def _on_tick(self) -> None:
        """Integrate up to now and publish the CoM state."""
        now_ns = self._now_ns()
        self.advance(now_ns)
        self._publish(now_ns)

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
        """Publish the CoM state stamped ``stamp_ns`` [ns]."""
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
