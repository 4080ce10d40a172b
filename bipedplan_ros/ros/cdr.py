# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Serialized ROS messages (XCDR1, little endian) written and read by field tables.

A message type is described once, as a :class:`Table` of its fields in rosidl's order
(:mod:`.tables`); everything here is driven by those tables:

- :class:`CdrWriter` serializes a value tree (nested mappings, missing fields default)
  exactly as ``rclpy.serialization.serialize_message`` lays it out, and can record where
  each field landed (the offsets that in-place updates and the start-up check use);
- :class:`Template` compiles a table with some fields fixed into literal bytes with holes,
  one per alignment phase, so that writing a message whose strings and sequences are mostly
  constant is a few appends and ``pack_into`` calls; the same compiled layout reads bytes.

Why hand-written CDR at all: the nodes publish bytes (``Publisher.publish`` takes them),
which skips rclpy's per-field Python -> C conversion of every pose and marker. The tables
are checked against the installed message definitions at node start
(:mod:`.table_check`), so a ROS update that changes a layout stops the node with the name
of the field instead of producing bytes a viewer misreads.

Alignment follows plain CDR: each primitive is aligned to its size, counted from the end
of the 4-byte encapsulation header; structures add no alignment of their own.
"""

from __future__ import annotations

from dataclasses import dataclass
import struct
from typing import Any, Iterable, Mapping, Union

import numpy as np

__all__ = ['BOOLEAN', 'CdrWriter', 'DOUBLE', 'ENCAPSULATION', 'FLOAT', 'HEAD', 'INT32', 'Kind',
           'MAX_ALIGN', 'OCTET', 'Primitive', 'STRING', 'SequenceOf', 'String', 'Table',
           'Template', 'UINT32', 'UINT8', 'default', 'leaves', 'packed_format', 'read_u32',
           'serialize', 'table']

#: Encapsulation header of XCDR1 (plain CDR) little endian; alignment counts from its end.
ENCAPSULATION = b'\x00\x01\x00\x00'
HEAD = len(ENCAPSULATION)
#: The largest alignment of a primitive: a compiled stretch of fields depends on the
#: position of its start modulo this.
MAX_ALIGN = 8
_U32 = struct.Struct('<I')


@dataclass(frozen=True)
class Primitive:
    """A fixed-size field type: its rosidl name and its ``struct`` code."""

    name: str
    code: str

    @property
    def size(self) -> int:
        """Size and alignment [bytes]."""
        return struct.calcsize('<' + self.code)

    @property
    def dtype(self) -> np.dtype:
        """The little-endian numpy type of the field."""
        return np.dtype('<' + self.code)


@dataclass(frozen=True)
class String:
    """An unbounded string: uint32 length (with the NUL), UTF-8 bytes, NUL."""

    name: str = 'string'


@dataclass(frozen=True)
class SequenceOf:
    """An unbounded sequence: uint32 count, then the elements."""

    element: Kind

    @property
    def name(self) -> str:
        """rosidl's name of the type, e.g. ``sequence<geometry_msgs/Point>``."""
        return f'sequence<{self.element.name}>'


@dataclass(frozen=True)
class Table:
    """The fields of a message type in rosidl's order: ``(name, kind)`` pairs."""

    name: str                                 # rosidl type, e.g. 'nav_msgs/Path'
    fields: tuple[tuple[str, Kind], ...]


Kind = Union[Primitive, String, SequenceOf, Table]

INT32 = Primitive('int32', 'i')
UINT32 = Primitive('uint32', 'I')
FLOAT = Primitive('float', 'f')
DOUBLE = Primitive('double', 'd')
BOOLEAN = Primitive('boolean', '?')
UINT8 = Primitive('uint8', 'B')
OCTET = Primitive('octet', 'c')
STRING = String()


def table(name: str, *fields: tuple[str, Kind]) -> Table:
    """A :class:`Table` from its rosidl name and its fields."""
    return Table(name, tuple(fields))


def default(kind: Kind) -> Any:
    """The value rosidl gives a field of ``kind`` by default; None for a table's defaults."""
    if isinstance(kind, Primitive):
        return {'?': False, 'c': b'\x00'}.get(kind.code, 0)
    if isinstance(kind, String):
        return ''
    if isinstance(kind, SequenceOf):
        return ()
    return None


