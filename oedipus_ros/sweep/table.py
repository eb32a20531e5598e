"""The results table of a sweep, written so that an interrupt loses nothing.

CSV (``.csv``): the table *is* the journal. Each finished case is appended as
one line, flushed and ``fsync``-ed before the next result is taken, so a
crash or ``kill -9`` loses at most the line being written. On open, a torn
last line (no newline at the end: the process died mid-write) is cut off,
the header is checked against this sweep's columns, and the ids already in
the file are the cases a rerun skips. No field ever holds a newline (error
texts are flattened), so "a line" and "a row" are the same thing. When a run
ends (complete or interrupted by SIGINT/SIGTERM), the file is rewritten in
case order through a temporary file and an atomic rename.

Parquet (``.parquet``): a Parquet file cannot be appended to, so finished
cases go to a JSON-lines journal next to it, ``<output>.partial.jsonl``
(same per-line flush + fsync, same torn-line rule), and at the end of a run
the existing table plus the journal are merged into ``<output>`` (temporary
file + atomic rename), after which the journal is removed. A run killed
before the merge leaves the journal; the next run reads table + journal,
skips those cases and merges everything. One journal line per case rather
than one Parquet part file per case: no file-count explosion on big sweeps,
and JSON keeps the types (ints, floats, NaN, text) until the merge.

In both formats a case id appears at most once; a table holding ids that are
not in this sweep (the sweep file, base scenario or reference changed) is an
error, not silently mixed.

One writer at a time: while a sweep has its table open, it holds an exclusive
``fcntl.flock`` on ``<output>.lock`` beside the (symlink-resolved) table,
which also guards the Parquet journal; the file holds the writer's pid. A
second sweep on the same table (the same sweep started twice, or another
sweep with the same output) fails at once with one line naming the table and
the other process, before it reads or writes anything. The lock file is
removed when the table is closed; a lock left by a killed process is free
again (the kernel drops flocks with the process).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
import fcntl
import json
import math
import os
from pathlib import Path
from typing import Any

from ..errors import LocatedError


@dataclass(frozen=True)
class Column:
    """A table column: ``type`` is ``str``, ``int``, ``float``, ``bool`` or ``json`` (vectors)."""

    name: str
    type: str


def _fsync(fh) -> None:
    fh.flush()
    os.fsync(fh.fileno())


def _cut_torn_line(path: Path) -> bool:
    """Drop a final line without its newline (the writer died mid-line). True if something was cut."""
    size = path.stat().st_size
    if size == 0:
        return False
    with path.open("rb+") as fh:
        fh.seek(-1, os.SEEK_END)
        if fh.read(1) == b"\n":
            return False
        # find the last newline
        pos, chunk = size, 65536
        last_nl = -1
        while pos > 0 and last_nl < 0:
            start = max(0, pos - chunk)
            fh.seek(start)
            buf = fh.read(pos - start)
            i = buf.rfind(b"\n")
            if i >= 0:
                last_nl = start + i
            pos = start
        fh.truncate(last_nl + 1)
        fh.flush()
        os.fsync(fh.fileno())
    return True


def _atomic_write(path: Path, write) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _csv_text(value: Any, ctype: str) -> str:
    if value is None:
        return "nan" if ctype == "float" else ""  # a failed case's metrics: NaN, as in the Parquet table
    if ctype == "json" or isinstance(value, (list, tuple)):
        return json.dumps(list(value) if isinstance(value, tuple) else value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else ("inf" if value > 0 else "-inf"))
    return str(value).replace("\r", " ").replace("\n", " ")


def cell_value(text: str, ctype: str) -> Any:
    """A CSV cell's text read back as its column type (``str``/``int``/``float``/``bool``/``json``);
    an empty non-text cell is None (a failed case's missing metric)."""
    if ctype == "str":
        return text
    if text == "":
        return None
    if ctype == "int":
        return int(text)
    if ctype == "float":
        return float(text)
    if ctype == "bool":
        return text == "true"
    return json.loads(text)


class TableLock:
    """The exclusive lock of one results table: ``flock`` on ``<table>.lock``, which holds the owner's pid."""

    def __init__(self, table: Path) -> None:
        self.table = table
        real = Path(os.path.realpath(table))
        self.path = real.with_name(real.name + ".lock")
        self._fd: int | None = None

    def acquire(self) -> None:
        """Take the lock now or raise :class:`LocatedError` naming the table and the process that has it."""
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise LocatedError(f"cannot create the lock file {self.path}: {exc.strerror or exc}", key="output",
                                 path=self.table) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                owner = os.pread(fd, 64, 0).decode(errors="replace").strip()
                os.close(fd)
                who = f"pid {owner}" if owner.isdigit() else "another process"
                raise LocatedError(
                    f"is being written by another sweep ({who}, lock {self.path}); wait for it to finish, or use "
                    "another --output", key="output", path=self.table) from None
            try:  # the holder before us may have removed the file after we opened it: lock the file on disk
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd

    def release(self) -> None:
        """Remove the lock file (while still holding the lock) and drop the lock; idempotent."""
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(fd)


class ResultTable:
    """Common interface: ``rows`` (done so far, by case id), :meth:`append`, :meth:`close`."""

    def __init__(self, path: Path, columns: list[Column], valid_ids: set[str], *, drop_failed: bool = False) -> None:
        self.path = path
        self.columns = columns
        self.names = [c.name for c in columns]
        self.valid_ids = valid_ids
        self.rows: dict[str, dict[str, Any]] = {}
        self.drop_failed = drop_failed
        self.lock: TableLock | None = None  # set by open_table; released by close()

    @property
    def done(self) -> set[str]:
        return set(self.rows)

    def _check_foreign(self, where: Path) -> None:
        foreign = [cid for cid in self.rows if cid not in self.valid_ids]
        if foreign:
            raise LocatedError(
                f"already holds {len(foreign)} case(s) that are not in this sweep (e.g. {foreign[0]}): it was written "
                "by a different sweep, or the sweep file, base scenario or reference changed since; use another "
                "--output or delete the file", key="output", path=where)

    def _take(self, row: dict[str, Any], where: Path, line: int) -> None:
        cid = row.get("case_id")
        if not cid:
            raise LocatedError("row without a case_id", key="output", path=where, line=line)
        if cid not in self.rows:
            self.rows[cid] = row

    def append(self, row: dict[str, Any]) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def sorted_rows(self) -> list[dict[str, Any]]:
        return sorted(self.rows.values(), key=lambda r: (r.get("case_index") is None, r.get("case_index") or 0))


class CsvTable(ResultTable):
    """Append-only CSV with flush + fsync per row (see the module docstring)."""

    def __init__(self, path: Path, columns: list[Column], valid_ids: set[str], *, drop_failed: bool = False) -> None:
        super().__init__(path, columns, valid_ids, drop_failed=drop_failed)
        path.parent.mkdir(parents=True, exist_ok=True)
        types = {c.name: c.type for c in columns}
        fresh = not path.exists() or path.stat().st_size == 0
        if not fresh:
            _cut_torn_line(path)
            with path.open(newline="") as fh:
                reader = csv.reader(fh)
                header = next(reader, None)
                if header is None:
                    fresh = True
                elif header != self.names:
                    raise LocatedError(
                        "exists with different columns (another sweep's table?); use another --output or delete it "
                        f"(expected {len(self.names)} columns starting {', '.join(self.names[:4])}, ...)",
                        key="output", path=path)
                else:
                    for line, rec in enumerate(reader, start=2):
                        if len(rec) != len(self.names):
                            raise LocatedError(f"malformed row ({len(rec)} fields, expected {len(self.names)})",
                                             key="output", path=path, line=line)
                        try:
                            row = {n: cell_value(v, types[n]) for n, v in zip(self.names, rec)}
                        except ValueError as exc:
                            raise LocatedError(f"malformed row: {exc}", key="output", path=path, line=line) from None
                        self._take(row, path, line)
            self._check_foreign(path)
            if drop_failed and any(r.get("status") != "ok" for r in self.rows.values()):
                self.rows = {k: r for k, r in self.rows.items() if r.get("status") == "ok"}
                self._rewrite()
        self._fh = path.open("a", newline="")
        self._w = csv.writer(self._fh, lineterminator="\n")
        self._types = types
        if fresh:
            self._fh.truncate(0)
            self._w.writerow(self.names)
            _fsync(self._fh)

    def _rewrite(self) -> None:
        def write(tmp: Path) -> None:
            with tmp.open("w", newline="") as fh:
                w = csv.writer(fh, lineterminator="\n")
                w.writerow(self.names)
                for r in self.sorted_rows():
                    w.writerow([_csv_text(r.get(c.name), c.type) for c in self.columns])
                _fsync(fh)
        _atomic_write(self.path, write)

    def append(self, row: dict[str, Any]) -> None:
        if row["case_id"] in self.rows:
            return
        # Keep the row in memory first: an interrupt between the two steps must not leave a
        # journal line that the final rewrite (from self.rows) then drops.
        self.rows[row["case_id"]] = row
        self._w.writerow([_csv_text(row.get(c.name), c.type) for c in self.columns])
        _fsync(self._fh)

    def close(self) -> None:
        try:
            if self._fh.closed:
                return
            self._fh.close()
            self._rewrite()  # case order; atomic, so an interrupt here leaves the appended file intact
        finally:
            if self.lock is not None:
                self.lock.release()


class ParquetTable(ResultTable):
    """Parquet output with a JSON-lines journal merged at the end (see the module docstring)."""

    def __init__(self, path: Path, columns: list[Column], valid_ids: set[str], *, drop_failed: bool = False,
                 metadata: dict[str, str] | None = None) -> None:
        super().__init__(path, columns, valid_ids, drop_failed=drop_failed)
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise LocatedError("Parquet output needs pyarrow (pip install pyarrow), or use a .csv output",
                             key="output") from None
        path.parent.mkdir(parents=True, exist_ok=True)
        self.journal = path.with_name(path.name + ".partial.jsonl")
        self.metadata = metadata or {}
        if path.exists():
            import pyarrow.parquet as pq  # optional extra: oedipus_ros[parquet]

            try:
                names = pq.read_schema(path).names
            except Exception as exc:  # pyarrow raises several types for a damaged file
                raise LocatedError(f"cannot read the Parquet table: {exc}; use another --output or delete it",
                                 key="output", path=path) from None
            if names != self.names:
                raise LocatedError("exists with different columns (another sweep's table?); use another --output or "
                                 "delete it", key="output", path=path)
            for i, row in enumerate(read_table(path)):
                self._take(row, path, i + 1)
        if self.journal.exists():
            _cut_torn_line(self.journal)
            with self.journal.open() as fh:
                for line, text in enumerate(fh, start=1):
                    if not text.strip():
                        continue
                    try:
                        row = json.loads(text)
                    except json.JSONDecodeError as exc:
                        raise LocatedError(f"malformed journal line: {exc}", key="output", path=self.journal,
                                         line=line) from None
                    self._take(row, self.journal, line)
        self._check_foreign(path)
        if drop_failed and any(r.get("status") != "ok" for r in self.rows.values()):
            self.rows = {k: r for k, r in self.rows.items() if r.get("status") == "ok"}
            self._merge()
        self._fh = self.journal.open("a")

    def append(self, row: dict[str, Any]) -> None:
        if row["case_id"] in self.rows:
            return
        self.rows[row["case_id"]] = row  # first: the merge at an interrupt writes from self.rows
        self._fh.write(json.dumps({c.name: row.get(c.name) for c in self.columns}) + "\n")
        _fsync(self._fh)

    def _arrow_table(self):
        import pyarrow as pa  # optional extra: oedipus_ros[parquet]

        types = {"str": pa.string(), "int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(),
                 "json": pa.list_(pa.float64())}
        rows = self.sorted_rows()
        arrays = []
        for c in self.columns:
            vals = [r.get(c.name) for r in rows]
            if c.type == "float":
                vals = [float("nan") if v is None else float(v) for v in vals]
            arrays.append(pa.array(vals, types[c.type]))
        table = pa.Table.from_arrays(arrays, names=self.names)
        return table.replace_schema_metadata({k.encode(): v.encode() for k, v in self.metadata.items()})

    def _merge(self) -> None:
        import pyarrow.parquet as pq  # optional extra: oedipus_ros[parquet]

        table = self._arrow_table()
        _atomic_write(self.path, lambda tmp: pq.write_table(table, tmp))
        if self.journal.exists():
            self.journal.unlink()

    def close(self) -> None:
        try:
            if self._fh.closed:
                return
            self._fh.close()
            self._merge()
        finally:
            if self.lock is not None:
                self.lock.release()


def open_table(path: Path, columns: list[Column], valid_ids: set[str], *, drop_failed: bool = False,
               metadata: dict[str, str] | None = None) -> ResultTable:
    """The table for ``path`` (format by suffix), locked for this process, with the rows already done loaded.

    Raises :class:`LocatedError` at once if another process has the table open (see the module docstring).
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LocatedError(f"cannot create the directory {path.parent}: {exc.strerror or exc}", key="output",
                         path=path) from None
    lock = TableLock(path)
    lock.acquire()
    try:
        if path.suffix.lower() == ".csv":
            table: ResultTable = CsvTable(path, columns, valid_ids, drop_failed=drop_failed)
        else:
            table = ParquetTable(path, columns, valid_ids, drop_failed=drop_failed, metadata=metadata)
    except BaseException:
        lock.release()
        raise
    table.lock = lock
    return table


def read_table(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Rows of a finished sweep table (CSV or Parquet) as dicts; CSV values stay text except case_index."""
    p = Path(path)
    if p.suffix.lower() == ".csv":
        with p.open(newline="") as fh:
            return list(csv.DictReader(fh))
    import pyarrow.parquet as pq  # optional extra: oedipus_ros[parquet]

    try:
        return pq.read_table(p).to_pylist()
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise LocatedError(f"cannot read the Parquet table: {exc}", key="output", path=p) from None
