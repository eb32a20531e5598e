"""Simulated time as integer nanoseconds of flight time (T+ seconds on the wire).

The graph's ROS time is the flight time T (s after launch), so T+450 s reads as
450 s in every tool. Steps live on an integer-nanosecond grid: stamps compare
exactly and never drift, in any process layout.
"""

from __future__ import annotations

from builtin_interfaces.msg import Time

NS = 1_000_000_000


def to_ns(seconds: float) -> int:
    return int(round(seconds * NS))


def to_msg(ns: int) -> Time:
    return Time(sec=ns // NS, nanosec=ns % NS)


def from_msg(t: Time) -> int:
    return int(t.sec) * NS + int(t.nanosec)
