"""Small energy-transfer study with the lumped-mass tether (issue 12, first honest version; no rclpy).

    python -m oedipus_ros.coupled.lumped_study [N ...]      (default: 0 10)

Protocol: coupled_flight with the massless line through separation (the calibrated
deployment, spool stop at T+448 s), then the line replaced by N beads (on the straight
line between the attachments, velocities interpolated; the wire's mass adds to the
payloads') from the spool stop to T+800 s, Radau rtol 1e-6. Printed per N: the energy
through each attachment (integral of F . v), the aft boom dissipation and rotational
energy change over T+448..T+800, both payloads' coning half-angle and spin-axis
deviation from the field at T+800 (the paper's figures plot the deviation), and the
tether damping. N = 0 is the massless line under the same protocol.
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np

__all__ = ["run_study"]


def run_study(beads: list[int], *, t_end_flight: float = 800.0) -> list[dict]:
    from ..scenario import load_scenario
    from ..scenario.coupled_build import build_coupled_simulation
    from .lumped import LumpedOptions, build_lumped, initial_lumped_state, simulate_lumped
    from .system import simulate_coupled

    sim = build_coupled_simulation(load_scenario("coupled_flight"))
    s = sim.factory(sim.config)
    t_end = t_end_flight - sim.flight_time_offset
    c = simulate_coupled(s.model, s.y0, s.mode0, t_end=t_end, sample_dt=10.0, options=sim.options,
                         stop_at="spool_stop")
    t0 = float(c.t[-1])
    rows = []
    for n in beads:
        lm = dataclasses.replace(build_lumped(s.model, n_beads=n), ell0=float(c.y[-1, 12]))
        y, m = initial_lumped_state(lm, c.y[-1], c.modes[-1])
        tr = simulate_lumped(lm, y, m, t0=t0, t_end=t_end, sample_dt=2.0, options=LumpedOptions(rtol=1e-6, atol=1e-8),
                             field=sim.field)
        e = tr.energy_terms
        a, f = tr.coupled.aft, tr.coupled.forward
        rows.append({
            "beads": n, "stop_flight_time_s": t0 + sim.flight_time_offset, "wall_s": tr.wall_time,
            "aft_attach_energy_J": float(e["attach_power_aft"][-1]),
            "aft_boom_dissipation_J": float(e["boom_dissipation_aft"][-1]),
            "aft_rotational_change_J": float(e["aft_rotational"][-1] - e["aft_rotational"][0]),
            "forward_attach_energy_J": float(e["attach_power_forward"][-1]),
            "tether_damping_J": float(e["tether_damping"][-1]),
            "aft_coning_deg": float(np.degrees(a.coning[-1])), "aft_deviation_deg": float(np.degrees(a.deviation[-1])),
            "forward_coning_deg": float(np.degrees(f.coning[-1])),
            "forward_deviation_deg": float(np.degrees(f.deviation[-1])),
        })
    return rows


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    beads = [int(a) for a in args] or [0, 10]
    rows = run_study(beads)
    keys = list(rows[0])
    print(" | ".join(keys))
    for r in rows:
        print(" | ".join(f"{r[k]:.5g}" if isinstance(r[k], float) else str(r[k]) for k in keys))


if __name__ == "__main__":
    main()
