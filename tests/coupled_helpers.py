"""Shared builders for the coupled-model tests (not a test module)."""

from __future__ import annotations

import math

import numpy as np

from oedipus_ros.coupled import (CoupledConfig, GravityConfig, LineConfig, SeparationConfig, SpoolConfig,
                                 ThrustConfig, build_coupled)
from oedipus_ros.coupled.kernel import OFF
from oedipus_ros.dynamics.integrate import PayloadState, build_model
from oedipus_ros.dynamics.payload import Payload


def point_body(name: str, mass: float, inertia: float = 1.0):
    """A rigid sphere-like body (isotropic inertia): no gravity-gradient torque, no booms."""
    return build_model(Payload(name=name, hub_inertia=((inertia, 0, 0), (0, inertia, 0), (0, 0, inertia)), mass=mass))


def rest_state(n: int = 0) -> PayloadState:
    return PayloadState(0.0, np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3), np.zeros(n), np.zeros(n))


def two_point_masses(*, ma: float = 131.0, mf: float = 84.0, EA: float = 200.0, J: float = 1e-3, brake: float = 100.0,
                     gravity: GravityConfig | None = None, fixed_radius: bool = True, damping: float = 0.0):
    """Two point masses (attachments at the mass centres), no thrust, spool locked by a strong brake."""
    cfg = CoupledConfig(
        line=LineConfig(EA=EA, damping_time=damping),
        spool=SpoolConfig(inertia=J, brake_torque=brake, fixed_radius=fixed_radius),
        thrust=ThrustConfig(force=0.0, shutoff_rate=0.0),
        separation=SeparationConfig(attachment_aft=(0, 0, 0), attachment_forward=(0, 0, 0)),
        gravity=gravity or GravityConfig(mode="none"),
    )
    return build_coupled(point_body("a", ma), point_body("f", mf), cfg)


def relative_state(model, d, ddot, ell: float, sigma: float = 0.0) -> np.ndarray:
    """State vector with the given relative position/velocity (forward minus aft), CM at rest at 0."""
    ma, mf = model.aft_mass, model.forward_mass
    M = ma + mf
    y = np.zeros(model.n_state)
    d, ddot = np.asarray(d, float), np.asarray(ddot, float)
    y[OFF["r_a"]:OFF["r_a"] + 3] = -mf / M * d
    y[OFF["r_f"]:OFF["r_f"] + 3] = ma / M * d
    y[OFF["v_a"]:OFF["v_a"] + 3] = -mf / M * ddot
    y[OFF["v_f"]:OFF["v_f"] + 3] = ma / M * ddot
    y[OFF["ell"]] = ell
    y[OFF["sigma"]] = sigma
    y[model.aft_slice] = rest_state(model.na).vector
    y[model.forward_slice] = rest_state(model.nf).vector
    return y


def separation(tr) -> np.ndarray:
    """Relative position forward minus aft, (T, 3)."""
    return tr.y[:, 6:9] - tr.y[:, 0:3]


def fit_frequency(t: np.ndarray, x: np.ndarray, omega_guess: float) -> float:
    """Angular frequency of x(t) = a + b cos(w t) + c sin(w t) by nonlinear least squares."""
    from scipy.optimize import least_squares

    def res(p):
        w = p[0]
        A = np.column_stack([np.ones_like(t), np.cos(w * t), np.sin(w * t)])
        coef, *_ = np.linalg.lstsq(A, x, rcond=None)
        return (A @ coef - x) / np.abs(x - x.mean()).max()

    sol = least_squares(res, [omega_guess], x_scale=[omega_guess], xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return float(sol.x[0])


DEG = math.pi / 180
