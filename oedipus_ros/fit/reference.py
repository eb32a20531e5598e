"""Reference histories (flight data, or a recorded run) and the residual against a model run.

A reference is one coning measure sampled at flight times: ``deviation`` (spin
axis from the field, the flight-data quantity of the paper's Fig. 3),
``coning`` (half-angle between spin axis and H) or ``momentum_offset`` (H from
the field). Inside, values are radians; files and reports use degrees.

CSV layout (a header row, then numbers; ``#`` lines and blank lines are
skipped)::

    flight_time_s,deviation_deg
    121.0,3.50
    121.1,3.52

Value columns recognised, per quantity: ``deviation_deg`` / ``deviation_rad``,
``coning_deg`` / ``coning_rad`` / ``coning_half_angle_rad``,
``momentum_offset_deg`` / ``momentum_offset_rad``. The time series written by
``oedipus-sim run --csv`` is therefore a valid reference. When a file holds
several quantities, choose one (``quantity=``). Flight times must strictly
increase.

Bags: :func:`load_reference` dispatches on the file suffix through
:data:`LOADERS`. A bag (``.mcap``, or a rosbag2 directory) loader is the hook
:func:`register_loader` -- the bag layer registers one when it lands
(``register_loader(".mcap", load_bag_reference)``; a loader takes
``(path, quantity)`` and returns a :class:`Reference`). Until then a bag
reference is a clear :class:`LocatedError`.
"""

from __future__ import annotations

from collections.abc import Callable
import csv
from dataclasses import dataclass, field
import math
import os
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..analysis.bagdata import load_run
from ..errors import BagError, LocatedError

Quantity = Literal["deviation", "coning", "momentum_offset"]
QUANTITIES: tuple[str, ...] = ("deviation", "coning", "momentum_offset")

#: column name -> (quantity, factor to radians)
_COLUMNS: dict[str, tuple[str, float]] = {
    "deviation_deg": ("deviation", math.pi / 180.0),
    "deviation_rad": ("deviation", 1.0),
    "coning_deg": ("coning", math.pi / 180.0),
    "coning_rad": ("coning", 1.0),
    "coning_half_angle_deg": ("coning", math.pi / 180.0),
    "coning_half_angle_rad": ("coning", 1.0),
    "momentum_offset_deg": ("momentum_offset", math.pi / 180.0),
    "momentum_offset_rad": ("momentum_offset", 1.0),
}
TIME_COLUMN = "flight_time_s"


@dataclass(frozen=True, eq=False)
class Reference:
    """A reference history: ``values`` (rad) of ``quantity`` at ``flight_time`` (s, T+), strictly increasing."""

    quantity: str
    flight_time: NDArray[np.float64]
    values: NDArray[np.float64]
    source: str = ""
    column: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.asarray(self.flight_time, dtype=float)
        v = np.asarray(self.values, dtype=float)
        if self.quantity not in QUANTITIES:
            raise LocatedError(f"quantity {self.quantity!r} is not one of {', '.join(QUANTITIES)}", path=self.source or None)
        if t.ndim != 1 or t.shape != v.shape:
            raise LocatedError("flight_time and values must be 1-D arrays of the same length", path=self.source or None)
        if t.size < 2:
            raise LocatedError(f"needs at least 2 samples, got {t.size}", path=self.source or None)
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise LocatedError("times and values must be finite", path=self.source or None)
        if np.any(np.diff(t) <= 0):
            i = int(np.argmax(np.diff(t) <= 0))
            raise LocatedError(f"flight times must strictly increase (sample {i + 1}: {t[i]:g} then {t[i + 1]:g})",
                           path=self.source or None)
        t.setflags(write=False)
        v.setflags(write=False)
        object.__setattr__(self, "flight_time", t)
        object.__setattr__(self, "values", v)

    @property
    def degrees(self) -> NDArray[np.float64]:
        return np.degrees(self.values)

    @property
    def span(self) -> tuple[float, float]:
        return float(self.flight_time[0]), float(self.flight_time[-1])

    def __len__(self) -> int:
        return int(self.flight_time.size)


