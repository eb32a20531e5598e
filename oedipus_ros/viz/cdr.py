"""Direct CDR encoding of ``visualization_msgs/MarkerArray`` from :class:`~.markers.MarkerSpec` (no ROS).

Why hand-written: building the rclpy message objects and serializing them costs
~0.66 ms per marker array of the aft payload (10 markers, 62 points; measured,
``benchmarks/bench_viz.py``), which alone is ~7 % of the graph's run at 2 Hz;
writing the bytes directly with :mod:`struct` costs a fraction of that. The
bytes are the ones ``rclpy.serialization.serialize_message`` produces
(XCDR1, little endian, the ROS 2 Jazzy definitions below); ``tests/test_viz.py``
holds the two byte-identical, and the recorded topic is read back with
``mcap-ros2-support`` and ``rosbags``.

Layout (each field aligned to its own size, counted from after the 4-byte
encapsulation header; strings are uint32 length incl. NUL + bytes + NUL;
sequences uint32 count + elements)::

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
from typing import Iterable

from .markers import MarkerSpec

__all__ = ["encode_marker_array"]

_NS = 1_000_000_000
_ADD = 0


class _Writer:
    __slots__ = ("buf",)

    def __init__(self) -> None:
        self.buf = bytearray(b"\x00\x01\x00\x00")

    def align(self, n: int) -> None:
        pad = (-(len(self.buf) - 4)) % n
        if pad:
            self.buf += b"\x00" * pad

    def u32(self, v: int) -> None:
        self.align(4)
        self.buf += struct.pack("<I", v)

    def i32(self, v: int) -> None:
        self.align(4)
        self.buf += struct.pack("<i", v)

    def string(self, s: str) -> None:
        b = s.encode("utf-8")
        self.u32(len(b) + 1)
        self.buf += b + b"\x00"

    def f64s(self, vals: Iterable[float]) -> None:
        v = tuple(vals)
        self.align(8)
        self.buf += struct.pack(f"<{len(v)}d", *v)

    def f32s(self, vals: Iterable[float]) -> None:
        v = tuple(vals)
        self.align(4)
        self.buf += struct.pack(f"<{len(v)}f", *v)

    def boolean(self, v: bool) -> None:
        self.buf += b"\x01" if v else b"\x00"

    def header(self, t_ns: int, frame: str) -> None:
        self.i32(t_ns // _NS)
        self.u32(t_ns % _NS)
        self.string(frame)


def _marker(w: _Writer, s: MarkerSpec, frame: str) -> None:
    t_ns = int(round(s.t * _NS))
    w.header(t_ns, frame)
    w.string(s.ns)
    w.i32(int(s.id))
    w.i32(int(s.kind))
    w.i32(_ADD)
    w.f64s((*s.position, *s.orientation, *s.scale))
    w.f32s(s.color)
    w.i32(0)  # lifetime: 0 = forever (until replaced)
    w.u32(0)
    w.boolean(False)  # frame_locked
    w.u32(len(s.points))
    if s.points:
        w.f64s([c for p in s.points for c in p])
    w.u32(0)  # colors
    w.string("")  # texture_resource
    w.header(0, "")  # texture.header
    w.string("")  # texture.format
    w.u32(0)  # texture.data
    w.u32(0)  # uv_coordinates
    w.string(s.text)
    w.string("")  # mesh_resource
    w.string("")  # mesh_file.filename
    w.u32(0)  # mesh_file.data
    w.boolean(False)  # mesh_use_embedded_materials


def encode_marker_array(specs: Iterable[MarkerSpec], *, frame: str = "inertial") -> bytes:
    """CDR bytes of the MarkerArray of ``specs`` (what the shell's :func:`~.ros_msg.marker_array` serializes to)."""
    items = list(specs)
    w = _Writer()
    w.u32(len(items))
    for s in items:
        _marker(w, s, frame)
    return bytes(w.buf)
