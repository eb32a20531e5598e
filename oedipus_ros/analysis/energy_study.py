"""The energy-transfer study, computed from the sweep tables (no rclpy, no plotting, nothing integrates).

    oedipus-reproduce --energy-only      (renders the study into docs/REPRODUCTION.md)

Reads the tables of ``config/sweeps/energy_*.yaml`` (``oedipus-sweep`` with ``runner: core`` on
coupled_flight: one row per case with both payloads' coning metrics and the energy bookkeeping
of :data:`oedipus_ros.scenario.coupled_build.ENERGY_COLUMNS`) and the optional time histories
(:data:`HISTORIES`), and returns an :class:`EnergyStudy`: the rows with the derived quantities and
the study's answer as data (:class:`EnergyAnswer`). The Markdown and the figures are drawn from it
by :mod:`oedipus_ros.reports.energy`.

Definitions (J, over each row's bookkept window ``energy_from_T_s`` .. T+800 s):

- attitude work of the tether on a payload, W: the attachment work (integral of F . v at the
  attachment point, a state of the lumped-line kernel) minus the work on the payload's mass
  centre (its translational energy change minus the tidal and thrust work, plus the kinetic
  energy leaving the forward payload with its wire), i.e. the integral of (r x F) . omega.
  Check: W equals the change of the payload's rotational + vibrational energy plus its boom
  dissipation (forward: plus its spool's energy change and the brake work, minus the spool
  pull's work) up to the gravity-gradient torque's work; the tables give the largest residual.
- reference: the row of the same table with both attachment points at the mass centres
  (``[0, 0, 0]``) and the other swept values equal: the line then exerts no torque on either
  payload (its coupling to attitude removed) while the deployment is the same.
- extra energy leaving a payload through the tether: -(W - W_ref); extra boom dissipation:
  D - D_ref.
- the flight's measure: the paper's Fig. 3 (and Figs. 7-9) plot the spin axis's angular
  deviation from the field, from the magnetometers; the tables give the deviation (and the
  coning half-angle) at T+800 s. Flight: aft "nearly 40 deg towards the end of the flight",
  forward ~7 deg (the paper's text).
- needed energy: at constant angular momentum H a symmetric prolate payload's rotational energy is
  T = H^2/2 (sin^2 theta / A + cos^2 theta / C), so coning from theta_0 to theta_1 needs
  Delta T = H^2/2 (1/C - 1/A)(sin^2 theta_1 - sin^2 theta_0) taken out of its attitude (rigid-body
  estimate with the scenario's inertias, A the mean transverse moment, H = C Omega / cos theta_0).
- reproducing the flight (:class:`FlightCriterion`): the aft deviation's largest value in the flight
  (its envelope: the flight's "nearly 40 deg towards the end") within [30, 50] deg, with the
  forward's deviation at T+800 s at most 15 deg (flight ~7 deg, "varied only slightly (i.e.,
  several degrees)").
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError

#: sweep name (config/sweeps/energy_<name>.yaml, table energy_<name>.csv) -> what it varies
SWEEPS = {
    "offset": "attachment radial offsets (massless line)",
    "damping": "line damping time (massless line)",
    "beads": "number of beads, beads from the spool stop",
    "beads_separation": "number of beads, beads from separation",
    "loss": "aft boom loss per cycle 10 % / 160 % (massless line)",
    "tolerance": "integrator tolerance: the numerical sensitivity of single runs (massless line)",
    "phase": "aft tip-off nutation phase: an ensemble over an unknown initial condition (massless line)",
}
#: the spread tables: name -> (swept key, what the answer calls it)
SPREADS = {"tolerance": ("coupled.rtol", "Numerical sensitivity"),
           "phase": ("initial.nutation_phase_deg", "Ensemble over the aft tip-off's nutation phase")}
#: optional time series (``oedipus-sim run coupled_flight --energy --csv``), name -> (file, the command's --set)
HISTORIES = {
    "default": ("history_default.csv", ""),
    "aft_offset": ("history_aft_offset.csv",
                   '--set "separation.attachment_aft=[0.18,0,0.5]" --set "separation.attachment_forward=[0,0,-0.6]"'),
}
ATT_A, ATT_F = "separation.attachment_aft", "separation.attachment_forward"
#: the flight's deviations from the field (deg): aft "nearly 40 deg towards the end", forward ~7 deg
FLIGHT_AFT_DEG, FLIGHT_FWD_DEG = 40.0, 7.0
#: line.damping_time of coupled_flight (s): an assumed value, not a measured one
ASSUMED_LINE_DAMPING_TIME_S = 0.05


# --------------------------------------------------------------------------- tables


def _value(text: str) -> Any:  # noqa: ANN401
    if text == "":
        return None
    if text.startswith("["):
        return tuple(float(v) for v in json.loads(text))
    try:
        return float(text)
    except ValueError:
        return text


def load_table(path: Path) -> tuple[list[str], list[dict[str, Any]]]:
    """(swept keys, rows with status ok) of a sweep table (CSV; the swept keys are the columns between
    ``case_index`` and ``status``)."""
    path = Path(path)
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        names = list(reader.fieldnames or [])
        rows = [{k: _value(v) for k, v in r.items()} for r in reader]
    if "case_index" not in names or "status" not in names or "aft_attitude_work_J" not in names:
        raise ParameterError(f"{path}: not a coupled sweep table with the energy columns (oedipus-sweep of a "
                         "config/sweeps/energy_*.yaml)")
    keys = names[names.index("case_index") + 1: names.index("status")]
    return keys, [r for r in rows if r["status"] == "ok"]


def failed_cases(path: Path) -> list[str]:
    """One line per case of a sweep table whose status is not ok: its swept values and the error."""
    path = Path(path)
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        names = list(reader.fieldnames or [])
        keys = names[names.index("case_index") + 1: names.index("status")] if "status" in names else []
        return [", ".join(f"{k}={r[k]}" for k in keys) + f": {r.get('error', '')}" for r in reader if r["status"] != "ok"]


def end_label(v: Any) -> str:  # noqa: ANN401
    """The name of an attachment point (m, body frame): ``[x, y, z]`` (``%g``), ``-`` if not swept. Rows are
    grouped by this label (two points that print alike are one pair of ends)."""
    return "-" if v is None else "[" + ", ".join(f"{x:g}" for x in v) + "]"


def _radial(v: Any) -> float:  # noqa: ANN401
    return float(math.hypot(v[0], v[1])) if v is not None else float("nan")


def _is_ref(r: dict[str, Any]) -> bool:
    return all(abs(x) == 0 for x in (r.get(ATT_A) or (1,))) and all(abs(x) == 0 for x in (r.get(ATT_F) or (1,)))


def derive(keys: list[str], rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows with the derived quantities: radial offsets (m), the forward attitude work and both residuals, and
    the extras against the reference row (same swept values except the attachments). Rows without a
    reference get NaN extras."""
    match = [k for k in keys if k not in (ATT_A, ATT_F)]
    out = []
    for r in rows:
        d = dict(r)
        d["aft_radial_m"], d["forward_radial_m"] = _radial(r.get(ATT_A)), _radial(r.get(ATT_F))
        d["reference"] = _is_ref(r)
        mc = r["forward_translational_change_J"] + r["wire_out_J"] - r["thrust_work_J"] - r["forward_tidal_work_J"]
        d["forward_attitude_work_J"] = r["forward_attach_work_J"] - mc
        d["forward_attitude_residual_J"] = d["forward_attitude_work_J"] - (
            r["forward_rotational_change_J"] + r["forward_vibrational_change_J"] + r["spool_change_J"]
            + r["forward_boom_dissipation_J"] + r["brake_work_J"] - r["spool_pull_work_J"])
        out.append(d)
    refs = {tuple(d.get(k) for k in match): d for d in out if d["reference"]}
    for d in out:
        ref = refs.get(tuple(d.get(k) for k in match))
        nan = float("nan")
        d["aft_extra_out_J"] = -(d["aft_attitude_work_J"] - ref["aft_attitude_work_J"]) if ref else nan
        d["aft_extra_boom_J"] = d["aft_boom_dissipation_J"] - ref["aft_boom_dissipation_J"] if ref else nan
        d["forward_extra_out_J"] = -(d["forward_attitude_work_J"] - ref["forward_attitude_work_J"]) if ref else nan
        d["forward_extra_boom_J"] = d["forward_boom_dissipation_J"] - ref["forward_boom_dissipation_J"] if ref else nan
        d["extra_tether_damping_J"] = d["tether_damping_J"] - ref["tether_damping_J"] if ref else nan
        d["aft_deviation_800_vs_ref_deg"] = d["deviation_T800_deg"] - ref["deviation_T800_deg"] if ref else nan
    return out


