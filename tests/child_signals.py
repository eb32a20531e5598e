"""Children that the tests signal start with the default SIGINT disposition.

A process inherits ignored signals across exec: under a non-interactive shell's background job
(``make test &``, CI runners) SIGINT is SIG_IGN, and a Python child started from there never
installs its KeyboardInterrupt handler, so a test's SIGINT would do nothing. ``restore_signals``
of :class:`subprocess.Popen` restores only SIGPIPE, SIGXFZ and SIGXFSZ, so pass
``preexec_fn=default_sigint`` (runs in the child between fork and exec).
"""

from __future__ import annotations

import signal

__all__ = ["default_sigint"]


def default_sigint() -> None:
    """Reset SIGINT (and SIGTERM) to their default dispositions in the child."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
