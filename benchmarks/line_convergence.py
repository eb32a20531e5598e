"""Convergence of the beaded line in its segment length h: the table the study's converged runs rest on.

    python benchmarks/line_convergence.py [--per-wavelength 10 20 40] [--set KEY=VALUE ...] [--out PATH]
                                          [--wall-limit 3600]

coupled_flight (with the ``--set`` overrides, e.g. line.damping_model=zener, flight.end=...) through the beaded
line from separation (run_energy, its integrator lumped.suggested_options) at each resolution
line.per_wavelength (segments per transverse wavelength at the spin frequency and line.resolved_tension,
0.13 N: 10 is h = 0.94 m; each level halves h if the values double), one process per level, sequentially.
Reported per level, at T+450 s and at the end of the run (T+800 s for the whole flight): aft and forward coning
half-angle and spin-axis deviation from the field (deg), the deployed length (m); the spool-end tension's mean
and maximum during separation (to T+448 s) and its mean and slack fraction after it; the energy terms of the
run (J, energy_columns: attachment work on each payload and on the aft attitude, boom dissipation, line
dissipation, brake work, each payload's translational change, the line's energy change, the insertions'
scheme loss); the CPU time. Then the difference between the two finest levels against the criterion "0.5 deg
or 2 %, whichever is larger" (a fraction of the samples: 0.02 absolute, i.e. 2 % of them). ``--out`` writes the table as Markdown (with the command and the load average).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time

SEPARATION_END = 448.0
CHECKS = (450.0, 800.0)
ENERGY = ("aft_attach_work_J", "forward_attach_work_J", "aft_attitude_work_J", "aft_boom_dissipation_J",
          "tether_damping_J", "brake_work_J", "aft_translational_change_J", "forward_translational_change_J",
          "tether_energy_change_J", "deploy_loss_J")


def _load() -> str:
    with open("/proc/loadavg", encoding="ascii") as f:
        return " ".join(f.read().split()[:3])


def _level(per_wavelength: float, sets: list, q) -> None:  # noqa: ANN001
    import numpy as np

    from oedipus_ros.scenario import load_scenario, parse_set_args
    from oedipus_ros.scenario.coupled_build import build_coupled_simulation, energy_columns, run_energy

    sc = load_scenario("coupled_flight", overrides=parse_set_args([*sets, f"line.per_wavelength={per_wavelength}"]))
    sim = build_coupled_simulation(sc)
    cpu = time.process_time()
    run = run_energy(sim)
    cpu = time.process_time() - cpu
    off = sim.flight_time_offset
    lt = run.lumped
    ft = lt.t + off
    c = lt.coupled
    out = {"per_wavelength": per_wavelength, "segment_length_m": lt.model.segment_length,
           "beads_max": int(lt.n_active.max()), "cpu_s": cpu, "simulated_s": float(lt.t[-1] - lt.t[0]),
           "end_flight_time_s": float(ft[-1])}
    for T in (*[x for x in CHECKS if x < ft[-1] - 1e-6], float(ft[-1])):
        i = int(np.argmin(np.abs(ft - T)))
        tag = f"T+{ft[i]:.0f}"
        out[f"{tag} aft coning deg"] = float(np.degrees(c.aft.coning[i]))
        out[f"{tag} aft deviation deg"] = float(np.degrees(c.aft.deviation[i]))
        out[f"{tag} forward coning deg"] = float(np.degrees(c.forward.coning[i]))
        out[f"{tag} forward deviation deg"] = float(np.degrees(c.forward.deviation[i]))
        out[f"{tag} deployed m"] = float(lt.length[i])
    Ts = lt.tension
    during, after = ft <= SEPARATION_END, ft > SEPARATION_END
    out["tension mean during separation N"] = float(Ts[during].mean()) if during.any() else float("nan")
    out["tension max during separation N"] = float(Ts[during].max()) if during.any() else float("nan")
    out["tension mean after separation N"] = float(Ts[after].mean()) if after.any() else float("nan")
    out["slack fraction after separation"] = float((Ts[after] <= 0).mean()) if after.any() else float("nan")
    cols = energy_columns(run)
    for k in ENERGY:
        out[k] = float(cols[k])
    q.put(out)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--per-wavelength", type=float, nargs="+", default=[10.0, 20.0, 40.0])
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--wall-limit", type=float, default=3600.0, help="wall seconds per level")
    p.add_argument("--out", metavar="PATH", help="write the Markdown table here")
    p.add_argument("--json", metavar="PATH")
    args = p.parse_args()
    load0 = _load()
    rows, missing = [], []
    for n in args.per_wavelength:
        q = mp.Queue()
        proc = mp.Process(target=_level, args=(n, args.sets, q))
        start = time.monotonic()
        proc.start()
        row = None
        while row is None and (proc.is_alive() or not q.empty()) and time.monotonic() - start < args.wall_limit:
            try:
                row = q.get(timeout=2.0)
            except Exception:  # noqa: BLE001 - queue.Empty
                pass
        if proc.is_alive():
            proc.terminate()
        proc.join()
        if row is None:
            missing.append(n)
            continue
        row["wall_s"] = time.monotonic() - start
        rows.append(row)
        print(f"per_wavelength {n:g}: done in {row['wall_s']:.0f} s wall, {row['cpu_s']:.0f} s CPU", file=sys.stderr)
    load1 = _load()
    keys = [k for k in rows[0] if k not in ("per_wavelength",)] if rows else []
    lines = [f"Command: `python benchmarks/line_convergence.py --per-wavelength "
             f"{' '.join(f'{n:g}' for n in args.per_wavelength)}"
             + "".join(f" --set {s}" for s in args.sets) + "`", "",
             f"Load average (1, 5, 15 min) before {load0}, after {load1} (2 shared cores).", ""]
    if missing:
        lines += [f"Not finished within {args.wall_limit:g} s wall: per_wavelength {missing}.", ""]
    lines += ["| quantity | " + " | ".join(f"lambda/{r['per_wavelength']:g}" for r in rows) + " | finest two: |diff| | "
              "criterion | met |", "|---|" + "---|" * (len(rows) + 3)]
    for k in keys:
        vals = [r.get(k, float("nan")) for r in rows]
        cells = [f"{v:.4g}" if isinstance(v, float) else str(v) for v in vals]
        crit = met = diff = ""
        if len(rows) >= 2 and all(isinstance(v, float) for v in vals[-2:]) and not k.endswith(("_s", "cpu_s")) \
                and k not in ("segment_length_m", "beads_max", "simulated_s", "end_flight_time_s"):
            d = abs(vals[-1] - vals[-2])
            if k.endswith(" deg"):
                bound, crit = max(0.5, 0.02 * abs(vals[-1])), "0.5 deg or 2 %"
            elif "fraction" in k:  # a fraction of the samples: 2 % of them, i.e. 0.02 absolute
                bound, crit = 0.02, "0.02 (2 % of the samples)"
            else:
                bound, crit = 0.02 * abs(vals[-1]), "2 %"
            diff, met = f"{d:.3g}", ("yes" if d <= bound else "no")
        lines.append(f"| {k} | " + " | ".join(cells) + f" | {diff} | {crit} | {met} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(rows, f, indent=2)
    return 0 if not missing else 1


if __name__ == "__main__":
    raise SystemExit(main())
