# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The plan's ``visualization_msgs/MarkerArray`` for RViz / Foxglove, written as bytes.

The bytes come from :class:`~.cdr.Template` s of the :data:`~.tables.MARKER` table, so
``Publisher.publish`` sends them without building a hundred Marker objects through rclpy
(slow enough to make the node miss states at 500 Hz). Footprints are the planner's foot
(:mod:`bipedplan_ros.core.constants`), so the viewer shows what the planner assumed.
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np

from .cdr import ENCAPSULATION, Template
from .paths import ReferenceArrays
from .tables import MARKER
from ..core.constants import FOOT_LENGTH, FOOT_THICKNESS, FOOT_WIDTH

__all__ = ['COM_COLOUR', 'CUBE', 'DELETEALL', 'ERROR_COLOUR', 'FOOT_SIZE', 'LEFT_COLOUR',
           'LINE_STRIP', 'MARKER_POINTS', 'MarkerBuilder', 'OK_COLOUR', 'RIGHT_COLOUR',
           'SPHERE', 'TEXT_VIEW_FACING', 'ZMP_COLOUR']

#: Marker colours (r, g, b, a).
LEFT_COLOUR = (0.2, 0.45, 1.0, 0.8)
RIGHT_COLOUR = (1.0, 0.55, 0.1, 0.8)
ZMP_COLOUR = (0.1, 0.8, 0.2, 1.0)
COM_COLOUR = (0.9, 0.9, 0.9, 1.0)
OK_COLOUR = (0.2, 0.9, 0.3, 1.0)
ERROR_COLOUR = (1.0, 0.1, 0.1, 1.0)
#: Footprint size: length, width, thickness [m] (the planner's foot).
FOOT_SIZE = (FOOT_LENGTH, FOOT_WIDTH, FOOT_THICKNESS)
#: Largest number of points of a marker line strip (they are for eyes).
MARKER_POINTS = 50

# Marker types and actions (visualization_msgs/Marker constants).
CUBE, SPHERE, LINE_STRIP, TEXT_VIEW_FACING, DELETEALL = 1, 2, 4, 9, 3
_ADD = 0
_NO_POSE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
_NO_SCALE = (0.0, 0.0, 0.0)
_NO_COLOUR = (0.0, 0.0, 0.0, 0.0)
_STRIP_SCALE = (0.015, 0.0, 0.0)
_SPHERE_SCALE = (0.06, 0.06, 0.06)
_TEXT_SCALE = (0.0, 0.0, 0.08)
#: What every marker sets; the rest (lifetime, textures, meshes, ...) stays empty.
_FIXED_SIZE = ('header.stamp', 'id', 'type', 'action', 'pose', 'scale', 'color')
_SLOTS = _FIXED_SIZE + ('points', 'text')
_COUNT = struct.Struct('<I')


