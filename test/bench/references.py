# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What the node benchmarks share: the four references of a state, counted per stamp."""

from __future__ import annotations

#: The references planner_node publishes for every state, each stamped with its stamp.
REFERENCES = ('zmp_reference', 'com_reference', 'dcm_reference', 'footsteps')


class CompletePlans:
    """Counts the references arriving per state stamp.

    A plan is complete when all four have arrived.

    Args:
        keep: Most stamps waiting for their other references (the oldest half is dropped
            beyond it: their other references were lost); None keeps them all.
    """

    def __init__(self, keep: int | None = None) -> None:
        self.pending: dict[int, int] = {}
        self._keep = keep

    def add(self, data: bytes) -> int | None:
        """Count one reference (its CDR bytes); its stamp [ns] if that completes the plan."""
        from bipedplan_ros.ros.checks import header_stamp_ns

        stamp = header_stamp_ns(data)
        seen = self.pending.get(stamp, 0) + 1
        if seen == len(REFERENCES):
            del self.pending[stamp]
            return stamp
        self.pending[stamp] = seen
        if self._keep is not None and len(self.pending) > self._keep:
            for key in sorted(self.pending)[:self._keep // 2]:
                del self.pending[key]
        return None
