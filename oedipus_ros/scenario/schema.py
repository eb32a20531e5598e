"""The scenario schema: one frozen, keyword-only dataclass per section, validated on construction.

Every key is a field whose metadata holds its :class:`KeySpec` (kind, unit,
range, description); validation, :func:`describe_keys` and the ROS parameter
declarations all read that one table. Values are ROS 2 parameter types only
(str, float, int, bool, homogeneous lists), so a scenario is also a ROS 2
parameter file. Angles are in degrees and say so in the key (``*_deg``,
``*_deg_s``); everything else is SI. :mod:`.build` converts to radians.

Keys whose default depends on ``payload.preset`` (Table 1 of Tyc & Han):
``payload.inertia``, ``payload.mass``, the ``booms.*`` geometry and material
values and ``initial.coning_deg``. The dataclass defaults are the aft
payload's; :meth:`Scenario.from_flat` (used by the loader) substitutes the
chosen preset's before applying what the file sets.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from .errors import ScenarioError

__all__ = [
    "KeySpec",
    "KeyInfo",
    "ScenarioInfo",
    "PayloadConfig",
    "BoomsConfig",
    "DampingConfig",
    "SpinConfig",
    "InitialConfig",
    "TetherConfig",
    "FlightConfig",
    "FieldConfig",
    "IntegratorOptionsConfig",
    "OutputConfig",
    "GraphConfig",
    "MagnetometerSection",
    "ConingSection",
    "RecordSection",
    "Scenario",
    "SECTIONS",
    "PRESETS",
    "PRESET_NAMES",
    "describe_keys",
    "format_keys",
    "all_keys",
    "key_spec",
    "preset_defaults",
]

Kind = Literal["str", "name", "float", "int", "bool", "enum", "vec3"]

PRESET_NAMES = ("aft", "forward")

#: Table 1 of Tyc & Han, per preset (the keys whose default depends on the preset).
#: Must agree with :func:`oedipus_ros.dynamics.payload.oedipus_aft` / ``oedipus_forward``
#: (tests hold them to it).
PRESETS: dict[str, dict[str, Any]] = {
    "aft": {
        "payload.inertia": (36.59, 39.24, 5.88),
        "payload.mass": 131.0,
        "booms.length": 2.57,
        "booms.root_offset": 0.18,
        "booms.density": 0.134,
        "booms.EI": 57.4,
        "booms.tip_mass": 0.054,
        "booms.loss_per_cycle": 0.10,
        "initial.coning_deg": 3.5,
    },
    "forward": {
        "payload.inertia": (24.27, 24.39, 1.84),
        "payload.mass": 84.0,
        "booms.length": 0.88,
        "booms.root_offset": 0.146,
        "booms.density": 0.367,
        "booms.EI": 3750.0,
        "booms.tip_mass": 0.015,
        "booms.loss_per_cycle": 0.0,
        "initial.coning_deg": 7.0,
    },
}

_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")


@dataclass(frozen=True, kw_only=True)
class KeySpec:
    """How one key is typed, bounded and documented.

    kind: ``float`` (int accepted and converted), ``int``, ``bool``, ``str``,
    ``name`` (a str usable in file names), ``enum`` (one of ``choices``),
    ``vec3`` (list of 3 numbers). ``lo``/``hi`` bound numbers (and each
    component of a vec3); ``lo_open``/``hi_open`` make a bound exclusive.
    ``nonzero``: a vec3 must not be the zero vector. ``preset``: the default
    comes from ``payload.preset``.
    """

    kind: Kind
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    nonzero: bool = False
    preset: bool = False

    @property
    def type_name(self) -> str:
        return {"vec3": "float[3]", "name": "str", "enum": "str"}.get(self.kind, self.kind)

    def range_text(self) -> str:
        """The allowed values, as written in error messages and ``--help``."""
        if self.kind == "enum":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "bool":
            return "true or false"
        if self.kind == "str":
            return "any string"
        if self.kind == "name":
            return "1-64 characters from [A-Za-z0-9_.-], starting with a letter or digit"
        if self.kind == "int":
            return f"an integer in {_fmt(self.lo)}..{_fmt(self.hi)}"
        interval = self._interval()
        unit = f" {self.unit}" if self.unit else ""
        if self.kind == "vec3":
            what = "a list of 3 numbers"
            if interval:
                what += f", each in {interval}{unit}"
            elif unit:
                what += f" ({self.unit.strip()})"
            if self.nonzero:
                what += ", not all zero"
            return what
        return f"a number in {interval}{unit}" if interval else f"a number{unit}"

    def _interval(self) -> str:
        if self.lo is None and self.hi is None:
            return ""
        lo = "(-inf" if self.lo is None else ("(" if self.lo_open else "[") + _fmt(self.lo)
        hi = "inf)" if self.hi is None else _fmt(self.hi) + (")" if self.hi_open else "]")
        return f"{lo}, {hi}"

    def _in_range(self, v: float) -> bool:
        if self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)):
            return False
        if self.hi is not None and (v > self.hi or (self.hi_open and v == self.hi)):
            return False
        return True

    def coerce(self, value: Any, key: str) -> Any:
        """Return ``value`` converted to this key's Python type, or raise :class:`ScenarioError`."""
        allowed = self.range_text()
        if value is None:
            raise ScenarioError(f"has no value (null; ROS parameters cannot be null); expected {allowed}", key=key)
        if isinstance(value, Mapping):
            raise ScenarioError(f"expected {allowed}, got a mapping {_short(value)}", key=key)
        k = self.kind
        if k in ("str", "name", "enum"):
            if not isinstance(value, str):
                hint = " (quote it to make it a string)" if k != "enum" else ""
                raise ScenarioError(f"expected {allowed}, got {_type(value)} {_short(value)}{hint}", key=key)
            if k == "name" and not _NAME_RE.match(value):
                raise ScenarioError(f"{value!r} is not a valid name; allowed: {allowed}", key=key)
            if k == "enum" and value not in self.choices:
                near = difflib.get_close_matches(value, self.choices, n=1, cutoff=0.5) or [
                    c for c in self.choices if c.lower() == value.lower()
                ]
                hint = f"; did you mean {near[0]!r}?" if near else ""
                raise ScenarioError(f"{value!r} is not allowed; expected {allowed}{hint}", key=key)
            return value
        if k == "bool":
            if not isinstance(value, bool):
                raise ScenarioError(f"expected {allowed}, got {_type(value)} {_short(value)}", key=key)
            return value
        if k == "int":
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):  # Integral: int, numpy ints
                raise ScenarioError(f"expected {allowed}, got {_type(value)} {_short(value)}", key=key)
            value = int(value)
            if not self._in_range(value):
                raise ScenarioError(f"{value} is out of range; expected {allowed}", key=key)
            return value
        if k == "float":
            v = _number(value)
            if v is None:
                raise ScenarioError(f"expected {allowed}, got {_type(value)} {_short(value)}", key=key)
            if not math.isfinite(v):
                raise ScenarioError(f"{value} is not finite; expected {allowed}", key=key)
            if not self._in_range(v):
                raise ScenarioError(f"{_fmt(v)} is out of range; expected {allowed}", key=key)
            return v
        if k == "vec3":
            if isinstance(value, (str, bytes)) or not (hasattr(value, "__len__") and hasattr(value, "__iter__")):
                raise ScenarioError(f"expected {allowed}, got {_type(value)} {_short(value)}", key=key)
            value = list(value)  # list, tuple, array.array (rclpy DOUBLE_ARRAY), numpy array
            if len(value) != 3:
                raise ScenarioError(f"expected {allowed}, got {len(value)} element(s) {_short(value)}", key=key)
            out = []
            for i, item in enumerate(value):
                v = _number(item)
                if v is None:
                    raise ScenarioError(
                        f"element {i} is {_type(item)} {_short(item)}; expected {allowed}", key=key
                    )
                if not math.isfinite(v) or not self._in_range(v):
                    raise ScenarioError(f"element {i} = {_fmt(v)} is out of range; expected {allowed}", key=key)
                out.append(v)
            if self.nonzero and not any(out):
                raise ScenarioError(f"{_short(value)} is the zero vector; expected {allowed}", key=key)
            return tuple(out)
        raise AssertionError(f"unknown kind {k!r}")  # pragma: no cover


