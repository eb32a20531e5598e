"""The ``scenario.*`` section of a scenario (see :class:`ScenarioInfo`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class ScenarioInfo(Section):
    """``scenario.*``: identification.

    name: str, 1-64 characters from [A-Za-z0-9_.-] (used in bag and plot file
        names); default ``unnamed`` (the loader uses the file's stem).
    description: str, free text (what the paper reports), default empty.
    """

    SECTION: ClassVar[str] = "scenario"
    ORDER: ClassVar[int] = 10
    name: str = key("unnamed", "name", "scenario identifier, used in output file names")
    description: str = key("", "str", "free text: which paper figure, what the paper reports")
