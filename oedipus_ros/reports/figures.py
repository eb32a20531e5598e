"""Paper-style figures of recorded runs (matplotlib, no pyplot: works under any backend, Agg by default).

:func:`plot_runs` draws, for one or several runs overlaid (one colour per run, legend =
scenario name from the manifest, else the file stem):

* deviation of the spin axis from the field, coning half-angle and momentum offset vs
  flight time (T+121 .. T+800 s by default), in degrees -- the paper's Figs. 3, 5, 7, 8, 9.
  Solid: true (``<ns>/coning/true``); dashed / dots: magnetometer only (deviation per
  sample, window fits at the window centres). A dotted vertical line marks separation end.
* the path of the angular momentum direction: the H unit vector projected on the plane
  normal to the field (the inertial X-Y plane for the default field along Z), as
  (offset from the field) x (cos, sin) of its azimuth, in degrees; a triangle marks the
  start, a filled circle the end of separation.

:func:`plot_coupled` draws a coupled run's tension and deployed length, and both payloads'
deviation and coning half-angle, vs flight time.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib import rcParams
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..analysis.bagdata import RunData
from ..analysis.coupled_facts import CoupledFacts
from ..analysis.summary import momentum_path, run_field_direction, timeline


PANELS = (("deviation", "deviation from field (deg)"), ("coning", "coning half-angle (deg)"),
          ("momentum_offset", "momentum offset (deg)"))


def figure_path(path: str | Path) -> Path:
    """The file a figure saved to ``path`` goes to: matplotlib adds its default format's suffix
    (``savefig.format``, png) to a name without one."""
    p = Path(path)
    return p if p.suffix else p.with_name(f"{p.name}.{rcParams['savefig.format']}")


def plot_runs(runs: Sequence[RunData], path: str | Path | None = None, *,
              t_range: tuple[float, float] | None = (121.0, 800.0), show_measured: bool = True,
              title: str | None = None, dpi: int = 120) -> Figure:
    """Figure of ``runs`` (see the module docstring); saved to ``path`` (format from its suffix) if given."""
    fig = Figure(figsize=(13.0, 8.0), layout="constrained")
    gs = fig.add_gridspec(3, 2, width_ratios=(1.7, 1.0))
    axes = {}
    for i, (key, ylabel) in enumerate(PANELS):
        ax = fig.add_subplot(gs[i, 0], sharex=axes.get("deviation"), label=key)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        axes[key] = ax
    axes["momentum_offset"].set_xlabel("flight time T (s after launch)")
    hp = fig.add_subplot(gs[:, 1], label="momentum_path")
    hp.set_title("H direction, projected normal to the field", fontsize="medium")
    hp.set_xlabel("X (deg from field)")
    hp.set_ylabel("Y (deg from field)")
    hp.set_aspect("equal", adjustable="datalim")
    hp.grid(True, alpha=0.3)
    hp.plot([0.0], [0.0], "k+", ms=12, label="_field")

    sep_ends: set[float] = set()
    for i, run in enumerate(runs):
        color = f"C{i % 10}"
        label = run.label
        tl = timeline(run)
        if np.isfinite(tl.separation_end_s):
            sep_ends.add(round(tl.separation_end_s, 6))
        ct = run.coning_true
        if ct is not None and len(ct.t):
            for key, y in (("deviation", ct.deviation), ("coning", ct.coning), ("momentum_offset", ct.momentum_offset)):
                axes[key].plot(ct.t, np.degrees(y), color=color, lw=1.0, label=label)
        if show_measured:
            cm, cw = run.coning_measured, run.coning_window
            if cm is not None and len(cm.t):
                axes["deviation"].plot(cm.t, np.degrees(cm.deviation), color=color, lw=0.6, ls="--", alpha=0.6,
                                       label=f"_meas{i}")
            if cw is not None and len(cw.t):
                axes["coning"].plot(cw.t, np.degrees(cw.coning), ls="none", marker="o", ms=3, color=color,
                                    label=f"_win{i}")
                axes["momentum_offset"].plot(cw.t, np.degrees(cw.momentum_offset), ls="none", marker="o", ms=3,
                                             color=color, label=f"_win{i}")
        ms = run.angular_momentum
        if ms is not None and len(ms.t):
            t, offset, az, _ = momentum_path(ms, run_field_direction(run))
            if len(t):
                od = np.degrees(offset)
                px, py = od * np.cos(az), od * np.sin(az)
                hp.plot(px, py, color=color, lw=1.0, label=label)
                hp.plot(px[:1], py[:1], marker="^", ms=8, color=color, ls="none", label=f"_start{i}")
                if t[0] - 1e-9 <= tl.separation_end_s <= t[-1] + 1e-9:
                    k = int(np.argmin(np.abs(t - tl.separation_end_s)))
                    hp.plot(px[k:k + 1], py[k:k + 1], marker="o", ms=8, color=color, mec="k", ls="none",
                            label=f"_sepend{i}")
    for te in sorted(sep_ends):
        for key, _ in PANELS:
            axes[key].axvline(te, color="0.4", ls=":", lw=1.0, label="_sep")
    if t_range is not None:
        axes["deviation"].set_xlim(*t_range)
    handles, labels = axes["deviation"].get_legend_handles_labels()
    if not handles:
        handles, labels = hp.get_legend_handles_labels()
    style = [Line2D([], [], color="k", lw=1.0), Line2D([], [], color="k", lw=0.6, ls="--", marker="o", ms=3),
             Line2D([], [], color="0.4", ls=":"), Line2D([], [], color="k", marker="^", ls="none"),
             Line2D([], [], color="k", marker="o", mec="k", ls="none")]
    slabels = ["true", "magnetometer only", "separation end", "H at separation start", "H at separation end"]
    fig.legend(handles + style, labels + slabels, fontsize="small", loc="outside lower center",
               ncols=min(len(handles) + len(style), 6))
    fig.suptitle(title or "OEDIPUS-A replay: " + ", ".join(r.label for r in runs))
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=dpi)
    return fig


def plot_coupled(run: RunData, facts: CoupledFacts, out_dir: Path) -> dict[str, str]:
    """Tension, deployed length and both payloads' deviation/coning vs flight time (``run``: the coupled bag
    with both namespaces' ``coning/true``), written to ``out_dir``; returns name -> file name."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {}
    fig = Figure(figsize=(8, 6))
    ax = fig.subplots(2, 1, sharex=True)
    ax[0].plot(facts.t, facts.tension, lw=0.6)
    ax[0].set_ylim(0, 2.5)
    ax[0].set_ylabel("tension (N)")
    ax[0].axvline(facts.separation_end_T_s, color="k", lw=0.5, ls="--")
    ax[0].set_title(f"coupled_flight, graph: tension (clipped at 2.5 N; peak {facts.tension_max_N:.0f} N at separation)",
                    fontsize=10)
    ax[1].plot(facts.t, facts.length)
    ax[1].set_ylabel("deployed length (m)")
    ax[1].set_xlabel("flight time T (s)")
    p = out_dir / "coupled_tension_length.png"
    fig.tight_layout()
    fig.savefig(p, dpi=110)
    files["tension_length"] = p.name
    fig = Figure(figsize=(8, 6))
    ax = fig.subplots(2, 1, sharex=True)
    for i, ns in enumerate(("aft", "forward")):
        ct = run[f"/{ns}/coning/true"]
        ax[i].plot(ct.t, np.degrees(ct["x"]), lw=0.5, label="deviation from the field")
        ax[i].plot(ct.t, np.degrees(ct["y"]), lw=1.0, label="coning half-angle")
        ax[i].set_ylabel(f"/{ns} (deg)")
        ax[i].axvline(facts.separation_end_T_s, color="k", lw=0.5, ls="--")
        ax[i].legend(loc="upper right", fontsize=8)
    ax[1].set_xlabel("flight time T (s)")
    p = out_dir / "coupled_coning.png"
    fig.tight_layout()
    fig.savefig(p, dpi=110)
    files["coning"] = p.name
    return files