def _number(value: Any) -> float | None:
    """int or float (not bool) as float, else None."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:  # numpy scalars
            import numpy as np

            if isinstance(value, (np.integer, np.floating)) and not isinstance(value, np.bool_):
                return float(value)
        except ImportError:  # pragma: no cover
            pass
        return None
    return float(value)


def _fmt(v: float | None) -> str:
    if v is None:
        return "?"
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e15:
        return str(int(v))
    return f"{v:g}"


def _type(value: Any) -> str:
    if isinstance(value, bool):
        return "a bool"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a float"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, Mapping):
        return "a mapping"
    return type(value).__name__


def _short(value: Any, limit: int = 60) -> str:
    text = repr(list(value) if isinstance(value, tuple) else value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _key(default: Any, kind: Kind, doc: str, **spec: Any) -> Any:
    """A dataclass field carrying its KeySpec."""
    return dataclasses.field(default=default, metadata={"spec": KeySpec(kind=kind, doc=doc, **spec)})


class _Section:
    """Mixin: validate and normalise every field from its KeySpec, then cross-check."""

    SECTION: ClassVar[str]

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            spec: KeySpec = f.metadata["spec"]
            object.__setattr__(self, f.name, spec.coerce(getattr(self, f.name), f"{self.SECTION}.{f.name}"))
        self._check()

    def _check(self) -> None:
        """Cross-field checks within the section (override)."""

    def to_dict(self) -> dict[str, Any]:
        """Plain types: tuples become lists."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out


# --------------------------------------------------------------------------- sections


@dataclass(frozen=True, kw_only=True)
class ScenarioInfo(_Section):
    """``scenario.*``: identification.

    name: str, 1-64 characters from [A-Za-z0-9_.-] (used in bag and plot file
        names); default ``unnamed`` (the loader uses the file's stem).
    description: str, free text (what the paper reports), default empty.
    """

    SECTION: ClassVar[str] = "scenario"
    name: str = _key("unnamed", "name", "scenario identifier, used in output file names")
    description: str = _key("", "str", "free text: which paper figure, what the paper reports")


