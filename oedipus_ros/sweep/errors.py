"""The one exception type of the sweep layer."""

from __future__ import annotations

from pathlib import Path

__all__ = ["SweepError", "SweepRunError"]


class SweepError(ValueError):
    """A sweep file, its keys or values, or the output table is invalid.

    Like :class:`oedipus_ros.scenario.ScenarioError`, the message stands alone
    (printed without a traceback): ``<file>:<line>: <key>: <what is wrong>``,
    with unknown parts left out. ``key`` is the sweep-file key the problem is
    about (``grid.tether.tension``, ``random.n``, ``output``) or ``None``.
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

    def __reduce__(self):  # keep the attributes through pickling (process pool, Dask)
        return (_rebuild, (self.reason, self.key, self.path, self.line))


def _rebuild(reason: str, key: str | None, path: Path | None, line: int | None) -> SweepError:
    return SweepError(reason, key=key, path=path, line=line)


class SweepRunError(RuntimeError):
    """The sweep machinery failed while running (a worker process died, the Dask cluster was lost).

    Rows already finished are in the table; a rerun continues from there.
    """
