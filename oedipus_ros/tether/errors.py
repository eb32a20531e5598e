"""Exceptions of the tether-profile layer."""

from __future__ import annotations

from ..errors import InputError


class TetherError(InputError, ValueError):
    """A tether profile parameter is invalid; the message names it and its allowed range."""
