"""Metrics of a coupled run: both payloads' coning measures and the tether's facts (no rclpy).

Flight time T = t + ``flight_time_offset``. Angles in degrees in the summary,
SI otherwise. "Separation end" is the first spool stop (the brake holding).
Momentum precession: the path length of each payload's inertial H direction
per second, before and after the separation end. The forward payload's cycle:
the dominant period of its momentum offset from the field, from 20 s after
separation to its end. The measures are those of a bag's coupled facts
(:mod:`oedipus_ros.analysis.coupled_facts`), computed by the same helpers.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .coupled_facts import direction_steps_deg, fft_period, force_angles, recoil_speed, time_mean
from .metrics import coning_metrics
from ..coupled.system import CoupledTrajectory


def coupled_summary(tr: CoupledTrajectory, *, flight_time_offset: float = 121.0) -> dict[str, Any]:
    """Machine-readable summary of a coupled run."""
    T = tr.t + flight_time_offset
    out: dict[str, Any] = {}
    for name, p in (("aft", tr.aft), ("forward", tr.forward)):
        out[name] = coning_metrics(T, p.deviation, p.coning, p.momentum_offset).to_dict()
    ev = tr.events
    off = next((e.t for e in ev if e.kind == "thrust_off"), None)
    stop = next((e.t for e in ev if e.kind == "spool_stop"), None)
    ten, ell, ang = tr.tension, tr.length, tr.line_angle
    line: dict[str, Any] = {
        "thrust_off_flight_time_s": None if off is None else off + flight_time_offset,
        "separation_end_flight_time_s": None if stop is None else stop + flight_time_offset,
        "deployed_length_at_end_m": float(np.interp(stop, tr.t, ell)) if stop is not None else float(ell[-1]),
        "deployed_length_final_m": float(ell[-1]),
        "events": {k: sum(e.kind == k for e in ev) for k in sorted({e.kind for e in ev})},
    }
    if off is not None:
        line["tension_just_after_thrust_off_N"] = float(np.interp(off + 1.0, tr.t, ten))
    if off is not None and stop is not None:
        brake = (tr.t > off + 1.0) & (tr.t < stop)
        line["tension_mean_braking_N"] = time_mean(tr.t, ten, brake)
        line["tension_max_braking_N"] = float(ten[brake].max()) if brake.any() else None
        line["tension_1s_before_end_N"] = float(np.interp(stop - 1.0, tr.t, ten))
    if stop is not None:
        after = tr.t > stop
        slack = next((e.t for e in ev if e.kind == "slack" and e.t > stop), None)
        line["first_slack_after_end_flight_time_s"] = None if slack is None else slack + flight_time_offset
        line["recoil_speed_max_m_s"] = recoil_speed(tr.t, tr.distance, after)
        late = tr.t > stop + 50.0
        line["tension_mean_after_end_plus_50s_N"] = time_mean(tr.t, ten, late)
        line["tension_max_after_end_plus_50s_N"] = float(ten[late].max()) if late.any() else None
        line["line_angle_mean_after_end_deg"] = (float(np.degrees(time_mean(tr.t, ang, after)))
                                                 if after.sum() > 1 else None)
    if off is not None and stop is not None:
        # The force the aft payload feels, as the paper's Eq. 11 angles (theta from the field, azimuth phi).
        fa = force_angles(tr.t, tr.force_on("aft"), tr.field, off, stop)
        if fa.t.size > 2:
            line["aft_force_theta_deg"] = fa.theta_stats
            line["aft_force_phi_rate_deg_s"] = fa.phi_rate_deg_s
    for tq in (450.0, 600.0, 800.0):
        line[f"line_angle_T+{tq:g}_deg"] = float(np.degrees(np.interp(tq, T, ang)))
    line["tension_max_N"] = float(ten.max())
    out["tether"] = line
    if stop is not None:
        prec: dict[str, Any] = {}
        for name, p in (("aft", tr.aft), ("forward", tr.forward)):
            step = direction_steps_deg(p.h_inertial)
            before, after = tr.t[1:] <= stop, tr.t[1:] > stop
            prec[f"{name}_during_separation_deg_s"] = float(step[before].sum() / (stop - tr.t[0]))
            if after.any():
                prec[f"{name}_after_separation_deg_s"] = float(step[after].sum() / (tr.t[-1] - stop))
        k = (tr.t > 20.0) & (tr.t < stop)
        if k.sum() > 8:
            prec["forward_momentum_offset_period_s"] = fft_period(tr.t[k], tr.forward.momentum_offset[k])
        out["momentum_precession"] = prec  # mean path rate of each payload's H direction, deg/s
    sim_s = float(tr.t[-1] - tr.t[0])
    out["performance"] = {"simulated_s": sim_s, "wall_time_s": tr.wall_time,
                          "sim_s_per_wall_s": sim_s / tr.wall_time if tr.wall_time > 0 else None,
                          "rhs_evaluations": tr.n_rhs, "aft_modal_dof": tr.model.na, "forward_modal_dof": tr.model.nf}
    return out


def coupled_columns(tr: CoupledTrajectory, *, flight_time_offset: float = 121.0) -> dict[str, np.ndarray]:
    """Time series for CSV (SI units, radians; inertial frame N)."""
    cols = {"flight_time_s": tr.t + flight_time_offset, "t_after_separation_s": tr.t,
            "tension_N": tr.tension, "deployed_length_m": tr.length, "deployed_length_rate_m_s": tr.length_rate,
            "attachment_distance_m": tr.distance, "spool_rate_rad_s": tr.spool_rate, "line_angle_rad": tr.line_angle,
            **{f"line_dir_{a}": tr.line_direction[:, i] for i, a in enumerate("xyz")}}
    for name, p in (("aft", tr.aft), ("forward", tr.forward)):
        cols.update({f"{name}_deviation_rad": p.deviation, f"{name}_coning_half_angle_rad": p.coning,
                     f"{name}_momentum_offset_rad": p.momentum_offset,
                     **{f"{name}_quat_{a}": p.quat[:, i] for i, a in enumerate("xyzw")},
                     **{f"{name}_omega_body_{a}_rad_s": p.omega[:, i] for i, a in enumerate("xyz")}})
    for i, a in enumerate("xyz"):
        cols[f"aft_force_{a}_N"] = tr.force_on("aft")[:, i]
    return cols
