"""``oedipus-reproduce``: regenerate docs/REPRODUCTION.md from runs recorded through the node graph.

    oedipus-reproduce [--out docs] [--bags bags/reproduction] [--coupled-only | --energy-only]

1. Records the paper's four scenarios (aft_free, aft_tether, aft_tether_damped,
   forward_tether) and aft_tether_damped under the paper's literal damping
   term, each through the whole node graph into an MCAP bag.
2. Runs the sensitivity studies on the core (damping convention and loss,
   the unknown attachment distance a_t, mode count, tether angle, initial
   attitude).
3. Computes the paper's statements next to the measured values
   (oedipus_ros.analysis.reproduction) and renders the report and its figures
   (oedipus_ros.reports.reproduction): where they disagree, by how much and why.

4. Records coupled_flight (both payloads on the computed tether) through the
   coupled graph, compares its facts with the flight's and the prescribed model's
   (oedipus_ros.analysis.coupled_facts) and renders the coupled section.
   ``--coupled-only`` regenerates just that section (and its figures) inside an
   existing REPRODUCTION.md.
5. The energy-transfer study from the committed sweep tables
   (oedipus_ros.analysis.energy_study, oedipus_ros.reports.energy);
   ``--energy-only`` regenerates just that section.

Every number in the report comes from these runs; nothing is typed in (the flight facts
quoted are the paper's statements). A graph run that fails ends the command with one line naming
the run, the node and why (exit 3); a bad option or scenario exits 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from ..analysis import energy_study
from ..reports import energy as energy_report
from ..scenario import load_scenario
from ._entry import command

def _energy(tables_dir: Path, out: Path) -> str:
    """The energy study of the sweep tables in ``tables_dir``, its section's markdown (figures to out/figures)."""
    tables = energy_study.load_tables(tables_dir)
    sc = load_scenario("coupled_flight")  # the aft payload whose coning the study explains
    needed = energy_study.NeededEnergy.of(inertia=sc.payload.inertia, spin_rate=2.0 * math.pi * sc.spin.rate_rev_s,
                                          theta0_deg=sc.initial.coning_deg)
    st = energy_study.study(tables, needed, histories=energy_study.load_histories(tables_dir))
    return energy_report.section(st, out / "figures")


@command("oedipus-reproduce", newline=True)
def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="oedipus-reproduce", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="docs", help="directory of REPRODUCTION.md and figures/ (default docs)")
    p.add_argument("--bags", default="bags/reproduction", help="where the bags go (default bags/reproduction)")
    p.add_argument("--coupled-only", action="store_true",
                   help="regenerate only the coupled-flight section (and its figures) in an existing REPRODUCTION.md")
    p.add_argument("--energy-only", action="store_true",
                   help="regenerate only the energy-transfer study's section from the sweep tables in --tables")
    p.add_argument("--tables", default="docs/energy_study",
                   help="the energy_*.csv sweep tables (oedipus-sweep config/sweeps/energy_*.yaml; default docs/energy_study)")
    args = p.parse_args(argv)
    if args.energy_only:
        doc = Path(args.out) / "REPRODUCTION.md"
        section = _energy(Path(args.tables), Path(args.out))
        doc.write_text(energy_report.splice(doc.read_text() if doc.exists() else "# Reproduction\n", section))
        print(f"wrote the energy study section of {doc}", file=sys.stderr)
        return 0
    out, bags = Path(args.out), Path(args.bags)
    out.mkdir(parents=True, exist_ok=True)
    bags.mkdir(parents=True, exist_ok=True)
    # Deferred so that --energy-only does not pay for them: the graph (rclpy), the core's kernels and the
    # reproduction's figures are 2.3 s of imports (3.8 s against the energy study's 1.5 s, medians of 5
    # `python -c "import ..."`).
    from . import _reproduction_runs as runs

    if args.coupled_only:
        runs.rewrite_coupled_section(bags, out)
        return 0
    text, record = runs.full_report(bags, out)
    if Path(args.tables).is_dir():
        text = energy_report.splice(text, _energy(Path(args.tables), out))
    (out / "REPRODUCTION.md").write_text(text)
    (out / "reproduction.json").write_text(json.dumps(record, indent=1, default=str) + "\n")
    print(f"wrote {out / 'REPRODUCTION.md'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
