# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The CDR tables (:mod:`.tables`) checked against the installed ROS messages.

:func:`verify_tables` runs once per process, at node start. For each table it compares the
fields, their order and types with rosidl's (``MsgClass.get_fields_and_field_types()``,
recursively), then serializes a sample value tree both ways (:class:`~.cdr.CdrWriter` and
``rclpy.serialization.serialize_message``) and compares the bytes outside the padding
(which Fast CDR leaves uninitialised); last, :func:`~.paths.read_path` must read the
rclpy bytes of a sample Path back, and :func:`~.odometry.read_odometry` those of sample
Odometries. Any difference is a :class:`RuntimeError` naming the
type and the field, so a ROS update that changes a layout stops the node at start.
"""

from __future__ import annotations

import functools
import importlib
import itertools
from typing import Any, Iterator

from .cdr import CdrWriter, Kind, SequenceOf, String, Table
from .odometry import check_odometry_reader
from .tables import PATH, TABLES
from ..core.constants import NS_PER_S

__all__ = ['check_bytes', 'check_fields', 'check_table', 'message_class', 'sample_value',
           'to_message', 'verify_tables']

_STRINGS = 'abcdefgh'


def message_class(type_name: str) -> type:
    """The rclpy message class of ``'package/Type'``."""
    package, _, name = type_name.partition('/')
    try:
        return getattr(importlib.import_module(f'{package}.msg'), name)
    except (ImportError, AttributeError) as error:
        raise RuntimeError(f'{type_name}: no such message type installed ({error})') from None


def check_fields(table: Table) -> None:
    """Raise RuntimeError unless ``table`` lists rosidl's fields, in order.

    With its types (and so on for every table inside it).
    """
    rosidl = list(message_class(table.name).get_fields_and_field_types().items())
    ours = [(name, kind.name) for name, kind in table.fields]
    for i in range(max(len(ours), len(rosidl))):
        mine = ours[i] if i < len(ours) else None
        theirs = rosidl[i] if i < len(rosidl) else None
        if mine != theirs:
            field = (mine or theirs)[0]
            raise RuntimeError(
                f'{table.name}: field {field!r} (number {i + 1}) is '
                f'{_describe(theirs)} in the installed message but {_describe(mine)} in '
                'the CDR table: the message layout changed, update ros/tables.py')
    for _, kind in table.fields:
        inner = kind.element if isinstance(kind, SequenceOf) else kind
        if isinstance(inner, Table):
            check_fields(inner)


def _describe(field: tuple[str, str] | None) -> str:
    return 'absent' if field is None else f'{field[0]!r} of type {field[1]}'


def sample_value(kind: Kind, counter: Iterator[int] | None = None) -> Any:
    """A value tree of ``kind`` with a different value in every field.

    Strings of varying lengths and sequences of 1 to 3 elements (so that every alignment case
    occurs).
    """
    counter = itertools.count(1) if counter is None else counter
    if isinstance(kind, Table):
        return {name: sample_value(field, counter) for name, field in kind.fields}
    k = next(counter)
    if isinstance(kind, SequenceOf):
        return [sample_value(kind.element, counter) for _ in range(k % 3 + 1)]
    if isinstance(kind, String):
        return _STRINGS[:k % len(_STRINGS)]
    if kind.code in 'fd':
        return k + 0.5
    return {'?': k % 2 == 1, 'c': bytes([k % 256]), 'B': k % 256, 'i': -k}.get(kind.code, k)


def to_message(kind: Kind, value: Any) -> Any:
    """The rclpy message (or field value) of a value tree."""
    if isinstance(kind, Table):
        msg = message_class(kind.name)()
        for name, field in kind.fields:
            setattr(msg, name, to_message(field, value[name]))
        return msg
    if isinstance(kind, SequenceOf):
        return [to_message(kind.element, item) for item in value]
    return value


def check_bytes(table: Table) -> None:
    """Raise RuntimeError unless the table's bytes of a sample equal rclpy's.

    Field by field (padding aside), and rclpy reads them back as the same message.
    """
    from rclpy.serialization import deserialize_message, serialize_message

    value = sample_value(table)
    message = to_message(table, value)
    theirs = serialize_message(message)
    writer = CdrWriter(record=True)
    writer.write(table, value)
    ours = bytes(writer.buf)
    if theirs[:2] != ours[:2]:
        raise RuntimeError(f'{table.name}: rclpy serializes with encapsulation '
                           f'{theirs[:4].hex()}, the CDR table writes {ours[:4].hex()}')
    for path, start, end in writer.leaf_spans:
        if ours[start:end] != theirs[start:end]:
            raise RuntimeError(
                f'{table.name}: field {path} is at bytes {start}-{end} {theirs[start:end].hex()} '
                f'from rclpy, {ours[start:end].hex()} from the CDR table')
    if len(ours) != len(theirs):
        raise RuntimeError(f'{table.name}: rclpy serializes the sample in {len(theirs)} '
                           f'bytes, the CDR table in {len(ours)} (after field '
                           f'{writer.leaf_spans[-1][0]})')
    if deserialize_message(ours, message_class(table.name)) != message:
        raise RuntimeError(f'{table.name}: rclpy reads the bytes of the CDR table as '
                           'another message')


def check_table(table: Table) -> None:
    """:func:`check_fields` then :func:`check_bytes`."""
    check_fields(table)
    check_bytes(table)


def _check_path_reader() -> None:
    """read_path must read rclpy's bytes of a sample Path as the sample."""
    from rclpy.serialization import serialize_message

    from .paths import read_path

    value = sample_value(PATH)
    arrays = read_path(serialize_message(to_message(PATH, value)))
    poses = value['poses']
    expected = [(p['header']['stamp']['sec'] * NS_PER_S + p['header']['stamp']['nanosec'],
                 *p['pose']['position'].values(), *p['pose']['orientation'].values())
                for p in poses]
    got = [(int(t), *xyz, *q) for t, xyz, q in zip(
        arrays.times_ns, arrays.positions.tolist(), arrays.orientations.tolist())]
    if arrays.frame_id != value['header']['frame_id'] or got != expected:
        raise RuntimeError(f'{PATH.name}: read_path reads a sample as {got}, not {expected}')


@functools.cache
def verify_tables() -> None:
    """Check every table the nodes use, once per process (see the module note)."""
    for table in TABLES:
        check_table(table)
    _check_path_reader()
    check_odometry_reader()