def _max_abs(rows: list[dict[str, Any]], key: str) -> float:
    v = [abs(d[key]) for d in rows if d.get(key) is not None and math.isfinite(d[key])]
    return max(v) if v else float("nan")


#: the residual columns whose largest magnitude each table reports (J)
RESIDUALS = ("aft_attitude_residual_J", "forward_attitude_residual_J", "aft_balance_residual_J",
             "forward_balance_residual_J")


@dataclass(frozen=True)
class SweepTable:
    """One sweep table: ``rows`` (status ok) with the derived quantities (:func:`derive`), its swept
    ``keys`` (CSV order), the ``failures`` (one line per failed case) and the largest |residual| (J)
    of each :data:`RESIDUALS` column (NaN if none is finite)."""

    name: str
    keys: list[str]
    rows: list[dict[str, Any]]
    failures: list[str]
    max_abs_residual: dict[str, float]

    @property
    def parameter_keys(self) -> list[str]:
        """The swept keys other than the two attachment points."""
        return [k for k in self.keys if k not in (ATT_A, ATT_F)]


def sweep_table(name: str, keys: list[str], rows: list[dict[str, Any]], failures: list[str] | None = None
                ) -> SweepTable:
    """The :class:`SweepTable` of a loaded table (:func:`load_table`'s keys and ok rows)."""
    derived = derive(keys, rows)
    return SweepTable(name, keys, derived, list(failures or []), {k: _max_abs(derived, k) for k in RESIDUALS})


