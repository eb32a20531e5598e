"""Exceptions of the calibration layer."""

from __future__ import annotations

from pathlib import Path

__all__ = ["FitError"]


class FitError(ValueError):
    """A reference history or fit request is invalid (message names the file, line or key)."""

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

    def __reduce__(self):
        return (_rebuild, (self.reason, self.key, self.path, self.line))


def _rebuild(reason: str, key: str | None, path: Path | None, line: int | None) -> FitError:
    return FitError(reason, key=key, path=path, line=line)

