"""The study's results as data (no plotting): from the screening and converged tables to the report's facts.

Everything the report says is computed here (:func:`analyse`) from the two tables (committed under
docs/reconstruction/, so ``oedipus-reconstruct --report-only`` rebuilds the report without running):

- each fact's pass fraction over the cases whose calibration was accepted (and per sub-fact);
- the cases that meet every fact, or, when none does, the best cases by score, and which facts
  conflict: for each pair of fact groups the cases passing each and both (a pair that is each met by
  some cases but never together conflicts);
- the surviving range of each input (over the cases meeting every fact, or the best
  :data:`BEST_FRACTION` by score when none does, said so);
- global sensitivity from the cases already run: first-order indices S1 by RBD-FAST on the given sample
  (``SALib.analyze.rbd_fast``: the output reordered along each input, its Fourier spectrum's first
  :data:`RBD_HARMONICS` harmonics; ~1 s for 200 cases and 19 inputs, where SALib's delta took ~15-30 s per
  output at 50 cases) and Spearman's rank correlation, on the design's unit-cube coordinates, of the aft
  coning at T+800 and the aft energy terms;
- the converged re-runs: each verdict next to its screening verdict;
- the energy flow at each attachment of the converged cases (and the answer's numbers).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..sweep.table import cell_value, Column
from .facts import FACT_GROUPS, FACTS
from .study import Study, design

BEST_FRACTION = 0.1
#: RBD-FAST's harmonics (SALib's default M = 10)
RBD_HARMONICS = 10
#: The inputs over whose bins the calibration's acceptance is reported, and the number of bins.
ACCEPTANCE_BY = ("aft_attachment_radius_m", "forward_exit_radius_m", "flight.separation_start")
ACCEPTANCE_BINS = 4
#: Fewer accepted calibrations than this: the analysis also takes the near-calibrated cases, whose settled
#: stop is within NEAR_S s and NEAR_M m of the target (the facts F1, F4..F7 change little over such a miss).
MIN_ACCEPTED, NEAR_S, NEAR_M = 30, 10.0, 10.0
#: The outputs whose sensitivity is reported: column -> what it is.
SENSITIVITY_OUTPUTS = {
    "F6_aft_coning_T800_deg": "aft coning half-angle at T+800 (deg)",
    "F6_aft_envelope_T800_deg": "aft deviation envelope T+750..800 (deg)",
    "aft_attitude_work_J": "the line's work on the aft attitude (J)",
    "aft_spin_work_J": "its spin part (J)",
    "aft_cone_work_J": "its coning part (J)",
    "aft_boom_dissipation_J": "aft boom dissipation (J)",
    "tether_damping_J": "line dissipation (J)",
}
#: The facts reported, not scored (F2: the calibration's targets; F3: the paper's own model): column -> what it is.
REPORTED = {
    "F2_stop_T_s": "F2: settled spool stop (flight time, s)",
    "F2_stop_length_m": "F2: deployed length there (m)",
    "F2_stop_mass_centre_distance_m": "F2: mass-centre distance there (m; the paper's 'separation distance')",
    "F3_first_slack_T_s": "F3: first slack after the stop (flight time, s)",
    "F3_recoil_speed_m_s": "F3: largest closing speed of the attachments after the stop (m/s)",
    "F3_tension_mean_after_N": "F3: mean pull from 50 s after the stop (N; the paper: ~0.13 N)",
    "F3_slack_fraction_after": "F3: fraction of that time slack",
    "F3_length_paid_after_stop_m": "F3: length paid out after the stop (m)",
    "F7_aft_H_sweep_before_deg": "F7 (before): the aft momentum's largest swing up to T+450 s (deg)",
    "F5a_period_first_s": "F5: first slow-cycle period of the forward deviation (s)",
    "F5a_period_last_s": "F5: last slow-cycle period up to T+450 s (s)",
}
#: The energy terms of the converged cases' table (J over the whole run): column -> label.
ENERGY_TERMS = {
    "aft_attach_work_J": "aft: line's work at the attachment",
    "aft_attitude_work_J": "aft: of it, on the attitude (omega . dH)",
    "aft_spin_work_J": "aft: its spin part (omega . H_hat) d|H|",
    "aft_cone_work_J": "aft: the rest (can change the coning)",
    "aft_boom_dissipation_J": "aft: boom dissipation",
    "aft_translational_change_J": "aft: translational energy change",
    "forward_attach_work_J": "forward: line's work at the exit",
    "forward_attitude_work_J": "forward: of it, on the attitude",
    "forward_spin_work_J": "forward: its spin part",
    "forward_cone_work_J": "forward: the rest",
    "forward_boom_dissipation_J": "forward: boom dissipation",
    "forward_translational_change_J": "forward: translational energy change",
    "tether_damping_J": "line's own dissipation",
    "brake_work_J": "brake's work",
    "spool_pull_work_J": "line's work on the spool",
    "thrust_work_J": "thrust's work",
}


def read_rows(path: Path, columns: list[Column]) -> list[dict[str, Any]]:
    """The rows of a study table (CSV) typed by ``columns``; [] if the file does not exist."""
    if not path.exists():
        return []
    types = {c.name: c.type for c in columns}
    with path.open(newline="") as fh:
        return [{k: cell_value(v, types.get(k, "str")) for k, v in r.items()} for r in csv.DictReader(fh)]


@dataclass
class Results:
    """What the report shows (see the module docstring); plain data, rendered by reports/reconstruction.py."""

    study: Study
    n_cases: int
    n_ran: int
    n_failed: int
    n_accepted: int
    failures: list[str]
    pass_fraction: dict[str, float]
    subfact_pass_fraction: dict[str, float]
    pass_all: list[dict[str, Any]]
    best: list[dict[str, Any]]
    joint: dict[tuple[str, str], int]
    group_counts: dict[str, int]
    conflicts: list[tuple[str, str]]
    survivors_label: str
    survivors: list[dict[str, Any]]
    ranges: dict[str, tuple[float, float, float, float]]
    sensitivity: dict[str, dict[str, dict[str, float]]]
    sensitivity_n: int
    converged: list[dict[str, Any]]
    verdicts: list[dict[str, Any]]
    accepted_rows: list[dict[str, Any]] = field(repr=False, default_factory=list)
    answer: dict[str, Any] = field(default_factory=dict)
    #: the cases not accepted whose settled stop is within NEAR_S and NEAR_M, and what the analysis is over
    n_near: int = 0
    #: the cases' integration wall time (median s, total s), every attempt of the calibration included
    cost: tuple[float, float] | None = None
    basis_label: str = ""
    #: each fact group's pass fraction over every case that ran, its calibration accepted or not
    pass_fraction_any: dict[str, float] = field(default_factory=dict)
    #: input -> [(lo, hi, cases, accepted)]: the calibration's acceptance over bins of the input
    acceptance_by: dict[str, list[tuple[float, float, int, int]]] = field(default_factory=dict)
    #: fact group -> input -> (min, median, max) over the analysed cases that meet that group (and their count)
    fact_ranges: dict[str, dict[str, tuple[float, float, float]]] = field(default_factory=dict)
    fact_counts: dict[str, int] = field(default_factory=dict)
    #: fact group -> energy term -> (min, median, max) over the analysed cases that meet that group
    fact_terms: dict[str, dict[str, tuple[float, float, float]]] = field(default_factory=dict)
    #: column -> (min, median, max) of the analysed cases
    basis_stats: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    #: |stop miss| quantiles (50, 90 %) of the cases not accepted: (time s, length m)
    miss_quantiles: tuple[float, float, float, float] | None = None
    #: categorical input -> choice -> (analysed cases with it, fact group -> pass fraction among them,
    #: survivors with it)
    by_choice: dict[str, dict[str, tuple[int, dict[str, float], int]]] = field(default_factory=dict)
    #: whether the cases that ran are the design's first n_ran (a prefix) rather than a subset
    ran_prefix: bool = True

    @property
    def inputs(self):  # noqa: ANN201
        return self.study.inputs


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _unit(study: Study, rows: list[dict[str, Any]]) -> np.ndarray:
    """The design's unit-cube coordinates of ``rows`` (by case index)."""
    pts = design(study.with_cases(max(study.cases, 1 + max(r["case_index"] for r in rows))))
    return pts[[r["case_index"] for r in rows]]


