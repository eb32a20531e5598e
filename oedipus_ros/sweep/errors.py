"""The one exception type of the sweep layer."""

from __future__ import annotations

from ..errors import RunError
from ..located_error import LocatedError

__all__ = ["SweepError", "SweepRunError"]


class SweepError(LocatedError):
    """A sweep file, its keys or values, or the output table is invalid.

    Like :class:`oedipus_ros.scenario.ScenarioError`, the message stands alone
    (printed without a traceback): ``<file>:<line>: <key>: <what is wrong>``,
    with unknown parts left out. ``key`` is the sweep-file key the problem is
    about (``grid.tether.tension``, ``random.n``, ``output``) or ``None``.
    """


class SweepRunError(RunError, RuntimeError):
    """The sweep machinery failed while running (a worker process died, the Dask cluster was lost).

    Rows already finished are in the table; a rerun continues from there.
    """
