"""docs/RECONSTRUCTION.md and its figures, rendered from :class:`~oedipus_ros.reconstruct.results.Results`.

:func:`write_report` writes the Markdown and the figures (matplotlib figures, no pyplot) and returns the
Markdown; every number comes from the results (computed in :mod:`oedipus_ros.reconstruct.results`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..reconstruct.facts import FACT_GROUPS, FACTS
from ..reconstruct.results import ENERGY_TERMS, SENSITIVITY_OUTPUTS, Results

__all__ = ["write_report", "markdown"]

_GROUP_TEXT = {
    "F0": "thrust phase 12-18 s",
    "F1": "braking tension 0.8-1.0 N after the spike and 1.7-2.0 N before the end",
    "F4": "line 5-10 deg from the field after separation",
    "F5": "forward: ~100 s cycle (85-105 s), mean 5-9 deg, within 7 +- 4 deg to T+800",
    "F6": "aft deviation envelope 30-45 deg at the end of the flight",
    "F7": "aft momentum moves <= 2 deg over T+460..800",
}


def _text(v: Any) -> str:  # noqa: ANN401
    """Text for a table cell (pipes escaped, one line)."""
    return " ".join(str(v).split()).replace("|", "\\|")


def _f(v: Any, fmt: str = ".3g") -> str:  # noqa: ANN401
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        return format(v, fmt)
    return _text(v)


def _inputs_table(res: Results) -> list[str]:
    out = ["| input | range | why |", "|---|---|---|"]
    for i in res.inputs:
        out.append(f"| `{i.name}` | {i.range_text} | {_text(i.why)} |")
    return out


def _facts_table(res: Results) -> list[str]:
    out = ["| fact | sub-fact (column) | band | whose tolerance | the paper | pass fraction |", "|---|---|---|---|---|---|"]
    for f in FACTS:
        out.append(f"| {f.group} | `{f.column}` | {f.lo:g} .. {f.hi:g} | {f.whose} | {_text(f.text)} | "
                   f"{res.subfact_pass_fraction[f.column]:.1%} |")
    out.append("")
    out.append("| fact group | what | pass fraction (analysed cases) | cases | pass fraction (every case run) |")
    out.append("|---|---|---|---|---|")
    for g in FACT_GROUPS:
        out.append(f"| {g} | {_GROUP_TEXT[g]} | **{res.pass_fraction[g]:.1%}** | {res.group_counts[g]} | "
                   f"{res.pass_fraction_any.get(g, math.nan):.1%} |")
    return out


def _case_row(res: Results, r: dict[str, Any]) -> str:
    vals = " | ".join(_f(r.get(i.name), ".4g") for i in res.inputs)
    facts = " | ".join(_f(r.get(f.column), ".3g") for f in FACTS)
    return f"| {r['case_index']} | {_f(r.get('score'), '.2f')} | {facts} | {vals} |"


def _cases_table(res: Results, rows: list[dict[str, Any]]) -> list[str]:
    head = "| case | score | " + " | ".join(f.column for f in FACTS) + " | " + " | ".join(i.name for i in res.inputs) + " |"
    return [head, "|" + "---|" * (2 + len(FACTS) + len(res.inputs)), *(_case_row(res, r) for r in rows)]


def _joint_table(res: Results) -> list[str]:
    out = ["| | " + " | ".join(FACT_GROUPS) + " |", "|---|" + "---|" * len(FACT_GROUPS)]
    for a in FACT_GROUPS:
        cells = []
        for b in FACT_GROUPS:
            if a == b:
                cells.append(f"**{res.group_counts[a]}**")
            else:
                key = (a, b) if (a, b) in res.joint else (b, a)
                cells.append(str(res.joint[key]))
        out.append(f"| {a} | " + " | ".join(cells) + " |")
    return out


def _ranges_table(res: Results) -> list[str]:
    out = ["| input | sampled | surviving min | median | max |", "|---|---|---|---|---|"]
    for i in res.inputs:
        if i.name in res.ranges:
            lo, med, hi, _ = res.ranges[i.name]
            out.append(f"| `{i.name}` | {i.range_text} | {lo:.4g} | {med:.4g} | {hi:.4g} |")
        elif i.choices:
            counts = {str(c): sum(str(r.get(i.name)) == str(c) for r in res.survivors) for c in i.choices}
            out.append(f"| `{i.name}` | {i.range_text} | " + ", ".join(f"{k}: {v}" for k, v in counts.items()) + " | | |")
    return out


def _sensitivity_table(res: Results) -> list[str]:
    if not res.sensitivity:
        return [f"(too few cases for the estimate: {res.sensitivity_n})"]
    cols = list(res.sensitivity)
    out = ["| input | " + " | ".join(f"{SENSITIVITY_OUTPUTS[c]}: delta (S1)" for c in cols) + " |",
           "|---|" + "---|" * len(cols)]
    for i in _sensitivity_inputs(res):
        out.append(f"| `{i.name}` | " + " | ".join(
            f"{res.sensitivity[c][i.name]['delta']:.2f} ± {res.sensitivity[c][i.name]['delta_conf']:.2f} "
            f"({res.sensitivity[c][i.name]['S1']:.2f})" for c in cols) + " |")
    return out


def _sensitivity_inputs(res: Results) -> list[Any]:
    """The inputs the sensitivity covers (a one-choice input is constant: left out)."""
    names = next(iter(res.sensitivity.values()), {})
    return [i for i in res.inputs if i.name in names]


def _acceptance_table(res: Results) -> list[str]:
    out = []
    for name, bins in res.acceptance_by.items():
        out.append(f"| `{name}` bin | cases | accepted | fraction |")
        out.append("|---|---|---|---|")
        for lo, hi, n, a in bins:
            out.append(f"| {lo:.4g} .. {hi:.4g} | {n} | {a} | {a / n:.0%} |" if n else f"| {lo:.4g} .. {hi:.4g} | 0 | 0 | – |")
        out.append("")
    return out


def _verdict_table(res: Results) -> list[str]:
    out = ["| case | screening verdict (" + "".join(g[1] for g in FACT_GROUPS) + ") | score | converged verdict | score | "
           "changed | stop miss (s, m) | beads |", "|---|---|---|---|---|---|---|---|"]
    for v in res.verdicts:
        c, s = v["case"], v["screening"] or {}
        status = c.get("status")
        if status != "ok":
            out.append(f"| {c.get('case_index')} | {v['screening_verdict']} | {_f(s.get('score'), '.2f')} | failed: "
                       f"{_text(str(c.get('error', ''))[:120])} | | | | |")
            continue
        out.append(f"| {c.get('case_index')} | {v['screening_verdict']} | {_f(s.get('score'), '.2f')} | "
                   f"{v['converged_verdict']} | {_f(c.get('score'), '.2f')} | {_f(v['changed'])} | "
                   f"{_f(c.get('stop_time_miss_s'), '.2f')}, {_f(c.get('stop_length_miss_m'), '.2f')} | {c.get('beads')} |")
    return out


def _energy_table(res: Results) -> list[str]:
    rows = [v["case"] for v in res.verdicts if v["case"].get("status") == "ok"]
    if not rows:
        rows = res.survivors[:10]
    out = ["| term (J, separation to the end) | " + " | ".join(f"case {r['case_index']}" for r in rows) + " |",
           "|---|" + "---|" * len(rows)]
    for k, label in ENERGY_TERMS.items():
        out.append(f"| {label} | " + " | ".join(_f(r.get(k), ".3g") for r in rows) + " |")
    return out


def _answer(res: Results) -> list[str]:
    a = res.answer
    t = a["terms"]

    def rng(k: str) -> str:
        s = t.get(k)
        return "–" if s is None else f"{s[1]:.3g} J (range {s[0]:.3g} .. {s[2]:.3g})"

    out = [f"Basis: {a['basis']} ({a['n']} case(s)). Energies are the line's work on each payload over the run "
           "(negative: out of the payload)."]
    out.append(f"- Aft payload: the line's work on its attitude {rng('aft_attitude_work_J')}, of which the spin part "
               f"{rng('aft_spin_work_J')} and the part that can change the coning {rng('aft_cone_work_J')}; its booms "
               f"dissipated {rng('aft_boom_dissipation_J')}; the line's own dissipation {rng('tether_damping_J')}.")
    out.append(f"- Forward payload: the line's work on its attitude {rng('forward_attitude_work_J')} (spin part "
               f"{rng('forward_spin_work_J')}, the rest {rng('forward_cone_work_J')}).")
    if not a["any_pass"]:
        out.append("- **No case meets every flight fact**, so the flight facts as scored here cannot decide where the "
                   "aft payload's extra energy went. The measurement that would: the aft payload's spin-rate history "
                   "during the separation (its magnetometer): an off-axis attachment that radiates at the spin rate "
                   "takes energy and angular momentum in the ratio Omega and spins the payload down (research note "
                   "18, section 4.2), while energy taken at fixed |H| (the coning part above) does not change it.")
    else:
        out.append("- The cases that meet every fact bound the answer by the ranges above.")
    ss = a.get("separation_start")
    if ss is not None:
        out.append(f"- Start of separation over {res.survivors_label}: median T+{ss[1]:.1f} s (range T+{ss[0]:.1f} .. "
                   f"T+{ss[2]:.1f} s).")
    return out


def markdown(res: Results, *, command: str, figures: dict[str, str]) -> str:
    """The report's Markdown (``figures``: name -> relative path)."""
    st = res.study
    lines = ["# Flight reconstruction: which tether hypotheses explain the OEDIPUS-A flight facts", "",
             f"Generated by `{command}` from the study file `{st.path}` and its results tables "
             f"(`{st.output}`, `{st.converged_output}`; `oedipus-reconstruct {st.path} --report-only` rebuilds this "
             "page from them). Do not edit by hand.", "",
             f"**Design**: {st.cases} cases, {'scrambled Sobol' + chr(39) if st.design == 'sobol' else 'Latin hypercube'} "
             f"(scipy.stats.qmc, seed {st.seed}) over {len(st.inputs)} inputs jointly; base scenario "
             f"`{st.scenario_source.name}` with {', '.join(f'`{k}` = {v}' for k, v in st.fixed.items()) or 'nothing'} fixed. "
             f"**Ran: {res.n_ran} of the {st.cases} designed cases** (the design's first {res.n_ran}: a Sobol' prefix, "
             "so a resumed run extends it); failed: "
             f"{res.n_failed}; calibration accepted: {res.n_accepted}.", "",
             "## Inputs", "", *_inputs_table(res), "",
             "## Calibration", "",
             "Each case's brake torque and thrust shut-off rate are fitted on the cheap point-mass deployment "
             "(translation, massless line and spool; the payloads as point masses with their lever arms along their "
             "mean spin axes; `oedipus_ros/coupled/point_mass.py`) so that the spool stops with **958 m deployed "
             "(the unstretched length the spool paid out)** at T+448 s; the mass-centre distance there is reported "
             "(F2). The calibration is accepted only where the full run's first spool stop is within 1 m and 1 s of "
             "that; otherwise the cheap model's targets are shifted by the full run's miss and both are repeated (at "
             "most twice).", "",
             f"Accepted: {res.n_accepted} of {res.n_ran - res.n_failed} cases that ran; corrections needed: "
             + ", ".join(f"{k}: {sum(r.get('calibration_corrections') == k for r in res.accepted_rows)}"
                         for k in range(4)) + ".", "",
             "Why calibrations fail: an attachment off the spin axis changes the line's length at the spin rate by more "
             "than its stretch (~4 cm at 1 N over 900 m), so the massless line goes slack and taut many times and, near "
             "the end, the slow spool sticks and slips again (a hysteresis brake holds up to its torque). The end of "
             "the separation is the *settled* stop (the first spool stop after which less than 1 m is paid out to the "
             "end of the run), and in that regime it jumps with small changes of the brake and shut-off (one case: "
             "965, 973, 981, 976, 963, 966 m, then 790 m, over six corrections): 1 m and 1 s are then finer than the "
             "case's own reproducibility. The acceptance over bins of the inputs that set it:", "",
             *_acceptance_table(res),
             (f"The cases not accepted miss by a median of {res.miss_quantiles[0]:.2g} s and {res.miss_quantiles[2]:.2g} m "
              f"(90 %: {res.miss_quantiles[1]:.2g} s, {res.miss_quantiles[3]:.2g} m). Their facts are in the table and in "
              "the last column of the pass fractions below, and the near-calibrated ones join the analysis when fewer than 30 are accepted (said below)."
              if res.miss_quantiles else ""), "",
             "## The flight facts and their pass fractions", "",
             f"**The analysis below is over {res.basis_label}.**", "",
             "Residual = (value - band centre) / half-width; a fact passes at |residual| <= 1; a case's score is its "
             "largest |residual| (F2 and F3 are reported, not scored). Estimators: `oedipus_ros/reconstruct/facts.py` "
             "(its docstring says what each measures and why). Whose tolerance: *paper* where the paper gives the "
             "band (F4: 7-8 +- 2 deg), *interpretation* where it is a reading of its words (research note 18, "
             "section 1.2).", "", *_facts_table(res), "",
             f"![pass fractions]({figures['pass']})", ""]
    if res.pass_all:
        lines += ["## Cases that meet every fact", "", *_cases_table(res, res.pass_all[:20]), ""]
    else:
        lines += ["## No case meets every fact: the best cases, and which facts conflict", "",
                  *_cases_table(res, res.best), "",
                  "Cases passing each fact group (diagonal) and each pair together:", "", *_joint_table(res), "",
                  ("Pairs never met together although each is met by some case: "
                   + ", ".join(f"{a} with {b}" for a, b in res.conflicts) + ".") if res.conflicts else
                  "No pair of fact groups is exclusive: every pair is met together by some case.", ""]
    lines += ["## Surviving ranges", "", f"Over {res.survivors_label}.", "", *_ranges_table(res), "",
              f"![marginals]({figures['marginals']})", "",
              "## Global sensitivity", "",
              f"SALib's moment-independent delta (with its 95 % confidence half-width) and the first-order Sobol' index "
              f"S1 estimated from the same given sample (`SALib.analyze.delta`; no extra design), over the "
              f"{res.sensitivity_n} analysed screening cases, on the design's unit-cube coordinates (a categorical input "
              "by its coordinate).", "", *_sensitivity_table(res), "",
              f"![sensitivity]({figures['sensitivity']})", "",
              "## Converged re-runs", "",
              f"The best {st.best} cases by screening score, re-run on the converged line (`converged.set` of the study "
              "file; `oedipus_ros/reconstruct/case.py` CONVERGED_LINE), each calibrated again on its own run. Verdict: "
              "one letter per fact group, P = pass.", "", *_verdict_table(res), "",
              "## Energy flow at the attachments", "",
              "For each converged case (J over the whole run). The attachment work splits into the translation's "
              "share and the attitude's (omega . dH); the attitude's into the spin part (omega . H_hat) d|H| (changes "
              "|H| at a fixed coning: what a wave radiated at the spin rate takes) and the rest (at fixed |H|: only it "
              "can raise the coning); `oedipus_ros/reconstruct/energy_split.py`. The flux and the dissipation are given, "
              "not a radiation/damping split.", "", *_energy_table(res), "",
              "## Answer: where did the aft payload's extra energy go, and why not the forward's?", "", *_answer(res), ""]
    return "\n".join(lines)