def load_tables(tables_dir: Path) -> dict[str, SweepTable]:
    """Every ``energy_<name>.csv`` of :data:`SWEEPS` found in ``tables_dir``, in :data:`SWEEPS` order;
    :class:`ParameterError` if there is none."""
    found = {}
    for name in SWEEPS:
        p = Path(tables_dir) / f"energy_{name}.csv"
        if p.exists():
            found[name] = sweep_table(name, *load_table(p), failed_cases(p))
    if not found:
        raise ParameterError(f"no energy_*.csv sweep table in {tables_dir} (run oedipus-sweep config/sweeps/energy_offset.yaml)")
    return found


# --------------------------------------------------------------------------- time histories


@dataclass(frozen=True)
class History:
    """One optional time history (:data:`HISTORIES`): its CSV columns (SI, radians, flight time s) and
    ``facts``: both payloads' deviation and coning (deg) at T+450 / T+800 s, the line's damping and the
    aft rotational energy change over the flight (J)."""

    name: str
    command_set: str
    columns: dict[str, np.ndarray]
    facts: dict[str, float]


def _read_history(path: Path) -> dict[str, np.ndarray]:
    with Path(path).open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) if r[k] not in ("", None) else np.nan for r in rows]) for k in rows[0]}


def _history_facts(h: dict[str, np.ndarray]) -> dict[str, float]:
    T = h["flight_time_s"]
    facts = {f"{p}_deviation_T{t:g}_deg": float(np.degrees(np.interp(t, T, h[f"{p}_deviation_rad"])))
             for p in ("aft", "forward") for t in (450.0, 800.0)}
    facts.update({f"{p}_coning_T{t:g}_deg": float(np.degrees(np.interp(t, T, h[f"{p}_coning_half_angle_rad"])))
                  for p in ("aft", "forward") for t in (450.0, 800.0)})
    facts["tether_damping_J"] = float(h["tether_damping_J"][-1] - h["tether_damping_J"][0])
    facts["aft_rotational_change_J"] = float(h["aft_rotational_J"][-1] - h["aft_rotational_J"][0])
    return facts


def load_histories(tables_dir: Path) -> dict[str, History]:
    """The :data:`HISTORIES` found in ``tables_dir`` (none is an empty dict)."""
    out = {}
    for name, (file, command_set) in HISTORIES.items():
        p = Path(tables_dir) / file
        if p.exists():
            cols = _read_history(p)
            out[name] = History(name, command_set, cols, _history_facts(cols))
    return out


# --------------------------------------------------------------------------- needed energy


