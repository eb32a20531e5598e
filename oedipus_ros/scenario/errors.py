"""The one exception type of the scenario layer."""

from __future__ import annotations

from pathlib import Path

from ..located_error import LocatedError

__all__ = ["ScenarioError"]


class ScenarioError(LocatedError):
    """A scenario file, key or override is invalid.

    The message stands alone (it is meant to be printed without a traceback):
    ``<file>:<line>: <dotted.key>: <what is wrong, and what is allowed>``, with
    the parts that are unknown left out.

    Attributes
    ----------
    key:
        Dotted key the error is about (``"tether.tension"``), or ``None``
        (file-level problems: missing file, malformed YAML).
    path:
        The scenario file (:class:`pathlib.Path`), or ``None`` (a scenario
        built in Python, or a command-line override).
    line:
        1-based line in ``path``, when known, else ``None``.
    reason:
        The message without the location prefix.
    """

    def located(self, *, path: str | Path | None = None, line: int | None = None) -> "ScenarioError":
        """A copy with the file (and line) filled in where they were unknown."""
        return ScenarioError(
            self.reason,
            key=self.key,
            path=self.path if self.path is not None else path,
            line=self.line if self.line is not None else line,
        )