def _pass_figure(res: Results, path: Path) -> None:
    fig = Figure(figsize=(7, 3.2))
    ax = fig.subplots()
    names = [f.column.split("_")[0] for f in FACTS]
    ax.bar(range(len(FACTS)), [100 * res.subfact_pass_fraction[f.column] for f in FACTS], color="tab:blue")
    ax.set_xticks(range(len(FACTS)), names)
    ax.set_ylabel("pass fraction (%)")
    ax.set_ylim(0, 100)
    ax.set_title(f"flight facts met ({len(res.accepted_rows)} analysed cases)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _marginal_figure(res: Results, path: Path) -> None:
    cont = [i for i in res.inputs if not i.choices]
    ncol = 4
    nrow = max(1, math.ceil(len(cont) / ncol))
    fig = Figure(figsize=(12, 2.3 * nrow))
    axes = np.atleast_1d(fig.subplots(nrow, ncol)).ravel()
    for ax, inp in zip(axes, cont):
        allv = [r[inp.name] for r in res.accepted_rows if isinstance(r.get(inp.name), float)]
        sv = [r[inp.name] for r in res.survivors if isinstance(r.get(inp.name), float)]
        bins = np.geomspace(inp.low, inp.high, 13) if inp.log else np.linspace(inp.low, inp.high, 13)
        ax.hist(allv, bins=bins, color="0.8", label="analysed")
        ax.hist(sv, bins=bins, color="tab:red", label="surviving")
        if inp.log:
            ax.set_xscale("log")
        ax.set_title(inp.name, fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes[len(cont):]:
        ax.set_visible(False)
    if cont:
        axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def _sensitivity_figure(res: Results, path: Path) -> None:
    inputs = _sensitivity_inputs(res)
    fig = Figure(figsize=(8, 0.3 * len(inputs) + 1.5))
    ax = fig.subplots()
    cols = list(res.sensitivity)[:3]
    y = np.arange(len(inputs))
    for j, c in enumerate(cols):
        ax.barh(y + 0.25 * j, [res.sensitivity[c][i.name]["delta"] for i in inputs], height=0.25,
                label=SENSITIVITY_OUTPUTS[c])
    ax.set_yticks(y + 0.25, [i.name for i in inputs], fontsize=7)
    ax.set_xlabel("delta (moment-independent)")
    if cols:
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def write_report(res: Results, doc: Path, *, command: str) -> str:
    """Write ``doc`` (Markdown) and its figures beside it in ``figures/reconstruction_*.png``; returns the text."""
    figdir = doc.parent / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    names = {"pass": "reconstruction_pass.png", "marginals": "reconstruction_marginals.png",
             "sensitivity": "reconstruction_sensitivity.png"}
    _pass_figure(res, figdir / names["pass"])
    _marginal_figure(res, figdir / names["marginals"])
    _sensitivity_figure(res, figdir / names["sensitivity"])
    text = markdown(res, command=command, figures={k: f"figures/{v}" for k, v in names.items()})
    doc.write_text(text + "\n")
    return text
