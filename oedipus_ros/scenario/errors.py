"""The one exception type of the scenario layer."""

from __future__ import annotations

from pathlib import Path

__all__ = ["ScenarioError"]


class ScenarioError(ValueError):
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

    def __init__(
        self,
        reason: str,
        *,
        key: str | None = None,
        path: str | Path | None = None,
        line: int | None = None,
    ) -> None:
        self.reason = str(reason)
        self.key = key
        self.path = Path(path) if path is not None else None
        self.line = line
        super().__init__(self._compose())

    def _compose(self) -> str:
        where = ""
        if self.path is not None:
            where = str(self.path) + (f":{self.line}" if self.line is not None else "") + ": "
        what = f"{self.key}: " if self.key is not None else ""
        return where + what + self.reason

    def __str__(self) -> str:
        return self._compose()

    def __reduce__(self):  # keep the attributes through pickling (multiprocessing, pytest-xdist)
        return (_rebuild, (self.reason, self.key, self.path, self.line))

    def located(self, *, path: str | Path | None = None, line: int | None = None) -> "ScenarioError":
        """A copy with the file (and line) filled in where they were unknown."""
        return ScenarioError(
            self.reason,
            key=self.key,
            path=self.path if self.path is not None else path,
            line=self.line if self.line is not None else line,
        )


def _rebuild(reason: str, key: str | None, path: Path | None, line: int | None) -> ScenarioError:
    return ScenarioError(reason, key=key, path=path, line=line)
