"""The deployment alone: translation, massless line and spool, the payloads as point masses.

The calibration's cheap model. It integrates the coupled state of :mod:`.system` with
:func:`.kernel.point_mass_rhs`: the same line kernel (:func:`.line.massless_line`), the same
translation (:func:`.kernel.translation`: thrust, tidal force) and the same events and mode
switches (:class:`.system.CoupledSystem`: taut/slack, thrust shut-off, brake stick/slip), but no
attitude dynamics: both payloads keep the identity attitude and zero rates, so each attachment sits
at its lever arm from its mass centre, fixed in N, and the spool turns on a body that does not
rotate (J sigma_dot = r T_s - brake).

Each payload's body z axis is replaced by its mean over the nutation, (z_b . H) H / |H|^2 at
separation: the lever arms lie along it and the thrust acts along the forward one. That matters
through the tidal force: with the forward payload's 7 deg tip-off its thrust, along the nutating
body axis, tilts the line by ~6 deg towards the local vertical, and the tidal stretching
(3 cos^2 alpha - 1) changes by ~5 %; with the thrust along inertial Z instead, the point-mass
deployment of the default flight stopped 0.8 s earlier with 3.2 m less line (0.09 s and 0.8 m
with gravity off). What it leaves out, and why that is small for the deployment: the attachments'
radial offsets (they turn with the spin; the line length changes by ~ r^2 / (2 L)), the
nutation itself, the reaction of the spool on the forward body's spin (the rotor's inertia
relative to a free body is J C / (C + J), 0.4 % below J) and the attitude's own energy. Whether that is
small enough is decided by the full run, not assumed: the study accepts a calibration only where the
full run's spool stops within 1 m of 958 m and 1 s of T+448 s (:mod:`oedipus_ros.reconstruct.calibration`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..stepping import Stepper
from .config import CoupledConfig
from .kernel import MODE, OFF, W_HOLD, massless_events, point_mass_rhs
from .system import CoupledModel, CoupledOptions, CoupledSystem


def _mean_axis(model: CoupledModel, which: str, y0: NDArray[np.float64]) -> NDArray[np.float64]:
    """The mean of a payload's body z axis over its nutation at separation: (z_b . H_hat) H_hat in N
    (a coning body's spin axis circles its angular momentum H)."""
    # a Trajectory only to read the payloads' state at separation
    from ..dynamics.integrate import Trajectory

    pl = model.aft if which == "aft" else model.forward
    sl = model.aft_slice if which == "aft" else model.forward_slice
    tr = Trajectory(pl, np.zeros(1), np.asarray(y0, dtype=float)[None, sl])
    h = tr.h_inertial[0]
    if which == "forward":  # the spool rotor's momentum J (omega . a + sigma) a; sigma = 0 at separation
        a = tr.rotation[0] @ np.asarray(model.config.spool.axis)
        h = h + model.config.spool.inertia * float(tr.omega[0] @ np.asarray(model.config.spool.axis)) * a
    h_hat = h / np.linalg.norm(h)
    z_b = tr.rotation[0] @ np.array([0.0, 0.0, 1.0])
    return float(z_b @ h_hat) * h_hat


def point_mass_config(config: CoupledConfig, aft_axis: NDArray[np.float64] = np.array([0.0, 0.0, 1.0]),
                      forward_axis: NDArray[np.float64] = np.array([0.0, 0.0, 1.0])) -> CoupledConfig:
    """``config`` as the point-mass model has it, given each payload's mean spin axis in N (``*_axis``,
    length cos of its coning): each attachment reduced to its axial lever arm along that axis, the thrust
    (of direction d in the forward body) along the forward axis with d's axial part, all in N (the
    point-mass model's rotations are the identity)."""
    se, th = config.separation, config.thrust
    za, zf = se.attachment_aft[2], se.attachment_forward[2]
    fa, ff = np.asarray(aft_axis, dtype=float), np.asarray(forward_axis, dtype=float)
    thrust = th.direction[2] * ff
    force = th.force * float(np.linalg.norm(thrust))
    direction = tuple(thrust / np.linalg.norm(thrust)) if force > 0 else th.direction
    return dataclasses.replace(
        config,
        separation=dataclasses.replace(se, attachment_aft=tuple(za * fa), attachment_forward=tuple(zf * ff)),
        thrust=dataclasses.replace(th, force=force, direction=direction))


class PointMassSystem(CoupledSystem):
    """The stepper's model of the point-mass deployment (events and mode switches of :class:`CoupledSystem`)."""

    rhs = staticmethod(point_mass_rhs)
    events = staticmethod(massless_events)
    label = "point-mass deployment"

    def holding(self, t: float, y: NDArray[np.float64]) -> float:
        m = np.array(self.p[MODE: MODE + 4])
        m[2] = 0.0
        p = self.model.p(m)
        work, dy = self.model.work(), np.empty(y.shape[0])
        point_mass_rhs(float(t), np.ascontiguousarray(y, dtype=float), p, work, dy)
        return float(work[W_HOLD])


@dataclass(frozen=True, eq=False)
class PointMassSetup:
    """The point-mass model (its config: :func:`point_mass_config`), its state and mode at separation."""

    model: CoupledModel
    y0: NDArray[np.float64]
    mode0: NDArray[np.float64]


def point_mass_setup(model: CoupledModel, y0: NDArray[np.float64], mode0: NDArray[np.float64]) -> PointMassSetup:
    """The point-mass counterpart of a full model's start (``model``, ``y0``, ``mode0`` at separation): each
    payload's body z axis replaced by its mean over the nutation (:func:`point_mass_config`), the line just
    taut over ``separation.initial_length`` along Z as in the full model, the same mass-centre
    velocities, both payloads at rest in the identity attitude."""
    fa, ff = _mean_axis(model, "aft", y0), _mean_axis(model, "forward", y0)
    pm = dataclasses.replace(model, config=point_mass_config(model.config, fa, ff))
    se = pm.config.separation
    ma, mf = pm.aft_mass, pm.forward_mass
    d = se.initial_length * np.array([0.0, 0.0, 1.0]) + np.asarray(se.attachment_aft) - np.asarray(se.attachment_forward)
    y = np.array(y0, dtype=float)
    y[OFF["r_a"]: OFF["r_a"] + 3] = -mf / (ma + mf) * d
    y[OFF["r_f"]: OFF["r_f"] + 3] = ma / (ma + mf) * d
    for sl in (pm.aft_slice, pm.forward_slice):
        block = np.zeros(sl.stop - sl.start)
        block[3] = 1.0  # quaternion (x, y, z, w) = identity
        y[sl] = block
    return PointMassSetup(pm, y, np.array(mode0, dtype=float))


def deployment_end(setup: PointMassSetup, options: CoupledOptions, t_max: float,
                   settle_m: float | None = None) -> tuple[float, float]:
    """Run the point-mass deployment to its first spool stop: (stop time s after separation, deployed
    length m); without a stop by ``t_max``: (t_max, length there + 1000 m), which pushes a root finder
    towards a stronger brake. Raises :class:`~oedipus_ros.errors.IntegrationError` if the spool runs out.

    ``settle_m`` (m): the *settled* stop instead (:func:`settled_stop`), the run taken to ``t_max``. A spool
    that the line snatches can stop for a moment long before the end and slip again as the line stretches;
    the first stop then jumps to such a moment when a calibrated value crosses a threshold."""
    stepper = Stepper(PointMassSystem(setup.model, setup.mode0), setup.y0, 0.0, options)
    if settle_m is None:
        adv = stepper.advance_to(t_max, stop_at="spool_stop")
        if not adv.stopped:
            return float(t_max), float(stepper.y[OFF["ell"]]) + 1e3
        return float(stepper.t), float(stepper.y[OFF["ell"]])
    stops: list[tuple[float, float]] = []
    while stepper.t < t_max and stepper.advance_to(t_max, stop_at="spool_stop").stopped:
        stops.append((float(stepper.t), float(stepper.y[OFF["ell"]])))
    end = float(stepper.y[OFF["ell"]])
    t, ell = _first_settled(stops, end, settle_m)
    return (t, ell) if t is not None else (float(t_max), end + 1e3)


def _first_settled(stops, end: float, settle_m: float) -> tuple[float | None, float | None]:  # noqa: ANN001
    """The first of the (time, deployed length) ``stops`` after which less than ``settle_m`` m is paid out to the
    run's ``end`` length (m); (None, None) if none."""
    for t, ell in stops:
        if end - ell < settle_m:
            return float(t), float(ell)
    return None, None


def settled_stop(t: NDArray[np.float64], length: NDArray[np.float64], events, settle_m: float  # noqa: ANN001
                 ) -> tuple[float | None, float | None]:
    """The end of the deployment on a run's samples (``t`` s, deployed ``length`` m, its ``events``): the first
    ``spool_stop`` after which the spool pays out less than ``settle_m`` m to the run's end, as (time s on
    ``t``'s clock, deployed length m there); (None, None) when the spool never settles."""
    stops = [(e.t, float(np.interp(e.t, t, length))) for e in events if e.kind == "spool_stop"]
    return _first_settled(stops, float(length[-1]), settle_m)
