"""The graph's fixed-layout messages as CDR bytes, without building rosidl message objects.

The nodes publish tens of thousands of small stamped messages per flight. Building each
through the generated Python classes (``Header``, ``Time``, ``Vector3`` ... each ``__init__``
with its own import and field checks) and converting it to C costs more than the dynamics;
``rclpy.Publisher.publish`` also accepts the serialized bytes, which the RMW sends as they are.
This module lays those bytes out with one :func:`struct.pack` per message (little-endian
XCDR1 with encapsulation ``00 01 00 00``, as rmw_fastrtps writes them: padding bytes zero,
dynamic-length parts aligned from the start of the body, a sequence's elements aligned only
when it has any), and reads the stamp and the doubles back out of a raw subscription's bytes.
The layouts are checked byte for byte against what a typed publish puts on the wire in
``tests/test_cdr.py`` (every message type the graph publishes this way, frame names of every
length modulo 8, zero and non-zero sequence lengths).

Only the layouts used here: a ``std_msgs/Header`` followed by fixed doubles
(``Vector3Stamped``, ``QuaternionStamped``, ``MagneticField``), a ``JointState`` with fixed
names and sequence lengths, and a bare ``Header`` (the lock-step sync). No rclpy import.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

_ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR little endian, no options
_NS = 1_000_000_000
_STAMP = struct.Struct("<iI")
_U32 = struct.Struct("<I")


def _pad(pos: int, align: int) -> int:
    """Zero bytes needed after ``pos`` (offset in the body, after the encapsulation) for ``align``."""
    return (-pos) % align


def _string_fmt(text: str, pos: int) -> tuple[str, tuple, int]:
    """struct format, values and new body offset of a CDR string at body offset ``pos``."""
    raw = text.encode("utf-8") + b"\x00"
    pad = _pad(pos, 4)
    fmt = f"{pad}xI{len(raw)}s" if pad else f"I{len(raw)}s"
    return fmt, (len(raw), raw), pos + pad + 4 + len(raw)


class StampedLayout:
    """``Header`` (stamp, ``frame``) then ``n`` float64 at 8-byte alignment: Vector3Stamped (3),
    QuaternionStamped (4), MagneticField (3 field + 9 covariance)."""

    def __init__(self, frame: str, n: int) -> None:
        fmt, svals, pos = _string_fmt(frame, 8)
        pad = _pad(pos, 8) if n else 0
        self.n = n
        self._fixed = svals
        self._struct = struct.Struct(f"<4siI{fmt}{pad}x{n}d")

    def pack(self, t_ns: int, values: Sequence[float]) -> bytes:
        """Bytes of the message stamped ``t_ns`` (ns, >= 0) carrying ``values`` (n floats)."""
        return self._struct.pack(_ENCAPSULATION, t_ns // _NS, t_ns % _NS, *self._fixed, *values)


class JointStateLayout:
    """``sensor_msgs/JointState`` with fixed ``names``, ``n_position`` positions, ``n_velocity``
    velocities and no efforts."""

    def __init__(self, frame: str, names: Sequence[str], n_position: int, n_velocity: int) -> None:
        fmt, fixed, pos = _string_fmt(frame, 8)
        pad = _pad(pos, 4)
        fmt += f"{pad}xI" if pad else "I"
        fixed += (len(names),)
        pos += pad + 4
        for name in names:
            f, v, pos = _string_fmt(name, pos)
            fmt += f
            fixed += v
        self._split = []
        for n in (n_position, n_velocity):
            pad = _pad(pos, 4)
            fmt += f"{pad}xI" if pad else "I"
            pos += pad + 4
            if n:
                pad = _pad(pos, 8)
                fmt += f"{pad}x{n}d"
                pos += pad + 8 * n
            self._split.append(n)
        pad = _pad(pos, 4)
        fmt += f"{pad}xI" if pad else "I"  # effort: empty
        self._fixed = fixed
        self._struct = struct.Struct("<4siI" + fmt)

    def pack(self, t_ns: int, position: Sequence[float], velocity: Sequence[float]) -> bytes:
        np_, nv = self._split
        return self._struct.pack(_ENCAPSULATION, t_ns // _NS, t_ns % _NS, *self._fixed, np_, *position,
                                 nv, *velocity, 0)


class HeaderLayout:
    """A bare ``std_msgs/Header`` with a fixed ``frame`` (the lock-step sync messages)."""

    def __init__(self, frame: str) -> None:
        fmt, self._fixed, _ = _string_fmt(frame, 8)
        self._struct = struct.Struct(f"<4siI{fmt}")

    def pack(self, t_ns: int) -> bytes:
        return self._struct.pack(_ENCAPSULATION, t_ns // _NS, t_ns % _NS, *self._fixed)


def stamp_ns(data: bytes) -> int:
    """Stamp (ns) of a CDR message whose first field is a ``builtin_interfaces/Time``."""
    sec, nsec = _STAMP.unpack_from(data, 4)
    return sec * _NS + nsec


def _doubles_offset(data: bytes) -> int:
    """Byte offset of the first float64 after a leading Header (its frame_id length varies)."""
    (length,) = _U32.unpack_from(data, 12)
    pos = 12 + length  # body offset after the frame_id string
    return 4 + pos + _pad(pos, 8)


_UNPACK = {n: struct.Struct(f"<{n}d") for n in (3, 4)}


def unpack_stamped(data: bytes, n: int = 3) -> tuple[int, tuple[float, ...]]:
    """(stamp ns, first ``n`` doubles) of a Header-first message with doubles after it
    (Vector3Stamped: 3, QuaternionStamped: 4 (x, y, z, w), MagneticField: 3 = the field)."""
    return stamp_ns(data), _UNPACK[n].unpack_from(data, _doubles_offset(data))
