# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The CDR field tables: checked against rosidl and rclpy, and the templates built on them."""

from __future__ import annotations

import dataclasses
import importlib
import sys

import numpy as np
import pytest
import rclpy
from rclpy.serialization import deserialize_message

from bipedplan_ros.ros import cdr, table_check, tables
from bipedplan_ros.ros.cdr import CdrWriter, ENCAPSULATION, Primitive, Table, Template


def _replace_field(table: Table, name: str, kind: object) -> Table:
    """``table`` with field ``name`` of another kind."""
    return dataclasses.replace(table, fields=tuple(
        (field, kind if field == name else old) for field, old in table.fields))


def test_the_installed_messages_match_every_table() -> None:
    """verify_tables passes with the installed ROS messages (and runs once per process)."""
    table_check.verify_tables()
    table_check.verify_tables()
    assert table_check.verify_tables.cache_info().hits >= 1


@pytest.mark.parametrize('wrong, type_name, field', [
    (_replace_field(tables.POINT, 'z', cdr.FLOAT), 'geometry_msgs/Point', 'z'),
    (dataclasses.replace(tables.POINT, fields=tables.POINT.fields[:2]),
     'geometry_msgs/Point', 'z'),
    (dataclasses.replace(tables.POINT, fields=tables.POINT.fields + (('w', cdr.DOUBLE),)),
     'geometry_msgs/Point', 'w'),
    (dataclasses.replace(tables.TIME, fields=tables.TIME.fields[::-1]),
     'builtin_interfaces/Time', 'nanosec'),
    (_replace_field(tables.PATH, 'poses', cdr.SequenceOf(tables.POSE)), 'nav_msgs/Path',
     'poses'),
    (_replace_field(tables.MARKER, 'color', _replace_field(tables.COLOR_RGBA, 'a', cdr.DOUBLE)),
     'std_msgs/ColorRGBA', 'a'),
])
def test_a_table_that_differs_from_rosidl_is_refused_naming_type_and_field(
        wrong, type_name, field) -> None:
    """A wrong type, a missing, extra or reordered field, anywhere inside a table.

    Is a RuntimeError naming the message type and the field.
    """
    with pytest.raises(RuntimeError, match=f"{type_name}: field '{field}'"):
        table_check.check_table(wrong)


def test_a_table_whose_bytes_differ_from_rclpy_is_refused_naming_the_field() -> None:
    """A table that encodes a field otherwise than rosidl fails, naming the field.

    The table has rosidl's names and types, but a double written as 4 bytes: the serialize_message
    comparison fails, naming it.
    """
    wrong_double = Primitive('double', 'f')
    point = _replace_field(tables.POINT, 'y', wrong_double)
    pose = _replace_field(tables.POSE, 'position', point)
    path = _replace_field(tables.PATH, 'poses', cdr.SequenceOf(
        _replace_field(tables.POSE_STAMPED, 'pose', pose)))
    table_check.check_fields(path)        # names and types agree with rosidl
    with pytest.raises(RuntimeError, match=r'nav_msgs/Path: field poses\[0\]\.pose\.position\.y'):
        table_check.check_table(path)


def test_a_node_with_a_wrong_table_does_not_start(monkeypatch) -> None:
    """planner_node checks the tables before anything else.

    A layout change is a RuntimeError at construction, not bad bytes later.
    """
    from bipedplan_ros.ros import planner_node

    wrong = _replace_field(tables.MARKER, 'id', cdr.UINT32)
    monkeypatch.setattr(planner_node, 'verify_tables',
                        lambda: table_check.check_table(tables.table(
                            'visualization_msgs/MarkerArray', ('markers', cdr.SequenceOf(wrong)))))
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(RuntimeError, match="visualization_msgs/Marker: field 'id'"):
            planner_node.PlannerNode(context=context)
    finally:
        rclpy.shutdown(context=context)


def _template_values(template: Template, value: dict) -> tuple:
    """The slot values of ``template`` taken from the value tree ``value``."""
    out = []
    for path in template.paths:
        item = value
        for part in path.split('.'):
            item = item[part]
        if isinstance(item, list):          # a sequence of Points: an (N, 3) array
            item = np.array([list(point.values()) for point in item], dtype=float)
        out.append(item)
    return tuple(out)


def _constants(template_slots: tuple, value: dict) -> dict:
    """The leaves of ``value`` outside the slots, by dotted path."""
    out = {}
    for path, _ in cdr.leaves(tables.MARKER):
        if not any(path == s or path.startswith(s + '.') for s in template_slots):
            item = value
            for part in path.split('.'):
                item = item[part]
            out[path] = item
    return out


