"""Exceptions of the tether-profile layer."""

from __future__ import annotations


class TetherError(ValueError):
    """A tether profile parameter is invalid; the message names it and its allowed range."""
