"""Stopping a run on SIGINT / SIGTERM at a safe point (no rclpy import: the CLIs import it early)."""

from __future__ import annotations

import signal
import threading


class Terminated(KeyboardInterrupt):
    """A SIGTERM ended the run (``signum``); a KeyboardInterrupt, so Ctrl-C handling covers it."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


class StopSignals:
    """SIGINT / SIGTERM request a stop instead of raising wherever Python happens to be.

    A signal handler that raises can interrupt a callback deep inside C code (an ODE solver's
    callback, a numba compile) and leave a traceback; instead the first signal is recorded and the
    spin loop calls :meth:`check` between slices, which raises ``KeyboardInterrupt`` (SIGINT) or
    :class:`Terminated` (SIGTERM) at a safe point. A second signal raises at once (a stuck step
    can still be interrupted). An inherited *ignored* SIGINT stays ignored. Main thread only;
    elsewhere this does nothing.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, object] = {}

    def __enter__(self) -> "StopSignals":
        if threading.current_thread() is not threading.main_thread():
            return self
        for sig in (signal.SIGINT, signal.SIGTERM):
            current = signal.getsignal(sig)
            if sig == signal.SIGINT and current == signal.SIG_IGN:
                continue
            self._previous[sig] = signal.signal(sig, self._on_signal)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)  # type: ignore[arg-type]
        self._previous.clear()

    def _on_signal(self, signum: int, frame: object) -> None:
        first = self.signum is None
        self.signum = signum
        if not first:
            self._raise()

    def _raise(self) -> None:
        if self.signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(self.signum)

    def check(self) -> None:
        """Raise if a stop was requested."""
        if self.signum is not None:
            self._raise()
