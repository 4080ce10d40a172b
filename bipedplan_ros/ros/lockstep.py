# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""When a lockstep simulation may take its next control period (no rclpy here).

A simulated robot in lockstep publishes its state stamped with its own time and waits:
it advances one control period only when the references stamped with that state have
arrived, so what it does depends on the states and plans alone, not on how loaded the
machine is. :class:`LockstepGate` keeps that bookkeeping for any set of reference topics
(``sim_node`` waits for ``zmp_reference``; a whole-body robot would add the feet):

- :meth:`LockstepGate.wait_for` when a state goes out; :meth:`LockstepGate.see` for each
  reference that arrives, True once all of that state's have;
- :meth:`LockstepGate.due` on a wall-clock timer: ``'resend'`` when the state should go
  out again (a best-effort state may be lost), ``'timeout'`` when the robot should advance
  anyway (counted, for /diagnostics). Before any reference has ever arrived there is no
  timeout: the robot waits for its planner to come up without its time moving;
- ``held`` (a paused robot): no timeout either; :meth:`LockstepGate.restart` when it
  resumes, so that the timeout counts from then.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ['LockstepGate']


@dataclass
class LockstepGate:
    """Which references of the state last sent have arrived, and since when it waits.

    Times of the wall clock [ns] (a steady clock: the simulated time does not move while
    the robot waits) and stamps of the simulated time [ns] are kept apart.
    """

    topics: tuple[str, ...]
    timeout_ns: int                       # advance anyway after this long [ns]
    resend_ns: int                        # send the state again after this long [ns]
    stamp_ns: int | None = None           # the state waited for (simulated time)
    steps: int = 0                        # periods advanced after all references came
    timeouts: int = 0                     # periods advanced without them
    last_timeout_stamp_ns: int | None = None
    held: bool = False                    # paused: wait without a timeout
    _arrived: set[str] = field(default_factory=set)
    _since_ns: int = 0                    # wall clock when the state first went out
    _sent_ns: int = 0                     # wall clock when it last went out
    _planner_seen: bool = False

    def wait_for(self, stamp_ns: int, wall_ns: int) -> None:
        """The state stamped ``stamp_ns`` went out at wall time ``wall_ns``: wait for it."""
        self.stamp_ns = stamp_ns
        self._arrived = set()
        self._since_ns = self._sent_ns = wall_ns

    def see(self, topic: str, stamp_ns: int) -> bool:
        """A reference of ``topic`` stamped ``stamp_ns`` arrived.

        True once every topic's reference for the state waited for has (the robot may take its
        step).
        """
        self._planner_seen = True
        if stamp_ns == self.stamp_ns and topic in self.topics:
            self._arrived.add(topic)
        return self.complete()

    def complete(self) -> bool:
        """Whether every reference of the state waited for has arrived."""
        return self.stamp_ns is not None and self._arrived.issuperset(self.topics)

    def due(self, wall_ns: int) -> str | None:
        """``'timeout'``, ``'resend'`` or None: what the robot should do at ``wall_ns``."""
        if self.stamp_ns is None or self.complete():
            return None
        if (not self.held and self._planner_seen
                and wall_ns - self._since_ns >= self.timeout_ns):
            self.timeouts += 1
            self.last_timeout_stamp_ns = self.stamp_ns
            return 'timeout'
        if wall_ns - self._sent_ns >= self.resend_ns:
            self._sent_ns = wall_ns
            return 'resend'
        return None

    def restart(self, wall_ns: int) -> None:
        """Count the wait for the same state from ``wall_ns`` on (after a pause)."""
        self._since_ns = self._sent_ns = wall_ns

    def stepped(self) -> None:
        """Count a period advanced with every reference in (not after a timeout)."""
        self.steps += 1
