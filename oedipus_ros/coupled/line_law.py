"""The line's constitutive laws as data: Kelvin-Voigt, and a Zener (generalised Maxwell) fit of a constant loss factor.

Two axial damping laws act on a segment's strain eps (the compiled laws are in :mod:`.line`):

- **Kelvin-Voigt** (``kelvin_voigt``): T = EA (eps + tau epsdot). Its loss factor is omega tau, proportional
  to the frequency (0.22 at the spin frequency and 0.03 at the 0.64 rad/s line-body mode for the default
  tau = 0.05 s).
- **Zener** (``zener``): an equilibrium spring E0 in parallel with m Maxwell arms (spring k_i in series with a
  dashpot of relaxation rate lambda_i). Arm i is carried by its dashpot strain q_i (an internal variable, one
  per arm and segment): the arm force is k_i (eps_m - q_i), q_i' = lambda_i (eps_m - q_i), and the tension
  is S = E0 eps_m + sum k_i (eps_m - q_i). The complex modulus is
  E*(omega) = E0 + sum_i k_i i omega / (lambda_i + i omega), its loss factor E''/E'. A loss factor independent
  of frequency has no causal time-domain form; :func:`fit_zener` chooses the arm moduli so that the loss factor
  stays within a few per cent of the chosen eta over the band :data:`BAND` (0.05-50 rad/s, the 0.69 rad/s
  nutation and the 4.46 rad/s spin inside it), the rates log-spaced over the band widened by
  :data:`PAD_DECADES` at each end.

Which modulus is EA (the key ``line.EA``) for the Zener law: the **storage modulus at the band's geometric
centre**, 1.58 rad/s (between the 0.64 rad/s line-body mode and the spin). A constant loss factor over three
decades implies, by Kramers-Kronig, a modulus that rises with frequency (|E*(50)| / |E*(0.05)| ~
exp((2 eta / pi) ln 1000): 1.05 at eta = 0.01, 1.6 at 0.1, 3.7 at 0.3); fixing it at the centre keeps the
stiffness the line shows at its own dynamics equal to EA whatever eta, with the relaxed (static) modulus E0
below it and the unrelaxed (instantaneous) modulus E0 + sum k_i above it (:class:`ZenerFit`).

Slack, for both laws (a segment is a wire that cannot push): the tension law is continuous in the state, so a
line of a thousand segments needs no taut/slack events.

- Kelvin-Voigt: T = max(0, EA eps + c epsdot) (c = EA tau). It dissipates (T - EA max(eps, 0)) s epsdot >= 0
  in every case (taut: c s epsdot^2; a taut wire shortening faster than eps / tau: T = 0 and the stored
  EA eps^2 s / 2 goes; a slack wire straightening faster than |eps| / tau: T = c epsdot + EA eps > 0). It
  differs from the gated law T = EA eps + c epsdot for eps > 0 only inside the strain window |eps| < tau
  |epsdot|, which is where the gated law's tension jumps by c epsdot.
- Zener: the material strain is eps_m = max(eps, eps_0(q)), eps_0 = sum k_i q_i / (E0 + sum k_i) the strain at
  which the material carries no tension: taut, the wire is straight (eps_m = eps); slack, it is bent at its
  tension-free strain while its dashpots relax. Then T = max(0, S(eps, q)), continuous, and the material
  dissipates sum k_i lambda_i (eps_m - q_i)^2 s >= 0 whether taut or slack (its stored energy
  W = E0 eps_m^2 / 2 + sum k_i (eps_m - q_i)^2 / 2 per unit unstretched length).

The spool-end segment (unstretched length s changing with the pay-out sdot): Kelvin-Voigt pulls on the spool
with T_s = T (1 + eps) - W (exactly Lagrangian: the segment then dissipates exactly what the law says). For the
Zener law the wire leaves the spool virgin (dashpot strains 0) and mixes into the segment's mean internal state
(dq_i/dt gains -(sdot / s) q_i): without it, the strain memory of the separation spike would ride out with every
metre of new wire and hold the line slack. The pull is then T_s = T (1 + eps) - K_u max(eps, 0)^2 / 2 (the energy
per unit length of virgin wire strained to eps), and the mixing dissipates (sdot / s) (W_in - W - sum k_i
(eps_m - q_i) q_i) s >= 0 (taut: sdot sum k_i q_i^2 / 2), so the segment's energy balance stays exact. Reeling in,
wire leaves with the segment's state (T_s = T (1 + eps) - W).

Transverse damping (``line.transverse_loss_factor``, a separate model choice, 0 by default): material damping
reaches a taut string's transverse waves only through the bending fraction EI k^2 / T of their energy
(docs/COUPLED.md), so the chain's axial law leaves them nearly undamped. The explicit model is a viscous
bending damping, a distributed moment B_d d/dt(u''), which on the chain damps each bead's velocity normal to
the chord of its neighbours (:func:`.line.chain_forces`); its loss factor is eta_t(omega, T) = B_d omega^3 rho /
T^2 (omega k^2 B_d / T with k^2 = omega^2 rho / T), and the key is its value at the spin frequency and 1 N
(:data:`TRANSVERSE_REFERENCE`): B_d = eta_t (1 N)^2 / (rho Omega^3).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError

#: The band over which the Zener law's loss factor is fitted, rad/s.
BAND = (0.05, 50.0)
#: How far (decades) the arms' relaxation rates reach beyond the band at each end.
PAD_DECADES = 0.3
#: Arms of the default fit: 5 arms padded by 0.3 decade keep the loss factor within +-3.5 % of eta for
#: eta <= 0.3 (+-5 % at eta = 1); 4 arms gave +-12 % with the padding, 6 arms +-1.3 % (measured by
#: :func:`fit_zener`, printed by tests/coupled/test_line_law.py).
DEFAULT_ARMS = 5
#: Room for arms in the parameter vector.
MAX_ARMS = 8
#: The law block of the parameter vector: model (0 Kelvin-Voigt, 1 Zener), arms m, relaxed modulus E0 (N),
#: unrelaxed modulus K_u = E0 + sum k_i (N), bending damping B_d (N m^2 s), arm moduli k_1..k_8 (N),
#: relaxation rates lambda_1..lambda_8 (1/s).
LAW = dict(model=0, arms=1, E0=2, Ku=3, bending=4, k=5, rate=5 + MAX_ARMS)
LAW_SIZE = 5 + 2 * MAX_ARMS
#: (frequency rad/s, tension N) at which ``line.transverse_loss_factor`` is the transverse waves' loss factor:
#: the spin (0.71 rev/s) and 1 N.
TRANSVERSE_REFERENCE = (2.0 * math.pi * 0.71, 1.0)

_MODELS = ("kelvin_voigt", "zener")


def complex_modulus(omega, E0: float, k, rates):  # noqa: ANN001, ANN201 - array of complex
    """E*(omega) of an equilibrium modulus E0 and Maxwell arms (moduli k_i, relaxation rates lambda_i, 1/s):
    E0 + sum k_i i omega / (lambda_i + i omega); same units as E0."""
    w = 1j * np.atleast_1d(np.asarray(omega, dtype=float))[:, None]
    k = np.asarray(k, dtype=float)[None, :]
    lam = np.asarray(rates, dtype=float)[None, :]
    return E0 + (k * w / (lam + w)).sum(axis=1)


@dataclass(frozen=True)
class ZenerFit:
    """A Zener fit of the loss factor ``loss_factor`` over :data:`BAND`, scaled so that the storage modulus at
    the band's geometric centre is 1: ``E0`` the relaxed modulus, ``k`` the arm moduli, ``rates`` their
    relaxation rates (1/s), ``deviation`` (min, max) of loss factor / eta - 1 over the band (measured on 400
    log-spaced frequencies). Multiply E0 and k by EA for the line's moduli (N)."""

    loss_factor: float
    rates: tuple[float, ...]
    E0: float
    k: tuple[float, ...]
    deviation: tuple[float, float]

    @property
    def unrelaxed(self) -> float:
        """E0 + sum k_i: the instantaneous modulus (relative to EA), which sets the axial wave speed above the band."""
        return self.E0 + sum(self.k)

    def loss(self, omega):  # noqa: ANN001, ANN201
        """The fitted law's loss factor E''/E' at omega (rad/s)."""
        E = complex_modulus(omega, self.E0, self.k, self.rates)
        return E.imag / E.real