def _sensitivity(study: Study, rows: list[dict[str, Any]]) -> tuple[dict[str, dict[str, dict[str, float]]], int]:
    # the sensitivity's libraries only when there are enough cases
    from SALib.analyze import rbd_fast
    from scipy.stats import spearmanr

    if len(rows) < 16:
        return {}, len(rows)
    varied = [j for j, i in enumerate(study.inputs) if not (i.choices and len(i.choices) < 2)]
    X = _unit(study, rows)[:, varied]
    names = [study.inputs[j].name for j in varied]
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    out: dict[str, dict[str, dict[str, float]]] = {}
    for col in SENSITIVITY_OUTPUTS:
        y = np.array([r.get(col) if _finite(r.get(col)) else np.nan for r in rows], dtype=float)
        k = np.isfinite(y)
        if k.sum() < 16 or np.ptp(y[k]) == 0:
            continue
        res = rbd_fast.analyze(problem, X[k], y[k], M=RBD_HARMONICS, num_resamples=100, conf_level=0.95,
                               print_to_console=False, seed=1)
        out[col] = {n: {"S1": float(res["S1"][j]), "S1_conf": float(res["S1_conf"][j]),
                        "rho": float(spearmanr(X[k][:, j], y[k]).statistic)}
                    for j, n in enumerate(problem["names"])}
    return out, len(rows)


