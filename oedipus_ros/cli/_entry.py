"""The one place that turns exceptions into a command's exit status and a one-line message.

Every ``oedipus-*`` command wraps its ``main`` with :func:`command`::

    @command("oedipus-sim")
    def main(argv=None) -> int: ...

and then raises instead of printing: an :class:`~oedipus_ros.errors.OedipusError` prints
``<prog>: <label>: <message>`` and exits with its ``exit_code`` (2 bad input, 3 a failed run);
an :class:`OSError` (a file that cannot be read or written) prints the file and the reason,
exit 2; Ctrl-C (:class:`KeyboardInterrupt`) prints ``<prog>: interrupted``, exit 130; a closed
output pipe (``| head``) ends quietly, exit 0. Exit codes: :mod:`oedipus_ros.graph_names`.
Anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import functools
import os
import sys
from typing import Callable, Sequence, TypeVar

from ..errors import OedipusError, one_line
from ..graph_names import EXIT_INPUT, EXIT_INTERRUPTED, EXIT_OK

Main = TypeVar("Main", bound=Callable[..., int])


def oserror_message(exc: OSError) -> str:
    """``<file>: <reason>`` of an OSError (the reason alone if it names no file)."""
    reason = exc.strerror or str(exc)
    return f"{exc.filename}: {reason}" if exc.filename else reason


def report(prog: str, exc: BaseException, *, newline: bool = False) -> int:
    """Print the one-line message of ``exc`` on stderr and return the exit status it maps to.

    ``newline``: start on a fresh line (a progress line may be on the terminal).
    Raises ``exc`` again if it is not one the commands handle (a bug: keep the traceback).
    """
    lead = "\n" if newline else ""
    if isinstance(exc, OedipusError):
        print(f"{lead}{prog}: {exc.label}: {one_line(exc)}", file=sys.stderr, flush=True)
        return exc.exit_code
    if isinstance(exc, BrokenPipeError):
        # stdout went away (`| head`): nothing more to say; keep Python from complaining at exit.
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return EXIT_OK
    if isinstance(exc, OSError):
        print(f"{lead}{prog}: error: {one_line(oserror_message(exc))}", file=sys.stderr, flush=True)
        return EXIT_INPUT
    if isinstance(exc, KeyboardInterrupt):
        print(f"{lead}{prog}: interrupted", file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
    raise exc


def command(prog: str, *, newline: bool = False) -> Callable[[Main], Main]:
    """Decorate a command's ``main(argv) -> int`` with the exception-to-exit-status mapping."""

    def wrap(fn: Main) -> Main:
        @functools.wraps(fn)
        def main(argv: Sequence[str] | None = None) -> int:
            try:
                return int(fn(argv))
            except (OedipusError, OSError, KeyboardInterrupt) as exc:
                return report(prog, exc, newline=newline)

        return main  # type: ignore[return-value]

    return wrap
