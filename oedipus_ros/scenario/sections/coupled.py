"""The ``coupled.*`` section of a scenario (see :class:`CoupledSection`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from ...errors import ScenarioError
from ..keys import key, Section


@dataclass(frozen=True, kw_only=True)
class CoupledSection(Section):
    """``coupled.*``: the coupled two-body flight (:mod:`oedipus_ros.coupled`, docs/COUPLED.md).

    With ``enabled`` the core flies both payloads joined by the line of the
    ``line``/``spool``/``thrust``/``separation``/``gravity`` sections: the aft
    payload is the one of ``payload``/``booms``/``initial``/``spin`` (preset
    aft), the forward payload is Table 1's forward payload set by the keys below.
    The ``tether`` section (the paper's prescribed force) is then not used.

    enabled: bool, default false.
    forward_n_modes: int, [0, 10], modes per direction of the forward booms;
        default 0 (rigid booms, as in config/forward_tether.yaml: they are very
        stiff, 421 rad/s against a 4.46 rad/s spin).
    forward_loss_per_cycle: [0, 5], energy fraction lost per cycle by the forward
        booms; default 0 (the paper: not measured, use 0).
    forward_coning_deg: deg, [0, 60), forward tip-off; default 7.0 (flight data).
    forward_nutation_phase_deg: deg, [-360, 360], default 0.
    method: ``DOP853C`` (default: the compiled DOP853 loop with the events,
        oedipus_ros/stepping/dop853.py) | ``DOP853`` | ``RK45`` | ``LSODA`` |
        ``Radau`` | ``BDF`` (scipy.integrate.solve_ivp; events need its dense output).
    rtol: [1e-13, 0.01], default 1e-9. atol: (0, 0.01], default 1e-11 (the
        convergence table of benchmarks/bench_coupled.py, docs/COUPLED.md).
    """

    SECTION: ClassVar[str] = "coupled"
    ORDER: ClassVar[int] = 160
    enabled: bool = key(False, "bool", "fly both payloads on the computed line")
    forward_n_modes: int = key(0, "int", "forward boom modes per direction (0 = rigid)", lo=0, hi=10)
    forward_loss_per_cycle: float = key(0.0, "float", "forward boom energy loss per cycle", lo=0.0, hi=5.0)
    forward_coning_deg: float = key(7.0, "float", "forward tip-off coning half-angle", unit="deg", lo=0.0,
                                    hi=60.0, hi_open=True)
    forward_nutation_phase_deg: float = key(0.0, "float", "forward initial transverse-rate direction", unit="deg",
                                            lo=-360.0, hi=360.0)
    method: Literal["DOP853C", "DOP853", "RK45", "LSODA", "Radau", "BDF"] = key(
        "DOP853C", "enum", "coupled ODE method", choices=("DOP853C", "DOP853", "RK45", "LSODA", "Radau", "BDF"))
    rtol: float = key(1e-9, "float", "coupled relative tolerance", lo=1e-13, hi=1e-2)
    atol: float = key(1e-11, "float", "coupled absolute tolerance", lo=0.0, hi=1e-2, lo_open=True)

    def check_scenario(self, scenario) -> None:  # noqa: ANN001

        if self.enabled and scenario.payload.preset != "aft":
            raise ScenarioError("needs payload.preset: aft (the payload/booms/initial keys "
                                f"describe the aft payload), got {scenario.payload.preset!r}", key="coupled.enabled")