@dataclass(frozen=True, kw_only=True)
class PayloadConfig(_Section):
    """``payload.*``: the rigid body (Table 1 of Tyc & Han).

    preset: ``aft`` | ``forward``; selects the Table 1 defaults of every
        preset-dependent key (inertia, mass, booms, tip-off coning).
    inertia: [A0, B0, C0], kg m^2, principal moments about x, y, z of the
        undeformed payload INCLUDING its booms; each in (0, 1000], and they
        must satisfy the triangle inequality (A0 + B0 >= C0, ...), as any rigid
        body does. The hub inertia is what is left after removing the booms
        and must stay positive. Default aft [36.59, 39.24, 5.88], forward
        [24.27, 24.39, 1.84].
    mass: kg, in (0, 1000]; informational (the mass centre is fixed).
        Default aft 131, forward 84.
    """

    SECTION: ClassVar[str] = "payload"
    preset: Literal["aft", "forward"] = _key(
        "aft", "enum", "Table 1 payload whose values are the defaults", choices=PRESET_NAMES
    )
    inertia: tuple[float, float, float] = _key(
        PRESETS["aft"]["payload.inertia"], "vec3", "principal inertia [A0, B0, C0] including the booms",
        unit="kg m^2", lo=0.0, hi=1000.0, lo_open=True, preset=True,
    )
    mass: float = _key(
        PRESETS["aft"]["payload.mass"], "float", "payload mass (informational)",
        unit="kg", lo=0.0, hi=1000.0, lo_open=True, preset=True,
    )

    def _check(self) -> None:
        a, b, c = self.inertia
        tol = 1e-9 * (a + b + c)
        for x, y, z, names in ((a, b, c, "A0 + B0 >= C0"), (b, c, a, "B0 + C0 >= A0"), (c, a, b, "C0 + A0 >= B0")):
            if x + y < z - tol:
                raise ScenarioError(
                    f"{list(self.inertia)} violates the triangle inequality {names}; principal moments of "
                    "a rigid body satisfy A0 + B0 >= C0, B0 + C0 >= A0, C0 + A0 >= B0",
                    key="payload.inertia",
                )


@dataclass(frozen=True, kw_only=True)
class BoomsConfig(_Section):
    """``booms.*``: one radial pair of identical wire booms along +/-x.

    n_modes: int 0..20, clamped-free modes per bending direction, default 3
        (0 = rigid booms: inertia kept, no modal coordinates).
    length: m, (0, 50]; aft 2.57, forward 0.88 (partly deployed).
    root_offset: m, [0, 5], radial offset of each boom root from the spin axis;
        aft 0.18, forward 0.146.
    density: kg/m, (0, 10], linear mass density; aft 0.134, forward 0.367.
    EI: N m^2, (0, 1e7], bending stiffness; aft 57.4, forward 3750 (approximate).
    tip_mass: kg, [0, 10], point mass at each boom tip; aft 0.054, forward 0.015.
    loss_per_cycle: fraction in [0, 5] of the vibrational energy lost per
        stress cycle (0.10 = 10 %; the paper's 160 % case is 1.6); aft 0.10,
        forward 0 (not measured). Its meaning is set by ``damping.convention``.
    plane_offset: m, [-5, 5], height of the boom plane above the mass centre
        along body z, default 0 (the paper's plane sits at z = -d, so this is -d in its notation).
    """

    SECTION: ClassVar[str] = "booms"
    n_modes: int = _key(3, "int", "clamped-free modes per bending direction (0 = rigid booms)", lo=0, hi=20)
    length: float = _key(
        PRESETS["aft"]["booms.length"], "float", "boom length", unit="m", lo=0.0, hi=50.0, lo_open=True, preset=True
    )
    root_offset: float = _key(
        PRESETS["aft"]["booms.root_offset"], "float", "radial offset of each boom root from the spin axis",
        unit="m", lo=0.0, hi=5.0, preset=True,
    )
    density: float = _key(
        PRESETS["aft"]["booms.density"], "float", "boom linear mass density",
        unit="kg/m", lo=0.0, hi=10.0, lo_open=True, preset=True,
    )
    EI: float = _key(
        PRESETS["aft"]["booms.EI"], "float", "boom bending stiffness",
        unit="N m^2", lo=0.0, hi=1e7, lo_open=True, preset=True,
    )
    tip_mass: float = _key(
        PRESETS["aft"]["booms.tip_mass"], "float", "point mass at each boom tip",
        unit="kg", lo=0.0, hi=10.0, preset=True,
    )
    loss_per_cycle: float = _key(
        PRESETS["aft"]["booms.loss_per_cycle"], "float",
        "energy fraction lost per stress cycle (0.10 = 10 %, paper's 160 % = 1.6)",
        lo=0.0, hi=5.0, preset=True,
    )
    plane_offset: float = _key(
        0.0, "float", "height of the boom plane above the mass centre (= -d in the paper's notation)", unit="m", lo=-5.0, hi=5.0
    )


@dataclass(frozen=True, kw_only=True)
class DampingConfig(_Section):
    """``damping.*``: meaning of ``booms.loss_per_cycle``.

    convention: ``energy_fraction`` (default: energy fraction eta lost per
        cycle, modal damping ratio zeta = eta / (4 pi)) | ``paper_eta`` (the
        paper's literal eta (Mcal/M) Omega qdot term). See
        :mod:`oedipus_ros.dynamics.assembly`.
    """

    SECTION: ClassVar[str] = "damping"
    convention: Literal["energy_fraction", "paper_eta"] = _key(
        "energy_fraction", "enum", "how loss_per_cycle becomes modal damping",
        choices=("energy_fraction", "paper_eta"),
    )