Loader = Callable[[Path, "str | None"], Reference]
#: file suffix (lower case, with the dot; "/" for a directory) -> loader
LOADERS: dict[str, Loader] = {}


def register_loader(suffix: str, loader: Loader) -> None:
    """Make :func:`load_reference` read files ending in ``suffix`` (``".mcap"``; ``"/"`` = a directory) with ``loader``."""
    LOADERS[suffix.lower()] = loader


def load_reference(path: str | os.PathLike[str], quantity: str | None = None) -> Reference:
    """Read a reference history; the loader is chosen by suffix (:data:`LOADERS`). Raises :class:`LocatedError`."""
    p = Path(path).expanduser()
    if quantity is not None and quantity not in QUANTITIES:
        raise LocatedError(f"unknown quantity {quantity!r}; expected one of {', '.join(QUANTITIES)}", key="quantity")
    if not p.exists():
        raise LocatedError("no such reference file", path=p)
    suffix = "/" if p.is_dir() else p.suffix.lower()
    loader = LOADERS.get(suffix)
    if loader is None:
        if suffix in (".mcap", "/", ".db3"):
            raise LocatedError(
                "bag references are not supported yet (no bag loader registered; export the history as CSV "
                f"with columns {TIME_COLUMN} and deviation_deg or coning_deg)", path=p)
        raise LocatedError(f"unsupported reference type {suffix or '(no suffix)'!r}; expected a CSV file "
                       f"({', '.join(sorted(LOADERS))})", path=p)
    return loader(p, quantity)