def _near(r: dict[str, Any]) -> bool:
    t, m = r.get("stop_time_miss_s"), r.get("stop_length_miss_m")
    return _finite(t) and _finite(m) and abs(t) <= NEAR_S and abs(m) <= NEAR_M


def _rescored(r: dict[str, Any]) -> dict[str, Any]:
    """A row not accepted, with its score and pass_all from its own residuals (the table sets them to inf
    and false for a calibration not accepted)."""
    rs = [r.get(f"r_{f.column}") for f in FACTS]
    out = dict(r)
    out["score"] = max(abs(x) for x in rs) if all(_finite(x) for x in rs) else math.inf
    out["pass_all"] = all(bool(r.get(f"pass_{g}")) for g in FACT_GROUPS)
    return out


def _verdict(r: dict[str, Any]) -> str:
    return "".join("P" if r.get(f"pass_{g}") else "-" for g in FACT_GROUPS)


def analyse(study: Study, screening: list[dict[str, Any]], converged: list[dict[str, Any]]) -> Results:
    """The report's data from the two tables' rows (typed, :func:`read_rows`)."""
    ok = [r for r in screening if r.get("status") == "ok"]
    failed = [r for r in screening if r.get("status") != "ok"]
    accepted = [r for r in ok if r.get("calibration_accepted")]
    near = [_rescored(r) for r in ok if not r.get("calibration_accepted") and _near(r)]
    if len(accepted) >= MIN_ACCEPTED:
        acc, basis_label = accepted, f"the {len(accepted)} cases whose calibration was accepted (1 m, 1 s)"
    else:
        acc = accepted + near
        basis_label = (f"the {len(accepted)} cases whose calibration was accepted (1 m, 1 s) and the {len(near)} "
                       f"near-calibrated ones (settled stop within {NEAR_S:g} s and {NEAR_M:g} m of T+448 s and 958 m), "
                       f"because fewer than {MIN_ACCEPTED} were accepted")
    n = max(len(acc), 1)
    pf = {g: sum(bool(r.get(f"pass_{g}")) for r in acc) / n for g in FACT_GROUPS}
    spf = {f.column: sum(_finite(r.get(f"r_{f.column}")) and abs(r[f"r_{f.column}"]) <= 1 for r in acc) / n
           for f in FACTS}
    pass_all = sorted([r for r in acc if r.get("pass_all")], key=lambda r: r["score"])
    ranked = sorted([r for r in acc if _finite(r.get("score"))], key=lambda r: r["score"])
    counts = {g: sum(bool(r.get(f"pass_{g}")) for r in acc) for g in FACT_GROUPS}
    joint, conflicts = {}, []
    for i, a in enumerate(FACT_GROUPS):
        for b in FACT_GROUPS[i + 1:]:
            joint[(a, b)] = sum(bool(r.get(f"pass_{a}")) and bool(r.get(f"pass_{b}")) for r in acc)
            if counts[a] and counts[b] and not joint[(a, b)]:
                conflicts.append((a, b))
    if pass_all:
        surv, label = pass_all, f"the {len(pass_all)} case(s) that meet every fact"
    else:
        k = max(1, int(math.ceil(BEST_FRACTION * len(ranked))))
        surv, label = ranked[:k], (f"no case meets every fact: the best {k} by score ({BEST_FRACTION:.0%} of the "
                                   f"{len(ranked)} analysed cases)")
    ranges = {}
    for inp in study.inputs:
        if inp.choices:
            continue
        vals = [r[inp.name] for r in surv if _finite(r.get(inp.name))]
        if vals:
            ranges[inp.name] = (float(min(vals)), float(np.median(vals)), float(max(vals)), float(np.mean(vals)))
    sens, sens_n = _sensitivity(study, ok)  # the model's response: every case that ran (see the report)
    by_inputs = {tuple(str(r.get(i.name)) for i in study.inputs): r for r in screening}
    verdicts = []
    for c in converged:
        s = by_inputs.get(tuple(str(c.get(i.name)) for i in study.inputs))
        verdicts.append({"case": c, "screening": s,
                         "screening_verdict": _verdict(s) if s else "?", "converged_verdict": _verdict(c),
                         "changed": (s is None) or any(bool(s.get(f"pass_{g}")) != bool(c.get(f"pass_{g}"))
                                                       for g in FACT_GROUPS)
                         if c.get("status") == "ok" else None})
    res = Results(study=study, n_cases=study.cases, n_ran=len(screening), n_failed=len(failed), n_accepted=len(accepted),
                  failures=[f"case {r['case_index']}: {r.get('error', '')}" for r in failed], pass_fraction=pf,
                  subfact_pass_fraction=spf, pass_all=pass_all, best=ranked[:10], joint=joint, group_counts=counts,
                  conflicts=conflicts, survivors_label=label, survivors=surv, ranges=ranges, sensitivity=sens,
                  sensitivity_n=sens_n, converged=converged, verdicts=verdicts, accepted_rows=acc)
    res.n_near, res.basis_label = len(near), basis_label
    walls = [r["wall_time_s"] for r in screening if _finite(r.get("wall_time_s"))]
    if walls:
        res.cost = (float(np.median(walls)), float(np.sum(walls)))
    res.pass_fraction_any = {g: sum(bool(r.get(f"pass_{g}")) for r in ok) / max(len(ok), 1) for g in FACT_GROUPS}
    for name in ACCEPTANCE_BY:
        inp = next((i for i in study.inputs if i.name == name), None)
        if inp is None or inp.choices:
            continue
        edges = np.linspace(inp.low, inp.high, ACCEPTANCE_BINS + 1)
        bins = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            inside = [r for r in ok if _finite(r.get(name)) and lo <= r[name] < hi + (1e-12 if hi == edges[-1] else 0.0)]
            bins.append((float(lo), float(hi), len(inside), sum(bool(r.get("calibration_accepted")) for r in inside)))
        res.acceptance_by[name] = bins
    rej = [r for r in ok if not r.get("calibration_accepted") and _finite(r.get("stop_time_miss_s"))
           and _finite(r.get("stop_length_miss_m"))]
    if rej:
        ts = np.abs([r["stop_time_miss_s"] for r in rej])
        ls = np.abs([r["stop_length_miss_m"] for r in rej])
        res.miss_quantiles = (float(np.median(ts)), float(np.quantile(ts, 0.9)), float(np.median(ls)),
                              float(np.quantile(ls, 0.9)))
    for g in FACT_GROUPS:
        passing = [r for r in acc if r.get(f"pass_{g}")]
        res.fact_counts[g] = len(passing)
        res.fact_terms[g] = {k: st for k in ENERGY_TERMS if (st := _stats(passing, k)) is not None}
        res.fact_ranges[g] = {i.name: st for i in study.inputs if not i.choices
                              and (st := _stats(passing, i.name)) is not None}
    for col in ("F0_thrust_s", "F1a_tension_after_spike_N", "F1b_tension_before_end_N", "F4_line_angle_deg",
                "F5a_forward_period_s", "F5b_forward_mean_deg", "F6_aft_envelope_T800_deg", "F6_aft_coning_T800_deg",
                "F7_aft_H_motion_deg", *REPORTED, *ENERGY_TERMS):
        if (st := _stats(acc, col)) is not None:
            res.basis_stats[col] = st
    for inp in study.inputs:
        if len(inp.choices) < 2:
            continue
        res.by_choice[inp.name] = {}
        for c in inp.choices:
            mine = [r for r in acc if str(r.get(inp.name)) == str(c)]
            res.by_choice[inp.name][str(c)] = (
                len(mine), {g: sum(bool(r.get(f"pass_{g}")) for r in mine) / max(len(mine), 1) for g in FACT_GROUPS},
                sum(str(r.get(inp.name)) == str(c) for r in surv))
    res.ran_prefix = sorted(r["case_index"] for r in screening) == list(range(len(screening)))
    res.answer = _answer(res)
    return res


