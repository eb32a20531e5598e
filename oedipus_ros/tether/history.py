"""A measured or prescribed tether-tension history, held piecewise constant over lock steps.

``tether.history_csv`` names a CSV with a header row and the columns ``flight_time_s`` (s, T+)
and ``tension_N`` (N): the tension magnitude, linearly interpolated between rows and 0 outside
them. It replaces the two-level profile (tension / residual tension) of
:class:`~oedipus_ros.tether.profile.TetherProfile`; the direction still comes from theta / phi.

The node graph holds the tether force over each lock step of ``graph.step`` seconds at its value
at the step's midpoint; :meth:`TensionHistory.held_segments` gives the dynamics core the same
piecewise-constant magnitude on the same grid, so ``runner: core`` (oedipus-sim, the sweep) and
``runner: graph`` apply the same tension for the same scenario. Times here are t, s after
separation (the core's time); the CSV's flight times are shifted by the separation time.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError

#: Required CSV columns.
COLUMNS = ("flight_time_s", "tension_N")
#: The largest tension-history file read (bytes): 700 s at 1 kHz is ~15 MB; a larger file (or a
#: device that never ends) is refused before it is read whole.
MAX_CSV_BYTES = 64 * 2**20


@dataclass(frozen=True, eq=False)
class TensionHistory:
    """Tension magnitude samples ``tension`` (N, >= 0) at strictly increasing ``t`` (s after
    separation), linearly interpolated, 0 outside; held over steps of ``hold_step`` s (> 0) that
    start at t = 0 (the lock-step grid). ``source``: the file it came from, for messages."""

    t: NDArray[np.float64]
    tension: NDArray[np.float64]
    hold_step: float
    source: str = ""

    def __post_init__(self) -> None:
        t, f = np.asarray(self.t, dtype=float), np.asarray(self.tension, dtype=float)
        where = f"{self.source}: " if self.source else ""
        if t.ndim != 1 or t.shape != f.shape or t.size < 2:
            raise ParameterError(f"{where}a tension history needs at least 2 (time, tension) rows")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(f))):
            raise ParameterError(f"{where}a tension history needs at least 2 rows of finite numbers")
        if np.any(np.diff(t) <= 0):
            raise ParameterError(f"{where}flight_time_s must increase strictly")
        if np.any(f < 0):
            raise ParameterError(f"{where}tension_N must be >= 0 N")
        if not (np.isfinite(self.hold_step) and self.hold_step > 0):
            raise ParameterError(f"{where}hold step must be finite and > 0 s, got {self.hold_step}")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "tension", f)

    def magnitude(self, t: ArrayLike) -> NDArray[np.float64]:
        """Interpolated tension (N) at times ``t`` after separation (s); 0 outside the samples."""
        return np.interp(np.asarray(t, dtype=float), self.t, self.tension, left=0.0, right=0.0)

    def outside(self, duration: float) -> bool:
        """True if every sample lies outside the run [0, ``duration``] s after separation (no tension at all)."""
        return bool(self.t[-1] <= 0.0 or self.t[0] >= duration)

    def held_segments(self, t_start: float, t_end: float) -> list[tuple[float, float, float]]:
        """(a, b, F): the magnitude held over the lock steps of [t_start, t_end], F = the value at
        each step's midpoint (what the tether node publishes); adjacent steps of equal F merged."""
        h = self.hold_step
        k0 = int(np.floor(t_start / h + 1e-9))
        k1 = int(np.ceil(t_end / h - 1e-9))
        edges = np.clip(h * np.arange(k0, k1 + 1, dtype=float), t_start, t_end)
        mids = h * (np.arange(k0, k1, dtype=float) + 0.5)
        F = self.magnitude(mids)
        out: list[tuple[float, float, float]] = []
        for a, b, f in zip(edges[:-1], edges[1:], F):
            if b <= a:
                continue
            if out and out[-1][2] == f:
                out[-1] = (out[-1][0], float(b), out[-1][2])
            else:
                out.append((float(a), float(b), float(f)))
        return out


def load_tension_history(path: str | Path, *, separation_start: float, hold_step: float) -> TensionHistory:
    """Read a tension-history CSV (columns :data:`COLUMNS`); flight times -> t after separation.

    Raises :class:`ParameterError` naming the file: unreadable, empty, larger than
    :data:`MAX_CSV_BYTES`, not CSV, missing columns, fewer than 2 rows, non-finite values, times not
    strictly increasing, negative tension.
    """
    p = Path(path)
    try:
        chunks, size = [], 0
        with open(p, "rb") as f:  # in pieces: read(MAX_CSV_BYTES) would allocate that much at once
            while chunk := f.read(1 << 20):
                size += len(chunk)
                if size > MAX_CSV_BYTES:
                    raise ParameterError(f"{p} is larger than {MAX_CSV_BYTES // 2**20} MiB, the most a tension "
                                      "history may be")
                chunks.append(chunk)
        raw = b"".join(chunks)
    except OSError as exc:
        raise ParameterError(f"cannot read {p}: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{p} is not a valid CSV: not UTF-8 text (byte {exc.start})") from None
    if not text.strip():
        raise ParameterError(f"{p} is empty; a tension history needs a header row ({','.join(COLUMNS)}) "
                          "and at least 2 rows")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # numpy's warnings (e.g. no data rows) become the one line below
            data = np.genfromtxt(io.StringIO(text), delimiter=",", names=True)
    except (ValueError, IndexError, UserWarning) as exc:
        reason = " ".join(str(exc).replace("Some errors were detected !", "").split())
        raise ParameterError(f"{p} is not a valid CSV: {reason}") from None
    names = data.dtype.names or ()
    if not set(COLUMNS) <= set(names):
        raise ParameterError(f"{p} needs the columns {', '.join(COLUMNS)}; has {list(names)}")
    t = np.atleast_1d(data["flight_time_s"]).astype(float)
    f = np.atleast_1d(data["tension_N"]).astype(float)
    return TensionHistory(t - separation_start, f, hold_step, source=str(p))
