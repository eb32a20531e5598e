"""The coupled flight's facts from a bag recorded through the coupled graph (no rclpy).

Reads ``/tether/spool`` (deployed length, its rate, tension), ``/tether/line`` (tension,
attachment distance, spool rate), ``/tether/direction``, ``/aft/tether/force_profile`` (the force
on the aft payload at each step start) and both payloads' ``coning/true`` and
``angular_momentum``. Event times come from the samples (20 Hz): the thrust shut-off is the
spool-rate maximum, the end of separation the first sample after it with the spool stopped
(spool rate exactly 0: the brake holding). Definitions as in :mod:`oedipus_ros.coupled.summary`
(the core-run summary) so the two can be compared. Flight time T in s, angles in degrees.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["coupled_facts", "plot_coupled", "deployment_arithmetic"]


def _mean(t: np.ndarray, x: np.ndarray, m: np.ndarray) -> float | None:
    if m.sum() < 2:
        return None
    return float(np.trapezoid(x[m], t[m]) / (t[m][-1] - t[m][0]))


def _path_rate(t: np.ndarray, H: np.ndarray, m: np.ndarray) -> float:
    """Mean path rate of the direction of H over the samples ``m``, deg/s."""
    h = H[m] / np.linalg.norm(H[m], axis=1, keepdims=True)
    step = np.degrees(np.arccos(np.clip(np.sum(h[1:] * h[:-1], 1), -1.0, 1.0)))
    return float(step.sum() / (t[m][-1] - t[m][0]))


def coupled_facts(run: Any, *, field: np.ndarray = np.array([0.0, 0.0, 1.0])) -> dict[str, Any]:  # noqa: ANN401
    """Facts of a coupled run from its bag (:func:`oedipus_ros.analysis.load_run` result)."""
    sp, ln, dr = run["/tether/spool"], run["/tether/line"], run["/tether/direction"]
    t = sp.t
    ell, ell_rate, T = sp["position"][:, 0], sp["velocity"][:, 0], sp["effort"][:, 0]
    L, sigma = ln["y"], ln["z"]
    d = np.stack([dr["x"], dr["y"], dr["z"]], 1)
    ang = np.degrees(np.arccos(np.clip(d @ field, -1.0, 1.0)))
    i_off = int(np.argmax(sigma))
    t_off = float(t[i_off])
    stopped = np.nonzero((np.arange(t.size) > i_off) & (sigma == 0.0))[0]
    i_stop = int(stopped[0]) if stopped.size else t.size - 1
    t_stop = float(t[i_stop])
    out: dict[str, Any] = {"thrust_off_T_s": t_off, "separation_end_T_s": t_stop,
                           "deployed_length_at_end_m": float(ell[i_stop]), "deployed_length_final_m": float(ell[-1])}
    brake = (t > t_off + 1.0) & (t < t_stop)
    out["tension_just_after_thrust_off_N"] = float(np.interp(t_off + 1.0, t, T))
    out["tension_mean_braking_N"] = _mean(t, T, brake)
    out["tension_min_braking_N"] = float(T[brake].min())
    out["tension_max_braking_N"] = float(T[brake].max())
    out["tension_1s_before_end_N"] = float(np.interp(t_stop - 1.0, t, T))
    out["tension_at_T"] = {f"T+{x:g}": float(np.interp(x, t, T)) for x in (130, 150, 200, 250, 300, 350, 400, 440)}
    out["tension_max_N"] = float(T.max())
    after = t > t_stop
    out["recoil_speed_max_m_s"] = float(-np.min(np.gradient(L[after], t[after]))) if after.sum() > 2 else None
    slack = np.nonzero(after & (T == 0.0))[0]
    out["first_slack_after_end_T_s"] = float(t[slack[0]]) if slack.size else None
    late = t > t_stop + 50.0
    out["tension_mean_after_end_plus_50s_N"] = _mean(t, T, late)
    out["slack_fraction_after_end_plus_50s"] = float(np.mean(T[late] == 0.0)) if late.any() else None
    out["line_angle_mean_after_end_deg"] = _mean(t, ang, after)
    out["line_angle_min_max_after_end_deg"] = (float(ang[after].min()), float(ang[after].max())) if after.any() else None
    for ns in ("aft", "forward"):
        H = run[f"/{ns}/angular_momentum"]
        Hv = np.stack([H["x"], H["y"], H["z"]], 1)
        out[f"{ns}_precession_during_deg_s"] = _path_rate(H.t, Hv, H.t <= t_stop)
        out[f"{ns}_precession_after_deg_s"] = _path_rate(H.t, Hv, H.t >= t_stop) if (H.t > t_stop).sum() > 2 else None
        ct = run[f"/{ns}/coning/true"]
        out[f"{ns}_coning_T800_deg"] = float(np.degrees(np.interp(800.0, ct.t, ct["y"])))
        out[f"{ns}_deviation_T800_deg"] = float(np.degrees(np.interp(800.0, ct.t, ct["x"])))
        sep = (ct.t >= ct.t[0] + 20.0) & (ct.t <= t_stop)
        out[f"{ns}_mean_deviation_separation_deg"] = _mean(ct.t, np.degrees(ct["x"]), sep)
        out[f"{ns}_mean_deviation_after_deg"] = _mean(ct.t, np.degrees(ct["x"]), ct.t >= t_stop)
        x = ct["z"][sep] - ct["z"][sep].mean()
        f = np.fft.rfftfreq(int(sep.sum()), float(np.median(np.diff(ct.t[sep]))))
        spec = np.abs(np.fft.rfft(x))
        out[f"{ns}_momentum_offset_period_s"] = float(1.0 / f[1 + int(np.argmax(spec[1:]))])
        x = np.degrees(ct["x"][sep]) - np.degrees(ct["x"][sep]).mean()
        spec = np.abs(np.fft.rfft(x))
        out[f"{ns}_deviation_period_s"] = float(1.0 / f[1 + int(np.argmax(spec[1:]))])
    pr = run["/aft/tether/force_profile"]
    F = np.stack([pr["points[0].positions"][:, i] for i in range(3)], 1)
    n = np.linalg.norm(F, axis=1)
    k = (pr.t > t_off) & (pr.t < t_stop) & (n > 0.05)
    th = np.degrees(np.arccos(np.clip(F[k] @ field / n[k], -1.0, 1.0)))
    ph = np.degrees(np.unwrap(np.arctan2(F[k, 1], F[k, 0])))
    out["aft_force_theta_deg"] = {"mean": float(th.mean()), "min": float(th.min()), "max": float(th.max())}
    out["aft_force_phi_rate_deg_s"] = float(np.polyfit(pr.t[k], ph, 1)[0])
    out["aft_force_phi_span_deg"] = float(ph.max() - ph.min())
    out["_series"] = {"t": t, "T": T, "ell": ell, "ang": ang, "force_t": pr.t[k], "theta": th, "phi": ph}
    return out


def deployment_arithmetic(mu: float, length: float, duration: float) -> dict[str, float]:
    """Relative motion of reduced mass ``mu`` (kg) ending at rest after ``duration`` (s):

    - constant tension: length = (T/mu) duration^2 / 2 -> T = 2 mu length / duration^2;
    - tension rising linearly 1 -> 2 N: v0 = 1.5 N duration / mu, length = (5/6) (1 N) duration^2 / mu.
    """
    return {"mean_tension_N": 2.0 * mu * length / duration**2,
            "initial_speed_m_s": 2.0 * length / duration,
            "length_if_1_to_2_N_m": (5.0 / 6.0) * 1.0 * duration**2 / mu}


def plot_coupled(run: Any, facts: dict[str, Any], out_dir: Path) -> dict[str, str]:  # noqa: ANN401
    """Tension, deployed length and both payloads' deviation/coning vs flight time; returns name -> file."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = facts["_series"]
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {}
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax[0].plot(s["t"], s["T"], lw=0.6)
    ax[0].set_ylim(0, 2.5)
    ax[0].set_ylabel("tension (N)")
    ax[0].axvline(facts["separation_end_T_s"], color="k", lw=0.5, ls="--")
    ax[0].set_title(f"coupled_flight, graph: tension (clipped at 2.5 N; peak {facts['tension_max_N']:.0f} N at separation)",
                    fontsize=10)
    ax[1].plot(s["t"], s["ell"])
    ax[1].set_ylabel("deployed length (m)")
    ax[1].set_xlabel("flight time T (s)")
    p = out_dir / "coupled_tension_length.png"
    fig.tight_layout()
    fig.savefig(p, dpi=110)
    plt.close(fig)
    files["tension_length"] = p.name
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, ns in enumerate(("aft", "forward")):
        ct = run[f"/{ns}/coning/true"]
        ax[i].plot(ct.t, np.degrees(ct["x"]), lw=0.5, label="deviation from the field")
        ax[i].plot(ct.t, np.degrees(ct["y"]), lw=1.0, label="coning half-angle")
        ax[i].set_ylabel(f"/{ns} (deg)")
        ax[i].axvline(facts["separation_end_T_s"], color="k", lw=0.5, ls="--")
        ax[i].legend(loc="upper right", fontsize=8)
    ax[1].set_xlabel("flight time T (s)")
    p = out_dir / "coupled_coning.png"
    fig.tight_layout()
    fig.savefig(p, dpi=110)
    plt.close(fig)
    files["coning"] = p.name
    return files
