"""Simulated time as integer nanoseconds of flight time (T+ seconds on the wire).

The graph's ROS time is the flight time T (s after launch), so T+450 s reads as
450 s in every tool. Steps live on an integer-nanosecond grid: stamps compare
exactly and never drift, in any process layout. ``NS`` and ``to_ns`` come from the
neutral :mod:`oedipus_ros.graph_names`; this module adds the message conversions.
"""

from __future__ import annotations

from builtin_interfaces.msg import Time

from ..graph_names import NS, to_ns


def to_msg(ns: int) -> Time:
    return Time(sec=ns // NS, nanosec=ns % NS)


def from_msg(t: Time) -> int:
    return int(t.sec) * NS + int(t.nanosec)