@functools.lru_cache(maxsize=256)
def fit_zener(loss_factor: float, arms: int = DEFAULT_ARMS) -> ZenerFit:
    """Arm moduli of ``arms`` Maxwell arms (rates log-spaced over :data:`BAND` widened by :data:`PAD_DECADES`)
    whose loss factor is closest to ``loss_factor`` over the band in the minimax sense (a least-squares fit of
    log(eta(omega) / eta), then refined on the p-norms p = 8 .. 64 of the same residual), scaled to unit storage
    modulus at the band centre (module docstring)."""
    from scipy.optimize import least_squares, minimize  # deferred: scipy.optimize's import cost, only for a fit

    eta = float(loss_factor)
    if not (math.isfinite(eta) and 0.0 < eta <= 1.0):
        raise ParameterError(f"line.loss_factor must be in (0, 1], got {loss_factor!r}")
    if not (isinstance(arms, (int, np.integer)) and 2 <= arms <= MAX_ARMS):
        raise ParameterError(f"line.zener_arms must be an integer in [2, {MAX_ARMS}], got {arms!r}")
    lo, hi = BAND
    rates = np.logspace(math.log10(lo) - PAD_DECADES, math.log10(hi) + PAD_DECADES, int(arms))
    w = np.logspace(math.log10(lo), math.log10(hi), 400)

    def residual(x: NDArray[np.float64]) -> NDArray[np.float64]:
        E = complex_modulus(w, 1.0, np.exp(x), rates)
        return np.log(E.imag / E.real / eta)

    # start: the arm moduli a constant-eta relaxation spectrum would give per decade of rates
    spacing = math.log(rates[1] / rates[0])
    x = least_squares(residual, np.full(int(arms), math.log(2.0 * eta / math.pi * spacing))).x
    for p in (8, 16, 32, 64):
        x = minimize(lambda v, p=p: float(np.sum(np.abs(residual(v)) ** p) ** (1.0 / p)), x, method="BFGS").x
    k = np.exp(x)
    storage = float(complex_modulus(math.sqrt(lo * hi), 1.0, k, rates).real[0])
    E = complex_modulus(w, 1.0, k, rates)
    dev = E.imag / E.real / eta - 1.0
    return ZenerFit(eta, tuple(float(r) for r in rates), 1.0 / storage, tuple(float(v / storage) for v in k),
                    (float(dev.min()), float(dev.max())))


