# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``/diagnostics``: the planner's status and the ``diagnostic_msgs/DiagnosticArray`` of it.

:class:`PlannerStatus` keeps what ``planner_node`` reports (message counts, windows of
solve times, of the states' delays and of the node's response times with their percentiles,
the last refused input or internal error) and decides
the level: ERROR "not capturable" over a recent refusal (WARN, or ERROR for a bug) over
STALE (no fresh state) over OK. :func:`diagnostic_array` builds the message (at most ten a
second, so through rclpy rather than as bytes).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .checks import set_stamp
from ..core.constants import NS_PER_S

__all__ = ['LEVELS', 'PERCENTILE_PERIOD', 'PlannerStatus', 'SOLVE_WINDOW', 'TIME_FIGURES',
           'TIME_WINDOWS', 'TimeWindow', 'WARN_HOLD', 'diagnostic_array']

#: Diagnostic levels by name (``diagnostic_msgs/DiagnosticStatus`` bytes).
LEVELS = {'OK': b'\x00', 'WARN': b'\x01', 'ERROR': b'\x02', 'STALE': b'\x03'}
#: A rejected input keeps the status at WARN for this long [s].
WARN_HOLD = 1.0
#: Solve times (and state delays, response times) kept for the percentiles on /diagnostics.
SOLVE_WINDOW = 10000
#: While states come, the percentiles are recomputed at most this often [s], and whenever the
#: times doubled: over a full window they cost enough to delay the state arriving behind
#: them. Once nothing came between two reports, they are made up to date.
PERCENTILE_PERIOD = 5.0
#: The windows of durations on /diagnostics and the figures of each, as the keys
#: ``<window>_<figure>_ms`` (e.g. ``response_time_p99_ms``).
TIME_WINDOWS = ('solve_time', 'state_delay', 'response_time')
TIME_FIGURES = ('p50', 'p99', 'max')


def diagnostic_array(stamp_ns: int, name: str, level: str, message: str,
                     values: dict[str, str], hardware_id: str = 'bipedplan') -> Any:
    """A ``diagnostic_msgs/DiagnosticArray`` holding one status.

    Args:
        stamp_ns: Header stamp [ns].
        name: Status name, e.g. ``'/robot1/planner_node: planner'``.
        level: ``'OK'``, ``'WARN'``, ``'ERROR'`` or ``'STALE'``.
        message: Short summary.
        values: Key/value pairs (already formatted as strings).
        hardware_id: Hardware id of the status.
    """
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    array = DiagnosticArray()
    set_stamp(array.header.stamp, stamp_ns)
    status = DiagnosticStatus(level=LEVELS[level], name=name, message=message,
                              hardware_id=hardware_id)
    status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    array.status = [status]
    return array


class TimeWindow:
    """The last ``size`` durations [s] and their p50, p99 and max [ms] for /diagnostics.

    The percentiles are those of at most :data:`PERCENTILE_PERIOD` ago (or of half as many
    durations) while durations come in, and of all of them at the first report after a
    report period with none (the max is always of all of them).
    """

    def __init__(self, size: int = SOLVE_WINDOW) -> None:
        self._values = np.zeros(size)
        self.count = 0                        # durations recorded
        self._reported = 0                    # count at the last report
        self._percentiles = (0, 0, 0.0, 0.0)  # (when [ns], of how many, p50, p99)

    def add(self, seconds: float) -> None:
        """Record a duration [s]."""
        self._values[self.count % self._values.shape[0]] = seconds
        self.count += 1

    def figures(self, now_ns: int) -> tuple[float, float, float]:
        """(p50, p99, max) [ms] of the window, for a report at ``now_ns``; zeros when empty."""
        count = self.count
        quiet = count == self._reported         # (none since the last report)
        self._reported = count
        kept = min(count, self._values.shape[0])
        if not kept:
            return 0.0, 0.0, 0.0
        values = self._values[:kept]
        done_ns, done_count, p50, p99 = self._percentiles
        if count != done_count and (quiet or count >= 2 * done_count
                                    or now_ns - done_ns >= PERCENTILE_PERIOD * NS_PER_S):
            p50, p99 = (float(v) for v in np.percentile(values, [50, 99]) * 1e3)
            self._percentiles = (now_ns, count, p50, p99)
        return p50, p99, float(values.max()) * 1e3