@pytest.mark.parametrize('phase', range(8))
def test_a_template_writes_what_the_table_writer_writes_and_reads_it_back(phase) -> None:
    """A Marker template gives the bytes of CdrWriter at every alignment phase.

    With fixed-size holes, a points array and a text, for the same sample; it reads its slots back.
    """
    slots = ('header.stamp', 'id', 'type', 'pose', 'color', 'points', 'text')
    value = table_check.sample_value(tables.MARKER)
    template = Template(tables.MARKER, slots, _constants(slots, value))
    values = _template_values(template, value)
    buf = bytearray(ENCAPSULATION) + bytes(phase)
    template.write(buf, values)
    writer = CdrWriter(phase)
    writer.write(tables.MARKER, value)
    assert bytes(buf) == bytes(writer.buf)

    everything = Template(tables.POSE_STAMPED, ('header', 'pose'))
    pose = table_check.sample_value(tables.POSE_STAMPED)
    writer = CdrWriter(phase)
    writer.write(tables.POSE_STAMPED, pose)
    got, offsets, end = everything.read(bytes(writer.buf), cdr.HEAD + phase)
    assert got == list(_template_values(everything, pose)) and end == len(writer.buf)


def test_rclpy_reads_a_template_marker_array() -> None:
    """A MarkerArray of two template markers deserializes to the sample's values."""
    slots = ('id', 'pose', 'points', 'text')
    value = table_check.sample_value(tables.MARKER)
    template = Template(tables.MARKER, slots, _constants(slots, value))
    buf = bytearray(ENCAPSULATION) + (2).to_bytes(4, 'little')
    template.write(buf, _template_values(template, value))
    template.write(buf, _template_values(template, value))
    array = deserialize_message(bytes(buf), table_check.message_class(tables.MARKER_ARRAY.name))
    expected = table_check.to_message(tables.MARKER, value)
    assert array.markers == [expected, expected]


def test_templates_refuse_unknown_fields_and_mixed_sequences() -> None:
    """A slot or constant that is not a field is a KeyError.

    A sequence slot whose elements are not one primitive type (PoseStamped) is a TypeError; a
    template with a fixed string cannot read.
    """
    with pytest.raises(KeyError, match="no field 'colour'"):
        Template(tables.MARKER, ('colour',))
    with pytest.raises(KeyError, match="no field 'header.frame'"):
        Template(tables.MARKER, (), {'header.frame': 'w'})
    with pytest.raises(TypeError, match='nav_msgs/Path.poses'):
        Template(tables.PATH, ('poses',))
    with pytest.raises(TypeError, match='cannot read'):
        Template(tables.HEADER, ('stamp',)).read(bytes(16), cdr.HEAD)


def test_the_0_1_module_path_gives_the_public_names_of_the_split_modules() -> None:
    """``bipedplan_ros.conversions`` still imports, with a DeprecationWarning.

    As one module holding the public names of checks, cdr, paths, markers and diagnostics.
    """
    from bipedplan_ros.ros import checks, diagnostics, markers, paths

    sys.modules.pop('bipedplan_ros.conversions', None)
    with pytest.warns(DeprecationWarning, match='bipedplan_ros.ros.checks, '):
        old = importlib.import_module('bipedplan_ros.conversions')
    for module in (checks, cdr, paths, markers, diagnostics):
        for name in module.__all__:
            assert getattr(old, name) is getattr(module, name), name
    assert old.read_path is paths.read_path and old.MarkerBuilder is markers.MarkerBuilder


@pytest.mark.parametrize('phase', range(8))
@pytest.mark.parametrize('count', [0, 1, 2, 3, 9, 120])
def test_template_write_rows_is_write_message_after_message(phase, count) -> None:
    """write_rows gives the bytes of write called once per message, columns or scalars.

    For the footprints' all-primitive template (one record array after the first message) and
    for one with a text slot (message by message), after any alignment phase.
    """
    rng = np.random.default_rng(count + 10 * phase)
    fixed = ('header.stamp', 'id', 'type', 'action', 'pose', 'scale', 'color')
    for slots, constants in ((fixed, {'header.frame_id': 'world', 'ns': 'footsteps'}),
                             (fixed + ('text',), {'header.frame_id': 'odom', 'ns': 'n'})):
        template = Template(tables.MARKER, slots, constants)
        columns = [int(rng.integers(0, 2**31)), int(rng.integers(0, 2**32)),
                   np.arange(count), 1, 0]
        columns += [rng.normal(size=count) if k % 3 else float(k) for k in range(10)]
        columns += [rng.uniform(size=count) for _ in range(4)]
        if 'text' in slots:
            columns.append('label')
        rows = bytearray(ENCAPSULATION) + bytes(phase)
        template.write_rows(rows, tuple(columns), count)
        one_by_one = bytearray(ENCAPSULATION) + bytes(phase)
        for i in range(count):
            template.write(one_by_one, tuple(c[i] if isinstance(c, np.ndarray) else c
                                             for c in columns))
        assert bytes(rows) == bytes(one_by_one), slots
