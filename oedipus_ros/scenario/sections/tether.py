"""The ``tether.*`` section of a scenario (see :class:`TetherConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from ...errors import ParameterError, ScenarioError
from ...tether.history import load_tension_history
from ..keys import Section, SectionsView, key


@dataclass(frozen=True, kw_only=True)
class TetherConfig(Section):
    """``tether.*``: the tether force model (the paper's Eq. 11).

    A force F along (sin th cos ph, sin th sin ph, cos th) in the inertial
    frame, ph = phi0 + phi_rate t, applied at (0, 0, attachment) in the body.

    enabled: bool, default true; false means no tether force at all (tension
        and residual tension are ignored).
    tension: N, [0, 10], during separation; default 1.0 (the paper's fit).
    theta_deg: deg, [0, 180], force angle from inertial Z; default 7.0
        (flight: 7-8 deg, +/- 2 deg).
    phi0_deg: deg, [-360, 360], azimuth at separation; default 126.0.
    phi_rate_deg_s: deg/s, [-10, 10], azimuth rate; default 0.65.
    attachment: m, [-5, 5], the a_t of the SPEC (r_t = (0, 0, a_t)); default
        0.5. Not given in the paper: the forward payload's ~100 s oscillation
        in its Fig. 9 implies a_t F / H ~ 2 pi / 100 s, i.e. a_t ~ 0.5 m.
    residual_tension: N, [0, 10], after separation completes; default 0.0
        (the paper mentions ~0.13 N from the gravity gradient).
    history_csv: path, default empty; a tension history (CSV with columns
        flight_time_s, tension_N, linearly interpolated, 0 outside) replacing
        the two-level profile (direction still from theta/phi), held over each
        lock step at its midpoint value, in the core (oedipus-sim, sweeps) and
        the node graph alike (tether/history.py). Relative paths are relative
        to the working directory. The file is read when the scenario is
        validated (so a sweep refuses a bad one before any case runs; a FIFO or
        device is left to the run, which reads it once), and
        refused if it is empty or malformed, or if its times lie wholly outside
        the flight (the run would be untethered).
    """

    SECTION: ClassVar[str] = "tether"
    ORDER: ClassVar[int] = 70
    enabled: bool = key(True, "bool", "apply the tether force (false: none at all)")
    tension: float = key(1.0, "float", "tension during separation", unit="N", lo=0.0, hi=10.0)
    theta_deg: float = key(7.0, "float", "force angle from inertial Z", unit="deg", lo=0.0, hi=180.0)
    phi0_deg: float = key(126.0, "float", "force azimuth at separation", unit="deg", lo=-360.0, hi=360.0)
    phi_rate_deg_s: float = key(0.65, "float", "force azimuth rate", unit="deg/s", lo=-10.0, hi=10.0)
    attachment: float = key(
        0.5, "float", "attachment height a_t on body z (not in the paper; ~0.5 m from Fig. 9)",
        unit="m", lo=-5.0, hi=5.0,
    )
    residual_tension: float = key(
        0.0, "float", "tension after separation completes (~0.13 N gravity gradient)", unit="N", lo=0.0, hi=10.0
    )
    history_csv: str = key(
        "", "str", "optional tension history CSV (columns flight_time_s, tension_N) replacing the two-level "
        "profile (core and graph alike); empty = none",
    )

    def check_scenario(self, scenario: SectionsView) -> None:
        if not (self.enabled and self.history_csv):
            return
        path = Path(self.history_csv)
        if path.exists() and not path.is_file():
            return  # a FIFO or device: reading it here would consume what the run is to read
        f = scenario.flight
        try:
            history = load_tension_history(self.history_csv, separation_start=f.separation_start,
                                           hold_step=scenario.graph.step)
        except ParameterError as exc:
            raise ScenarioError(str(exc), key="tether.history_csv") from None
        if history.outside(f.end - f.separation_start):
            t0, t1 = history.t[0] + f.separation_start, history.t[-1] + f.separation_start
            raise ScenarioError(
                f"{self.history_csv}: its flight times T+{t0:g} .. T+{t1:g} s lie wholly outside the flight "
                f"T+{f.separation_start:g} .. T+{f.end:g} s: the run would have no tether force",
                key="tether.history_csv")