def leaves(kind: Table, prefix: str = '') -> list[tuple[str, Kind]]:
    """The fields of ``kind`` that are not tables, with dotted paths, in wire order."""
    out: list[tuple[str, Kind]] = []
    for name, field in kind.fields:
        if isinstance(field, Table):
            out += leaves(field, f'{prefix}{name}.')
        else:
            out.append((f'{prefix}{name}', field))
    return out


def packed_format(kind: Table) -> str:
    """The ``struct`` format of a table of primitives that has no inner padding."""
    fmt, offset = '<', 0
    for path, field in leaves(kind):
        if not isinstance(field, Primitive) or offset % field.size:
            raise TypeError(f'{kind.name}.{path} is not a packed primitive')
        fmt += field.code
        offset += field.size
    return fmt


class CdrWriter:
    """Appends XCDR1 little-endian fields to :attr:`buf`.

    Args:
        phase: Start as if ``phase`` bytes of data were already written (their bytes are
            in :attr:`buf` too): compiles a stretch of fields for that alignment.
        record: Keep :attr:`spans` (every field's ``(start, end)`` by dotted path, elements
            as ``poses[3]``) and :attr:`leaf_spans` (the primitives, strings and sequence
            counts: all bytes that are not padding).
    """

    def __init__(self, phase: int = 0, record: bool = False) -> None:
        self.buf = bytearray(ENCAPSULATION) + bytes(phase)
        self.spans: dict[str, tuple[int, int]] | None = {} if record else None
        self.leaf_spans: list[tuple[str, int, int]] | None = [] if record else None

    def align(self, size: int) -> None:
        """Pad to a multiple of ``size`` bytes from the data start."""
        self.buf += bytes(-(len(self.buf) - HEAD) % size)

    def primitive(self, kind: Primitive, value: Any) -> int:
        """Append one primitive; return its offset."""
        self.align(kind.size)
        offset = len(self.buf)
        self.buf += struct.pack('<' + kind.code, value)
        return offset

    def string(self, text: str) -> int:
        """Append a string; return the offset of its length."""
        data = text.encode() + b'\x00'
        offset = self.primitive(UINT32, len(data))
        self.buf += data
        return offset

    def write(self, kind: Kind, value: Any, path: str = '') -> int:
        """Append ``value`` as ``kind``; return where its first byte went.

        A table's value is a mapping, or None: missing fields take their defaults.
        """
        if isinstance(kind, Table):
            start = None
            for name, field in kind.fields:
                item = default(field) if value is None else value.get(name, default(field))
                at = self.write(field, item, f'{path}.{name}' if path else name)
                start = at if start is None else start
            start = len(self.buf) if start is None else start
        else:
            if isinstance(kind, Primitive):
                start = self.primitive(kind, value)
            elif isinstance(kind, String):
                start = self.string(value)
            else:
                start = self.primitive(UINT32, len(value))
            if self.leaf_spans is not None:
                end = start + 4 if isinstance(kind, SequenceOf) else len(self.buf)
                self.leaf_spans.append((path, start, end))
            if isinstance(kind, SequenceOf):
                for i, item in enumerate(value):
                    self.write(kind.element, item, f'{path}[{i}]')
        if self.spans is not None:
            self.spans[path] = (start, len(self.buf))
        return start


def serialize(kind: Table, value: Mapping[str, Any] | None) -> bytes:
    """The serialized message of a value tree (see :meth:`CdrWriter.write`)."""
    writer = CdrWriter()
    writer.write(kind, value)
    return bytes(writer.buf)


def read_u32(data: bytes, offset: int) -> tuple[int, int]:
    """The aligned uint32 at ``offset`` (a length or count) and the offset after it."""
    offset += -(offset - HEAD) % 4
    return _U32.unpack_from(data, offset)[0], offset + 4


def _selected(path: str, names: Iterable[str]) -> bool:
    return any(path == name or path.startswith(name + '.') for name in names)


