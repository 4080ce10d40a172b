# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What ``planner_node`` publishes of a plan: the reference Paths and the markers, as bytes.

The serialized buffers (:class:`~.paths.ReferenceMessages`, :class:`~.markers.MarkerBuilder`)
are kept between plans and rebuilt only when ``world_frame`` changes.
"""

from __future__ import annotations

from typing import Any

from nav_msgs.msg import Path
from visualization_msgs.msg import MarkerArray

from .checks import set_stamp, time_of
from .markers import MarkerBuilder
from .paths import ReferenceArrays, ReferenceMessages
from .qos import REFERENCE_QOS

__all__ = ['PlanOutput']


class PlanOutput:
    """The reference and marker publishers of a node, with their message buffers."""

    def __init__(self, node: Any, frame_id: str) -> None:
        self.frame_id = frame_id
        self.messages = ReferenceMessages(frame_id)
        self.markers = MarkerBuilder(frame_id)
        self._markers_stamp_ns = -1           # the plan whose markers went out last
        self._zmp = node.create_publisher(Path, 'zmp_reference', REFERENCE_QOS)
        self._com = node.create_publisher(Path, 'com_reference', REFERENCE_QOS)
        self._dcm = node.create_publisher(Path, 'dcm_reference', REFERENCE_QOS)
        self._left = node.create_publisher(Path, 'left_foot_reference', REFERENCE_QOS)
        self._right = node.create_publisher(Path, 'right_foot_reference', REFERENCE_QOS)
        self._footsteps = node.create_publisher(Path, 'footsteps', REFERENCE_QOS)
        self._plan_markers = node.create_publisher(MarkerArray, 'plan_markers', REFERENCE_QOS)

    def set_frame(self, frame_id: str) -> None:
        """Publish in ``frame_id`` from now on."""
        if frame_id != self.frame_id:
            self.frame_id = frame_id
            self.messages = ReferenceMessages(frame_id)
            self.markers = MarkerBuilder(frame_id)

    def publish_references(self, stamp_ns: int, refs: ReferenceArrays,
                           com_height: float) -> None:
        """Stamp the references with ``stamp_ns`` [ns] and publish them.

        Footsteps last (a consumer that needs them all waits for that one).
        """
        messages = self.messages
        messages.write(stamp_ns, refs, com_height)
        self._zmp.publish(messages.zmp.data())
        self._com.publish(messages.com.data())
        self._dcm.publish(messages.dcm.data())
        self._left.publish(messages.left_foot.data())
        self._right.publish(messages.right_foot.data())
        self._footsteps.publish(messages.footsteps.data())

    def build_markers(self, plan: Any, refs: ReferenceArrays, stamp_ns: int,
                      com_height: float) -> bytes | None:
        """The serialized markers of ``plan`` stamped ``stamp_ns`` [ns].

        None if those of that stamp were built already (even if that failed).
        """
        if stamp_ns == self._markers_stamp_ns:
            return None
        self._markers_stamp_ns = stamp_ns
        return self.markers.build(plan, refs, time_of(stamp_ns), com_height)

    def publish_markers(self, data: bytes) -> None:
        """Publish markers built by :meth:`build_markers`."""
        self._plan_markers.publish(data)

    def publish_delete_all(self, stamp_ns: int) -> None:
        """Clear the viewers: one DELETEALL marker stamped ``stamp_ns`` [ns].

        The next plan's markers start afresh.
        """
        from visualization_msgs.msg import Marker

        marker = Marker(action=Marker.DELETEALL)
        marker.header.frame_id = self.frame_id
        set_stamp(marker.header.stamp, stamp_ns)
        self._plan_markers.publish(MarkerArray(markers=[marker]))
        self.markers = MarkerBuilder(self.frame_id)
        self._markers_stamp_ns = -1