def load_reference_csv(path: str | os.PathLike[str], quantity: str | None = None) -> Reference:
    """Read a CSV reference (see the module docstring). Raises :class:`LocatedError` naming file, line and column."""
    p = Path(path)
    try:
        fh = p.open(newline="")
    except OSError as exc:
        raise LocatedError(f"cannot read: {exc.strerror or exc}", path=p) from None
    with fh:
        rows = [(i + 1, r) for i, r in enumerate(csv.reader(fh))]
    rows = [(ln, r) for ln, r in rows if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not rows:
        raise LocatedError(f"is empty; expected a header row with {TIME_COLUMN} and a value column", path=p)
    head_line, header = rows[0]
    header = [h.strip() for h in header]
    if TIME_COLUMN not in header:
        raise LocatedError(f"has no {TIME_COLUMN!r} column (header: {', '.join(header)})", path=p, line=head_line)
    present = [c for c in header if c in _COLUMNS]
    if quantity is not None:
        present = [c for c in present if _COLUMNS[c][0] == quantity]
    quantities = sorted({_COLUMNS[c][0] for c in present})
    if not present:
        want = [c for c, (q, _) in _COLUMNS.items() if quantity is None or q == quantity]
        raise LocatedError(f"has no value column{' for ' + quantity if quantity else ''}; expected one of "
                       f"{', '.join(want)} (header: {', '.join(header)})", path=p, line=head_line)
    if len(quantities) > 1:
        raise LocatedError(f"holds several quantities ({', '.join(quantities)}); choose one with quantity / --quantity",
                       path=p, line=head_line)
    col = next((c for c in present if c.endswith("_deg")), present[0])  # prefer degrees if both are there
    q, factor = _COLUMNS[col]
    it, iv = header.index(TIME_COLUMN), header.index(col)
    t: list[float] = []
    v: list[float] = []
    for ln, r in rows[1:]:
        for idx, name, out in ((it, TIME_COLUMN, t), (iv, col, v)):
            if idx >= len(r):
                raise LocatedError(f"row has {len(r)} fields, no value for {name!r}", path=p, line=ln)
            try:
                x = float(r[idx])
            except ValueError:
                raise LocatedError(f"{name}: {r[idx]!r} is not a number", path=p, line=ln) from None
            if not math.isfinite(x):
                raise LocatedError(f"{name}: {r[idx]!r} is not finite", path=p, line=ln)
            out.append(x)
        if len(t) > 1 and t[-1] <= t[-2]:
            raise LocatedError(f"{TIME_COLUMN} must strictly increase ({t[-2]:g} then {t[-1]:g})", path=p, line=ln)
    if len(t) < 2:
        raise LocatedError(f"needs at least 2 data rows, got {len(t)}", path=p)
    return Reference(q, np.asarray(t), np.asarray(v) * factor, source=str(p), column=col)


register_loader(".csv", load_reference_csv)
register_loader(".txt", load_reference_csv)


def model_history(trajectory, quantity: str) -> NDArray[np.float64]:
    """The model's history of ``quantity`` (rad) from a :class:`~oedipus_ros.dynamics.integrate.Trajectory`."""
    if quantity == "deviation":
        return np.asarray(trajectory.deviation)
    if quantity == "coning":
        return np.asarray(trajectory.coning)
    if quantity == "momentum_offset":
        return np.asarray(trajectory.momentum_offset)
    raise LocatedError(f"unknown quantity {quantity!r}; expected one of {', '.join(QUANTITIES)}", key="quantity")


GRIDS = ("reference", "model")


def residual(model_time: NDArray[np.float64], model_values: NDArray[np.float64], reference: Reference,
             grid: str = "reference") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Model minus reference (rad) on the overlap of the two time spans; returns (flight times, residuals).

    grid ``reference`` (default): at the reference's sample times inside the
    model run, the model linearly interpolated there (the model is sampled
    densely, every ``output.sample_dt``). Each residual is then one measured
    sample, so the residual count is the data count and the least-squares
    covariance is not inflated by interpolated, correlated points when the
    reference is sparser than the model.
    grid ``model``: at the model's sample times inside the reference's span,
    the reference interpolated there.
    The two are identical when the reference was sampled at the model's times.
    """
    tm = np.asarray(model_time, dtype=float)
    xm = np.asarray(model_values, dtype=float)
    tr, xr = reference.flight_time, reference.values
    eps = 1e-9
    if grid == "reference":
        sel = (tr >= tm[0] - eps) & (tr <= tm[-1] + eps)
        t = tr[sel]
        return t, np.interp(t, tm, xm) - xr[sel]
    if grid == "model":
        sel = (tm >= tr[0] - eps) & (tm <= tr[-1] + eps)
        t = tm[sel]
        return t, xm[sel] - np.interp(t, tr, xr)
    raise LocatedError(f"unknown residual grid {grid!r}; expected one of {', '.join(GRIDS)}", key="residual_grid")


def load_bag_reference(path: str | os.PathLike[str], quantity: str | None = None) -> Reference:
    """A reference history from a recorded run (MCAP file or bag directory).

    ``deviation`` (the default) is the magnetometer-only deviation of
    ``<ns>/coning/measured`` (what flight data is); ``coning`` and
    ``momentum_offset`` are the true values of ``<ns>/coning/true``.
    """
    q = quantity or "deviation"
    try:
        run = load_run(path, topics=["coning_measured", "coning_true"])
    except BagError as exc:
        raise LocatedError(f"cannot read the bag: {exc}", path=Path(path)) from None
    series = run.coning_measured if q == "deviation" else run.coning_true
    if series is None or len(series.t) < 2:
        raise LocatedError(f"has no {'coning/measured' if q == 'deviation' else 'coning/true'} samples", path=Path(path))
    values = {"deviation": series.deviation, "coning": getattr(series, "coning", None),
              "momentum_offset": getattr(series, "momentum_offset", None)}[q]
    topic = "coning/measured x" if q == "deviation" else f"coning/true {q}"
    return Reference(q, np.asarray(series.t, dtype=float), np.asarray(values, dtype=float), source=str(path),
                     column=topic, meta={"warnings": list(run.warnings)})


register_loader(".mcap", load_bag_reference)
register_loader("/", load_bag_reference)
