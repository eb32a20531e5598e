"""The ``integrator.*`` section of a scenario (see :class:`IntegratorOptionsConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from ..keys import Section, key

__all__ = ["IntegratorOptionsConfig"]


@dataclass(frozen=True, kw_only=True)
class IntegratorOptionsConfig(Section):
    """``integrator.*``: see :class:`oedipus_ros.dynamics.integrate.IntegratorOptions`.

    method: ``LSODA`` (default; Adams/BDF switching, handles the stiff forward
        booms) | ``DOP853`` | ``RK45`` | ``Radau`` | ``BDF``.
    rtol: relative tolerance in [1e-13, 0.01], default 1e-10.
    atol: absolute tolerance in (0, 0.01], default 1e-12.
    max_step: s, [0, 1000], largest internal step; 0 (default) = no limit
        (ROS parameters cannot hold inf).
    """

    SECTION: ClassVar[str] = "integrator"
    ORDER: ClassVar[int] = 100
    method: Literal["LSODA", "DOP853", "RK45", "Radau", "BDF"] = key(
        "LSODA", "enum", "ODE method", choices=("LSODA", "DOP853", "RK45", "Radau", "BDF")
    )
    rtol: float = key(1e-10, "float", "relative tolerance", lo=1e-13, hi=1e-2)
    atol: float = key(1e-12, "float", "absolute tolerance", lo=0.0, hi=1e-2, lo_open=True)
    max_step: float = key(0.0, "float", "largest internal step (0 = no limit)", unit="s", lo=0.0, hi=1000.0)