def needed_energy(*, inertia: tuple[float, float, float], spin_rate: float, theta0_deg: float,
                  theta1_deg: float) -> float:
    """Rotational energy (J) a symmetric payload must lose at constant H to cone from theta0 to theta1
    (``inertia`` = (A, B, C), C about the spin axis; ``spin_rate`` body spin rate, rad/s)."""
    A, C = 0.5 * (inertia[0] + inertia[1]), inertia[2]
    t0, t1 = math.radians(theta0_deg), math.radians(theta1_deg)
    H = C * spin_rate / math.cos(t0)
    return 0.5 * H * H * (1.0 / C - 1.0 / A) * (math.sin(t1) ** 2 - math.sin(t0) ** 2)


@dataclass(frozen=True)
class NeededEnergy:
    """The energy (J) the aft payload's attitude must lose to cone from its tip-off ``theta0_deg`` to the
    flight's ``theta1_deg`` (:func:`needed_energy`), with the inputs: principal inertias (kg m^2, the third
    about the spin axis) and the body spin rate (rad/s)."""

    inertia: tuple[float, float, float]
    spin_rate: float
    theta0_deg: float
    theta1_deg: float
    joules: float

    @classmethod
    def of(cls, *, inertia: tuple[float, float, float], spin_rate: float, theta0_deg: float,
           theta1_deg: float = FLIGHT_AFT_DEG) -> NeededEnergy:
        inertia = tuple(float(v) for v in inertia)
        return cls(inertia, spin_rate, theta0_deg, theta1_deg,
                   needed_energy(inertia=inertia, spin_rate=spin_rate, theta0_deg=theta0_deg, theta1_deg=theta1_deg))

    @property
    def transverse_inertia(self) -> float:
        """A, the mean transverse moment (kg m^2)."""
        return 0.5 * (self.inertia[0] + self.inertia[1])


# --------------------------------------------------------------------------- the answer


@dataclass(frozen=True)
class FlightCriterion:
    """Reproducing the flight: the aft deviation's largest value in [aft_min_deg, aft_max_deg] and the
    forward's deviation at T+800 s at most forward_max_deg (deg; see the module docstring)."""

    aft_min_deg: float = 30.0
    aft_max_deg: float = 50.0
    forward_max_deg: float = 15.0

    def forward_calm(self, row: dict[str, Any]) -> bool:
        return row["forward_deviation_T800_deg"] <= self.forward_max_deg

    def met(self, row: dict[str, Any]) -> bool:
        return self.aft_min_deg <= row["deviation_max_deg"] <= self.aft_max_deg and self.forward_calm(row)


@dataclass(frozen=True)
class EndsGroup:
    """Rows of one table with the same pair of ends (:func:`end_label`), sorted by ``order_key`` when
    that is given; ``change_J``: largest minus smallest aft extra energy out (J), None if not computed."""

    aft_end: str
    forward_end: str
    rows: list[dict[str, Any]]
    change_J: float | None = None


@dataclass(frozen=True)
class Spread:
    """The spread of single runs over a swept key that should not matter (:data:`SPREADS`): the
    ``values`` of ``key`` in the table and, per pair of ends with an off-axis aft end and at least two
    runs, its rows."""

    name: str
    key: str
    what: str
    values: list[float]
    groups: list[EndsGroup]


@dataclass(frozen=True)
class Loss160:
    """The paper's 160 % aft loss on the coupled flight (energy_loss): its rows with the aft end on the
    axis (or at the mass centre) and off it, the 10 % rows for scale; ``growth_missing``: with the ends on
    the axes the aft deviation stays below the criterion's lower bound."""

    on_axis: list[dict[str, Any]]
    off_axis: list[dict[str, Any]]
    ten_percent: list[dict[str, Any]]
    growth_missing: bool


@dataclass(frozen=True)
class Closest:
    """The case meeting the criterion closest to the flight (least |aft max - 40| + |forward T+800 - 7|),
    the smallest aft radial offset among the cases meeting it (m), the largest |extra out| of a forward
    payload whose line leaves on its axis (J, NaN if none), and whether the line's extra damping exceeds
    the aft booms' extra dissipation in that case (the tether, not the booms, is the sink)."""

    row: dict[str, Any]
    min_aft_radial_m: float
    forward_on_axis_max_out_J: float
    tether_is_the_sink: bool