@dataclass(frozen=True, kw_only=True)
class SpinConfig(_Section):
    """``spin.*``.

    rate_rev_s: rev/s (cps), (0, 10], spin rate about body z at separation,
        default 0.71 (Table 1, both payloads).
    """

    SECTION: ClassVar[str] = "spin"
    rate_rev_s: float = _key(0.71, "float", "spin rate at separation", unit="rev/s", lo=0.0, hi=10.0, lo_open=True)


@dataclass(frozen=True, kw_only=True)
class InitialConfig(_Section):
    """``initial.*``: the state at separation.

    coning_deg: deg, [0, 60), tip-off coning half-angle (angle between body z
        and H); aft 3.5, forward 7.0 (flight data, the paper's Fig. 3).
    nutation_phase_deg: deg, [-360, 360], direction of the transverse rate in
        the body x-y plane (0 = along boom 1), default 0.
    booms: ``quasi_static`` (default: the quasi-static response to the rigid
        coning motion, deflection and its rate, so separation does not start
        free boom vibration) | ``static`` (centrifugal equilibrium of the
        frozen initial rate, at rest) | ``rest`` (undeformed, at rest).
    attitude: ``body_aligned`` (default: N coincides with B at separation,
        as in the SPEC) | ``momentum_aligned`` (H along inertial Z).
    """

    SECTION: ClassVar[str] = "initial"
    coning_deg: float = _key(
        PRESETS["aft"]["initial.coning_deg"], "float", "tip-off coning half-angle",
        unit="deg", lo=0.0, hi=60.0, hi_open=True, preset=True,
    )
    nutation_phase_deg: float = _key(
        0.0, "float", "direction of the initial transverse rate in the body x-y plane",
        unit="deg", lo=-360.0, hi=360.0,
    )
    booms: Literal["quasi_static", "static", "rest"] = _key(
        "quasi_static", "enum", "initial boom deflection", choices=("quasi_static", "static", "rest")
    )
    attitude: Literal["body_aligned", "momentum_aligned"] = _key(
        "body_aligned", "enum", "initial attitude", choices=("body_aligned", "momentum_aligned")
    )


