"""The one exception root of oedipus_ros, and the two kinds of failure under it.

Every layer keeps its own exception type in its own ``errors.py`` (ScenarioError, ModelError,
IntegrationError, TetherError, BagError, SweepError, FitError, NodeConfigError, ...), derived
from one of these:

* :class:`InputError` -- the input is invalid (a key, file, option, parameter or bag); the
  message names it and what is allowed. Commands exit with :data:`~oedipus_ros.graph_names.EXIT_INPUT`.
* :class:`RunError` -- valid input, but the run failed (integration, a failed node or worker).
  Commands exit with :data:`~oedipus_ros.graph_names.EXIT_FAILED`.

Catching :class:`OedipusError` catches every error the package raises on purpose; anything else
is a bug. ``exit_code`` and ``label`` are what :mod:`oedipus_ros.cli._entry` prints and returns.
Imports nothing but :mod:`oedipus_ros.graph_names`.
"""

from __future__ import annotations

from .graph_names import EXIT_FAILED, EXIT_INPUT

__all__ = ["OedipusError", "InputError", "RunError", "one_line"]


class OedipusError(Exception):
    """Root of every exception oedipus_ros raises on purpose (its message stands alone, one line)."""

    #: Exit status of a command that stops on this error.
    exit_code: int = EXIT_FAILED
    #: What the command prints before the message: ``<prog>: <label>: <message>``.
    label: str = "error"


class InputError(OedipusError):
    """Invalid input; the message names the key, file or option and the allowed range."""

    exit_code = EXIT_INPUT


class RunError(OedipusError):
    """The input was valid but the run failed (integration failure, failed node, dead worker)."""

    exit_code = EXIT_FAILED


def one_line(message: object) -> str:
    """``message`` as one printable line: control characters (a newline or carriage return in a
    ``--set`` value or a file name the message quotes) are shown as escapes (``\\n``, ``\\x1b``)."""
    text = str(message)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in text)
