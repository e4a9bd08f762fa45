"""The exact CDR bytes of a message, for recordings that other readers check strictly.

``rclpy.serialization.serialize_message`` returns rmw_fastrtps' *estimated* size, not the bytes
it wrote: after an empty sequence of 8-byte numbers (``float64[] weights = []``) the estimate
counts an alignment that is never written, so the buffer ends in 4 stray bytes. ROS readers
ignore them; rosbags refuses the message ("CDR message size mismatch"). :func:`exact` cuts them
off, and only when the shorter bytes deserialise to the same message, so a size computed wrongly
keeps rmw's bytes instead of losing data.

>>> from std_msgs.msg import String
>>> from rclpy.serialization import serialize_message
>>> data = serialize_message(String(data="hi"))
>>> cdr_size(String(data="hi")) == len(data) == len(exact(String(data="hi"), data))
True
"""

from __future__ import annotations

from typing import Any

#: bytes of each primitive (XCDR1, which rmw_fastrtps writes for ROS 2 messages)
_SIZES = {"boolean": 1, "octet": 1, "char": 1, "uint8": 1, "int8": 1, "int16": 2, "uint16": 2,
          "int32": 4, "uint32": 4, "float": 4, "int64": 8, "uint64": 8, "double": 8}
_HEADER = 4  # the encapsulation header; alignment counts from after it


def _align(pos: int, n: int) -> int:
    return pos + (-pos) % n


def _field(pos: int, kind: Any, value: Any) -> int:
    """The position after ``value`` of rosidl type ``kind`` (a message's ``SLOT_TYPES`` entry, a
    ``rosidl_parser.definition`` object, told apart by its class name) written at ``pos``."""
    what = type(kind).__name__
    if what == "BasicType":
        n = _SIZES[kind.typename]  # KeyError (long double) -> no exact size
        return _align(pos, n) + n
    if what in ("UnboundedString", "BoundedString"):
        return _align(pos, 4) + 4 + len(value.encode("utf-8")) + 1
    if what == "NamespacedType":
        return _message(pos, value)
    if what in ("Array", "BoundedSequence", "UnboundedSequence"):
        items = len(value)
        if what != "Array":
            pos = _align(pos, 4) + 4  # the element count; nothing is aligned for no elements
        if items and type(kind.value_type).__name__ == "BasicType":
            n = _SIZES[kind.value_type.typename]
            return _align(pos, n) + n * items
        for item in value:
            pos = _field(pos, kind.value_type, item)
        return pos
    raise NotImplementedError(what)  # wstrings: no exact size, rmw's bytes are kept


def _message(pos: int, msg: Any) -> int:
    for name, kind in zip(msg.__slots__, msg.SLOT_TYPES):
        pos = _field(pos, kind, getattr(msg, name))
    return pos


def cdr_size(msg: Any) -> int:
    """The number of bytes rmw writes for ``msg`` (encapsulation header included)."""
    return _HEADER + _message(0, msg)


def exact(msg: Any, data: bytes) -> bytes:
    """``data`` (``serialize_message(msg)``) without the bytes past the end of the message."""
    try:
        size = cdr_size(msg)
    except (KeyError, NotImplementedError):
        return data
    if size >= len(data):
        return data
    from rclpy.serialization import deserialize_message

    try:
        same = deserialize_message(data[:size], type(msg)) == msg
    except Exception:  # noqa: BLE001 - a size computed wrongly: keep rmw's bytes, never lose the message
        same = False
    return data[:size] if same else data


__all__ = ["cdr_size", "exact"]
