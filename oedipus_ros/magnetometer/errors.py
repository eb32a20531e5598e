"""The one exception type of the magnetometer layer."""

from __future__ import annotations

from ..errors import InputError

__all__ = ["MagnetometerError"]


class MagnetometerError(InputError, ValueError):
    """A magnetometer configuration value or measurement input is invalid.

    The message names the offending field (``saturation``, ``quat``, ...) and
    the allowed range, and stands alone (fit to print without a traceback).
    """
