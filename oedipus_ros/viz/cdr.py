"""Direct CDR encoding of ``visualization_msgs/MarkerArray`` from :class:`~.markers.MarkerSpec` (no ROS).

Why hand-written: building the rclpy message objects and serializing them
is several times slower than writing the bytes with :mod:`struct` (aft payload,
10 markers, 62 points; ``benchmarks/bench_viz.py`` on the shared 2-core
machine, two runs: 843 us vs 155 us and 2385 us vs 122 us per array), and the
node publishes the bytes directly (``Publisher.publish`` takes ``bytes``). The
encoding is XCDR1, little endian, of the ROS 2 Jazzy definitions below, with
zero padding. ``tests/test_viz.py`` holds the decoded values equal to rclpy's
own ``serialize_message`` (whose buffer carries uninitialised padding bytes and
an estimated-size tail, so bytes cannot be compared), and reads the recorded
topic back with ``mcap-ros2-support`` and ``rosbags``.

Layout (each field aligned to its own size, counted from after the 4-byte
encapsulation header; strings are uint32 length incl. NUL + bytes + NUL;
sequences uint32 count + elements; the whole message is zero-padded to a
multiple of 4 bytes, which is what another process receives from Fast DDS)::

    MarkerArray: Marker[] markers
    Marker: Header header (int32 sec, uint32 nanosec, string frame_id), string ns,
        int32 id, int32 type, int32 action, Pose pose (float64 x7), Vector3 scale
        (float64 x3), ColorRGBA color (float32 x4), Duration lifetime (int32, uint32),
        bool frame_locked, Point[] points (float64 x3 each), ColorRGBA[] colors,
        string texture_resource, CompressedImage texture (Header, string format,
        uint8[] data), UVCoordinate[] uv_coordinates, string text,
        string mesh_resource, MeshFile mesh_file (string filename, uint8[] data),
        bool mesh_use_embedded_materials
"""

from __future__ import annotations

import struct
from itertools import chain
from typing import Iterable

from .markers import MarkerSpec

__all__ = ["encode_marker_array"]

_NS = 1_000_000_000
_ADD = 0


_HEAD = struct.Struct("<iI")
_IDS = struct.Struct("<iii")
_POSE = struct.Struct("<10d4fiI?")  # pose (7), scale (3), colour (4 x f32), lifetime, frame_locked
_U32 = struct.Struct("<I")
# colors[] = 0, texture_resource = "", texture = {header {0, 0, ""}, format "", data[] = 0},
# uv_coordinates[] = 0: every item 4-byte aligned, so from a 4-aligned offset the bytes are fixed.
_TAIL_AFTER_POINTS = (_U32.pack(0) + _U32.pack(1) + b"\x00" + b"\x00" * 3 + _HEAD.pack(0, 0) + _U32.pack(1)
                      + b"\x00" + b"\x00" * 3 + _U32.pack(1) + b"\x00" + b"\x00" * 3 + _U32.pack(0) + _U32.pack(0))


class _Writer:
    """CDR (XCDR1, little endian) into one bytearray; offsets count from after the 4-byte header."""

    __slots__ = ("buf",)

    def __init__(self) -> None:
        self.buf = bytearray(b"\x00\x01\x00\x00")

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


def _marker(w: _Writer, s: MarkerSpec, frame: str) -> None:
    t_ns = int(round(s.t * _NS))
    w.align(4)
    w.buf += _HEAD.pack(t_ns // _NS, t_ns % _NS)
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


def encode_marker_array(specs: Iterable[MarkerSpec], *, frame: str = "inertial") -> bytes:
    """CDR bytes of the MarkerArray of ``specs`` (the values of :func:`oedipus_ros.ros.markers.marker_array`)."""
    items = list(specs)
    w = _Writer()
    w.u32(len(items))
    for s in items:
        _marker(w, s, frame)
    # Zero padding to a multiple of 4 bytes, as Fast DDS pads a serialized payload on the wire: the
    # bytes are then the same whether a subscriber is in this process or another one.
    w.align(4)
    return bytes(w.buf)
