"""Shared base of the input-error types that point at a place in a file.

Each layer keeps its own exception type (:class:`~oedipus_ros.scenario.ScenarioError`,
:class:`~oedipus_ros.sweep.SweepError`, :class:`~oedipus_ros.fit.FitError`); this
base (an :class:`~oedipus_ros.errors.InputError`) only gives them one message format, ``<file>:<line>: <key>: <reason>`` with
the unknown parts left out, and pickling that keeps the attributes (process
pools, Dask).
"""

from __future__ import annotations

from pathlib import Path

from .errors import InputError

__all__ = ["LocatedError"]


class LocatedError(InputError, ValueError):
    """An invalid input, located by file, line and key.

    Attributes: ``reason`` (the message without the location), ``key`` (dotted
    key or ``None``), ``path`` (:class:`pathlib.Path` or ``None``), ``line``
    (1-based, or ``None``).
    """

    def __init__(self, reason: str, *, key: str | None = None, path: str | Path | None = None,
                 line: int | None = None) -> None:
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

    def __reduce__(self):  # keep the attributes through pickling
        return (_rebuild, (type(self), self.reason, self.key, self.path, self.line))


def _rebuild(cls: type, reason: str, key: str | None, path: Path | None, line: int | None) -> LocatedError:
    return cls(reason, key=key, path=path, line=line)
