"""The project's hand-written CDR, where it beats the libraries on a hot path (no rclpy, no ROS).

One module for the ROS nodes (publish and receive), the visualization (MarkerArray) and the
analysis (a bag's topics into arrays). Everything else goes through the libraries:
``rclpy.serialization`` in the shell and ``mcap_ros2``'s decoder for any message the fixed
layouts below do not cover. Kept because ``python benchmarks/bench_codec.py --bag <an
oedipus-mission aft_tether bag>`` (both ways in one process, interleaved) measured, on the
shared 2-core machine:

=============================================  ==============================  =======
per message (best of 7; load average 2.4)      library                         hand
=============================================  ==============================  =======
encode Vector3Stamped                          rclpy: 15.7 us (reused 7.4 us)  0.50 us
encode JointState, 12 boom modes               18.9 us (reused 9.5 us)         1.13 us
encode JointTrajectory, 11 points x 4          95 us (reused 40 us)            4.4 us
encode Header (the lock-step sync)             8.1 us (reused 5.0 us)          0.44 us
publish Vector3Stamped (encode included)       publish(typed) 17.7 us          9.6 us
decode Vector3Stamped (stamp and vector)       deserialize_message 16.7 us     0.66 us
decode JointState, 12 boom modes               19.3 us                         5.5 us
decode JointTrajectory, 11 points x 4          120 us                          28.5 us
MarkerArray, aft payload (10 markers, 58 pts)  rclpy 646 us, mcap_ros2 776 us  71 us
aft_tether mission bag into arrays (679 s,     mcap_ros2 7.7 s, rosbags 1.9 s  0.51 s
116 841 messages): read + decode               (reading alone: 0.46 s)
the same, decode only (bytes in memory)        7.2 s / 1.5 s                   0.051 s
=============================================  ==============================  =======

(QuaternionStamped, MagneticField, the energy JointState: 7-31x on encode, 25x on decode.)

Bytes: XCDR1 little endian, encapsulation ``00 01 00 00``, as rmw_fastrtps writes them: each
field aligned to its own size counted from after the 4-byte encapsulation, padding bytes zero,
strings uint32 length (with the NUL) + bytes + NUL, sequences uint32 count + elements (aligned
only when there are any). ``tests/ros/test_cdr.py`` and ``tests/graph/test_coupled_graph.py`` hold every
layout byte for byte to what a typed rclpy publish puts on the wire; ``tests/viz/test_viz.py`` the
MarkerArray to rclpy's values; ``tests/analysis/test_analysis.py`` the topic decoder to the generic one.

* Encode (the nodes): :class:`StampedLayout` (a Header, then n float64: Vector3Stamped,
  QuaternionStamped, MagneticField), :class:`HeaderLayout`, :class:`JointStateLayout` /
  :class:`JointStateEffortLayout` (fixed names and sequence lengths), :class:`TrajectoryLayout`;
  :func:`encode_marker_array` (``visualization_msgs/MarkerArray`` of :class:`~oedipus_ros.viz.
  markers.MarkerSpec`). One :func:`struct.pack` per message (``Publisher.publish`` sends bytes
  as they are).
* Decode received bytes (the nodes' raw subscriptions): :func:`stamp_ns`, :func:`unpack_stamped`,
  :func:`unpack_joint_state`, :func:`unpack_trajectory`.
* Decode a topic (the analysis): :func:`decode_fixed` reads every message of a topic in one
  ``numpy.frombuffer`` when they share one layout (CDR has no field tags: with equal lengths and
  equal variable parts -- string and sequence lengths, string bytes -- the offsets found from the
  schema (:func:`parse_msgdefs`) and the first message hold for all); else :class:`LayoutMismatch`.
"""

from __future__ import annotations

import re
import struct
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import chain
from typing import Any

import numpy as np

_ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR little endian, no options
_NS = 1_000_000_000
_STAMP = struct.Struct("<iI")
_U32 = struct.Struct("<I")