@dataclass(frozen=True, kw_only=True)
class TetherConfig(_Section):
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
        flight_time_s, tension_N, linearly interpolated, 0 outside) that the
        tether node publishes instead of the two-level profile (direction
        still from theta/phi). Relative paths are relative to the working
        directory. The core alone (oedipus-sim) ignores it.
    """

    SECTION: ClassVar[str] = "tether"
    enabled: bool = _key(True, "bool", "apply the tether force (false: none at all)")
    tension: float = _key(1.0, "float", "tension during separation", unit="N", lo=0.0, hi=10.0)
    theta_deg: float = _key(7.0, "float", "force angle from inertial Z", unit="deg", lo=0.0, hi=180.0)
    phi0_deg: float = _key(126.0, "float", "force azimuth at separation", unit="deg", lo=-360.0, hi=360.0)
    phi_rate_deg_s: float = _key(0.65, "float", "force azimuth rate", unit="deg/s", lo=-10.0, hi=10.0)
    attachment: float = _key(
        0.5, "float", "attachment height a_t on body z (not in the paper; ~0.5 m from Fig. 9)",
        unit="m", lo=-5.0, hi=5.0,
    )
    residual_tension: float = _key(
        0.0, "float", "tension after separation completes (~0.13 N gravity gradient)", unit="N", lo=0.0, hi=10.0
    )
    history_csv: str = _key(
        "", "str", "optional tension history CSV (columns flight_time_s, tension_N) replacing the two-level "
        "profile in the node graph; empty = none",
    )


@dataclass(frozen=True, kw_only=True)
class FlightConfig(_Section):
    """``flight.*``: the flight sequence, in flight time T+ (s).

    separation_start: s, [0, 3600], default 121 (t = 0 of the dynamics).
    separation_end: s, [0, 3600], default 450; the tension drops to the
        residual value here. Must be > separation_start.
    end: s, [0, 3600], default 800 (end of flight data). Must be >
        separation_start; it may come before separation_end (a short run that
        stops during separation).
    """

    SECTION: ClassVar[str] = "flight"
    separation_start: float = _key(121.0, "float", "separation starts (t = 0)", unit="s (T+)", lo=0.0, hi=3600.0)
    separation_end: float = _key(450.0, "float", "separation completes; tension drops", unit="s (T+)", lo=0.0, hi=3600.0)
    end: float = _key(800.0, "float", "end of the run", unit="s (T+)", lo=0.0, hi=3600.0)

    def _check(self) -> None:
        if not self.separation_end > self.separation_start:
            raise ScenarioError(
                f"{_fmt(self.separation_end)} must be greater than flight.separation_start "
                f"({_fmt(self.separation_start)}); flight times must increase "
                "(separation_start < separation_end, separation_start < end)",
                key="flight.separation_end",
            )
        if not self.end > self.separation_start:
            raise ScenarioError(
                f"{_fmt(self.end)} must be greater than flight.separation_start ({_fmt(self.separation_start)}); "
                "flight times must increase (separation_start < separation_end, separation_start < end)",
                key="flight.end",
            )


@dataclass(frozen=True, kw_only=True)
class FieldConfig(_Section):
    """``field.*``: the geomagnetic field, inertially fixed.

    direction: 3-vector in the inertial frame, any length but not zero
        (normalised by the build step); default [0, 0, 1] (inertial Z: the ACS
        aligned the spin axis to within 1 deg of the field).
    """

    SECTION: ClassVar[str] = "field"
    direction: tuple[float, float, float] = _key(
        (0.0, 0.0, 1.0), "vec3", "field direction, inertial (normalised)", unit="inertial", nonzero=True
    )


@dataclass(frozen=True, kw_only=True)
class IntegratorOptionsConfig(_Section):
    """``integrator.*``: see :class:`oedipus_ros.dynamics.integrate.IntegratorOptions`.

    method: ``LSODA`` (default; Adams/BDF switching, handles the stiff forward
        booms) | ``DOP853`` | ``RK45`` | ``Radau`` | ``BDF``.
    rtol: relative tolerance in [1e-13, 0.01], default 1e-10.
    atol: absolute tolerance in (0, 0.01], default 1e-12.
    max_step: s, [0, 1000], largest internal step; 0 (default) = no limit
        (ROS parameters cannot hold inf).
    """

    SECTION: ClassVar[str] = "integrator"
    method: Literal["LSODA", "DOP853", "RK45", "Radau", "BDF"] = _key(
        "LSODA", "enum", "ODE method", choices=("LSODA", "DOP853", "RK45", "Radau", "BDF")
    )
    rtol: float = _key(1e-10, "float", "relative tolerance", lo=1e-13, hi=1e-2)
    atol: float = _key(1e-12, "float", "absolute tolerance", lo=0.0, hi=1e-2, lo_open=True)
    max_step: float = _key(0.0, "float", "largest internal step (0 = no limit)", unit="s", lo=0.0, hi=1000.0)


@dataclass(frozen=True, kw_only=True)
class OutputConfig(_Section):
    """``output.*``.

    sample_dt: s, (0, 100], output sample interval; default 0.1. Must not
        exceed the run length (flight.end - flight.separation_start).
    """

    SECTION: ClassVar[str] = "output"
    sample_dt: float = _key(0.1, "float", "output sample interval", unit="s", lo=0.0, hi=100.0, lo_open=True)


@dataclass(frozen=True, kw_only=True)
class GraphConfig(_Section):
    """``graph.*``: how the ROS 2 node graph runs a scenario (ignored by the core alone).

    step: s, (0, 10], lock-step interval: the flight-sequence node advances
        /clock by this much once every node has finished the previous step; the
        tether force is held (inertially) over a step; default 0.5.
    telemetry_rate_hz: Hz, [1, 1000], attitude / rates / momentum / modes /
        energy publication rate; default 20. step * rate must be a whole number
        and 1e9 / rate an integer number of nanoseconds.
    magnetometer_rate_hz: Hz, [1, 1000], magnetometer sample rate, same rules;
        default 20.
    rate: real-time factor, [0, 1000]; 0 (default) runs as fast as possible.
    """

    SECTION: ClassVar[str] = "graph"
    step: float = _key(0.5, "float", "lock-step interval of /clock", unit="s", lo=0.0, hi=10.0, lo_open=True)
    telemetry_rate_hz: float = _key(20.0, "float", "payload telemetry rate", unit="Hz", lo=1.0, hi=1000.0)
    magnetometer_rate_hz: float = _key(20.0, "float", "magnetometer sample rate", unit="Hz", lo=1.0, hi=1000.0)
    rate: float = _key(0.0, "float", "real-time factor (0 = as fast as possible)", lo=0.0, hi=1000.0)

    def _check(self) -> None:
        for key in ("telemetry_rate_hz", "magnetometer_rate_hz"):
            r = getattr(self, key)
            per_step = self.step * r
            period_ns = 1e9 / r
            if abs(per_step - round(per_step)) > 1e-9 or abs(period_ns - round(period_ns)) > 1e-6:
                raise ScenarioError(
                    f"{_fmt(r)} Hz does not fit the lock-step grid: graph.step * rate = {per_step:g} must be a "
                    f"whole number and 1e9 / rate an integer (e.g. 1, 2, 4, 5, 10, 20, 25, 40, 50, 100 Hz "
                    f"with step 0.5 s)", key=f"graph.{key}",
                )


@dataclass(frozen=True, kw_only=True)
class MagnetometerSection(_Section):
    """``magnetometer.*``: the emulated three-axis magnetometer (graph only).

    See :class:`oedipus_ros.magnetometer.MagnetometerConfig` for the
    measurement chain. The field direction is ``field.direction``; the sample
    rate is ``graph.magnetometer_rate_hz``.

    field_strength: T, (0, 1e-3], |B|; default 5.3e-5 (auroral zone).
    mount_rpy_deg: deg, each in [-180, 180], sensor orientation in the body
        frame as roll, pitch, yaw (sensor -> body); default [0, 0, 0].
    bias: T, each in [-1e-3, 1e-3], additive per sensor axis; default 0.
    scale_factor: each in [0.5, 2], gain per sensor axis; default 1.
    misalignment: each in [-0.1, 0.1], symmetric cross-axis coupling
        (xy, xz, yz); default 0.
    noise_std: T, each in [0, 1e-5], white noise per sample and axis;
        default 5e-9 (5 nT).
    saturation: T, [0, 1e-2], symmetric full scale; 0 = none; default
        6.5536e-5 (+/-65536 nT).
    lsb: T, [0, 1e-5], quantisation step (round half away from zero);
        0 = none; default 2e-9 (16 bits over +/-65536 nT).
    seed: int, [0, 2147483647], noise seed; default 0.
    """

    SECTION: ClassVar[str] = "magnetometer"
    field_strength: float = _key(5.3e-5, "float", "field magnitude |B|", unit="T", lo=0.0, hi=1e-3, lo_open=True)
    mount_rpy_deg: tuple[float, float, float] = _key(
        (0.0, 0.0, 0.0), "vec3", "sensor orientation in the body frame (roll, pitch, yaw)", unit="deg",
        lo=-180.0, hi=180.0,
    )
    bias: tuple[float, float, float] = _key((0.0, 0.0, 0.0), "vec3", "bias per sensor axis", unit="T",
                                            lo=-1e-3, hi=1e-3)
    scale_factor: tuple[float, float, float] = _key((1.0, 1.0, 1.0), "vec3", "gain per sensor axis", lo=0.5, hi=2.0)
    misalignment: tuple[float, float, float] = _key(
        (0.0, 0.0, 0.0), "vec3", "symmetric cross-axis coupling (xy, xz, yz)", lo=-0.1, hi=0.1
    )
    noise_std: tuple[float, float, float] = _key((5e-9, 5e-9, 5e-9), "vec3", "white noise 1-sigma per sample",
                                                 unit="T", lo=0.0, hi=1e-5)
    saturation: float = _key(6.5536e-5, "float", "symmetric full scale (0 = none)", unit="T", lo=0.0, hi=1e-2)
    lsb: float = _key(2e-9, "float", "quantisation step (0 = none)", unit="T", lo=0.0, hi=1e-5)
    seed: int = _key(0, "int", "noise seed", lo=0, hi=2147483647)

    def _check(self) -> None:
        if self.saturation and self.lsb > self.saturation:
            raise ScenarioError(f"{self.lsb:g} T exceeds magnetometer.saturation = {self.saturation:g} T",
                                key="magnetometer.lsb")


@dataclass(frozen=True, kw_only=True)
class ConingSection(_Section):
    """``coning.*``: the coning node's windowed estimator (graph only).

    window_s: s, (0, 600], analysis window; cover >= 2 precession periods
        2 pi A/|H| (aft ~8.6 s); default 20.
    window_step_s: s, [0, 600], spacing of window starts; 0 (default) = window_s
        (adjacent windows). Must not exceed window_s.
    """

    SECTION: ClassVar[str] = "coning"
    window_s: float = _key(20.0, "float", "estimator window", unit="s", lo=0.0, hi=600.0, lo_open=True)
    window_step_s: float = _key(0.0, "float", "spacing of windows (0 = window_s)", unit="s", lo=0.0, hi=600.0)

    def _check(self) -> None:
        if self.window_step_s > self.window_s:
            raise ScenarioError(f"{self.window_step_s:g} s exceeds coning.window_s = {self.window_s:g} s",
                                key="coning.window_step_s")


@dataclass(frozen=True, kw_only=True)
class RecordSection(_Section):
    """``record.*``: the MCAP recorder of the node graph.

    enabled: bool, default true (oedipus-mission records every run).
    path: output .mcap file (or directory with layout ``directory``); empty
        (default) = ``bags/<scenario>_<UTC timestamp>.mcap`` (``bags/<scenario>_<UTC>/``).
    layout: ``file`` (default: one .mcap) | ``directory`` (rosbag2 bag
        directory: the .mcap plus metadata.yaml, for ``ros2 bag play``).
    topics: comma-separated topic names to record; empty (default) = every
        topic of the graph (data topics, /clock, /flight/phase, sync).
    chunk_size_kib: KiB, [1, 65536], uncompressed size at which a chunk is
        compressed, written and flushed; a killed recorder loses at most the
        chunk being built; default 256.
    """

    SECTION: ClassVar[str] = "record"
    enabled: bool = _key(True, "bool", "record the run to MCAP")
    path: str = _key("", "str", "output file or directory (empty = bags/<scenario>_<UTC>.mcap)")
    layout: Literal["file", "directory"] = _key("file", "enum", "bag layout", choices=("file", "directory"))
    topics: str = _key("", "str", "comma-separated topics to record (empty = all)")
    chunk_size_kib: int = _key(256, "int", "chunk size before compression", unit="KiB", lo=1, hi=65536)


@dataclass(frozen=True, kw_only=True)
class VizSection(_Section):
    """``viz.*``: the visualization node's 3-D markers (graph only; see docs/VISUALIZATION.md).

    enabled: bool, default true: oedipus-mission runs the visualization node
        and records <ns>/markers.
    rate_hz: Hz, (0, 1000], marker arrays per second of flight time; must divide
        graph.telemetry_rate_hz; default 2.
    magnification: [1, 10000], factor the boom deflections are drawn with
        (1 = true geometry); default 10.
    """

    SECTION: ClassVar[str] = "viz"
    enabled: bool = _key(True, "bool", "run the visualization node (markers)")
    rate_hz: float = _key(2.0, "float", "marker rate in flight time", unit="Hz", lo=0.0, hi=1000.0, lo_open=True)
    magnification: float = _key(10.0, "float", "boom deflection magnification", lo=1.0, hi=10000.0)


#: Section name -> dataclass, in file order.
SECTIONS: dict[str, type[_Section]] = {
    "scenario": ScenarioInfo,
    "payload": PayloadConfig,
    "booms": BoomsConfig,
    "damping": DampingConfig,
    "spin": SpinConfig,
    "initial": InitialConfig,
    "tether": TetherConfig,
    "flight": FlightConfig,
    "field": FieldConfig,
    "integrator": IntegratorOptionsConfig,
    "output": OutputConfig,
    "graph": GraphConfig,
    "magnetometer": MagnetometerSection,
    "coning": ConingSection,
    "record": RecordSection,
    "viz": VizSection,
}


def _specs() -> dict[str, tuple[KeySpec, Any]]:
    out: dict[str, tuple[KeySpec, Any]] = {}
    for sec, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):  # type: ignore[arg-type]
            out[f"{sec}.{f.name}"] = (f.metadata["spec"], f.default)
    return out


_SPECS = _specs()


def all_keys() -> tuple[str, ...]:
    """Every dotted key, in file order."""
    return tuple(_SPECS)


def key_spec(key: str) -> KeySpec:
    """The :class:`KeySpec` of a dotted key (raises :class:`ScenarioError` if unknown)."""
    try:
        return _SPECS[key][0]
    except KeyError:
        raise unknown_key_error(key) from None


def preset_defaults(preset: str) -> dict[str, Any]:
    """Flat defaults of every key for ``preset`` (``aft`` or ``forward``)."""
    spec = _SPECS["payload.preset"][0]
    preset = spec.coerce(preset, "payload.preset")
    out = {k: d for k, (s, d) in _SPECS.items()}
    out.update(PRESETS[preset])
    out["payload.preset"] = preset
    return out


def unknown_key_error(key: str) -> ScenarioError:
    """ScenarioError for a key not in the schema, with a 'did you mean' suggestion."""
    parts = key.split(".")
    if parts[0] in SECTIONS and len(parts) == 1:
        return ScenarioError(
            f"is a section, not a key; set one of its keys: {', '.join(_section_keys(parts[0]))}", key=key
        )
    for n in range(len(parts) - 1, 0, -1):  # value given as a mapping: 'tether.tension.x'
        prefix = ".".join(parts[:n])
        if prefix in _SPECS:
            spec = _SPECS[prefix][0]
            return ScenarioError(f"expected {spec.range_text()}, got a mapping (key {key!r})", key=prefix)
    near = difflib.get_close_matches(key, list(_SPECS), n=1, cutoff=0.6)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    if parts[0] in SECTIONS:
        allowed = f"keys of {parts[0]!r}: {', '.join(_section_keys(parts[0]))}"
    else:
        sec_near = difflib.get_close_matches(parts[0], list(SECTIONS), n=1, cutoff=0.6)
        if not near and sec_near:
            hint = f"; did you mean section {sec_near[0]!r}?"
        allowed = f"sections: {', '.join(SECTIONS)}"
    return ScenarioError(f"unknown key{hint} (allowed {allowed})", key=key)


def _section_keys(section: str) -> list[str]:
    return [f.name for f in dataclasses.fields(SECTIONS[section])]  # type: ignore[arg-type]


# --------------------------------------------------------------------------- the scenario


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """A complete, validated scenario: one sub-dataclass per section.

    Cross-section checks: the booms' own inertia must leave a positive-definite
    hub (payload.inertia minus the undeformed booms), and output.sample_dt must
    not exceed the run length. ``source`` is the file it was loaded from (not
    part of the schema; ignored by ``==``).
    """

    scenario: ScenarioInfo = dataclasses.field(default_factory=ScenarioInfo)
    payload: PayloadConfig = dataclasses.field(default_factory=PayloadConfig)
    booms: BoomsConfig = dataclasses.field(default_factory=BoomsConfig)
    damping: DampingConfig = dataclasses.field(default_factory=DampingConfig)
    spin: SpinConfig = dataclasses.field(default_factory=SpinConfig)
    initial: InitialConfig = dataclasses.field(default_factory=InitialConfig)
    tether: TetherConfig = dataclasses.field(default_factory=TetherConfig)
    flight: FlightConfig = dataclasses.field(default_factory=FlightConfig)
    field: FieldConfig = dataclasses.field(default_factory=FieldConfig)
    integrator: IntegratorOptionsConfig = dataclasses.field(default_factory=IntegratorOptionsConfig)
    output: OutputConfig = dataclasses.field(default_factory=OutputConfig)
    graph: GraphConfig = dataclasses.field(default_factory=GraphConfig)
    magnetometer: MagnetometerSection = dataclasses.field(default_factory=MagnetometerSection)
    coning: ConingSection = dataclasses.field(default_factory=ConingSection)
    record: RecordSection = dataclasses.field(default_factory=RecordSection)
    viz: VizSection = dataclasses.field(default_factory=VizSection)
    source: str | None = dataclasses.field(default=None, compare=False)

    def __post_init__(self) -> None:
        for sec, cls in SECTIONS.items():
            if not isinstance(getattr(self, sec), cls):
                raise ScenarioError(f"must be a {cls.__name__}, got {type(getattr(self, sec)).__name__}", key=sec)
        if self.output.sample_dt > self.duration:
            raise ScenarioError(
                f"{_fmt(self.output.sample_dt)} s exceeds the run length flight.end - flight.separation_start = "
                f"{_fmt(self.duration)} s; expected a number in (0, {_fmt(self.duration)}] s",
                key="output.sample_dt",
            )
        self._check_hub()

    def _check_hub(self) -> None:
        from ..dynamics.payload import boom_undeformed_inertia, radial_pair

        import numpy as np

        b = self.booms
        pair = radial_pair(
            "boom", along="x", root_offset=b.root_offset, length=b.length, density=b.density, EI=b.EI,
            tip_mass=b.tip_mass, loss_per_cycle=b.loss_per_cycle, n_modes=b.n_modes, plane_offset=b.plane_offset,
        )
        booms_inertia = sum((boom_undeformed_inertia(x) for x in pair), np.zeros((3, 3)))
        hub = np.diag(self.payload.inertia) - booms_inertia
        eig = np.linalg.eigvalsh(hub)
        if eig.min() <= 0.0:
            raise ScenarioError(
                f"{list(self.payload.inertia)} kg m^2 is less than the booms' own inertia "
                f"{np.round(np.diag(booms_inertia), 4).tolist()} kg m^2 allows (hub principal values would be "
                f"{np.round(eig, 4).tolist()}); payload.inertia includes the booms, so it must exceed their "
                "contribution: raise it, or reduce booms.length / booms.density / booms.tip_mass / booms.root_offset",
                key="payload.inertia",
            )

    # ---- convenience -----------------------------------------------------

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def duration(self) -> float:
        """Run length, s after separation (flight.end - flight.separation_start)."""
        return self.flight.end - self.flight.separation_start

    # ---- conversions -----------------------------------------------------

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Nested plain types ({section: {key: value}}), lists for vectors."""
        return {sec: getattr(self, sec).to_dict() for sec in SECTIONS}

    def to_flat(self) -> dict[str, Any]:
        """Dotted keys -> plain values, in file order (as ROS parameter names)."""
        return {f"{sec}.{k}": v for sec, d in self.to_dict().items() for k, v in d.items()}

    def replace(self, **flat: Any) -> "Scenario":
        """A copy with dotted keys changed (``s.replace(**{"tether.tension": 2.0})``), re-validated."""
        merged = self.to_flat()
        for k in flat:
            key_spec(k)
        merged.update(flat)
        return Scenario.from_flat(merged, source=self.source)

    @classmethod
    def from_flat(cls, values: Mapping[str, Any], *, source: str | None = None) -> "Scenario":
        """Build from dotted keys: preset defaults first, then ``values``. Unknown keys are errors."""
        for k in values:
            if k not in _SPECS:
                raise unknown_key_error(k)
        merged = preset_defaults(values.get("payload.preset", _SPECS["payload.preset"][1]))
        merged.update(values)
        sections: dict[str, Any] = {}
        for sec, sec_cls in SECTIONS.items():
            kwargs = {f.name: merged[f"{sec}.{f.name}"] for f in dataclasses.fields(sec_cls)}  # type: ignore[arg-type]
            sections[sec] = sec_cls(**kwargs)
        return cls(**sections, source=source)

    @classmethod
    def from_dict(cls, nested: Mapping[str, Any], *, source: str | None = None) -> "Scenario":
        """Build from a nested (or partly dotted) mapping, as :meth:`to_dict` produces."""
        return cls.from_flat(flatten(nested), source=source)


