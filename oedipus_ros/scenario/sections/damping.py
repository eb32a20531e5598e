"""The ``damping.*`` section of a scenario (see :class:`DampingConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class DampingConfig(Section):
    """``damping.*``: meaning of ``booms.loss_per_cycle``.

    convention: ``energy_fraction`` (default: energy fraction eta lost per
        cycle, modal damping ratio zeta = eta / (4 pi)) | ``paper_eta`` (the
        paper's literal eta (Mcal/M) Omega qdot term). See
        :mod:`oedipus_ros.dynamics.assembly`.
    """

    SECTION: ClassVar[str] = "damping"
    ORDER: ClassVar[int] = 40
    convention: Literal["energy_fraction", "paper_eta"] = key(
        "energy_fraction", "enum", "how loss_per_cycle becomes modal damping",
        choices=("energy_fraction", "paper_eta"),
    )