def _pad(pos: int, align: int) -> int:
    """Zero bytes needed after ``pos`` (offset in the body, after the encapsulation) for ``align``."""
    return (-pos) % align


def _align(off: int, a: int) -> int:
    """Absolute offset ``off`` aligned to ``a`` in the body (the body starts at byte 4)."""
    return off + _pad(off - 4, a)


# =========================================================================== fixed layouts: encode


def _string_fmt(text: str, pos: int) -> tuple[str, tuple, int]:
    """struct format, values and new body offset of a CDR string at body offset ``pos``."""
    raw = text.encode("utf-8") + b"\x00"
    pad = _pad(pos, 4)
    fmt = f"{pad}xI{len(raw)}s" if pad else f"I{len(raw)}s"
    return fmt, (len(raw), raw), pos + pad + 4 + len(raw)


def _frame_and_names_fmt(frame: str, names: Sequence[str]) -> tuple[str, tuple, int]:
    """struct format, values and body offset after a Header's frame_id (``frame``, after the stamp)
    and a string sequence (``names``): the head of JointState and JointTrajectory."""
    fmt, fixed, pos = _string_fmt(frame, 8)
    pad = _pad(pos, 4)
    fmt += f"{pad}xI" if pad else "I"
    fixed += (len(names),)
    pos += pad + 4
    for name in names:
        f, v, pos = _string_fmt(name, pos)
        fmt += f
        fixed += v
    return fmt, fixed, pos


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


