# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What the two simulated robots' nodes share: the lockstep pause, ``/clock``, the state.

``sim_node`` (the LIP) and ``humanoid_sim`` (the MuJoCo biped) both run in real time or in
lockstep (:mod:`.lockstep`), where ``paused`` holds their time and may be set at run time
only; both publish their time on ``/clock`` with each state when asked, and their CoM as a
``nav_msgs/Odometry`` in the world frame. :class:`LockstepRobot` holds that part once; a
node using it has ``_gate`` (a :class:`~.lockstep.LockstepGate`, None in real time),
``_wall`` (a steady clock), ``_clock_pub`` (None without /clock), ``_now_ns()`` (its time),
``_publish(stamp_ns)`` and ``_step()`` (one control period, then the state out).
"""

from __future__ import annotations

from typing import Any

from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rosgraph_msgs.msg import Clock as ClockMessage

from .checks import set_stamp
from ..core.constants import NS_PER_S

__all__ = ['LOCKSTEP_CHECK', 'LOCKSTEP_RESEND', 'LockstepRobot', 'com_state_message']

#: In lockstep: how often the wait is checked, and after how long the state goes out
#: again (a best-effort state may be lost) [s, wall clock].
LOCKSTEP_CHECK = 0.02
LOCKSTEP_RESEND = 0.2


def com_state_message(frame: str) -> Odometry:
    """The ``com_state`` message to fill: in ``frame``, of ``base_link``, not rotated."""
    state = Odometry()
    state.header.frame_id = frame
    state.child_frame_id = 'base_link'
    state.pose.pose.orientation.w = 1.0
    return state


class LockstepRobot:
    """A simulated robot node's ``paused`` parameter, lockstep state and clock (mix-in)."""

    _gate: Any
    _wall: Any
    _clock_pub: Any

    def _on_set_parameters(self, parameters: list[Any]) -> SetParametersResult:
        """Refuse ``paused`` in real time (only a lockstep robot holds its own time)."""
        if self._gate is None and any(p.name == 'paused' for p in parameters):
            return SetParametersResult(successful=False, reason='paused needs lockstep')
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, parameters: list[Any]) -> None:
        """Lockstep: ``paused`` set; resuming, take the step now if its references are in."""
        for parameter in parameters:
            if parameter.name == 'paused' and parameter.value != self._gate.held:
                self._gate.held = parameter.value
                self._paused(parameter.value)
                if not parameter.value:
                    self._gate.restart(self._wall.now().nanoseconds)
                    if self._gate.complete():
                        self._gate.stepped()
                        self._step()

    def _paused(self, paused: bool) -> None:
        """Say that the robot was paused or resumed, and when."""
        self.get_logger().info(f'{"paused" if paused else "resumed"} at '
                               f't={self._now_ns() / NS_PER_S:.3f} s')

    def _send_state(self) -> None:
        """Lockstep: publish the state (and the clock) and wait for its references."""
        self._publish(self._now_ns())
        self._gate.wait_for(self._now_ns(), self._wall.now().nanoseconds)

    def _publish_clock(self, stamp_ns: int) -> None:
        """Publish ``stamp_ns`` [ns] on /clock, if asked to."""
        if self._clock_pub is not None:
            clock = ClockMessage()
            set_stamp(clock.clock, stamp_ns)
            self._clock_pub.publish(clock)
