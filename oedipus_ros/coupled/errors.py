"""Exceptions of the coupled two-body model (one type per failure layer)."""

from __future__ import annotations

from ..errors import InputError, OedipusError, RunError

__all__ = ["CoupledError", "CoupledConfigError", "CoupledIntegrationError"]


class CoupledError(OedipusError):
    """Base class of every error raised by :mod:`oedipus_ros.coupled`."""


class CoupledConfigError(CoupledError, InputError, ValueError):
    """A coupled-model input is out of range; the message names the field and the allowed range."""


class CoupledIntegrationError(CoupledError, RunError, RuntimeError):
    """The coupled integration failed (solver failure, non-finite state, event loop runaway).

    ``time`` is the time after separation (s) where it was detected.
    """

    label = "integration failed"

    def __init__(self, message: str, *, time: float) -> None:
        super().__init__(message)
        self.time = float(time)