class PlannerStatus:
    """What ``planner_node`` reports on /diagnostics, and when it changed.

    The node passes the inputs of every decision (``plan``: the latest plan or None,
    ``state_ns``: the latest accepted state's stamp [ns] or None, ``timeout``:
    ``state_timeout`` [s]), so this holds only its own bookkeeping.
    """

    def __init__(self) -> None:
        self.counts = {'states_received': 0, 'states_rejected': 0, 'plans_published': 0}
        self.last_error = ''
        self.published_ns = 0               # when the last status went out [ns]
        self._last_error_level = 'WARN'
        self._last_error_ns: int | None = None
        self._published: tuple[str, str] | None = None
        self.solve_times = TimeWindow()
        self.state_delays = TimeWindow()
        self.response_times = TimeWindow()

    def record_solve(self, seconds: float) -> None:
        """Count a replan that took ``seconds`` [s]."""
        self.solve_times.add(seconds)

    def record_state(self, delay: float, response: float) -> None:
        """Count a state answered: its delay and the node's response time [s].

        ``delay``: from the state's stamp to the node's callback taking it (transport and
        queueing, on the node's clock). ``response``: from then to its references published.
        """
        self.state_delays.add(delay)
        self.response_times.add(response)

    def record_error(self, reason: str, level: str, now_ns: int) -> None:
        """Remember why an input was refused (``level`` WARN) or a bug hit (ERROR)."""
        self.last_error = reason
        self._last_error_level = level
        self._last_error_ns = now_ns

    def level(self, now_ns: int, plan: Any, state_ns: int | None,
              timeout: float) -> tuple[str, str]:
        """(level, message) of the planner now."""
        stale = state_ns is None or (now_ns - state_ns) / NS_PER_S > timeout
        recent = (self._last_error_ns is not None
                  and (now_ns - self._last_error_ns) / NS_PER_S <= WARN_HOLD)
        if plan is not None and not stale and not plan.capturable:
            return 'ERROR', 'not capturable'
        if recent:
            return self._last_error_level, self.last_error
        if stale:
            return 'STALE', 'stale state'
        return 'OK', 'ok'

    def changed(self, now_ns: int, plan: Any, state_ns: int | None, timeout: float,
                min_interval: float) -> bool:
        """Whether the level differs from the one last published.

        Which is older than ``min_interval`` [s].
        """
        return (self.level(now_ns, plan, state_ns, timeout) != self._published
                and now_ns - self.published_ns >= min_interval * NS_PER_S)

    def report(self, now_ns: int, name: str, plan: Any, state_ns: int | None,
               timeout: float, hardware_id: str = 'bipedplan') -> Any:
        """The DiagnosticArray of the status now (and it counts as published).

        Named ``name`` with ``hardware_id``.
        """
        level, message = self.level(now_ns, plan, state_ns, timeout)
        figures = dict(zip(TIME_WINDOWS, (window.figures(now_ns) for window in (
            self.solve_times, self.state_delays, self.response_times))))
        values = {
            'solve_time_ms': f'{plan.solve_time * 1e3:.3f}' if plan is not None else '',
            'capturability_margin_m': f'{plan.margin:.4f}' if plan is not None else '',
            'capturable': str(bool(plan.capturable)).lower() if plan is not None else '',
            'state_age_s': (f'{(now_ns - state_ns) / NS_PER_S:.3f}'
                            if state_ns is not None else ''),
            'last_error': self.last_error,
            **{key: str(value) for key, value in self.counts.items()},
            **{f'{kind}_{label}_ms': f'{value:.3f}' for kind, values in figures.items()
               for label, value in zip(TIME_FIGURES, values)},
            'plan': str(plan.message) if plan is not None else '',
        }
        self._published = (level, message)
        self.published_ns = now_ns
        return diagnostic_array(now_ns, name, level, message, values, hardware_id)
