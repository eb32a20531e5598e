"""Exceptions of the command-line layer."""

from __future__ import annotations

from ..located_error import LocatedError

__all__ = ["OptionError"]


class OptionError(LocatedError):
    """A command-line option has a bad value; ``key`` is the option (``--workers``)."""