class Template:
    """A table with some fields fixed, compiled for fast repeated writes (and reads).

    ``slots`` name the fields given at each :meth:`write` (a table field stands for all
    its leaves, in wire order; :attr:`paths` lists them); every other field is fixed to
    ``constants[path]`` or its default. Primitive slots are holes in literal bytes; a
    string slot takes a ``str``, a sequence slot an ``(N, k)`` array (its elements must be
    ``k`` primitives of one type, like ``geometry_msgs/Point``) or None for empty.

    :meth:`read` walks serialized bytes through the same compiled layout; a template that
    reads must have every string and sequence as a slot.
    """

    def __init__(self, kind: Table, slots: Iterable[str],
                 constants: Mapping[str, Any] | None = None) -> None:
        slots, constants = tuple(slots), dict(constants or {})
        all_leaves = leaves(kind)
        for name in slots + tuple(constants):
            if not any(_selected(path, (name,)) for path, _ in all_leaves):
                raise KeyError(f'{kind.name} has no field {name!r}')
        self.kind = kind
        self.paths: list[str] = []
        self._parts: list[_Stretch | _Dynamic] = []
        self._readable = True
        items: list[tuple[Primitive | String | SequenceOf, int | None, Any]] = []
        for path, field in all_leaves:
            if not _selected(path, slots):
                items.append((field, None, constants.get(path, default(field))))
                self._readable = self._readable and isinstance(field, Primitive)
            elif isinstance(field, Primitive):
                items.append((field, len(self.paths), None))
                self.paths.append(path)
            else:
                if items:
                    self._parts.append(_Stretch(items))
                items = []
                self._parts.append(_Dynamic(field, len(self.paths), f'{kind.name}.{path}'))
                self.paths.append(path)
        if items:
            self._parts.append(_Stretch(items))

    def write(self, buf: bytearray, values: tuple) -> None:
        """Append the message with the slots' ``values`` (in :attr:`paths` order)."""
        for part in self._parts:
            part.write(buf, values)

    def write_rows(self, buf: bytearray, columns: tuple, count: int) -> None:
        """Append ``count`` messages, slot ``j`` of message ``i`` being ``columns[j][i]``.

        A column is an (count,) array or one value for every message. The bytes are those of
        :meth:`write` message after message. When every slot is a primitive and, after the
        first message, each starts at the same alignment phase (its length a multiple of
        MAX_ALIGN), the rest are written as one numpy record array: ~0.05 us a message against
        ~1 us.
        """
        columns = tuple(columns)

        def row(i: int) -> tuple:
            return tuple(c[i] if isinstance(c, np.ndarray) else c for c in columns)

        if count <= 0:
            return
        self.write(buf, row(0))
        parts = self._parts
        if count == 1:
            return
        layout = parts[0].records((len(buf) - HEAD) % MAX_ALIGN) if (
            len(parts) == 1 and isinstance(parts[0], _Stretch)) else None
        if layout is None:
            for i in range(1, count):
                self.write(buf, row(i))
            return
        literal, dtype = layout
        block = bytearray(literal * (count - 1))
        records = np.frombuffer(block, dtype)
        for j, column in enumerate(columns):
            records[f's{j}'] = column[1:] if isinstance(column, np.ndarray) else column
        buf += block

    def read(self, data: bytes, offset: int) -> tuple[list, list[int], int]:
        """The slots' values of the message at ``offset``, where they are, and its end.

        The offsets are those of the strings and sequences (their length) and of the first
        slot of each run of adjacent primitive slots (0 for the others).
        """
        if not self._readable:
            raise TypeError(f'a template of {self.kind.name} with fixed strings or '
                            'sequences cannot read')
        values: list = [None] * len(self.paths)
        offsets = [0] * len(self.paths)
        for part in self._parts:
            offset = part.read(data, offset, values, offsets)
        return values, offsets, offset