class HeaderLayout:
    """A bare ``std_msgs/Header`` with a fixed ``frame`` (the lock-step sync messages)."""

    def __init__(self, frame: str) -> None:
        fmt, self._fixed, _ = _string_fmt(frame, 8)
        self._struct = struct.Struct(f"<4siI{fmt}")

    def pack(self, t_ns: int) -> bytes:
        return self._struct.pack(_ENCAPSULATION, t_ns // _NS, t_ns % _NS, *self._fixed)


class JointStateEffortLayout:
    """``sensor_msgs/JointState`` with fixed ``names`` and ``n_position`` positions, ``n_velocity``
    velocities and ``n_effort`` efforts (the coupled tether node's spool and energy topics)."""

    def __init__(self, frame: str, names: Sequence[str], n_position: int, n_velocity: int, n_effort: int) -> None:
        fmt, fixed, pos = _frame_and_names_fmt(frame, names)
        self._parts = []
        for n in (n_position, n_velocity, n_effort):
            pad = _pad(pos, 4)
            fmt += f"{pad}xI" if pad else "I"
            pos += pad + 4
            if n:
                pad = _pad(pos, 8)
                fmt += f"{pad}x{n}d"
                pos += pad + 8 * n
            self._parts.append(n)
        self._fixed = fixed
        self._struct = struct.Struct("<4siI" + fmt)

    def pack(self, t_ns: int, position: Sequence[float], velocity: Sequence[float], effort: Sequence[float]) -> bytes:
        n_p, n_v, n_e = self._parts
        return self._struct.pack(_ENCAPSULATION, t_ns // _NS, t_ns % _NS, *self._fixed, n_p, *position,
                                 n_v, *velocity, n_e, *effort)


class JointStateLayout(JointStateEffortLayout):
    """``sensor_msgs/JointState`` with fixed ``names``, ``n_position`` positions, ``n_velocity``
    velocities and no efforts (the payload's boom modes)."""

    def __init__(self, frame: str, names: Sequence[str], n_position: int, n_velocity: int) -> None:
        super().__init__(frame, names, n_position, n_velocity, 0)

    def pack(self, t_ns: int, position: Sequence[float], velocity: Sequence[float]) -> bytes:  # type: ignore[override]
        n_p, n_v, _ = self._parts
        return self._struct.pack(_ENCAPSULATION, t_ns // _NS, t_ns % _NS, *self._fixed, n_p, *position,
                                 n_v, *velocity, 0)


class TrajectoryLayout:
    """``trajectory_msgs/JointTrajectory`` with a fixed ``frame`` and ``joint_names``: K points, each
    with len(joint_names) positions, no velocities/accelerations/efforts, and its time_from_start
    (the coupled tether node's force profiles). One struct per point count K (cached)."""

    def __init__(self, frame: str, joint_names: Sequence[str]) -> None:
        fmt, fixed, pos = _frame_and_names_fmt(frame, joint_names)
        self.n = len(joint_names)
        self._head_fmt, self._fixed, self._head_pos = fmt, fixed, pos
        self._structs: dict[int, struct.Struct] = {}

    def _struct_for(self, k: int) -> struct.Struct:
        s = self._structs.get(k)
        if s is None:
            fmt, pos = self._head_fmt, self._head_pos
            pad = _pad(pos, 4)
            fmt += f"{pad}xI" if pad else "I"
            pos += pad + 4
            n = self.n
            for _ in range(k):
                pad = _pad(pos, 4)
                fmt += f"{pad}xI" if pad else "I"  # positions count
                pos += pad + 4
                if n:
                    pad = _pad(pos, 8)
                    fmt += f"{pad}x{n}d"
                    pos += pad + 8 * n
                pad = _pad(pos, 4)
                fmt += f"{pad}x3IiI" if pad else "3IiI"  # velocities, accelerations, effort: empty; Duration
                pos += pad + 20
            s = self._structs[k] = struct.Struct("<4siI" + fmt)
        return s

    def pack(self, t_ns: int, rel_ns: Sequence[int], positions: Sequence[Sequence[float]]) -> bytes:
        """Bytes of the trajectory stamped ``t_ns`` with points at ``rel_ns`` (ns after the stamp, >= 0)
        carrying ``positions`` (K rows of len(joint_names) floats)."""
        k = len(rel_ns)
        vals: list = [_ENCAPSULATION, t_ns // _NS, t_ns % _NS, *self._fixed, k]
        n = self.n
        for r, row in zip(rel_ns, positions):
            vals.append(n)
            vals.extend(row)
            vals.extend((0, 0, 0, r // _NS, r % _NS))
        return self._struct_for(k).pack(*vals)


# =========================================================================== received bytes: decode


def stamp_ns(data: bytes) -> int:
    """Stamp (ns) of a CDR message whose first field is a ``builtin_interfaces/Time``."""
    sec, nsec = _STAMP.unpack_from(data, 4)
    return sec * _NS + nsec


class _Doubles(dict):
    """n -> the struct of n little-endian float64, made on first use."""

    def __missing__(self, n: int) -> struct.Struct:
        s = self[n] = struct.Struct(f"<{n}d")
        return s


_DOUBLES = _Doubles()


def unpack_stamped(data: bytes, n: int = 3) -> tuple[int, tuple[float, ...]]:
    """(stamp ns, first ``n`` doubles) of a Header-first message with doubles after it
    (Vector3Stamped: 3, QuaternionStamped: 4 (x, y, z, w), MagneticField: 3 = the field)."""
    (length,) = _U32.unpack_from(data, 12)
    return stamp_ns(data), _DOUBLES[n].unpack_from(data, _align(16 + length, 8))  # after the frame_id


def _string_end(data: bytes, off: int) -> int:
    """Absolute offset after the CDR string at absolute offset ``off`` (4-aligned in the body)."""
    (length,) = _U32.unpack_from(data, off)
    return off + 4 + length


def _after_frame_and_names(data: bytes) -> int:
    """Absolute offset after a leading Header and a string sequence (JointState, JointTrajectory)."""
    off = _align(_string_end(data, 12), 4)
    (n_names,) = _U32.unpack_from(data, off)
    off += 4
    for _ in range(n_names):
        off = _string_end(data, _align(off, 4))
    return off


def unpack_joint_state(data: bytes) -> tuple[int, tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """(stamp ns, positions, velocities, efforts) of a CDR ``sensor_msgs/JointState``."""
    off = _after_frame_and_names(data)
    out = []
    for _ in range(3):
        off = _align(off, 4)
        (n,) = _U32.unpack_from(data, off)
        off += 4
        if n:
            off = _align(off, 8)
            out.append(_DOUBLES[n].unpack_from(data, off))
            off += 8 * n
        else:
            out.append(())
    return stamp_ns(data), out[0], out[1], out[2]


_POINTS: dict[int, np.dtype] = {}  # positions per point -> the record of a point after the first


def unpack_trajectory(data: bytes) -> tuple[int, np.ndarray, np.ndarray]:
    """(stamp ns, time_from_start of each point (int64 ns, (K,)), positions (float64, (K, n))) of a CDR
    ``trajectory_msgs/JointTrajectory`` whose K points all carry n positions and nothing else (as
    :class:`TrajectoryLayout` writes them). From the second point on every point starts at a body
    offset = 4 mod 8 and takes 24 + 8 n bytes, so they are read as one strided numpy record array."""
    off = _align(_after_frame_and_names(data), 4)
    (k,) = _U32.unpack_from(data, off)
    off += 4
    if k == 0:
        return stamp_ns(data), np.zeros(0, dtype=np.int64), np.zeros((0, 0))
    off = _align(off, 4)
    (n,) = _U32.unpack_from(data, off)
    first = _align(off + 4, 8) if n else off + 4
    pos = np.empty((k, n))
    rel = np.empty(k, dtype=np.int64)
    pos[0] = _DOUBLES[n].unpack_from(data, first)
    tail = _align(first + 8 * n, 4)
    nv, na, ne, sec, nsec = struct.unpack_from("<3IiI", data, tail)
    rel[0] = sec * _NS + nsec
    bad = nv or na or ne
    if k > 1:
        base = _align(tail + 20, 4)
        dt = _POINTS.get(n)
        if dt is None:
            dt = _POINTS[n] = np.dtype([("n", "<u4"), ("pos", "<f8", (n,)), ("nv", "<u4"), ("na", "<u4"),
                                        ("ne", "<u4"), ("sec", "<i4"), ("nsec", "<u4")])
        if (base - 4) % 8 != 4 or dt.itemsize != 24 + 8 * n or base + (k - 1) * dt.itemsize > len(data):
            raise ValueError("unpack_trajectory: unexpected layout")
        rec = np.frombuffer(data, dtype=dt, count=k - 1, offset=base)
        if np.any(rec["n"] != n):
            raise ValueError("unpack_trajectory: the points carry different numbers of positions")
        bad = bad or np.any(rec["nv"]) or np.any(rec["na"]) or np.any(rec["ne"])
        pos[1:] = rec["pos"].reshape(k - 1, n)
        rel[1:] = rec["sec"].astype(np.int64) * _NS + rec["nsec"]
    if bad:
        raise ValueError("unpack_trajectory: points with velocities, accelerations or efforts are not supported")
    return stamp_ns(data), rel, pos


# =========================================================================== MarkerArray: encode
#
# Layout (ROS 2 Jazzy)::
#
#     MarkerArray: Marker[] markers
#     Marker: Header header (int32 sec, uint32 nanosec, string frame_id), string ns,
#         int32 id, int32 type, int32 action, Pose pose (float64 x7), Vector3 scale
#         (float64 x3), ColorRGBA color (float32 x4), Duration lifetime (int32, uint32),
#         bool frame_locked, Point[] points (float64 x3 each), ColorRGBA[] colors,
#         string texture_resource, CompressedImage texture (Header, string format,
#         uint8[] data), UVCoordinate[] uv_coordinates, string text,
#         string mesh_resource, MeshFile mesh_file (string filename, uint8[] data),
#         bool mesh_use_embedded_materials

_ADD = 0
_IDS = struct.Struct("<iii")
_POSE = struct.Struct("<10d4fiI?")  # pose (7), scale (3), colour (4 x f32), lifetime, frame_locked
# colors[] = 0, texture_resource = "", texture = {header {0, 0, ""}, format "", data[] = 0},
# uv_coordinates[] = 0: every item 4-byte aligned, so from a 4-aligned offset the bytes are fixed.
_EMPTY_STRING = _U32.pack(1) + b"\x00" * 4  # length 1, the NUL, 3 bytes to the next 4-byte boundary
_TAIL_AFTER_POINTS = (_U32.pack(0) + _EMPTY_STRING + _STAMP.pack(0, 0) + _EMPTY_STRING + _EMPTY_STRING
                      + _U32.pack(0) + _U32.pack(0))


class _Writer:
    """CDR into one bytearray; offsets count from after the 4-byte encapsulation."""

    __slots__ = ("buf",)

    def __init__(self) -> None:
        self.buf = bytearray(_ENCAPSULATION)

    def align(self, n: int) -> None:
        pad = (-(len(self.buf) - 4)) % n
        if pad:
            self.buf += b"\x00" * pad

    def u32(self, v: int) -> None:
        self.align(4)
        self.buf += _U32.pack(v)

    def string(self, s: str) -> None:
        b = s.encode("utf-8")
        self.align(4)
        self.buf += _U32.pack(len(b) + 1)
        self.buf += b
        self.buf += b"\x00"


def _marker(w: _Writer, s: Any, frame: str) -> None:
    t_ns = int(round(s.t * _NS))
    w.align(4)
    w.buf += _STAMP.pack(t_ns // _NS, t_ns % _NS)
    w.string(frame)
    w.string(s.ns)
    w.align(4)
    w.buf += _IDS.pack(int(s.id), int(s.kind), _ADD)
    w.align(8)
    w.buf += _POSE.pack(*s.position, *s.orientation, *s.scale, *s.color, 0, 0, False)  # lifetime 0 = forever
    n = len(s.points)
    w.u32(n)
    if n:
        w.align(8)
        w.buf += struct.pack(f"<{3 * n}d", *chain.from_iterable(s.points))
    w.align(4)
    w.buf += _TAIL_AFTER_POINTS
    w.string(s.text)
    w.string("")  # mesh_resource
    w.string("")  # mesh_file.filename
    w.u32(0)  # mesh_file.data
    w.buf += b"\x00"  # mesh_use_embedded_materials


def encode_marker_array(specs: Iterable[Any], *, frame: str = "inertial") -> bytes:
    """CDR bytes of the MarkerArray of ``specs`` (:class:`oedipus_ros.viz.markers.MarkerSpec`: ns, id,
    kind, t (s), position, orientation [x, y, z, w], scale, color, points, text), all in ``frame``."""
    items = list(specs)
    w = _Writer()
    w.u32(len(items))
    for s in items:
        _marker(w, s, frame)
    # Zero padding to a multiple of 4 bytes, as Fast DDS pads a serialized payload on the wire: the
    # bytes are then the same whether a subscriber is in this process or another one.
    w.align(4)
    return bytes(w.buf)


# =========================================================================== a topic: decode in bulk

#: ROS primitive -> (numpy dtype code, size in bytes)
PRIMITIVES = {
    "bool": ("u1", 1), "byte": ("u1", 1), "char": ("u1", 1), "uint8": ("u1", 1), "int8": ("i1", 1),
    "int16": ("i2", 2), "uint16": ("u2", 2), "int32": ("i4", 4), "uint32": ("u4", 4),
    "int64": ("i8", 8), "uint64": ("u8", 8), "float32": ("f4", 4), "float64": ("f8", 8),
}
_STRINGS = ("string", "wstring")
_BUILTIN_DEFS = {
    "builtin_interfaces/Time": [("int32", "sec", None), ("uint32", "nanosec", None)],
    "builtin_interfaces/Duration": [("int32", "sec", None), ("uint32", "nanosec", None)],
}
_SEPARATOR = re.compile(r"^={3,}\s*$")
_CONSTANT = re.compile(r"^[A-Za-z][A-Za-z0-9_]*\s*=")
_TYPE = re.compile(r"^(?P<base>[A-Za-z0-9_/]+)(?:<=\d+)?(?P<arr>\[(?P<bound><=)?(?P<n>\d*)\])?$")

# field: (base type "pkg/Type" or primitive, name, array) with array None (scalar), -1
# (sequence, bounded or not) or N (fixed array)
FieldDef = tuple[str, str, int | None]


def norm_type(t: str) -> str:
    """``pkg/msg/Type`` -> ``pkg/Type`` (names as the definitions' ``MSG:`` lines write them)."""
    parts = t.split("/")
    return f"{parts[0]}/{parts[-1]}" if len(parts) >= 2 else t


def parse_msgdefs(type_name: str, text: str) -> dict[str, list[FieldDef]]:
    """Sections of a concatenated ros2msg definition -> {"pkg/Type": [(type, name, array)]}."""
    sections: list[list[str]] = [[]]
    for line in text.splitlines():
        if _SEPARATOR.match(line):
            sections.append([])
        else:
            sections[-1].append(line)
    defs: dict[str, list[FieldDef]] = {}
    for i, lines in enumerate(sections):
        name = norm_type(type_name)
        if i > 0:
            head = next((ln for ln in lines if ln.strip()), "")
            if not head.startswith("MSG:"):
                raise ValueError(f"schema section {i} has no 'MSG:' line")
            name = norm_type(head[4:].strip())
            lines = lines[lines.index(head) + 1:]
        pkg = name.split("/")[0]
        fields: list[FieldDef] = []
        for raw in lines:
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            ftype, _, rest = line.partition(" ")
            rest = rest.strip()
            if not rest or _CONSTANT.match(rest):
                continue
            m = _TYPE.match(ftype)
            if m is None:
                raise ValueError(f"cannot parse field type {ftype!r}")
            base = m.group("base")
            if base not in PRIMITIVES and base not in _STRINGS:
                if base == "Header":
                    base = "std_msgs/Header"
                base = norm_type(base if "/" in base else f"{pkg}/{base}")
            arr: int | None = None
            if m.group("arr"):
                arr = int(m.group("n")) if m.group("n") and not m.group("bound") else -1
            fields.append((base, rest.split()[0], arr))
        defs.setdefault(name, fields)
    for k, v in _BUILTIN_DEFS.items():
        defs.setdefault(k, v)
    return defs


def leaf_dtype(defs: dict[str, list[FieldDef]], type_name: str, leaf: str, fallback: np.dtype) -> np.dtype:
    """The schema's primitive type of a dotted leaf (``header.stamp.sec``, ``points[2].x``), else ``fallback``."""
    tname = norm_type(type_name)
    parts = re.sub(r"\[\d+\]", "", leaf).split(".")
    for i, part in enumerate(parts):
        f = next((f for f in defs.get(tname, []) if f[1] == part), None)
        if f is None:
            return fallback
        if i == len(parts) - 1:
            return np.dtype(PRIMITIVES[f[0]][0]) if f[0] in PRIMITIVES else fallback
        tname = f[0]
    return fallback


class LayoutMismatch(ValueError):
    """The messages of a topic do not share one fixed layout (or the schema has what it does not
    handle: wstring); decode them one by one instead."""


@dataclass
class _Layout:
    length: int
    numeric: list[tuple[str, int, str, tuple[int, ...]]]  # name, offset, dtype code, shape
    strings: dict[str, Any]  # name -> str or tuple[str, ...] (constant over the topic)
    structural: list[tuple[int, int]]  # byte ranges that must equal the template's
    little: bool


def _layout(type_name: str, defs: dict[str, list[FieldDef]], buf: bytes) -> _Layout:
    """Offsets of every leaf of ``type_name`` in the message ``buf`` (the template)."""
    if len(buf) < 4 or buf[0] != 0 or buf[1] not in (0, 1):
        raise LayoutMismatch("not plain CDR")
    little = buf[1] == 1
    u32 = struct.Struct("<I" if little else ">I")
    numeric: list[tuple[str, int, str, tuple[int, ...]]] = []
    strings: dict[str, Any] = {}
    structural: list[tuple[int, int]] = [(0, 4)]

    def read_len(p: int) -> tuple[int, int]:
        p = _align(p, 4)
        if p + 4 > len(buf):
            raise LayoutMismatch("short message")
        structural.append((p, 4))
        return u32.unpack_from(buf, p)[0], p + 4

    def read_string(p: int) -> tuple[str, int]:
        n, p = read_len(p)
        if p + n > len(buf):
            raise LayoutMismatch("short message")
        structural.append((p, n))
        return buf[p:p + n].rstrip(b"\0").decode("utf-8", "replace"), p + n

    def walk(tname: str, prefix: str, p: int) -> int:
        fields = defs.get(tname)
        if fields is None:
            raise LayoutMismatch(f"no definition for {tname}")
        if not fields:  # empty message: one placeholder uint8
            return p + 1
        for base, name, arr in fields:
            full = prefix + name
            if base == "wstring":
                raise LayoutMismatch("wstring")
            count = 1 if arr is None else arr
            if arr == -1:
                count, p = read_len(p)
            if base in PRIMITIVES:
                code, size = PRIMITIVES[base]
                if count:
                    p = _align(p, size)
                numeric.append((full, p, code, () if arr is None else (count,)))
                p += size * count
            elif base == "string":
                if arr is None:
                    strings[full], p = read_string(p)
                else:
                    vals = []
                    for _ in range(count):
                        s, p = read_string(p)
                        vals.append(s)
                    strings[full] = tuple(vals)
            elif arr is None:
                p = walk(base, full + ".", p)
            else:
                for i in range(count):
                    p = walk(base, f"{full}[{i}].", p)
            if p > len(buf):
                raise LayoutMismatch("short message")
        return p

    walk(norm_type(type_name), "", 4)
    return _Layout(len(buf), numeric, strings, structural, little)


def decode_fixed(type_name: str, schema_text: str, datas: Sequence[bytes]) -> dict[str, np.ndarray]:
    """Every message of one topic (type ``type_name``, ros2msg ``schema_text``, CDR ``datas``) as
    dotted leaf -> array over the messages (numbers in the schema's dtype, strings as object arrays);
    raises :class:`LayoutMismatch` when the messages do not share one layout."""
    n = len(datas)
    lengths = np.fromiter(map(len, datas), dtype=np.int64, count=n)
    if n == 0 or np.any(lengths != lengths[0]):
        raise LayoutMismatch("message lengths differ")
    try:
        lay = _layout(type_name, parse_msgdefs(type_name, schema_text), datas[0])
    except LayoutMismatch:
        raise
    except (ValueError, struct.error, IndexError) as exc:  # a schema parse_msgdefs cannot read, a short message
        raise LayoutMismatch(str(exc)) from exc
    blob = b"".join(datas)
    raw = np.frombuffer(blob, dtype=np.uint8).reshape(n, lay.length)
    cols = np.concatenate([np.arange(o, o + k) for o, k in lay.structural if k]) if lay.structural else np.arange(0)
    if cols.size and not np.array_equal(raw[:, cols], np.broadcast_to(raw[0, cols], (n, cols.size))):
        raise LayoutMismatch("variable parts differ between messages")
    end = "<" if lay.little else ">"
    out: dict[str, np.ndarray] = {}
    if lay.numeric:
        dt = np.dtype({
            "names": [f"f{i}" for i in range(len(lay.numeric))],
            "formats": [(end + code, shape) if shape else end + code for _, _, code, shape in lay.numeric],
            "offsets": [off for _, off, _, _ in lay.numeric],
            "itemsize": lay.length,
        })
        rec = np.frombuffer(blob, dtype=dt)
        for i, (name, _, _, _) in enumerate(lay.numeric):
            out[name] = rec[f"f{i}"].astype(rec[f"f{i}"].dtype.newbyteorder("="))
    for name, value in lay.strings.items():
        col = np.empty(n, dtype=object)
        col[:] = [value] * n
        out[name] = col
    return out