def bending_damping(transverse_loss_factor: float, linear_density: float) -> float:
    """B_d (N m^2 s) of the viscous bending damping whose transverse loss factor is ``transverse_loss_factor`` at
    :data:`TRANSVERSE_REFERENCE` on a wire of ``linear_density`` (kg/m) (module docstring)."""
    if transverse_loss_factor == 0.0 or linear_density <= 0.0:
        return 0.0
    omega, T = TRANSVERSE_REFERENCE
    return float(transverse_loss_factor) * T * T / (linear_density * omega**3)


def law_vector(model: str, EA: float, *, loss_factor: float = 0.0, arms: int = DEFAULT_ARMS,
               transverse_loss_factor: float = 0.0, linear_density: float = 0.0) -> NDArray[np.float64]:
    """The law block (:data:`LAW`, :data:`LAW_SIZE` floats) of the parameter vector: ``model`` 'kelvin_voigt'
    (E0 = K_u = EA, no arms; its damping c = EA tau is the coupled parameter vector's) or 'zener' (the fit of
    ``loss_factor`` with ``arms`` arms, moduli in N), and the bending damping of ``transverse_loss_factor``."""
    if model not in _MODELS:
        raise ParameterError(f"line.damping_model must be one of {', '.join(_MODELS)}, got {model!r}")
    v = np.zeros(LAW_SIZE)
    v[LAW["bending"]] = bending_damping(transverse_loss_factor, linear_density)
    if model == "kelvin_voigt":
        v[LAW["E0"]] = v[LAW["Ku"]] = EA
        return v
    f = fit_zener(float(loss_factor), int(arms))
    m = len(f.rates)
    v[LAW["model"]], v[LAW["arms"]] = 1.0, m
    v[LAW["E0"]] = EA * f.E0
    v[LAW["k"]: LAW["k"] + m] = EA * np.asarray(f.k)
    v[LAW["rate"]: LAW["rate"] + m] = f.rates
    v[LAW["Ku"]] = v[LAW["E0"]] + float(np.sum(v[LAW["k"]: LAW["k"] + m]))
    return v
