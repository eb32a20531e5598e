"""Exceptions of the calibration layer."""

from __future__ import annotations

from ..located_error import LocatedError

__all__ = ["FitError"]


class FitError(LocatedError):
    """A reference history or fit request is invalid (message names the file, line or key)."""
