"""The ``spin.*`` section of a scenario (see :class:`SpinConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class SpinConfig(Section):
    """``spin.*``.

    rate_rev_s: rev/s (cps), (0, 10], spin rate about body z at separation,
        default 0.71 (Table 1, both payloads).
    """

    SECTION: ClassVar[str] = "spin"
    ORDER: ClassVar[int] = 50
    rate_rev_s: float = key(0.71, "float", "spin rate at separation", unit="rev/s", lo=0.0, hi=10.0, lo_open=True)
