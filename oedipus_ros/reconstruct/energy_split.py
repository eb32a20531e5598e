"""The energy flow through each attachment, split into what changes the spin and what can change the coning.

The line's power at an attachment point is F . v_p = F . v_c + tau . omega (v_c the payload's mass
centre, tau = rho x F the line's torque, omega the body rate): the translation's share and the
attitude's (omega . dH, dH = tau dt the line's angular impulse). The attitude's share splits once more,
by the direction of H:

    omega . dH = (omega . H_hat) d|H|  +  omega_perp . dH

The first part changes |H| at a fixed angle between the body and H, i.e. the spin: (omega . H_hat) is
dE/d|H| at fixed coning (for a symmetric rigid body E = |H|^2 (cos^2 theta / C + sin^2 theta / A) / 2,
and omega . H_hat = |H| (cos^2 theta / C + sin^2 theta / A)). A wave radiated at the spin rate,
circularly polarised about the spin axis, carries energy and angular momentum in the ratio Omega and
takes only this part (docs/reconstruction/RESEARCH.md, section 4.2). The second part changes the energy at fixed |H|:
only it can raise the coning.

Measured here from samples: the attitude's total share is the run's exact integral (attachment work
minus the work on the mass centre: :func:`oedipus_ros.scenario.coupled_build.energy_columns`); the
spin part is the Stieltjes sum  sum_k (omega . H_hat)_(k+1/2) (|H|_(k+1) - |H|_k) over the samples,
which takes the exact increments of the state function |H| (continuous through every snatch of the
line) against the slowly varying dE/d|H|, minus the gravity gradient's own share
int (omega . H_hat)(H_hat . tau_gg) dt (trapezoid; tau_gg is smooth). The coning part is the rest.
For the forward payload H includes the spool rotor's momentum and omega is the body's rate.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def spin_work(t: NDArray[np.float64], omega_body: NDArray[np.float64], h_body: NDArray[np.float64],
              gg_torque_body: NDArray[np.float64] | None = None) -> float:
    """The spin part of the external torques' work on a payload (J) over the samples ``t`` (s):
    sum (omega . H_hat) d|H| (body-frame rates (n, 3) rad/s and momenta (n, 3) N m s), less the gravity
    gradient's share when its torque (n, 3, N m, body frame) is given."""
    hn = np.linalg.norm(h_body, axis=1)
    rate = np.einsum("ij,ij->i", omega_body, h_body) / hn  # omega . H_hat = dE/d|H| at fixed coning
    w = float(np.sum(0.5 * (rate[1:] + rate[:-1]) * np.diff(hn)))
    if gg_torque_body is not None:
        p = rate * np.einsum("ij,ij->i", h_body, gg_torque_body) / hn
        w -= float(np.trapezoid(p, t))
    return w
