"""Exceptions of the ROS shell layer."""

from __future__ import annotations

from ..errors import InputError


class NodeConfigError(InputError, ValueError):
    """A node's parameters are missing, malformed or out of range; the message names the parameter."""
