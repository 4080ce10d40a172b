# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The field table of each message type the nodes serialize or read by hand (:mod:`.cdr`).

One table per type, its fields in the order and with the types rosidl gives them
(``MsgClass.get_fields_and_field_types()``); :mod:`.table_check` compares them with the
installed messages at node start. Only unbounded strings and sequences appear here.
"""

from __future__ import annotations

from .cdr import (BOOLEAN, DOUBLE, FLOAT, INT32, SequenceOf, STRING, table, UINT32, UINT8)

__all__ = ['COLOR_RGBA', 'COMPRESSED_IMAGE', 'DURATION', 'HEADER', 'MARKER', 'MARKER_ARRAY',
           'MESH_FILE', 'PATH', 'POINT', 'POSE', 'POSE_STAMPED', 'QUATERNION', 'TABLES', 'TIME',
           'UV_COORDINATE', 'VECTOR3']

TIME = table('builtin_interfaces/Time', ('sec', INT32), ('nanosec', UINT32))
DURATION = table('builtin_interfaces/Duration', ('sec', INT32), ('nanosec', UINT32))
HEADER = table('std_msgs/Header', ('stamp', TIME), ('frame_id', STRING))
COLOR_RGBA = table('std_msgs/ColorRGBA', ('r', FLOAT), ('g', FLOAT), ('b', FLOAT),
                   ('a', FLOAT))

POINT = table('geometry_msgs/Point', ('x', DOUBLE), ('y', DOUBLE), ('z', DOUBLE))
VECTOR3 = table('geometry_msgs/Vector3', ('x', DOUBLE), ('y', DOUBLE), ('z', DOUBLE))
QUATERNION = table('geometry_msgs/Quaternion', ('x', DOUBLE), ('y', DOUBLE), ('z', DOUBLE),
                   ('w', DOUBLE))
POSE = table('geometry_msgs/Pose', ('position', POINT), ('orientation', QUATERNION))
POSE_STAMPED = table('geometry_msgs/PoseStamped', ('header', HEADER), ('pose', POSE))

#: ``nav_msgs/Path``: the planner's references, footstep lists.
PATH = table('nav_msgs/Path', ('header', HEADER), ('poses', SequenceOf(POSE_STAMPED)))

COMPRESSED_IMAGE = table('sensor_msgs/CompressedImage', ('header', HEADER),
                         ('format', STRING), ('data', SequenceOf(UINT8)))
UV_COORDINATE = table('visualization_msgs/UVCoordinate', ('u', FLOAT), ('v', FLOAT))
MESH_FILE = table('visualization_msgs/MeshFile', ('filename', STRING),
                  ('data', SequenceOf(UINT8)))
MARKER = table(
    'visualization_msgs/Marker',
    ('header', HEADER), ('ns', STRING), ('id', INT32), ('type', INT32), ('action', INT32),
    ('pose', POSE), ('scale', VECTOR3), ('color', COLOR_RGBA), ('lifetime', DURATION),
    ('frame_locked', BOOLEAN), ('points', SequenceOf(POINT)),
    ('colors', SequenceOf(COLOR_RGBA)), ('texture_resource', STRING),
    ('texture', COMPRESSED_IMAGE), ('uv_coordinates', SequenceOf(UV_COORDINATE)),
    ('text', STRING), ('mesh_resource', STRING), ('mesh_file', MESH_FILE),
    ('mesh_use_embedded_materials', BOOLEAN))
#: ``visualization_msgs/MarkerArray``: the plan's markers.
MARKER_ARRAY = table('visualization_msgs/MarkerArray', ('markers', SequenceOf(MARKER)))

#: The top-level types the nodes write or read as bytes (checked at node start).
TABLES = (PATH, MARKER_ARRAY)
