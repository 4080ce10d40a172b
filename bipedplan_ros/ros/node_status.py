# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""How ``planner_node`` reports: what it ignored and why, and its status on ``/diagnostics``.

The status (:class:`~.diagnostics.PlannerStatus`) is published when it changes (rate-limited)
and at least every ``DIAGNOSTICS_PERIOD``, from the state callback when one is due (just after
the references went out) or from the check timer when no state comes.
"""

from __future__ import annotations

import traceback
from typing import Any

from ..core.constants import NS_PER_S

#: Rate of the diagnostics check; a status is published on change and at least every
#: ``DIAGNOSTICS_PERIOD`` [s].
DIAGNOSTICS_CHECK_PERIOD = 0.1
DIAGNOSTICS_PERIOD = 1.0
#: A status change is published at once unless the last status is younger than this [s].
DIAGNOSTICS_MIN_INTERVAL = 0.05


class NodeStatus:
    """The reporting part of :class:`~.planner_node.PlannerNode`.

    Uses the node's ``_status``, ``_warn``, ``_logged_errors``, ``_active``, ``_plan``,
    ``_state``, ``_planner``, ``_diagnostics_pub``, ``_hardware_id`` and ``_diagnostics_due``;
    gives it :meth:`_now_ns`.
    """

    def _on_diagnostics_timer(self) -> None:
        """Publish the status when it changed (e.g. went stale) at once.

        Once a second after the next state's references (or at the next tick if no state came).
        """
        if self._now_ns() - self._status.published_ns >= DIAGNOSTICS_PERIOD * NS_PER_S:
            if self._diagnostics_due:
                self._publish_diagnostics()
            else:
                self._diagnostics_due = True
        else:
            self._check_diagnostics(min_interval=0.0)

    def _reject(self, reason: str, level: str = 'WARN') -> None:
        """Record why an input was ignored and report it."""
        self._status.record_error(reason, level, self._now_ns())
        self._warn('reject', reason)
        self._check_diagnostics()

    def _fail(self, what: str, error: Exception) -> None:
        """Record an unexpected exception (a bug) without stopping the node."""
        text = f'{what}: internal error {type(error).__name__}: {error}'
        if text not in self._logged_errors and len(self._logged_errors) < 100:
            self._logged_errors.add(text)
            self.get_logger().error(f'{text}\n{traceback.format_exc()}')
        self._reject(text, 'ERROR')

    def _status_inputs(self) -> tuple[Any, int | None, float]:
        """What the status depends on: the plan, the state's stamp [ns], state_timeout."""
        return (self._plan, None if self._state is None else self._state.stamp_ns,
                self._planner.params.state_timeout)

    def _check_diagnostics(self, min_interval: float = DIAGNOSTICS_MIN_INTERVAL) -> None:
        """Publish the status at once if it changed (rate-limited by ``min_interval``)."""
        if not self._active:
            return
        now_ns = self._now_ns()
        if self._status.changed(now_ns, *self._status_inputs(), min_interval):
            self._publish_diagnostics(now_ns)

    def _publish_diagnostics(self, now_ns: int | None = None) -> None:
        """Publish the planner's status on /diagnostics."""
        now_ns = self._now_ns() if now_ns is None else now_ns
        self._diagnostics_pub.publish(self._status.report(
            now_ns, f'{self.get_fully_qualified_name()}: planner', *self._status_inputs(),
            self._hardware_id))
        self._diagnostics_due = False

    def _now_ns(self) -> int:
        """The node's clock [ns] (simulated time with use_sim_time)."""
        return self.get_clock().now().nanoseconds
