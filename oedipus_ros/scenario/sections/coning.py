"""The ``coning.*`` section of a scenario (see :class:`ConingSection`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ...errors import ScenarioError
from ..keys import key, Section


@dataclass(frozen=True, kw_only=True)
class ConingSection(Section):
    """``coning.*``: the coning node's windowed estimator (graph only).

    window_s: s, (0, 600], analysis window; cover >= 2 precession periods
        2 pi A/|H| (aft ~8.6 s); default 20.
    window_step_s: s, [0, 600], spacing of window starts; 0 (default) = window_s
        (adjacent windows). Must not exceed window_s.
    """

    SECTION: ClassVar[str] = "coning"
    ORDER: ClassVar[int] = 140
    window_s: float = key(20.0, "float", "estimator window", unit="s", lo=0.0, hi=600.0, lo_open=True)
    window_step_s: float = key(0.0, "float", "spacing of windows (0 = window_s)", unit="s", lo=0.0, hi=600.0)

    def check(self) -> None:
        if self.window_step_s > self.window_s:
            raise ScenarioError(f"{self.window_step_s:g} s exceeds coning.window_s = {self.window_s:g} s",
                                key="coning.window_step_s")
