"""The ``integrator.*`` section of a scenario (see :class:`IntegratorOptionsConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from ...errors import ScenarioError
from ..keys import fmt_number, key, Section


@dataclass(frozen=True, kw_only=True)
class IntegratorOptionsConfig(Section):
    """``integrator.*``: see :class:`oedipus_ros.dynamics.integrate.IntegratorOptions`.

    method: ``auto`` (default: the compiled DOP853C, or Radau when the booms
        are stiff) | ``DOP853C`` | ``LSODA`` | ``DOP853`` | ``RK45`` | ``Radau`` | ``BDF``.
    rtol: relative tolerance in [1e-13, 0.01], default 1e-8.
    atol: absolute tolerance in [1e-16, 0.01], default 1e-10 (smaller values
        ask for less than the rounding error of the state: the step collapses).
    max_step: s, 0 (default: no limit; ROS parameters cannot hold inf) or
        [0.001, 1000], largest internal step.
    """

    SECTION: ClassVar[str] = "integrator"
    ORDER: ClassVar[int] = 100
    method: Literal["auto", "DOP853C", "LSODA", "DOP853", "RK45", "Radau", "BDF"] = key(
        "auto", "enum", "ODE method", choices=("auto", "DOP853C", "LSODA", "DOP853", "RK45", "Radau", "BDF")
    )
    rtol: float = key(1e-8, "float", "relative tolerance", lo=1e-13, hi=1e-2)
    atol: float = key(1e-10, "float", "absolute tolerance", lo=1e-16, hi=1e-2)
    max_step: float = key(0.0, "float", "largest internal step (0 = no limit)", unit="s", lo=0.0, hi=1000.0)

    def check(self) -> None:
        if 0.0 < self.max_step < 1e-3:
            raise ScenarioError(
                f"{fmt_number(self.max_step)} s is below 0.001 s; allowed: 0 (no limit) or [0.001, 1000] s "
                "(smaller limits only multiply the steps: a 679 s flight would take > 6.8e5 of them)",
                key="integrator.max_step",
            )
