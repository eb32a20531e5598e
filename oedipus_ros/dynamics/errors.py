"""Exceptions raised by the dynamics core (one type per failure layer)."""

from __future__ import annotations

from ..errors import InputError, OedipusError, RunError


class DynamicsError(OedipusError):
    """Base class of every error raised by :mod:`oedipus_ros.dynamics`."""


class ModelError(DynamicsError, InputError, ValueError):
    """A boom, payload or coefficient definition is physically invalid.

    The message names the offending field and the allowed range.
    """


class IntegrationError(DynamicsError, RunError, RuntimeError):
    """The integration failed: non-finite state, divergence or solver failure.

    Attributes
    ----------
    time:
        Time after separation (s) at which the failure was detected.
    reason:
        Short machine-friendly reason (``"non-finite state"``, ``"divergence"``,
        ``"solver failure"``).
    """

    label = "integration failed"

    def __init__(self, message: str, *, time: float, reason: str) -> None:
        super().__init__(message)
        self.time = float(time)
        self.reason = reason