def flatten(nested: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """{'a': {'b': 1}, 'c.d': 2} -> {'a.b': 1, 'c.d': 2}; duplicate dotted keys are errors."""
    out: dict[str, Any] = {}
    for k, v in nested.items():
        if not isinstance(k, str):
            raise ScenarioError(f"keys must be strings, got {k!r}", key=prefix or None)
        full = f"{prefix}.{k}" if prefix else k
        items = flatten(v, full) if isinstance(v, Mapping) and v else {full: v}
        for kk, vv in items.items():
            if kk in out:
                raise ScenarioError("is given twice", key=kk)
            out[kk] = vv
    return out


# --------------------------------------------------------------------------- documentation


@dataclass(frozen=True, kw_only=True)
class KeyInfo:
    """One row of :func:`describe_keys`.

    default: the value, or {preset: value} when it depends on payload.preset.
    lo, hi: numeric bounds (None if unbounded or not numeric); choices: enum values.
    """

    key: str
    type: str
    default: Any
    range: str
    unit: str
    description: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] = ()

    @property
    def default_text(self) -> str:
        def one(v: Any) -> str:
            if isinstance(v, tuple):
                return "[" + ", ".join(_fmt(x) for x in v) + "]"
            if isinstance(v, bool):
                return "true" if v else "false"
            if isinstance(v, float):
                return _fmt(v)
            return repr(v) if isinstance(v, str) else str(v)

        if isinstance(self.default, dict):
            return ", ".join(f"{p}: {one(v)}" for p, v in self.default.items())
        return one(self.default)


def describe_keys() -> list[KeyInfo]:
    """Every key with type, default, allowed range, unit and description (README / ``--help``)."""
    rows = []
    for key, (spec, default) in _SPECS.items():
        if spec.preset:
            default = {p: PRESETS[p][key] for p in PRESET_NAMES}
        rows.append(
            KeyInfo(
                key=key, type=spec.type_name, default=default, range=spec.range_text(), unit=spec.unit,
                description=spec.doc, lo=spec.lo, hi=spec.hi, choices=spec.choices,
            )
        )
    return rows


def format_keys() -> str:
    """:func:`describe_keys` as a plain-text table."""
    rows = [("key", "type", "default", "unit", "allowed", "description")]
    rows += [(r.key, r.type, r.default_text, r.unit, r.range, r.description) for r in describe_keys()]
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = []
    for r in rows:
        head = "  ".join(c.ljust(w) for c, w in zip(r[:4], widths))
        lines.append(f"{head}  {r[4]}; {r[5]}" if r is not rows[0] else f"{head}  allowed; description")
    return "\n".join(lines)
