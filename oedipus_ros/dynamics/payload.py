"""Payload = rigid hub + any list of flexible booms, and the reference configurations.

Body frame B (Oxyz): origin at the payload mass centre, z the symmetry / spin
axis, x along the base of boom 1. Inertias are about the mass centre in body
axes, kg m^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError
from .boom import Boom, PointMass


def _inertia_matrix(value: ArrayLike, what: str) -> NDArray[np.float64]:
    a = np.asarray(value, dtype=float)
    if a.shape == (3,):
        a = np.diag(a)
    if a.shape != (3, 3) or not np.all(np.isfinite(a)):
        raise ParameterError(f"{what}: must be 3 principal values or a 3x3 matrix, got shape {a.shape}")
    if not np.allclose(a, a.T, rtol=0, atol=1e-12 * max(1.0, np.abs(a).max())):
        raise ParameterError(f"{what}: inertia matrix must be symmetric")
    return 0.5 * (a + a.T)


def boom_undeformed_inertia(boom: Boom) -> NDArray[np.float64]:
    """Inertia (kg m^2, body axes, about the body origin) of the undeformed boom."""
    r = np.asarray(boom.root, dtype=float)
    e = np.asarray(boom.axis, dtype=float)
    ig = boom.integrals
    rho_l = boom.density * boom.length
    l = boom.length
    J = lambda a, b: (a @ b) * np.eye(3) - 0.5 * (np.outer(a, b) + np.outer(b, a))  # noqa: E731
    return rho_l * (ig.mu0 * J(r, r) + 2.0 * l * ig.mu1 * J(r, e) + l * l * ig.mu2 * J(e, e))


@dataclass(frozen=True)
class Payload:
    """Rigid hub plus flexible booms.

    Attributes
    ----------
    name: label.
    hub_inertia: inertia of the rigid hub alone (booms excluded), kg m^2, 3x3.
    booms: the flexible booms.
    mass: total payload mass, kg (informational: the mass centre is fixed).
    """

    name: str
    hub_inertia: tuple[tuple[float, float, float], ...]
    booms: tuple[Boom, ...] = field(default_factory=tuple)
    mass: float = float("nan")

    def __post_init__(self) -> None:
        hub = _inertia_matrix(self.hub_inertia, f"payload {self.name} hub_inertia")
        eig = np.linalg.eigvalsh(hub)
        if eig.min() <= 0.0:
            raise ParameterError(
                f"payload {self.name}: hub inertia (total minus booms) must be positive definite; "
                f"principal values {np.round(eig, 6).tolist()} kg m^2. The booms are heavier "
                f"than the total inertia allows."
            )
        object.__setattr__(self, "hub_inertia", tuple(map(tuple, hub)))
        object.__setattr__(self, "booms", tuple(self.booms))
        names = [b.name for b in self.booms]
        if len(set(names)) != len(names):
            raise ParameterError(f"payload {self.name}: boom names must be unique, got {names}")

    @classmethod
    def from_total_inertia(
        cls, name: str, total_inertia: ArrayLike, booms: tuple[Boom, ...] | list[Boom], *, mass: float = float("nan")
    ) -> "Payload":
        """Build a payload whose undeformed inertia *including the booms* is ``total_inertia``.

        Table 1's A0, B0, C0 include the booms, so the hub inertia is what is
        left after removing each undeformed boom's own inertia.
        """
        total = _inertia_matrix(total_inertia, f"payload {name} total inertia")
        hub = total - sum((boom_undeformed_inertia(b) for b in booms), np.zeros((3, 3)))
        return cls(name=name, hub_inertia=tuple(map(tuple, hub)), booms=tuple(booms), mass=mass)

    @property
    def undeformed_inertia(self) -> NDArray[np.float64]:
        """Hub plus undeformed booms, kg m^2."""
        return np.asarray(self.hub_inertia) + sum(
            (boom_undeformed_inertia(b) for b in self.booms), np.zeros((3, 3))
        )

    @property
    def n_dof(self) -> int:
        """Number of modal coordinates (2 per mode per boom)."""
        return sum(2 * b.n_modes for b in self.booms)


def radial_pair(
    prefix: str,
    *,
    along: str,
    root_offset: float,
    length: float,
    density: float,
    EI: float,
    tip_mass: float = 0.0,
    loss_per_cycle: float = 0.0,
    n_modes: int = 3,
    plane_offset: float = 0.0,
) -> tuple[Boom, Boom]:
    """Two identical radial booms along +/- ``along`` ('x' or 'y').

    The roots sit at +/- ``root_offset`` along that axis, at height
    ``plane_offset`` on body z. The paper's radial plane sits at z = -d, so
    ``plane_offset = -d`` in its notation. t1 = z x e is in the spin plane
    (in-plane bending), t2 = z (out-of-plane bending) for both booms.
    """
    axes = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0])}
    if along not in axes:
        raise ParameterError(f"radial_pair {prefix}: along must be 'x' or 'y', got {along!r}")
    z = np.array([0.0, 0.0, 1.0])
    pms = (PointMass(tip_mass, 1.0),) if tip_mass > 0 else ()
    booms = []
    for sign, tag in ((1.0, "+"), (-1.0, "-")):
        e = sign * axes[along]
        t1 = np.cross(z, e)
        booms.append(
            Boom(
                name=f"{prefix}{tag}{along}",
                root=tuple(root_offset * e + plane_offset * z),
                axis=tuple(e),
                t1=tuple(t1),
                t2=tuple(z),
                length=length,
                density=density,
                EI=EI,
                point_masses=pms,
                loss_per_cycle=loss_per_cycle,
                n_modes=n_modes,
            )
        )
    return booms[0], booms[1]


def axial_boom(
    name: str, *, sign: float, root_offset: float, length: float, density: float, EI: float,
    tip_mass: float = 0.0, loss_per_cycle: float = 0.0, n_modes: int = 3,
) -> Boom:
    """An axial boom along +z (sign=+1) or -z (sign=-1), root at sign*root_offset on z."""
    e = np.array([0.0, 0.0, float(np.sign(sign))])
    pms = (PointMass(tip_mass, 1.0),) if tip_mass > 0 else ()
    return Boom(
        name=name, root=tuple(root_offset * e), axis=tuple(e), t1=(1.0, 0.0, 0.0),
        t2=tuple(np.cross(e, [1.0, 0.0, 0.0])), length=length, density=density, EI=EI,
        point_masses=pms, loss_per_cycle=loss_per_cycle, n_modes=n_modes,
    )


# Table 1 of Tyc & Han. Inertias include the booms.
def oedipus_aft(*, n_modes: int = 3, loss_per_cycle: float = 0.10) -> Payload:
    """OEDIPUS-A aft payload: one radial Be-Cu pair along +/-x (Table 1)."""
    booms = radial_pair(
        "boom", along="x", root_offset=0.18, length=2.57, density=0.134, EI=57.4,
        tip_mass=0.054, loss_per_cycle=loss_per_cycle, n_modes=n_modes,
    )
    return Payload.from_total_inertia("aft", (36.59, 39.24, 5.88), booms, mass=131.0)


def oedipus_forward(*, n_modes: int = 3, loss_per_cycle: float = 0.0) -> Payload:
    """OEDIPUS-A forward payload: partly deployed stiff fibreglass pair along +/-x (Table 1)."""
    booms = radial_pair(
        "boom", along="x", root_offset=0.146, length=0.88, density=0.367, EI=3750.0,
        tip_mass=0.015, loss_per_cycle=loss_per_cycle, n_modes=n_modes,
    )
    return Payload.from_total_inertia("forward", (24.27, 24.39, 1.84), booms, mass=84.0)


def three_orthogonal_pairs(
    *,
    hub_inertia: ArrayLike = (40.0, 42.0, 8.0),
    a: tuple[float, float, float, float] = (0.18, 0.20, 0.30, 0.35),
    lengths: tuple[float, float, float, float] = (2.5, 1.8, 1.2, 1.0),
    densities: tuple[float, float, float, float] = (0.134, 0.10, 0.08, 0.09),
    EIs: tuple[float, float, float, float] = (57.4, 30.0, 120.0, 80.0),
    tip_masses: tuple[float, float, float, float] = (0.054, 0.03, 0.02, 0.025),
    d: float = 0.0,
    n_modes: int = 3,
    loss_per_cycle: float = 0.0,
) -> Payload:
    """The paper's general layout (its Fig. 4): radial pairs along x and y, axial +z and -z.

    Index j = 0..3 follows the paper's boom types 1..4: radial x pair, radial y
    pair, axial +z boom, axial -z boom. ``d`` is the height of the radial
    plane on body z (the paper's plane offset with the opposite sign).
    """
    bx = radial_pair("x", along="x", root_offset=a[0], length=lengths[0], density=densities[0],
                     EI=EIs[0], tip_mass=tip_masses[0], loss_per_cycle=loss_per_cycle,
                     n_modes=n_modes, plane_offset=d)
    by = radial_pair("y", along="y", root_offset=a[1], length=lengths[1], density=densities[1],
                     EI=EIs[1], tip_mass=tip_masses[1], loss_per_cycle=loss_per_cycle,
                     n_modes=n_modes, plane_offset=d)
    zp = axial_boom("z+", sign=1.0, root_offset=a[2], length=lengths[2], density=densities[2],
                    EI=EIs[2], tip_mass=tip_masses[2], loss_per_cycle=loss_per_cycle, n_modes=n_modes)
    zm = axial_boom("z-", sign=-1.0, root_offset=a[3], length=lengths[3], density=densities[3],
                    EI=EIs[3], tip_mass=tip_masses[3], loss_per_cycle=loss_per_cycle, n_modes=n_modes)
    return Payload(name="three_pairs", hub_inertia=tuple(map(tuple, _inertia_matrix(hub_inertia, "hub"))),
                   booms=(*bx, *by, zp, zm))
