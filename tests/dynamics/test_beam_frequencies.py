"""Boom frequencies against textbook values (independent references).

References: clamped-free Euler-Bernoulli eigenvalues (Blevins, "Formulas for
natural frequency and mode shape", table 8-1); cantilever with tip mass
(Blevins table 8-8 / Laura et al. 1974: lambda_1 = 1.41996 at mu = 0.5,
1.24792 at mu = 1); rotating cantilever without hub radius (Wright et al. 1982,
Yoo & Shin 1998: out-of-plane omega-bar_1 = 3.6816 at Omega-bar = 1, in-plane
3.5432) and the Southwell coefficient growth with hub radius, kappa_1 ~ 1.1933 +
1.571 R/L (the first-mode Rayleigh value (1/2) int (1 - xi^2) phi'^2 + (R/L)
int (1 - xi) phi'^2).
"""

from __future__ import annotations

import numpy as np
import pytest

from oedipus_ros.dynamics import Payload, build_model, clamped_free_eigenvalues, radial_pair
from oedipus_ros.dynamics.modal import clamped_hub_modes


def _cantilever(n_modes: int, *, tip: float = 0.0, hub_radius: float = 0.0):
    """Unit cantilever pair (EI = rho = l = 1) on a heavy hub, so omega-bar = omega."""
    booms = radial_pair("b", along="x", root_offset=hub_radius, length=1.0, density=1.0, EI=1.0,
                        tip_mass=tip, n_modes=n_modes)
    return build_model(Payload(name="beam", hub_inertia=((1e3, 0, 0), (0, 1e3, 0), (0, 0, 1e3)), booms=booms))


def test_clamped_free_eigenvalues_textbook():
    """lambda_n = 1.87510, 4.69409, 7.85476 (Blevins); the roots themselves to 1e-5."""
    np.testing.assert_allclose(clamped_free_eigenvalues(3), [1.87510, 4.69409, 7.85476], atol=1e-5)


def test_nonspinning_frequencies_within_0p1_percent():
    """Hub held still: omega_n = lambda_n^2 sqrt(EI/(rho l^4)) within 0.1 %."""
    modes = clamped_hub_modes(_cantilever(4), 0.0)
    # 2 booms x 2 directions share each frequency.
    lam = np.sqrt(modes.omega[::4][:3])
    np.testing.assert_allclose(lam, [1.87510, 4.69409, 7.85476], rtol=1e-3)


@pytest.mark.parametrize(("mu", "lam1"), [(0.5, 1.41996), (1.0, 1.24792)])
def test_tip_mass_first_eigenvalue(mu, lam1):
    """Tip mass ratio mu = m/(rho l): lambda_1 within 0.3 % with 8 comparison functions.

    Clamped-free shapes are not the tip-mass modes, so this also tests the
    full (non-diagonal) mass matrix and its convergence: the Rayleigh-Ritz
    estimate must approach the exact value from above.
    """
    lams = [np.sqrt(clamped_hub_modes(_cantilever(n, tip=mu), 0.0).omega[0]) for n in (2, 4, 8)]
    assert lams[0] >= lams[1] >= lams[2] >= lam1 * (1 - 1e-6)  # Ritz bound, monotone
    assert abs(lams[-1] / lam1 - 1) < 3e-3


def test_spinning_cantilever_southwell_values():
    """Omega-bar = 1, no hub radius: out-of-plane 3.6816, in-plane 3.5432 within 0.3 %."""
    modes = clamped_hub_modes(_cantilever(6), 1.0)
    first_out = min(w for w, p in zip(modes.omega, modes.plane) if p == "out-of-plane")
    first_in = min(w for w, p in zip(modes.omega, modes.plane) if p == "in-plane")
    assert abs(first_out / 3.6816 - 1) < 3e-3
    assert abs(first_in / 3.5432 - 1) < 3e-3


def test_southwell_coefficient_grows_with_hub_radius():
    """kappa_1 = (omega^2 - omega_0^2) / Omega^2 ~ 1.1933 + 1.571 R/L (slow spin, first mode)."""
    spin = 1e-2
    w0 = clamped_free_eigenvalues(1)[0] ** 2
    for R in (0.0, 0.25, 0.5, 1.0):
        modes = clamped_hub_modes(_cantilever(6, hub_radius=R), spin)
        out = min(w for w, p in zip(modes.omega, modes.plane) if p == "out-of-plane")
        kappa = (out**2 - w0**2) / spin**2
        assert abs(kappa - (1.1933 + 1.571 * R)) < 2e-3 * (1 + R), (R, kappa)


def test_in_plane_softening_is_one_omega_squared():
    """In-plane omega^2 = out-of-plane omega^2 - Omega^2 for a radial boom (centrifugal softening)."""
    spin = 0.7
    modes = clamped_hub_modes(_cantilever(6, hub_radius=0.3), spin)
    out = min(w for w, p in zip(modes.omega, modes.plane) if p == "out-of-plane")
    inp = min(w for w, p in zip(modes.omega, modes.plane) if p == "in-plane")
    assert abs((out**2 - inp**2) / spin**2 - 1.0) < 1e-6


def test_axial_boom_frequencies_split_by_spin_rate():
    """An isotropic boom along the spin axis is an isotropic oscillator seen from a frame
    rotating at Omega: its body-frame frequencies are |omega_0 +/- Omega| (e.g. Meirovitch,
    Methods of Analytical Dynamics, rotating-frame gyroscopic systems), however soft it is:
    K - Omega^2 M < 0 here, yet the Coriolis coupling keeps it stable."""
    from oedipus_ros.dynamics import axial_boom

    boom = axial_boom("mast", sign=1.0, root_offset=0.3, length=2.0, density=0.2, EI=0.05, n_modes=1)
    model = build_model(Payload(name="mast", hub_inertia=((40.0, 0, 0), (0, 40.0, 0), (0, 0, 8.0)), booms=(boom,)))
    spin = 4.46
    w0 = clamped_hub_modes(model, 0.0).omega[0]
    modes = clamped_hub_modes(model, spin)
    np.testing.assert_allclose(np.sort(modes.omega), np.sort([spin - w0, spin + w0]), rtol=1e-9)
    assert np.all(np.abs(modes.decay) < 1e-9)
