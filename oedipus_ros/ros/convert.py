"""Core arrays <-> standard messages (SI units, radians, REP 103 frames)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from geometry_msgs.msg import Quaternion, QuaternionStamped, Vector3, Vector3Stamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from . import timebase

if TYPE_CHECKING:
    from numpy.typing import NDArray


def header(t_ns: int, frame: str) -> Header:
    return Header(stamp=timebase.to_msg(t_ns), frame_id=frame)


def vector3_stamped(t_ns: int, frame: str, v: "NDArray[np.float64]") -> Vector3Stamped:
    return Vector3Stamped(header=header(t_ns, frame), vector=Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2])))


def quaternion_stamped(t_ns: int, frame: str, q: "NDArray[np.float64]") -> QuaternionStamped:
    n = q / np.linalg.norm(q)
    return QuaternionStamped(
        header=header(t_ns, frame),
        quaternion=Quaternion(x=float(n[0]), y=float(n[1]), z=float(n[2]), w=float(n[3])),
    )


def joint_state(t_ns: int, frame: str, names: list[str], q: "NDArray[np.float64]", v: "NDArray[np.float64]") -> JointState:
    return JointState(header=header(t_ns, frame), name=names, position=q.tolist(), velocity=v.tolist(), effort=[])


def vec(msg: Vector3) -> "NDArray[np.float64]":
    return np.array([msg.x, msg.y, msg.z])


def quat(msg: Quaternion) -> "NDArray[np.float64]":
    return np.array([msg.x, msg.y, msg.z, msg.w])
