"""Errors of the bag layer: every one names the file (``.path``) and, where known, the byte offset."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError


class BagError(InputError):
    """A bag could not be written or read.

    ``path``: the file concerned (``None`` for a lookup that has no file, such as an unknown
    message type); ``offset``: byte offset in that file where the problem was found, if known.
    The message (``str(exc)``) already names both.
    """

    def __init__(self, message: str, *, path: str | Path | None = None, offset: int | None = None) -> None:
        super().__init__(message)
        self.path = Path(path) if path is not None else None
        self.offset = offset

    def __reduce__(self):  # keep the attributes through pickling (multiprocessing)
        return (_rebuild, (type(self), str(self), self.path, self.offset))


def _rebuild(cls: type, message: str, path: Path | None, offset: int | None) -> BagError:
    return cls(message, path=path, offset=offset)


class BagWriteError(BagError):
    """Writing failed (disk full, permission, closed writer, ...): nothing is silently dropped."""


class BagFormatError(BagError):
    """The file is not a readable MCAP bag (bad magic, truncated beyond repair, corrupt records)."""


class DefinitionNotFoundError(BagError):
    """A message type's definition (.msg/.idl) or type hash (.json) was not found in the share dirs."""
