"""Inputs of the coupled two-body model, with documented defaults (SI units, radians).

Sources. From Tyc & Han (the paper): masses 84 / 131 kg, Table 1 payloads, ~1200 m
of Teflon-coated stranded tin-copper wire "slightly less than 1 mm" in diameter on a
spool on the forward payload, springs then argon thrusters (~15 s, shut off at a
predetermined spool rate), then a magnetic hysteresis brake (constant torque),
separation complete with 958 m at apogee T+448 s. Everything else below is NOT in
the paper; each default states its reasoning. Two values, the brake torque and the
thrust shut-off rate, are calibrated (``python -m oedipus_ros.coupled.calibrate``)
so that the spool stops at 958 m at T+448 s; that is the only fit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np

from ..errors import ParameterError

#: Earth's gravitational parameter, m^3/s^2 (WGS 84).
MU_EARTH = 3.986004418e14
#: Mean Earth radius, m (IUGG).
R_EARTH = 6.3710088e6


def _check(name: str, value: float, lo: float, hi: float, *, lo_open: bool = False) -> None:
    ok = np.isfinite(value) and (value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        br = "(" if lo_open else "["
        raise ParameterError(f"{name} must be in {br}{lo:g}, {hi:g}], got {value!r}")


def _vec(name: str, v, *, unit: bool = False) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ParameterError(f"{name} must be a finite 3-vector, got {v!r}")
    if unit:
        n = float(np.linalg.norm(a))
        if n == 0.0:
            raise ParameterError(f"{name} must be a non-zero direction, got {v!r}")
        a = a / n
    return (float(a[0]), float(a[1]), float(a[2]))


@dataclass(frozen=True, kw_only=True)
class LineConfig:
    """The tether's material (massless line, or the beaded line of :mod:`.lumped`).

    EA: axial stiffness, N. Default 2.0e4 N: a stranded tin-copper conductor of
    ~0.6 mm over the strands inside the Teflon (0.95 mm overall), fill ~0.75 ->
    ~0.21 mm^2 of copper; E ~ 100 GPa for the stranded lay (solid Cu 117 GPa, the
    helix softens it) -> EA ~ 2e4 N. With the Zener law, the storage modulus at
    the fitted band's centre, 1.58 rad/s (:mod:`.line_law`).
    damping_model: ``kelvin_voigt`` (default: T = EA (eps + tau eps_rate), loss factor
    omega tau) or ``zener`` (a loss factor ``loss_factor`` nearly independent of
    frequency over 0.05-50 rad/s, ``zener_arms`` Maxwell arms; :mod:`.line_law`).
    damping_time: Kelvin-Voigt retardation time tau, s. Default 0.05 s: a loss factor
    omega tau ~ 0.03 at the ~0.6 rad/s line-body oscillation of the deployed 958 m
    line (0.22 at the spin frequency); no measurement found (docs/COUPLED.md).
    loss_factor: the Zener law's loss factor eta, (0, 0.5]. Default 0.03: the top of
    the physically expected 1e-3..3e-2 for the wire (docs/COUPLED.md). Above 0.5 the
    fitted relaxed modulus falls below 0.19 EA (a constant eta over three decades
    needs a modulus rising ~exp((2 eta / pi) ln 1000) across the band).
    zener_arms: Maxwell arms of the fit, [2, 8]. Default 5 (+-3.5 % up to eta = 0.3).
    transverse_loss_factor: loss factor of the beaded line's transverse waves at
    the spin frequency and 1 N from an explicit viscous bending damping, [0, 0.1];
    default 0 (the material law alone reaches them only through the bending
    fraction EI k^2 / T <~ 3e-3; :mod:`.line_law`). The massless line has none.
    linear_density: kg/m, the beaded line's mass (informational for the massless
    line): Cu 8960 kg/m^3 x 0.21 mm^2 + PTFE 2200 kg/m^3 x 0.43 mm^2 ~ 2.9 g/m.
    """

    EA: float = 2.0e4
    damping_time: float = 0.05
    linear_density: float = 2.9e-3
    damping_model: str = "kelvin_voigt"
    loss_factor: float = 0.03
    zener_arms: int = 5
    transverse_loss_factor: float = 0.0

    def __post_init__(self) -> None:
        _check("line.EA (N)", self.EA, 0.0, 1e9, lo_open=True)
        _check("line.damping_time (s)", self.damping_time, 0.0, 10.0)
        _check("line.linear_density (kg/m)", self.linear_density, 0.0, 1.0)
        if self.damping_model not in ("kelvin_voigt", "zener"):
            raise ParameterError(f"line.damping_model must be 'kelvin_voigt' or 'zener', got {self.damping_model!r}")
        _check("line.loss_factor", self.loss_factor, 0.0, 0.5, lo_open=True)
        if not (isinstance(self.zener_arms, (int, np.integer)) and 2 <= self.zener_arms <= 8):
            raise ParameterError(f"line.zener_arms must be an integer in [2, 8], got {self.zener_arms!r}")
        _check("line.transverse_loss_factor", self.transverse_loss_factor, 0.0, 0.1)

    @property
    def arms(self) -> int:
        """Internal variables per segment: the Zener arms, 0 for Kelvin-Voigt."""
        return int(self.zener_arms) if self.damping_model == "zener" else 0


@dataclass(frozen=True, kw_only=True)
class SpoolConfig:
    """Spool on the forward payload.

    inertia: axial inertia J_s of spool + wound wire, kg m^2, held constant.
    Default 0.008: drum ~0.002 plus the wire (1200 m x 2.9 g/m = 3.5 kg at
    (r_core^2 + r^2)/2) is 0.013 full and 0.003 at 958 m out; 0.008 is the mean.
    The change is not modelled: a massless line cannot carry the momentum the
    paid-out wire takes away. 0 = massless spool (test limit).
    axis: spool axis in the forward body frame (unit). Default body z (coaxial
    with the spin, the natural layout for deployment along the spin axis; the
    paper does not say). Positive sigma pays out.
    core_radius, winding_width, wire_diameter (m), total_length (m):
    r(ell) = sqrt(r_core^2 + (L_total - ell) d^2 / (pi w)). Defaults 0.03 m core,
    0.08 m width (a drum that fits a ~0.4 m diameter payload), 0.95 mm wire
    ("slightly less than 1 mm"), 1200 m (the paper) -> full radius 0.072 m,
    0.042 m at 958 m out.
    brake_torque: hysteresis-brake torque tau_b, N m, constant while slipping,
    static holding capacity the same (a hysteresis brake's torque does not
    depend on speed). CALIBRATED (see module docstring).
    fixed_radius: use r = core_radius always (test limit).
    """

    inertia: float = 0.008
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    core_radius: float = 0.03
    winding_width: float = 0.08
    wire_diameter: float = 0.95e-3
    total_length: float = 1200.0
    brake_torque: float = 0.05
    fixed_radius: bool = False

    def __post_init__(self) -> None:
        _check("spool.inertia (kg m^2)", self.inertia, 0.0, 1.0)
        object.__setattr__(self, "axis", _vec("spool.axis", self.axis, unit=True))
        _check("spool.core_radius (m)", self.core_radius, 0.0, 1.0, lo_open=True)
        _check("spool.winding_width (m)", self.winding_width, 0.0, 1.0, lo_open=True)
        _check("spool.wire_diameter (m)", self.wire_diameter, 0.0, 0.01, lo_open=True)
        _check("spool.total_length (m)", self.total_length, 0.0, 1e5, lo_open=True)
        _check("spool.brake_torque (N m)", self.brake_torque, 0.0, 100.0)

    def radius(self, ell: float) -> float:
        """Winding radius (m) with ``ell`` m paid out."""
        if self.fixed_radius:
            return self.core_radius
        wound = max(self.total_length - ell, 0.0)
        return math.sqrt(self.core_radius**2 + wound * self.wire_diameter**2 / (math.pi * self.winding_width))


@dataclass(frozen=True, kw_only=True)
class ThrustConfig:
    """Argon thrusters on the forward payload.

    force: N, along ``direction`` (forward body frame) through its mass centre.
    Default 28 N: the paper's ~15 s thrust phase must bring the relative speed
    from the springs' ~1 m/s to the ~6 m/s that a constant-deceleration coast over
    the remaining ~312 s to 958 m needs (2 x 958 / 312); (6 - 1) m/s x 84 kg / 15 s
    = 28 N.
    direction: default +z (away from the aft payload, which sits on -z).
    shutoff_rate: spool rate (rad/s) at which the thrust stops and the brake
    engages. CALIBRATED (see module docstring). 0 = no thrust phase (brake from the start).
    shutoff_signal: what is compared with ``shutoff_rate``: ``spool_rate`` (default: the spool's
    own rate, its first crossing) or ``separation_rate`` (the mass centres' separation speed over the
    winding radius, the rate of a steady payout: :func:`.kernel.separation_rate`). During the thrust the
    brake is off, so the line snatches the spool and lets it overrun: its rate rises in steps, one per
    snatch, and a first crossing can only fall at a snatch, so the thrust's duration jumps between snatches
    as the shut-off rate changes (the calibration's stop then jumps too). The separation rate is the mean
    the spool's rate keeps over those cycles and rises smoothly. The paper: the thrusters "were shut off
    once a predetermined angular velocity was observed in the tether spool"; how the flight's tachometer
    averaged is not stated.
    """

    force: float = 28.0
    direction: tuple[float, float, float] = (0.0, 0.0, 1.0)
    shutoff_rate: float = 75.0
    shutoff_signal: str = "spool_rate"

    def __post_init__(self) -> None:
        _check("thrust.force (N)", self.force, 0.0, 1e4)
        object.__setattr__(self, "direction", _vec("thrust.direction", self.direction, unit=True))
        _check("thrust.shutoff_rate (rad/s)", self.shutoff_rate, 0.0, 1e4)
        if self.shutoff_signal not in ("spool_rate", "separation_rate"):
            raise ParameterError("thrust.shutoff_signal must be 'spool_rate' or 'separation_rate', "
                                 f"got {self.shutoff_signal!r}")


@dataclass(frozen=True, kw_only=True)
class SeparationConfig:
    """Separation geometry and the springs.

    spring_velocity: relative velocity of the mass centres at separation, m/s,
    along the forward spin axis. Default 1.0 m/s: manacle-ring separation
    springs typically give ~1 m/s (assumption; the paper gives none).
    attachment_aft: tether end on the aft payload, aft body frame, m. Default
    (0, 0, 0.5): the paper's a_t = 0.5 m, on the spin axis toward the forward payload.
    attachment_forward: spool exit on the forward payload, forward body frame,
    m. Default (0, 0, -0.6): on the spin axis, toward the aft payload (assumed).
    initial_length: unstretched line deployed at separation, m (between the
    two attachment points, just taut). Default 0.5 m (assumed).
    """

    spring_velocity: float = 1.0
    attachment_aft: tuple[float, float, float] = (0.0, 0.0, 0.5)
    attachment_forward: tuple[float, float, float] = (0.0, 0.0, -0.6)
    initial_length: float = 0.5

    def __post_init__(self) -> None:
        _check("separation.spring_velocity (m/s)", self.spring_velocity, 0.0, 100.0)
        object.__setattr__(self, "attachment_aft", _vec("separation.attachment_aft", self.attachment_aft))
        object.__setattr__(self, "attachment_forward", _vec("separation.attachment_forward", self.attachment_forward))
        _check("separation.initial_length (m)", self.initial_length, 0.0, 1e4, lo_open=True)


@dataclass(frozen=True, kw_only=True)
class GravityConfig:
    """Gravity gradient along a ballistic arc.

    mode: 'none' (no gravity gradient), 'arc' (R(t) = R_apo - g_apo (t - t_apo)^2 / 2) or 'fixed' (R = R_apo).
    apogee_height: m above the mean Earth radius. Default 512 km: OEDIPUS-A's
    reported apogee (James & Whalen 1991, the paper's ref. 1; not in Tyc & Han).
    With it the arc falls back to ~0 km at T+800 s, consistent with the paper's
    re-entry "at approximately T+800 s".
    apogee_time: s after separation; default 327 s (apogee at T+448 s, the paper, with separation at
    T+121 s). The scenario layer sets it from the apogee's *flight* time,
    ``gravity.apogee_flight_time - flight.separation_start``, so a later start of separation
    does not move the apogee (it stays at T+448 s).
    vertical_from_field: angle of the local vertical from the field (inertial Z),
    rad. Default 12 deg: the geomagnetic dip at Andoya (69.3 N) is ~78 deg, so
    the field line (which the spin axes follow within 1 deg) is ~12 deg from the
    vertical. vertical_azimuth: its azimuth about Z from inertial X, rad (default 0).
    """

    mode: str = "arc"
    apogee_height: float = 512e3
    apogee_time: float = 327.0
    vertical_from_field: float = math.radians(12.0)
    vertical_azimuth: float = 0.0
    mu: float = MU_EARTH

    def __post_init__(self) -> None:
        if self.mode not in ("none", "arc", "fixed"):
            raise ParameterError(f"gravity.mode must be 'none', 'arc' or 'fixed', got {self.mode!r}")
        _check("gravity.apogee_height (m)", self.apogee_height, 0.0, 1e8)
        _check("gravity.apogee_time (s)", self.apogee_time, -1e5, 1e5)
        _check("gravity.vertical_from_field (rad)", self.vertical_from_field, 0.0, math.pi)
        _check("gravity.vertical_azimuth (rad)", self.vertical_azimuth, -2 * math.pi, 2 * math.pi)
        _check("gravity.mu (m^3/s^2)", self.mu, 0.0, 1e16, lo_open=True)

    def altitude(self, t: float) -> float | None:
        """Height above the mean Earth radius (m) at ``t`` s after separation, as the kernel's R(t) has it
        (``arc``: apogee_height - g_apo (t - apogee_time)^2 / 2, g_apo = mu / R_apo^2; ``fixed``: the apogee
        height); None with gravity off."""
        if self.mode == "none":
            return None
        if self.mode == "fixed":
            return float(self.apogee_height)
        r_apo = R_EARTH + self.apogee_height
        return float(self.apogee_height - 0.5 * self.mu / r_apo**2 * (t - self.apogee_time) ** 2)

    @property
    def vertical(self) -> tuple[float, float, float]:
        """Unit local vertical in the inertial frame N."""
        b, a = self.vertical_from_field, self.vertical_azimuth
        return (math.sin(b) * math.cos(a), math.sin(b) * math.sin(a), math.cos(b))


@dataclass(frozen=True, kw_only=True)
class CoupledConfig:
    """All inputs of the coupled model other than the two payloads."""

    line: LineConfig = field(default_factory=LineConfig)
    spool: SpoolConfig = field(default_factory=SpoolConfig)
    thrust: ThrustConfig = field(default_factory=ThrustConfig)
    separation: SeparationConfig = field(default_factory=SeparationConfig)
    gravity: GravityConfig = field(default_factory=GravityConfig)

    def __post_init__(self) -> None:
        if self.spool.inertia == 0.0:
            if self.line.damping_model != "kelvin_voigt" or self.line.damping_time != 0.0:
                raise ParameterError("a massless spool (spool.inertia = 0) needs the undamped line "
                                     "(line.damping_model kelvin_voigt with line.damping_time = 0)")
            if self.thrust.force != 0.0 and self.thrust.shutoff_rate != 0.0:
                raise ParameterError("a massless spool (spool.inertia = 0) cannot have a thrust phase "
                                         "(set thrust.shutoff_rate = 0)")
        if self.separation.initial_length >= self.spool.total_length:
            raise ParameterError("separation.initial_length must be < spool.total_length")
