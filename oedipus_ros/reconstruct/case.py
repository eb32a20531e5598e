"""One case of the reconstruction, as a sweep runner: calibrate, fly, measure the facts, book the energy.

The runners (:func:`run_screening`, :func:`run_converged`) take a sweep :class:`~oedipus_ros.sweep.CaseTask`
(the case's whole scenario as dotted keys) and return a :class:`~oedipus_ros.sweep.History` whose
``extra`` holds every column of the study's table: the calibration (:mod:`.calibration`), the facts and
the score (:mod:`.facts`), the energy bookkeeping and its split (:mod:`.energy_split`). The sweep
package's engines, table, lock and resume run them.

The line: a case runs on whatever line its scenario names (``line.*`` keys; the energy-bookkept
lumped-line kernel, :func:`~oedipus_ros.scenario.coupled_build.run_energy`, which for ``line.beads`` = 0
is the massless line exactly). The screening runs the study file's screening line (the massless one);
the converged re-run applies :func:`converged_line` on top, the one place that names the converged
line's keys.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..coupled.calibrate import with_brake_and_shutoff
from ..errors import IntegrationError
from ..coupled.kernel import gravity_k
from ..scenario import Scenario
from ..sweep.run import CaseTask, History
from .calibration import (CHECK_UNTIL_T_S, LENGTH_TOLERANCE_M, MAX_CORRECTIONS, TARGET_LENGTH_M, TARGET_STOP_T_S,
                          TIME_TOLERANCE_S, accepted, calibrate_cheap, miss, settled_stop)
from .energy_split import spin_work
from .facts import FactInputs, measure, score

#: The converged line's scenario keys, applied on top of a case for its re-run: 10 segments per transverse
#: wavelength at the spin rate and the line's lowest resolved tension (line.per_wavelength,
#: line.resolved_tension = 0.13 N: h ~ 0.94 m, ~1000 beads from separation; docs/COUPLED.md has its
#: convergence table). A study file's ``converged.set`` replaces it.
CONVERGED_LINE: dict[str, Any] = {"line.per_wavelength": 10}

ENERGY_SPLIT_COLUMNS = ("aft_spin_work_J", "aft_cone_work_J", "forward_attitude_work_J", "forward_spin_work_J",
                        "forward_cone_work_J", "aft_gg_spin_share_J")


def converged_line(flat: dict[str, Any], keys: dict[str, Any] | None = None) -> dict[str, Any]:
    """The case's scenario keys with the converged line's (``keys``, default :data:`CONVERGED_LINE`). The one
    place to point at another line model."""
    return {**flat, **(CONVERGED_LINE if keys is None else keys)}


def _gg_torque_body(tr, k: np.ndarray, vertical: np.ndarray) -> np.ndarray:  # noqa: ANN001
    """3 k (e_b x I e_b) (N m, body frame) of a payload trajectory, e_b the local vertical in its body frame."""
    eb = np.einsum("tba,b->ta", tr.rotation, vertical)
    Ie = np.einsum("tab,tb->ta", tr.inertia, eb)
    return 3.0 * k[:, None] * np.cross(eb, Ie)


def _energy(run) -> dict[str, float]:  # noqa: ANN001
    # the energy bookkeeping's columns: only for a case that ran
    from ..scenario.coupled_build import energy_columns

    e = energy_columns(run)
    hist = run.history
    p = hist.model.params
    k = np.array([gravity_k(float(t), p) for t in hist.t])
    e_v = np.asarray(hist.model.config.gravity.vertical) if hist.model.config.gravity.mode != "none" else np.zeros(3)
    out = dict(e)
    a, f = hist.aft, hist.forward
    ga = _gg_torque_body(a, k, e_v)
    gf = _gg_torque_body(f, k, e_v)
    spin_aft_total = spin_work(hist.t, a.omega, a.h_body)
    out["aft_spin_work_J"] = spin_work(hist.t, a.omega, a.h_body, ga)
    out["aft_gg_spin_share_J"] = spin_aft_total - out["aft_spin_work_J"]
    out["aft_cone_work_J"] = e["aft_attitude_work_J"] - out["aft_spin_work_J"]
    out["forward_attitude_work_J"] = e["forward_attach_work_J"] - (
        e["forward_translational_change_J"] - e["forward_tidal_work_J"] - e["thrust_work_J"])
    out["forward_spin_work_J"] = spin_work(hist.t, f.omega, f.h_body, gf)
    out["forward_cone_work_J"] = out["forward_attitude_work_J"] - out["forward_spin_work_J"]
    return {k2: float(v) for k2, v in out.items()}


def _ends(run, offset: float) -> tuple[float | None, float | None, float | None]:  # noqa: ANN001
    """(thrust shut-off, settled spool stop) flight times (s) and the deployed length there (m)
    (:func:`~.calibration.settled_stop`)."""
    h = run.history
    off = next((e.t for e in h.events if e.kind == "thrust_off"), None)
    stop, ell = settled_stop(h.t, h.length, h.events)
    return (None if off is None else off + offset), (None if stop is None else stop + offset), ell


def run_case(scenario: Scenario) -> tuple[History, dict[str, Any]]:
    """Calibrate ``scenario`` (the cheap model, each attempt checked on the full model's deployment to
    T+:data:`~.calibration.CHECK_UNTIL_T_S`, defect-corrected at most :data:`~.calibration.MAX_CORRECTIONS`
    times), fly the best attempt to the end, accept it on that run and measure it: (the aft payload's
    history for the sweep's own columns, every column of the study's table).

    Every attempt, the first too, flies the deployment only: a first attempt flown to the end was thrown away
    whenever it needed a correction, and on the converged line the flight after the spool stop is the expensive
    part (the slack, snatching line after an off-axis stop; Zener there at ~0.05-0.15 s of flight per CPU s, measured
    on docs/COUPLED.md's reproducer). An attempt accepted at once pays one extra deployment."""
    # in the worker: the scenario's coupled build only where a case runs
    from ..scenario.coupled_build import build_coupled_simulation, run_energy

    sim = build_coupled_simulation(scenario)
    S = sim.flight_time_offset
    check = dataclasses.replace(sim, t_end=min(sim.t_end, CHECK_UNTIL_T_S - S))
    target_t, target_l = TARGET_STOP_T_S - S, TARGET_LENGTH_M
    guess, best = None, None
    cheap_evals, wall, rhs, corrections = 0, 0.0, 0, 0
    for corrections in range(MAX_CORRECTIONS + 1):
        cheap = calibrate_cheap(sim.factory, sim.config, target_time=target_t, target_length=target_l, guess=guess)
        cheap_evals += cheap.evaluations
        config = with_brake_and_shutoff(sim.config, cheap.brake_torque, cheap.shutoff_rate)
        failure = None
        try:
            dep = run_energy(dataclasses.replace(check, config=config))
        except IntegrationError as exc:  # the spool ran out of wire: the full model deploys further
            dep, stop, ell, failure = None, exc.time + S, sim.config.spool.total_length, exc
        else:
            wall += dep.wall_time
            rhs += dep.n_rhs
            _, stop, ell = _ends(dep, S)
        m = miss(stop, ell)
        if best is None or m < best[0]:
            # the check is the whole flight when the flight ends before it; a check that ran out of wire is the whole
            # flight's failure too (the same configuration, the same run up to there)
            best = (m, cheap, config, dep if check.t_end >= sim.t_end else None, failure)
        if m <= 1.0 or stop is None or not cheap.success:
            break
        # defect correction: the cheap model aims off by the full model's defect at the same brake and shut-off
        target_t = (TARGET_STOP_T_S - S) - ((stop - S) - cheap.stop_time)
        target_l = TARGET_LENGTH_M - (ell - cheap.stop_length)
        guess = (cheap.brake_torque, cheap.shutoff_rate)
    _, cheap, config, run, failure = best
    if failure is not None:
        raise failure
    if run is None:
        run = run_energy(dataclasses.replace(sim, config=config))
        wall += run.wall_time
        rhs += run.n_rhs
    off, stop, ell = _ends(run, S)
    ok = accepted(stop, ell)
    hist, lumped = run.history, run.lumped
    T = hist.t + S
    facts = measure(FactInputs(
        T=T, aft_deviation=hist.aft.deviation, aft_coning=hist.aft.coning, forward_deviation=hist.forward.deviation,
        aft_H=hist.aft.h_inertial, r_aft=hist.y[:, 0:3], r_forward=hist.y[:, 6:9], length=hist.length,
        spool_pull=np.interp(hist.t, lumped.t, lumped.spool_pull), distance=hist.distance, field=hist.field,
        start=S, thrust_off=off, stop=stop))
    extra: dict[str, Any] = {
        "brake_torque_Nm": cheap.brake_torque, "shutoff_rate_rad_s": cheap.shutoff_rate,
        "calibration_accepted": bool(ok), "calibration_corrections": corrections,
        "calibration_cheap_evaluations": cheap_evals, "calibration_cheap_ok": bool(cheap.success),
        "stop_time_miss_s": (stop - TARGET_STOP_T_S) if stop is not None else math.nan,
        "stop_length_miss_m": (ell - TARGET_LENGTH_M) if ell is not None else math.nan,
        "beads": run.beads,
        **facts, **score(facts), **_energy(run),
    }
    if not ok:
        extra["score"] = math.inf
        extra["pass_all"] = False
    a, f = hist.aft, hist.forward
    h = History(np.asarray(T), np.asarray(a.deviation), np.asarray(a.coning), np.asarray(a.momentum_offset), wall,
                rhs, forward=(np.asarray(f.deviation), np.asarray(f.coning), np.asarray(f.momentum_offset)),
                extra=extra)
    return h, extra


def _scenario(task: CaseTask) -> Scenario:
    return Scenario.from_flat(task.flat, source=task.source)


def run_screening(task: CaseTask) -> History:
    """Sweep runner: the case on its own (the screening) line."""
    return run_case(_scenario(task))[0]


def run_converged(task: CaseTask) -> History:
    """Sweep runner of the converged re-run: the case's scenario already carries the converged line's keys
    (:func:`converged_line`, applied when the re-run's cases are built)."""
    return run_case(_scenario(task))[0]


# the tolerances the rows are judged by, for the report
ACCEPTANCE = {"length_m": LENGTH_TOLERANCE_M, "time_s": TIME_TOLERANCE_S}
