"""The one exception type of the visualization layer."""

from __future__ import annotations

from ..errors import InputError

__all__ = ["VizError"]


class VizError(InputError, ValueError):
    """A visualization option or input state is invalid.

    The message names the offending field (``magnification``, ``quat``,
    ``q``, ...) and the allowed range or shape.
    """