@dataclass(frozen=True)
class EnergyAnswer:
    """The study's answer as data, every number from the rows. ``rows``: the 10 % rows it is read from
    (every table but the spread tables and energy_loss's 160 % rows); empty if there is none, and then
    every other field is empty."""

    criterion: FlightCriterion
    rows: list[dict[str, Any]]
    hits: list[dict[str, Any]] = field(default_factory=list)
    largest_aft: dict[str, Any] | None = None
    largest_aft_forward_calm: dict[str, Any] | None = None
    aft_most_out: dict[str, Any] | None = None
    aft_most_boom: dict[str, Any] | None = None
    aft_most_out_fraction_of_needed: float | None = None
    forward_most_out: dict[str, Any] | None = None
    forward_deviation_on_axis: list[float] = field(default_factory=list)
    forward_deviation_off_axis: list[float] = field(default_factory=list)
    beads: list[EndsGroup] = field(default_factory=list)
    beads_separation: list[EndsGroup] = field(default_factory=list)
    spreads: list[Spread] = field(default_factory=list)
    loss_160: Loss160 | None = None
    damping: list[dict[str, Any]] = field(default_factory=list)
    closest: Closest | None = None

    @property
    def reproduces_the_flight(self) -> bool:
        """Does any case meet the criterion?"""
        return bool(self.hits)


def _finite(rows: list[dict[str, Any]], key: str) -> list[dict[str, Any]]:
    return [d for d in rows if d.get(key) is not None and math.isfinite(d[key])]


def _beads(table: SweepTable | None) -> list[EndsGroup]:
    """energy_beads: per forward end, the off-axis-aft rows by bead count and the spread of their extra out."""
    out: list[EndsGroup] = []
    if not table or not table.rows:
        return out
    for fv in sorted({d[ATT_F] for d in table.rows if d.get(ATT_F) is not None}):
        s_ = sorted((d for d in table.rows if d[ATT_F] == fv and d["aft_radial_m"] > 0
                     and math.isfinite(d["aft_extra_out_J"])), key=lambda d: d["line.beads"])
        if len(s_) > 1:
            out.append(EndsGroup(end_label(s_[0].get(ATT_A)), end_label(fv), s_,
                                 max(d["aft_extra_out_J"] for d in s_) - min(d["aft_extra_out_J"] for d in s_)))
    return out


def _ends(d: dict[str, Any]) -> tuple[str, str]:
    return end_label(d.get(ATT_A)), end_label(d.get(ATT_F))


def _beads_separation(table: SweepTable | None) -> list[EndsGroup]:
    out: list[EndsGroup] = []
    if not table or not table.rows:
        return out
    for key_ in sorted({_ends(d) for d in table.rows if d["aft_radial_m"] > 0}):
        g = sorted((d for d in table.rows if _ends(d) == key_ and math.isfinite(d["aft_extra_out_J"])),
                   key=lambda d: d["line.beads"])
        if len(g) > 1:
            out.append(EndsGroup(*key_, g, max(d["aft_extra_out_J"] for d in g) - min(d["aft_extra_out_J"] for d in g)))
    return out


def _spreads(tables: dict[str, SweepTable]) -> list[Spread]:
    out = []
    for name, (key, what) in SPREADS.items():
        tab = tables.get(name)
        if not tab or not tab.rows:
            continue
        groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
        for d in tab.rows:
            if d["aft_radial_m"] > 0 and math.isfinite(d["aft_extra_out_J"]):
                groups.setdefault(_ends(d), []).append(d)
        kept = [EndsGroup(a, f, g) for (a, f), g in sorted(groups.items()) if len(g) >= 2]
        if kept:
            vals = sorted({d[key] for d in tab.rows if d.get(key) is not None})
            out.append(Spread(name, key, what, vals, kept))
    return out


def _loss_160(table: SweepTable | None, criterion: FlightCriterion) -> Loss160 | None:
    if not table or not table.rows:
        return None
    hi = [d for d in table.rows if (d.get("booms.loss_per_cycle") or 0.0) > 1.0]
    lo = [d for d in table.rows if 0.0 < (d.get("booms.loss_per_cycle") or 0.0) < 1.0]
    if not (hi and lo):
        return None
    on = [d for d in hi if d["aft_radial_m"] == 0]
    off = [d for d in hi if d["aft_radial_m"] > 0]
    return Loss160(on, off, lo, bool(on and max(d["deviation_max_deg"] for d in on) < criterion.aft_min_deg))