class MarkerBuilder:
    """Builds the ``visualization_msgs/MarkerArray`` of a plan, as its serialized bytes.

    Namespaces and ids are stable: ``footsteps`` (one CUBE per foot, stance first, then the
    planned footholds, coloured by side), ``zmp`` and ``com`` (LINE_STRIPs), ``capture_point``
    (SPHERE) and ``status`` (TEXT_VIEW_FACING), both red when the plan is not capturable.
    When the number of markers shrinks, a DELETEALL marker comes first so no stale
    footprint is left in the viewer. :func:`rclpy.serialization.deserialize_message`
    reads the bytes.
    """

    def __init__(self, frame_id: str) -> None:
        self.frame_id = frame_id
        self._count = 0
        # Footprints have no points and no text: their whole marker is literal bytes with
        # holes for stamp, id, pose and colour.
        self._footprint = Template(MARKER, _FIXED_SIZE,
                                   {'header.frame_id': frame_id, 'ns': 'footsteps'})
        self._templates = {ns: Template(MARKER, _SLOTS, {'header.frame_id': frame_id,
                                                         'ns': ns})
                           for ns in ('', 'zmp', 'com', 'capture_point', 'status')}

    def _marker(self, buf: bytearray, stamp: tuple[int, int], ns: str, kind: int,
                pose: tuple = _NO_POSE, scale: tuple = _NO_SCALE,
                colour: tuple = _NO_COLOUR, points: np.ndarray | None = None,
                text: str = '', action: int = _ADD) -> None:
        """Append one marker of id 0.

        ``pose`` (x, y, z, qx, qy, qz, qw), ``scale`` (x, y, z), ``colour`` (r, g, b, a),
        ``points`` (N, 3).
        """
        self._templates[ns].write(buf, stamp + (0, kind, action) + pose + scale + colour
                                  + (points, text))

    def _footprints(self, buf: bytearray, stamp: tuple[int, int], xy: np.ndarray,
                    yaws: np.ndarray, colours: np.ndarray) -> None:
        """Append the footprint CUBEs: ``xy`` (K, 2), ``yaws`` (K,), ``colours`` (K, 4)."""
        count = len(yaws)
        half = 0.5 * yaws
        self._footprint.write_rows(
            buf, stamp + (np.arange(count), CUBE, _ADD, xy[:, 0], xy[:, 1], FOOT_THICKNESS / 2,
                          0.0, 0.0, np.sin(half), np.cos(half)) + FOOT_SIZE
            + tuple(colours.T), count)

    def build(self, plan: Any, refs: ReferenceArrays, stamp: Any, com_height: float) -> bytes:
        """Return the serialized MarkerArray of ``plan``.

        Sampled as ``refs`` (see :func:`~.paths.sample_plan`).

        ``stamp`` is a ``builtin_interfaces/Time``; the line strips reuse the samples of the
        published references (at most ``MARKER_POINTS`` points each), nothing is re-evaluated.
        """
        stamp = (int(stamp.sec), int(stamp.nanosec))
        xy, yaws, _ = plan.footstep_arrays()
        stance = plan.stance
        count = len(stance) + len(xy) + 4             # footprints, 2 strips, sphere, text
        clear = count < self._count
        buf = bytearray(ENCAPSULATION) + _COUNT.pack(count + clear)   # MarkerArray.markers
        if clear:
            self._marker(buf, stamp, '', 0, action=DELETEALL)
        sides = [f.side for f in stance] + list(plan.footstep_sides())
        feet_xy = np.concatenate([np.reshape([f.position[:2] for f in stance], (-1, 2)),
                                  np.reshape(xy, (-1, 2))])
        headings = np.concatenate([[f.yaw for f in stance], yaws]).astype(float)
        colours = np.array([LEFT_COLOUR if side == 'left' else RIGHT_COLOUR for side in sides],
                           dtype=float).reshape(-1, 4)
        colours[:len(stance), 3] = 1.0                   # the feet on the ground: opaque
        self._footprints(buf, stamp, feet_xy, headings, colours)
        for ns, samples, z, colour in (('zmp', refs.zmp, 0.005, ZMP_COLOUR),
                                       ('com', refs.com, com_height, COM_COLOUR)):
            kept = samples[::max(1, -(-len(samples) // MARKER_POINTS))]
            points = np.empty((len(kept), 3))
            points[:, :2] = kept
            points[:, 2] = z
            self._marker(buf, stamp, ns, LINE_STRIP, scale=_STRIP_SCALE, colour=colour,
                         points=points)
        state_colour = OK_COLOUR if plan.capturable else ERROR_COLOUR
        dcm = refs.dcm[0].tolist()
        self._marker(buf, stamp, 'capture_point', SPHERE, (dcm[0], dcm[1], 0.03) + _NO_POSE[3:],
                     _SPHERE_SCALE, state_colour)
        com = refs.com[0].tolist()
        self._marker(buf, stamp, 'status', TEXT_VIEW_FACING,
                     (com[0], com[1], com_height + 0.25) + _NO_POSE[3:], _TEXT_SCALE,
                     COM_COLOUR if plan.capturable else ERROR_COLOUR,
                     text=plan.message if plan.capturable else f'not capturable: {plan.message}')
        self._count = count
        return bytes(buf)
