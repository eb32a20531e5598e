"""The paper's statements next to the measured values, as data (no rclpy, no plotting).

The inputs are the runs ``oedipus-reproduce`` records through the node graph (:class:`GraphRun`:
the bag, its loaded topics and :class:`~oedipus_ros.analysis.summary.RunSummary`) and the
sensitivity runs on the dynamics core (:class:`CoreMetrics` per run, :class:`Sensitivity`).
:func:`reproduction_results` returns a :class:`ReproductionResults`: the paper's statements
(:data:`STATEMENTS`, the values its text states) and every number the report quotes, with the
verdicts that are computed. The Markdown is :mod:`oedipus_ros.reports.reproduction`'s.

Degrees, seconds, N m s; flight time T in s after launch.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .bagdata import RunData
from .metrics import value_at
from .summary import RunSummary, dominant_period


@dataclass(frozen=True)
class Statement:
    """One of the paper's statements (with the figure it refers to) and the value it states."""

    claim: str
    paper: str


#: The paper's statements the report checks, in the report's order (Tyc & Han's text).
STATEMENTS = {
    "tipoff": Statement("Aft tip-off at separation ≈ 3.5° (flight, Fig. 3)", "3.5°"),
    "no_tether": Statement("No tether, 10 % loss: coning stays well within 10° (Fig. 5, NASA pre-flight)", "< 10°"),
    "precession": Statement("Tether: H precesses during separation and becomes nearly fixed at T+450 s (Fig. 7, "
                            "attitude studies)", "precession, then fixed"),
    "tether_loss_10": Statement("Tether, 10 % loss: coning grows, but slower than in flight (Fig. 7)", "grows, ≪ 40°"),
    "tether_loss_160": Statement("Tether, 160 % loss: approaches ~40° near T+800 s, good agreement with flight "
                                 "(Fig. 8)", "~40°"),
    "forward_period": Statement("Forward payload: cyclic oscillation, period ≈ 100 s (Fig. 9)", "≈ 100 s"),
    "forward_mean": Statement("Forward payload: mean deviation about constant; flight ≈ 7° (Figs. 3, 9)", "≈ 7°, steady"),
}
#: the flight's aft coning near T+800 s (Fig. 8, deg), the forward period (Fig. 9, s) and mean deviation (deg)
PAPER_CONING_DEG = 40.0
PAPER_FORWARD_PERIOD_S = 100.0
PAPER_FORWARD_DEVIATION_DEG = 7.0
#: the prescribed tension of the paper's tether model during separation (N)
PAPER_TENSION_N = 1.0
#: "the coning grows" on aft_tether: at T+800 s above this factor times the tip-off
GROWTH_FACTOR = 1.1
#: the forward payload's means: over separation (T+121 .. T+450 s) and after it (to T+800 s)
FORWARD_MEAN_SPANS = ((121.0, 450.0), (450.0, 800.0))


# --------------------------------------------------------------------------- the core's sensitivity runs


@dataclass(frozen=True)
class CoreMetrics:
    """One core run: coning half-angle at T+800 s (deg), largest deviation from the field (deg), momentum
    offset at T+450 s (deg), deviation at separation (deg), dominant deviation period over separation (s,
    NaN if none; :func:`~oedipus_ros.analysis.summary.dominant_period`), |H| at separation (N m s)."""

    coning_800: float
    deviation_max: float
    offset_450: float
    deviation_0: float
    period: float
    H: float

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def core_metrics(flight_time: ArrayLike, *, deviation: ArrayLike, coning: ArrayLike, momentum_offset: ArrayLike,
                 h_inertial: ArrayLike, separation: tuple[float, float]) -> CoreMetrics:
    """:class:`CoreMetrics` of a core trajectory: the three measures (rad) and H (inertial, N m s, (N, 3)) at
    the flight times ``flight_time`` (s); ``separation``: (start, end) flight times (s)."""
    T = np.asarray(flight_time, dtype=float)
    deviation, coning = np.asarray(deviation, dtype=float), np.asarray(coning, dtype=float)
    per = dominant_period(T, np.degrees(deviation), separation)
    return CoreMetrics(
        coning_800=float(np.degrees(value_at(T, coning, 800.0))),
        deviation_max=float(np.degrees(deviation.max())),
        offset_450=float(np.degrees(value_at(T, momentum_offset, 450.0))),
        deviation_0=float(np.degrees(deviation[0])),
        period=float(per.period_s) if per is not None else float("nan"),
        H=float(np.linalg.norm(np.asarray(h_inertial)[0])),
    )


@dataclass(frozen=True)
class Sensitivity:
    """The sensitivity studies on the core: aft_tether's coning vs the loss per cycle under both damping
    conventions (``loss[convention][loss]``), forward_tether and aft_tether_damped vs the attachment distance
    a_t (m), aft_tether_damped vs the mode count and the tether angle (deg), aft_free vs the initial attitude,
    and the first mode's damping ratio of aft_tether_damped under each convention (``zeta``)."""

    loss: dict[str, dict[float, CoreMetrics]]
    a_t_forward: dict[float, CoreMetrics]
    a_t_aft: dict[float, CoreMetrics]
    modes: dict[int, CoreMetrics]
    theta: dict[float, CoreMetrics]
    attitude: dict[str, CoreMetrics]
    zeta: dict[str, float]

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """JSON form (docs/reproduction.json): each study's values keyed by their text."""
        out: dict[str, dict[str, Any]] = {
            "loss": {conv: {eta: m.to_dict() for eta, m in v.items()} for conv, v in self.loss.items()}}
        for name in ("a_t_forward", "a_t_aft", "modes", "theta", "attitude"):
            out[name] = {str(k): m.to_dict() for k, m in getattr(self, name).items()}
        out["zeta"] = {str(k): z for k, z in self.zeta.items()}
        return out