def _damping(table: SweepTable | None) -> list[dict[str, Any]]:
    """energy_damping: the rows with the aft end off the axis and the forward end at its axis, by damping time."""
    if not table or not table.rows:
        return []
    aoff = [d for d in table.rows if d["aft_radial_m"] > 0 and d["forward_radial_m"] == 0
            and math.isfinite(d["aft_extra_out_J"])]
    return sorted(aoff, key=lambda d: d["line.damping_time"])


def _answer(tables: dict[str, SweepTable], need: NeededEnergy, criterion: FlightCriterion) -> EnergyAnswer:
    rows = [d for n, t in tables.items() for d in t.rows
            if n not in SPREADS and (n != "loss" or (d.get("booms.loss_per_cycle") or 0.0) < 1.0)]
    if not rows:
        return EnergyAnswer(criterion, rows)
    hits = [d for d in rows if criterion.met(d)]
    calm = [d for d in rows if criterion.forward_calm(d)]
    out = _finite(rows, "aft_extra_out_J")
    o = max(out, key=lambda d: d["aft_extra_out_J"]) if out else None
    fo = _finite(rows, "forward_extra_out_J")
    closest = None
    if hits:
        h = min(hits, key=lambda d: abs(d["deviation_max_deg"] - FLIGHT_AFT_DEG)
                + abs(d["forward_deviation_T800_deg"] - FLIGHT_FWD_DEG))
        fwd_axis = [abs(d["forward_extra_out_J"]) for d in rows if d.get(ATT_F) and d["forward_radial_m"] == 0
                    and math.isfinite(d["forward_extra_out_J"])]
        closest = Closest(h, min(d["aft_radial_m"] for d in hits), max(fwd_axis) if fwd_axis else float("nan"),
                          h["extra_tether_damping_J"] > h["aft_extra_boom_J"])
    return EnergyAnswer(
        criterion, rows, hits,
        largest_aft=max(rows, key=lambda d: d["deviation_max_deg"]),
        largest_aft_forward_calm=max(calm, key=lambda d: d["deviation_max_deg"]) if calm else None,
        aft_most_out=o,
        aft_most_boom=max(_finite(rows, "aft_extra_boom_J"), key=lambda d: d["aft_extra_boom_J"]) if out else None,
        aft_most_out_fraction_of_needed=o["aft_extra_out_J"] / need.joules if o else None,
        forward_most_out=max(fo, key=lambda d: d["forward_extra_out_J"]) if fo else None,
        forward_deviation_on_axis=[d["forward_deviation_T800_deg"] for d in rows if d["forward_radial_m"] == 0],
        forward_deviation_off_axis=[d["forward_deviation_T800_deg"] for d in rows if d["forward_radial_m"] > 0],
        beads=_beads(tables.get("beads")),
        beads_separation=_beads_separation(tables.get("beads_separation")),
        spreads=_spreads(tables),
        loss_160=_loss_160(tables.get("loss"), criterion),
        damping=_damping(tables.get("damping")),
        closest=closest,
    )


# --------------------------------------------------------------------------- the study


@dataclass(frozen=True)
class EnergyStudy:
    """The study: the tables (name -> :class:`SweepTable`, in :data:`SWEEPS` order), the time
    histories, the needed energy and the answer."""

    tables: dict[str, SweepTable]
    histories: dict[str, History]
    needed: NeededEnergy
    answer: EnergyAnswer

    def table_of(self, row: dict[str, Any]) -> SweepTable | None:
        """The table ``row`` (one of the tables' row objects) belongs to."""
        return next((t for t in self.tables.values() if any(r is row for r in t.rows)), None)


def study(tables: dict[str, SweepTable], needed: NeededEnergy, *, histories: dict[str, History] | None = None,
          criterion: FlightCriterion = FlightCriterion()) -> EnergyStudy:
    """The study of ``tables`` (name -> :class:`SweepTable`, e.g. :func:`load_tables`)."""
    return EnergyStudy(dict(tables), dict(histories or {}), needed, _answer(tables, needed, criterion))
