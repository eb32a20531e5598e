"""The one exception type of the coning layer."""

from __future__ import annotations

from ..errors import InputError

__all__ = ["ConingError"]


class ConingError(InputError, ValueError):
    """An estimator configuration value or input array is invalid.

    The message names the offending field (``window``, ``field``, ...) and the
    allowed range or shape.
    """
