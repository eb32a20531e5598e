"""Every exception oedipus_ros raises on purpose: one root and the few kinds users catch.

::

    OedipusError                      the root; anything else the package raises is a bug
    ├── InputError                    invalid input: exit 2 (EXIT_INPUT)
    │   ├── ParameterError            a value out of range or of the wrong shape (also a ValueError):
    │   │                             a model, tether, sensor, estimator, visualization or node parameter
    │   ├── LocatedError              an invalid entry of a file or command line, located:
    │   │   │                         ``<file>:<line>: <key>: <reason>`` (sweep files, references, options)
    │   │   └── ScenarioError         ... of a scenario (file, key or override)
    │   └── BagError                  a bag that cannot be written or read (``path``, ``offset``)
    └── RunError                      valid input, but the run failed: exit 3 (EXIT_FAILED)
        └── IntegrationError          the integration failed (``time``, ``reason``)

Every message stands alone (one line, fit to print without a traceback) and names what is wrong
and what is allowed. ``exit_code`` and ``label`` are what :mod:`oedipus_ros.cli._entry` prints and
returns (``<prog>: <label>: <message>``). A failed fit is not an error: ``oedipus-fit`` returns
:data:`~oedipus_ros.graph_names.EXIT_NOT_CONVERGED` (4); an interrupted run is a
``KeyboardInterrupt`` (exit 130). Imports nothing but :mod:`oedipus_ros.graph_names`.
"""

from __future__ import annotations

from pathlib import Path

from .graph_names import EXIT_FAILED, EXIT_INPUT

__all__ = ["BagError", "InputError", "IntegrationError", "LocatedError", "OedipusError", "ParameterError",
           "RunError", "ScenarioError"]


class OedipusError(Exception):
    """Root of every exception oedipus_ros raises on purpose (its message stands alone, one line)."""

    #: Exit status of a command that stops on this error.
    exit_code: int = EXIT_FAILED
    #: What the command prints before the message: ``<prog>: <label>: <message>``.
    label: str = "error"


class InputError(OedipusError):
    """Invalid input; the message names the key, file or option and the allowed range."""

    exit_code = EXIT_INPUT


class ParameterError(InputError, ValueError):
    """A parameter value is out of range or of the wrong shape; the message names the field
    (``tether.tension``, ``saturation``, ``window``, ``magnification``, a node parameter ...)."""


class LocatedError(InputError, ValueError):
    """An invalid input, located by file, line and key: ``<file>:<line>: <key>: <reason>`` with the
    unknown parts left out (sweep files, reference histories, command-line options; scenarios:
    :class:`ScenarioError`).

    Attributes: ``reason`` (the message without the location), ``key`` (dotted key, an option such
    as ``--workers``, or ``None``), ``path`` (:class:`pathlib.Path` or ``None``), ``line`` (1-based,
    or ``None``). Pickling keeps them (process pools, Dask).
    """

    def __init__(self, reason: str, *, key: str | None = None, path: str | Path | None = None,
                 line: int | None = None) -> None:
        self.reason = str(reason)
        self.key = key
        self.path = Path(path) if path is not None else None
        self.line = line
        super().__init__(self._compose())

    def _compose(self) -> str:
        where = ""
        if self.path is not None:
            where = str(self.path) + (f":{self.line}" if self.line is not None else "") + ": "
        what = f"{self.key}: " if self.key is not None else ""
        return where + what + self.reason

    def __str__(self) -> str:
        return self._compose()

    def __reduce__(self):  # keep the attributes through pickling
        return (_rebuild_located, (type(self), self.reason, self.key, self.path, self.line))


def _rebuild_located(cls: type, reason: str, key: str | None, path: Path | None, line: int | None) -> LocatedError:
    return cls(reason, key=key, path=path, line=line)


class ScenarioError(LocatedError):
    """A scenario file, key or override is invalid: ``<file>:<line>: <dotted.key>: <what is wrong,
    and what is allowed>``. ``key`` is the dotted key (``"tether.tension"``) or ``None`` (a missing
    file, malformed YAML); ``path`` ``None`` for a scenario built in Python or an override."""

    def located(self, *, path: str | Path | None = None, line: int | None = None) -> "ScenarioError":
        """A copy with the file (and line) filled in where they were unknown."""
        return ScenarioError(
            self.reason,
            key=self.key,
            path=self.path if self.path is not None else path,
            line=self.line if self.line is not None else line,
        )


class BagError(InputError):
    """A bag could not be written or read (disk full, a closed writer, not MCAP, truncated beyond
    repair, an unknown message type, undecodable messages).

    ``path``: the file concerned (``None`` for a lookup that has no file, such as an unknown
    message type); ``offset``: byte offset in that file where the problem was found, if known.
    The message (``str(exc)``) already names both.
    """

    def __init__(self, message: str, *, path: str | Path | None = None, offset: int | None = None) -> None:
        super().__init__(message)
        self.path = Path(path) if path is not None else None
        self.offset = offset

    def __reduce__(self):  # keep the attributes through pickling (multiprocessing)
        return (_rebuild_bag, (type(self), str(self), self.path, self.offset))


def _rebuild_bag(cls: type, message: str, path: Path | None, offset: int | None) -> BagError:
    return cls(message, path=path, offset=offset)


class RunError(OedipusError, RuntimeError):
    """The input was valid but the run failed (a failed node, a dead worker, a lost Dask cluster)."""

    exit_code = EXIT_FAILED


class IntegrationError(RunError):
    """The integration failed: non-finite state, divergence, solver failure, an event loop runaway.

    ``time``: time after separation (s) where it was detected; ``reason``: a short machine-friendly
    reason (``"non-finite state"``, ``"divergence"``, ``"solver failure"``) or ``None``.
    """

    label = "integration failed"

    def __init__(self, message: str, *, time: float, reason: str | None = None) -> None:
        super().__init__(message)
        self.time = float(time)
        self.reason = reason
def one_line(message: object) -> str:  # not in __all__: that lists the error kinds
    """``message`` as one printable line: control characters (a newline or carriage return in a
    ``--set`` value or a file name the message quotes) are shown as escapes (``\\n``, ``\\x1b``)."""
    text = str(message)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in text)