class _Stretch:
    """Consecutive fixed-size fields (constants and primitive holes) between dynamic slots.

    Compiled per alignment phase into ``(literal, holes)``: ``holes`` are ``(offset,
    Struct, first slot, stop slot)``, offsets relative to the stretch start (adjacent
    holes share one ``Struct``, padding as ``x``).
    """

    def __init__(self, items: list) -> None:
        self._items = items
        self._compiled: dict[int, tuple] = {}

    def _compile(self, phase: int) -> tuple:
        writer = CdrWriter(phase)
        base = HEAD + phase
        groups: list[list] = []     # [offset, format, first slot, stop slot, end]
        after_hole = False
        for kind, slot, value in self._items:
            if slot is None:
                writer.write(kind, value)
                after_hole = False
                continue
            offset = writer.primitive(kind, default(kind)) - base
            if after_hole:
                group = groups[-1]
                group[1] += 'x' * (offset - group[4]) + kind.code
                group[3] = slot + 1
            else:
                groups.append([offset, '<' + kind.code, slot, slot + 1, 0])
            groups[-1][4] = offset + kind.size
            after_hole = True
        holes = tuple((o, struct.Struct(f), first, stop) for o, f, first, stop, _ in groups)
        compiled = (bytes(writer.buf[base:]), holes)
        self._compiled[phase] = compiled
        return compiled

    def records(self, phase: int) -> tuple[bytes, np.dtype] | None:
        """``(literal, dtype)``: the stretch at ``phase`` as a numpy record (field ``s<slot>``).

        None unless the next one starts at the same phase (its length a multiple of MAX_ALIGN).
        """
        literal, holes = self._compiled.get(phase) or self._compile(phase)
        if len(literal) % MAX_ALIGN:
            return None
        names, formats, offsets = [], [], []
        for offset, packer, first, _ in holes:
            slot = first
            for code in packer.format[1:]:
                if code != 'x':
                    names.append(f's{slot}')
                    formats.append(np.dtype('<' + code))
                    offsets.append(offset)
                    slot += 1
                offset += struct.calcsize('<' + code)
        return literal, np.dtype({'names': names, 'formats': formats, 'offsets': offsets,
                                  'itemsize': len(literal)})

    def write(self, buf: bytearray, values: tuple) -> None:
        phase = (len(buf) - HEAD) % MAX_ALIGN
        literal, holes = self._compiled.get(phase) or self._compile(phase)
        base = len(buf)
        buf += literal
        for offset, packer, first, stop in holes:
            packer.pack_into(buf, base + offset, *values[first:stop])

    def read(self, data: bytes, offset: int, values: list, offsets: list) -> int:
        phase = (offset - HEAD) % MAX_ALIGN
        literal, holes = self._compiled.get(phase) or self._compile(phase)
        for at, packer, first, stop in holes:
            values[first:stop] = packer.unpack_from(data, offset + at)
            offsets[first] = offset + at
        return offset + len(literal)


class _Dynamic:
    """A string or sequence slot; a sequence's elements are read and written as an array."""

    def __init__(self, kind: String | SequenceOf, slot: int, where: str) -> None:
        self.kind, self.slot = kind, slot
        self._string = isinstance(kind, String)
        if not self._string:
            element = kind.element
            fields = [element] if isinstance(element, Primitive) else [
                field for _, field in leaves(element)]
            if not isinstance(element, (Primitive, Table)) or any(f != fields[0]
                                                                  for f in fields):
                raise TypeError(f'{where}: a sequence of {element.name} cannot be a slot '
                                '(its elements are not primitives of one type)')
            self._dtype, self._width = fields[0].dtype, len(fields)

    def write(self, buf: bytearray, values: tuple) -> None:
        value = values[self.slot]
        buf += bytes(-(len(buf) - HEAD) % 4)
        if self._string:
            data = value.encode() + b'\x00'
            buf += _U32.pack(len(data))
            buf += data
            return
        count = 0 if value is None else len(value)
        buf += _U32.pack(count)
        if count:
            buf += bytes(-(len(buf) - HEAD) % self._dtype.itemsize)
            buf += np.ascontiguousarray(value, dtype=self._dtype).tobytes()

    def read(self, data: bytes, offset: int, values: list, offsets: list) -> int:
        offsets[self.slot] = offset + -(offset - HEAD) % 4
        count, offset = read_u32(data, offset)
        if self._string:
            values[self.slot] = data[offset:offset + count - 1].decode()
            return offset + count
        if count:
            offset += -(offset - HEAD) % self._dtype.itemsize
        array = np.frombuffer(data, self._dtype, count * self._width, offset)
        values[self.slot] = array.reshape(count, self._width)
        return offset + array.nbytes