# --------------------------------------------------------------------------- the graph runs and the results


@dataclass(frozen=True)
class GraphRun:
    """One flight recorded through the node graph: its bag, the topics loaded from it, their summary and
    the run's wall time (s)."""

    label: str
    bag: Path
    run: RunData
    summary: RunSummary
    wall_s: float


def _mean_deviation(run: RunData, t0: float, t1: float) -> float:
    ct = run.coning_true
    m = (ct.t >= t0) & (ct.t <= t1)
    return float(np.degrees(ct.deviation[m].mean()))


@dataclass(frozen=True)
class ReproductionResults:
    """What the report states: the runs (label -> :class:`GraphRun`), the :class:`Sensitivity`, the paper's
    :data:`STATEMENTS` and the numbers computed from them (deg, s, N m s, m):

    - forward_tether's mean deviation over separation and after it (:data:`FORWARD_MEAN_SPANS`) and its
      |H| (from the core run with a_t = 0.5 m);
    - the attachment distance a 100 s forward period implies, 2 pi H / (100 s x 1 N), and each studied
      a_t's precession period 2 pi H / (a_t x 1 N) (``precession_period_s``);
    - the ratio of the two conventions' damping ratios (paper_eta / energy_fraction);
    - the largest momentum offset of the tethered aft runs;
    - the verdicts: does aft_tether's coning grow (T+800 above :data:`GROWTH_FACTOR` x the tip-off), the
      damped runs' coning at T+800 s over the paper's 40 deg (by run label), the forward means over 7 deg.
    """

    runs: dict[str, GraphRun]
    sensitivity: Sensitivity
    statements: dict[str, Statement]
    forward_mean_deviation_separation_deg: float
    forward_mean_deviation_after_deg: float
    forward_H: float
    implied_attachment_m: float
    precession_period_s: dict[float, float]
    zeta_ratio: float
    offset_max_deg: float
    aft_tether_coning_grows: bool
    coning_over_paper: dict[str, float]
    forward_mean_over_flight: tuple[float, float]

    def summary(self, label: str) -> RunSummary:
        return self.runs[label].summary

    def at(self, label: str, when: int, quantity: str) -> float:
        """A run's true ``quantity`` (deviation | coning | momentum_offset), deg, at T+``when`` s."""
        return self.runs[label].summary.true.metrics.at[f"T+{when}"][f"{quantity}_deg"]

    def maximum(self, label: str, quantity: str) -> float:
        """A run's largest true ``quantity`` (deviation | coning | momentum_offset), deg."""
        return self.runs[label].summary.true.metrics.max[f"{quantity}_deg"]["value"]

    def tipoff(self, label: str) -> float:
        """A run's coning half-angle at separation, deg."""
        return self.runs[label].summary.true.metrics.tipoff_coning_deg


def reproduction_results(runs: dict[str, GraphRun], sensitivity: Sensitivity) -> ReproductionResults:
    """The :class:`ReproductionResults` of the recorded ``runs`` (labels aft_free, aft_tether, aft_tether_damped,
    aft_tether_damped_paper_eta, forward_tether) and the core's ``sensitivity``."""
    def at(k: str, when: int, q: str) -> float:
        return runs[k].summary.true.metrics.at[f"T+{when}"][f"{q}_deg"]

    fwd = runs["forward_tether"].run
    during, after = (_mean_deviation(fwd, *span) for span in FORWARD_MEAN_SPANS)
    H_fwd = sensitivity.a_t_forward[0.5].H
    z = sensitivity.zeta
    return ReproductionResults(
        runs=runs, sensitivity=sensitivity, statements=STATEMENTS,
        forward_mean_deviation_separation_deg=during, forward_mean_deviation_after_deg=after,
        forward_H=H_fwd,
        implied_attachment_m=2 * math.pi * H_fwd / (PAPER_FORWARD_PERIOD_S * PAPER_TENSION_N),
        precession_period_s={a: 2 * math.pi * H_fwd / (a * PAPER_TENSION_N) for a in sensitivity.a_t_forward},
        zeta_ratio=z["paper_eta"] / z["energy_fraction"],
        offset_max_deg=max(runs[k].summary.true.metrics.max["momentum_offset_deg"]["value"]
                           for k in ("aft_tether", "aft_tether_damped")),
        aft_tether_coning_grows=at("aft_tether", 800, "coning")
        > GROWTH_FACTOR * runs["aft_tether"].summary.true.metrics.tipoff_coning_deg,
        coning_over_paper={k: at(k, 800, "coning") / PAPER_CONING_DEG
                           for k in ("aft_tether_damped", "aft_tether_damped_paper_eta")},
        forward_mean_over_flight=(during / PAPER_FORWARD_DEVIATION_DEG, after / PAPER_FORWARD_DEVIATION_DEG),
    )
