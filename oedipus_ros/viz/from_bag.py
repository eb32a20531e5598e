"""Payload geometry from a recorded bag (ROS-free): the model from the bag's manifest, the
state from its topics. Used by ``oedipus-analyze --markers`` and ``--animate``.

The scenario is rebuilt from the manifest's parameters (keys this version does
not know are dropped, with a warning), so the boom list, tether attachment and
field are the recorded run's. The state at a sample time t comes from the
recorded <ns>/attitude, <ns>/boom_modes (matched by joint name),
<ns>/angular_momentum and <ns>/tether/force (the force held over the step
ending at t, as in the visualization node). Sample times are the telemetry
stamps on the grid separation_start + k / rate_hz (integer nanoseconds).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

from ..analysis.bagdata import load_run
from ..bag import BagReader
from ..errors import ParameterError
from ..scenario import build, describe_keys, from_ros_parameters, ScenarioError
from .geometry import GeometryOptions, payload_geometry, PayloadGeometry, PayloadSampler

_NS = 1_000_000_000


@dataclass
class BagStates:
    """The drawable state series of one recorded run (flight time stamps in ns)."""

    path: Path
    namespace: str
    sampler: PayloadSampler
    t_ns: np.ndarray
    quat: np.ndarray
    q: np.ndarray
    H: np.ndarray
    force_t_ns: np.ndarray
    force: np.ndarray
    separation_start_ns: int
    step_ns: int
    warnings: list[str]

    def force_at(self, t_ns: int) -> np.ndarray:
        """The tether force held over the step ending at ``t_ns`` (at separation: the first step's)."""
        if self.force.size == 0:
            return np.zeros(3)
        k = np.searchsorted(self.force_t_ns, t_ns, side="left") - 1  # last stamp < t
        if t_ns == self.separation_start_ns or k < 0:
            k = max(int(np.searchsorted(self.force_t_ns, t_ns, side="left")), 0)
            k = min(k, len(self.force_t_ns) - 1)
        return self.force[k]

    def sample_indices(self, rate_hz: float) -> np.ndarray:
        """Indices of the samples on the grid separation_start + k / rate_hz."""
        if not (np.isfinite(rate_hz) and rate_hz > 0):
            raise ParameterError(f"rate_hz: must be > 0, got {rate_hz}")
        period = int(round(_NS / rate_hz))
        rel = self.t_ns - self.separation_start_ns
        idx = np.nonzero((rel >= 0) & (rel % period == 0))[0]
        if idx.size == 0:
            raise ParameterError(f"{self.path}: no telemetry sample on the {rate_hz:g} Hz grid from separation on")
        return idx


def _scenario(run) -> tuple[object, list[str]]:  # noqa: ANN001

    m = run.manifest or {}
    params = m.get("parameters") if isinstance(m.get("parameters"), dict) else None
    if not params:
        raise ParameterError(f"{run.path}: the bag has no run manifest with the scenario parameters "
                       "(needed for the boom layout)")
    known = {k.key for k in describe_keys()}
    warnings = [f"{run.path}: manifest key {k} is unknown to this version; ignored" for k in params if k not in known]
    flat = {k: (tuple(v) if isinstance(v, list) else v) for k, v in params.items() if k in known}
    try:
        sc = from_ros_parameters(flat, source=f"{run.path} manifest")
        return build(sc), warnings
    except ScenarioError as exc:
        raise ParameterError(f"{run.path}: manifest scenario: {exc}") from None


def load_states(path: str | Path, *, options: GeometryOptions | None = None) -> BagStates:
    """Load everything needed to draw the run in ``path`` (raises :class:`ParameterError` naming what is missing)."""
    keys = ("attitude", "boom_modes", "angular_momentum", "tether_force")
    run = load_run(path, topics=list(keys))
    missing = [k for k in ("attitude", "angular_momentum") if k not in run]
    if missing:
        raise ParameterError(f"{path}: the bag lacks the topic(s) {', '.join(run.resolve(k) for k in missing)}")
    sim, warnings = _scenario(run)
    warnings = list(run.warnings) + warnings
    model = sim.model
    labels = model.coefficients.labels
    att = run["attitude"]
    t_ns = np.round(np.asarray(att.t) * _NS).astype(np.int64)
    quat = att.stack("x", "y", "z", "w")
    Hs = run["angular_momentum"]
    h_t = np.round(np.asarray(Hs.t) * _NS).astype(np.int64)
    H = Hs.stack("x", "y", "z")
    if not np.array_equal(h_t, t_ns):
        common, ia, ih = np.intersect1d(t_ns, h_t, return_indices=True)
        t_ns, quat, H = common, quat[ia], H[ih]
    n = len(labels)
    if n:
        if "boom_modes" not in run:
            raise ParameterError(f"{path}: the bag lacks {run.resolve('boom_modes')} (the model has {n} modal coordinates)")
        bm = run["boom_modes"]
        names = list(getattr(bm, "names", []) or [])
        want = [lab.joint_name for lab in labels]
        if names and names != want:
            pos = {nm: i for i, nm in enumerate(names)}
            if any(w not in pos for w in want):
                raise ParameterError(f"{path}: boom_modes joints {names} do not match the model's {want}")
            cols = [pos[w] for w in want]
        else:
            cols = list(range(n))
        qpos = np.asarray(bm.position)[:, cols]
        b_t = np.round(np.asarray(bm.t) * _NS).astype(np.int64)
        common, ia, ib = np.intersect1d(t_ns, b_t, return_indices=True)
        t_ns, quat, H, qpos = common, quat[ia], H[ia], qpos[ib]
    else:
        qpos = np.zeros((t_ns.size, 0))
    if "tether_force" in run:
        f = run["tether_force"]
        f_t = np.round(np.asarray(f.t) * _NS).astype(np.int64)
        force = f.stack("x", "y", "z")
    else:
        f_t, force = np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        warnings.append(f"{path}: no tether force topic; drawn as zero")
    sc = sim.scenario
    sampler = PayloadSampler(model.payload, labels, tether_attachment=model.tether_attachment, field=sim.field,
                             options=options or GeometryOptions(magnification=sc.viz.magnification))
    return BagStates(Path(path), run.namespace or sc.payload.preset, sampler, t_ns, quat, qpos, H, f_t, force,
                     int(round(sc.flight.separation_start * _NS)), int(round(sc.graph.step * _NS)), warnings)


def geometries(states: BagStates, rate_hz: float) -> Iterator[PayloadGeometry]:
    """The payload's geometry at every sample of the ``rate_hz`` grid, in time order."""
    for i in states.sample_indices(rate_hz):
        t = int(states.t_ns[i])
        yield payload_geometry(states.sampler, t=t / _NS, quat=states.quat[i], q=states.q[i], momentum=states.H[i],
                               tether_force=states.force_at(t))


def analysis_topic_names(path: str | Path) -> list[str]:
    """Every topic of the bag except marker arrays (``*/markers``): what a summary loads.

    Decoding MarkerArray goes through the generic per-message decoder (variable
    lengths), 1.7 s for the 680 arrays of a full flight (measured), and no
    analysis uses it.
    """
    with BagReader(path) as r:
        return [t for t, info in r.topics().items() if info.type_name != "visualization_msgs/msg/MarkerArray"]