def _stats(rows: list[dict[str, Any]], col: str) -> tuple[float, float, float] | None:
    v = [r[col] for r in rows if _finite(r.get(col))]
    if not v:
        return None
    return float(np.min(v)), float(np.median(v)), float(np.max(v))


def _answer(res: Results) -> dict[str, Any]:
    """The numbers of the answer: the energy terms (min, median, max) over the converged cases that were
    accepted, or over the screening survivors when no converged case ran, and the separation start's
    posterior median (over the survivors)."""
    conv_ok = [v["case"] for v in res.verdicts if v["case"].get("status") == "ok" and v["case"].get("calibration_accepted")]
    conv_pass = [r for r in conv_ok if r.get("pass_all")]
    basis_rows, basis = (conv_pass, "the converged re-runs that meet every fact") if conv_pass else (
        (conv_ok, "the converged re-runs (none meets every fact)") if conv_ok else (res.survivors, res.survivors_label))
    out: dict[str, Any] = {"basis": basis, "n": len(basis_rows), "any_pass": bool(res.pass_all) or bool(conv_pass)}
    out["terms"] = {k: _stats(basis_rows, k) for k in ENERGY_TERMS}
    out["separation_start"] = _stats(res.survivors, "flight.separation_start")
    out["survivor_terms"] = {k: _stats(res.survivors, k) for k in ENERGY_TERMS}
    return out
