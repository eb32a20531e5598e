"""BagReader: read an MCAP bag (ours or rosbag2's), tolerating truncated and corrupt files (no rclpy).

Strategy: the summary (footer -> summary section, CRC-checked) gives schemas, channels, chunk and
metadata indexes. Without a valid summary (a killed or truncated recording, a damaged summary) the
file is scanned record by record from the start; the scan stops at the first record that does not
fit in the file, or, after a damaged stretch, resumes at the next record that is a plausible chunk.
Every chunk is checked (record header, decompression, size, CRC) before its messages are used; a
bad chunk is skipped. Each problem becomes an entry of :attr:`BagReader.warnings` naming the file
and the byte offset ("<file>: ... at byte offset N"); anything that makes the file unreadable as a
whole raises :class:`BagError` (:class:`BagFormatError`) naming it. Loops are bounded by the file
size: no hang, no read past the end of the file.
"""

from __future__ import annotations

import heapq
import json
import os
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, NamedTuple

from .errors import BagError, BagFormatError
from .manifest import MANIFEST_CRC_KEY, MANIFEST_KEY, MANIFEST_RECORD

MAGIC = b"\x89MCAP0\r\n"
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")
_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")
_CHUNK_HEAD = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression length
_FOOTER = struct.Struct("<BQQQI")  # opcode, length (20), summary start, summary offset start, crc
_FOOTER_LEN = 1 + 8 + 20
_KNOWN_OPS = frozenset(range(0x01, 0x10))
_MAX_SMALL_RECORD = 64 * 1024 * 1024  # schema / channel / metadata / summary records
_MAX_CHUNK = 2**31  # uncompressed bytes of one chunk
_COMPRESSIONS = ("", "zstd", "lz4")


class TopicInfo(NamedTuple):
    topic: str
    type_name: str
    message_count: int
    schema_text: str
    qos_yaml: str
    #: extras (after the contract's five fields)
    type_hash: str = ""
    schema_encoding: str = ""
    message_encoding: str = ""


class BagMessage(NamedTuple):
    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


class _Corrupt(Exception):
    def __init__(self, message: str, offset: int | None = None) -> None:
        super().__init__(message)
        self.offset = offset


class _Buf:
    """Bounds-checked little-endian reader over a bytes object."""

    __slots__ = ("b", "pos", "end", "base")

    def __init__(self, b: bytes, base: int = 0) -> None:
        self.b, self.pos, self.end, self.base = b, 0, len(b), base

    def take(self, n: int) -> bytes:
        if n < 0 or self.pos + n > self.end:
            raise _Corrupt(f"field of {n} bytes runs past the end of its record", self.base + self.pos)
        out = self.b[self.pos:self.pos + n]
        self.pos += n
        return out

    def u16(self) -> int:
        return _U16.unpack(self.take(2))[0]

    def u32(self) -> int:
        return _U32.unpack(self.take(4))[0]

    def u64(self) -> int:
        return _U64.unpack(self.take(8))[0]

    def string(self) -> str:
        at = self.base + self.pos
        try:
            return self.take(self.u32()).decode("utf-8")
        except UnicodeDecodeError:
            raise _Corrupt("string is not valid UTF-8", at) from None

    def blob(self) -> bytes:
        return self.take(self.u32())

    def str_map(self) -> dict[str, str]:
        n = self.u32()
        sub = _Buf(self.take(n), self.base + self.pos - n)
        out: dict[str, str] = {}
        while sub.pos < sub.end:
            k = sub.string()
            out[k] = sub.string()
        return out


@dataclass
class _Schema:
    id: int
    name: str
    encoding: str
    data: bytes
    offset: int


@dataclass
class _Channel:
    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]
    offset: int


@dataclass
class _ChunkRef:
    offset: int  # of the chunk record (opcode byte)
    start: int
    end: int
    compression: str
    uncompressed_size: int
    crc: int
    data_offset: int
    data_length: int
    counts: dict[int, int] | None = None  # per channel, once decoded successfully
    bad: bool = False
    verify_header: bool = False  # indexed mode: re-read and check the record header first


class BagReader:
    """Read a bag: an ``.mcap`` file or a bag directory (its ``.mcap`` is found through
    ``metadata.yaml`` or as the single ``*.mcap`` inside). Context manager.

    ``messages()`` yields in log-time order; ``start_ns`` / ``end_ns`` are inclusive bounds on the
    log time. ``warnings``: problems met so far (a partial read), each naming the file and the byte
    offset. ``complete``: the file has a valid summary (it was closed properly).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.warnings: list[str] = []
        self.complete = False
        self.profile = ""
        self.library = ""
        self._fd: int | None = None
        self._warned: set[str] = set()
        self._schemas: dict[int, _Schema] = {}
        self._channels: dict[int, _Channel] = {}
        self._chunks: list[_ChunkRef] = []
        self._loose: list[tuple[int, int, int, int, bytes]] = []  # top-level messages: cid, log, pub, offset, data
        self._metadata: dict[str, dict[str, str]] = {}
        self._metadata_at: dict[str, int] = {}
        self._counts: dict[int, int] | None = None
        self.path = self._resolve(Path(path))
        try:
            self._fd = os.open(self.path, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
            self.size = os.fstat(self._fd).st_size
        except OSError as exc:
            self.close()
            raise BagError(f"{self.path}: cannot open the bag: {exc.strerror or exc}", path=self.path) from None
        try:
            self._load()
        except BagError:
            self.close()
            raise
        except Exception as exc:  # noqa: BLE001 - anything unexpected about a bad file is a BagError
            self.close()
            raise BagFormatError(f"{self.path}: unreadable MCAP file: {type(exc).__name__}: {exc}",
                                 path=self.path) from None

    # ------------------------------------------------------------------ opening

    @staticmethod
    def _resolve(p: Path) -> Path:
        if p.is_dir():
            found: list[Path] = []
            meta = p / "metadata.yaml"
            if meta.is_file():
                try:
                    import yaml

                    doc = yaml.safe_load(meta.read_text(encoding="utf-8"))
                    rel = doc["rosbag2_bagfile_information"]["relative_file_paths"]
                    found = [p / Path(str(r)).name for r in rel if (p / Path(str(r)).name).is_file()]
                except Exception:  # noqa: BLE001 - a bad metadata.yaml: fall back to the .mcap files
                    found = []
            if not found:
                found = sorted(x for x in p.glob("*.mcap") if x.is_file())
            if not found:
                raise BagError(f"{p}: bag directory without an .mcap file", path=p)
            if len(found) > 1:
                names = ", ".join(x.name for x in found)
                raise BagError(f"{p}: bag directory with {len(found)} .mcap files ({names}); "
                               "split bags are not supported, open one file", path=p)
            return found[0]
        if not p.exists():
            raise BagError(f"{p}: no such bag file or directory", path=p)
        return p

    def _pread(self, offset: int, n: int) -> bytes:
        if self._fd is None:
            raise BagError(f"{self.path}: the reader is closed", path=self.path)
        if offset < 0 or n <= 0 or offset >= self.size:
            return b""
        n = min(n, self.size - offset)
        parts = []
        while n > 0:
            try:
                b = os.pread(self._fd, n, offset)
            except OSError as exc:
                raise BagError(f"{self.path}: read error ({exc.strerror or exc}) at byte offset {offset}",
                               path=self.path, offset=offset) from None
            if not b:
                break
            parts.append(b)
            offset += len(b)
            n -= len(b)
        return b"".join(parts)

    def _warn(self, message: str, offset: int | None = None) -> None:
        text = f"{self.path}: {message}" + ("" if offset is None else f" at byte offset {offset}")
        if text not in self._warned:
            self._warned.add(text)
            self.warnings.append(text)

    def _load(self) -> None:
        if self.size == 0:
            raise BagFormatError(f"{self.path}: empty file, not an MCAP bag", path=self.path, offset=0)
        if self._pread(0, 8) != MAGIC:
            raise BagFormatError(f"{self.path}: not an MCAP file (bad magic at byte offset 0)", path=self.path,
                                 offset=0)
        self._read_header()
        problem = self._read_summary()
        if problem is None:
            self.complete = True
            if self._chunks and not self._channels:  # a writer that does not repeat channels in the summary
                self._chunks.clear()
                stop = self._scan()
                if stop is not None:
                    self._warn(f"linear read stopped: {stop[0]}", stop[1])
            return
        message, offset = problem
        self._schemas.clear()
        self._channels.clear()
        self._chunks.clear()
        self._metadata.clear()
        self._metadata_at.clear()
        self._warn(f"{message}; reading the file linearly", offset)
        stop = self._scan()
        if stop is not None:
            self._warn(f"linear read stopped: {stop[0]}", stop[1])

    def _read_header(self) -> None:
        head = self._pread(8, 9)
        if len(head) == 9 and head[0] == 0x01:
            length = _U64.unpack_from(head, 1)[0]
            if length <= _MAX_SMALL_RECORD:
                try:
                    b = _Buf(self._pread(17, length), 17)
                    self.profile = b.string()
                    self.library = b.string()
                except _Corrupt:
                    pass

    # ------------------------------------------------------------------ summary (indexed) path

    def _read_summary(self) -> tuple[str, int] | None:
        """Load from the summary; None on success, else (problem, offset) for the fallback warning."""
        size = self.size
        if size < 8 + 9 + _FOOTER_LEN + 8 or self._pread(size - 8, 8) != MAGIC:
            return "no MCAP footer (recording not finished: killed or truncated file)", size
        foot_at = size - 8 - _FOOTER_LEN
        op, length, summary_start, offset_start, crc = _FOOTER.unpack(self._pread(foot_at, _FOOTER_LEN))
        if op != 0x02 or length != 20:
            return "corrupt MCAP footer", foot_at
        if summary_start == 0:
            return "file has no summary section", foot_at
        if not 8 < summary_start <= foot_at or foot_at - summary_start > _MAX_SMALL_RECORD * 4:
            return "MCAP footer points to an invalid summary offset", foot_at
        summary = self._pread(summary_start, foot_at - summary_start)
        if crc:
            actual = zlib.crc32(summary)
            actual = zlib.crc32(struct.pack("<BQQQ", 0x02, 20, summary_start, offset_start), actual)
            if actual != crc:
                return "summary CRC mismatch (damaged summary)", summary_start
        try:
            self._parse_summary(summary, summary_start)
        except _Corrupt as exc:
            return f"damaged summary ({exc})", exc.offset if exc.offset is not None else summary_start
        self._data_end = summary_start
        self._check_data_crc(summary_start)
        return None

    def _check_data_crc(self, summary_start: int) -> None:
        """The DataEnd record's CRC of the data section: catches damage in the records that have no
        CRC of their own (header, schemas, channels, metadata) -- chunks are checked one by one."""
        at = summary_start - 13
        rec = self._pread(at, 13) if at >= 8 else b""
        if len(rec) != 13 or rec[0] != 0x0F or _U64.unpack_from(rec, 1)[0] != 4:
            return
        expected = _U32.unpack_from(rec, 9)[0]
        if not expected:
            return
        crc, pos = 0, 0
        while pos < at:
            block = self._pread(pos, min(1 << 22, at - pos))
            if not block:
                break
            crc = zlib.crc32(block, crc)
            pos += len(block)
        if crc != expected:
            self._warn("data section CRC mismatch: a record of the file is damaged (chunks are checked one by one, "
                       "the summary is intact); data end record", at)

    def _parse_summary(self, summary: bytes, base: int) -> None:
        pos, n = 0, len(summary)
        metadata_indexes: list[tuple[int, int, str]] = []
        while pos < n:
            if n - pos < 9:
                raise _Corrupt("truncated summary record", base + pos)
            op, length = _REC.unpack_from(summary, pos)
            if pos + 9 + length > n:
                raise _Corrupt("summary record runs past the summary", base + pos)
            body = _Buf(summary[pos + 9:pos + 9 + length], base + pos + 9)
            if op == 0x03:
                self._add_schema(body, base + pos)
            elif op == 0x04:
                self._add_channel(body, base + pos)
            elif op == 0x08:
                start, end, coff, clen = body.u64(), body.u64(), body.u64(), body.u64()
                body.take(body.u32())  # message index offsets
                body.u64()  # message index length
                comp = body.string()
                csize, usize = body.u64(), body.u64()
                head = 8 + 8 + 8 + 4 + 4 + len(comp.encode()) + 8
                if (comp not in _COMPRESSIONS or not 8 <= coff < base or coff + clen > base or clen != 9 + head + csize
                        or usize > _MAX_CHUNK):
                    raise _Corrupt("inconsistent chunk index", base + pos)
                self._chunks.append(_ChunkRef(offset=coff, start=start, end=end, compression=comp,
                                              uncompressed_size=usize, crc=0, data_offset=coff + 9 + head,
                                              data_length=csize, verify_header=True))
            elif op == 0x0D:
                off, ln = body.u64(), body.u64()
                metadata_indexes.append((off, ln, body.string()))
            pos += 9 + length
        for off, ln, name in metadata_indexes:
            rec = self._pread(off, ln) if 8 <= off < base and 9 <= ln <= _MAX_SMALL_RECORD else b""
            try:
                if len(rec) != ln or rec[0] != 0x0C or _U64.unpack_from(rec, 1)[0] != ln - 9:
                    raise _Corrupt("metadata record does not match its index", off)
                self._add_metadata(_Buf(rec[9:], off + 9), off)
            except _Corrupt as exc:
                self._warn(f"metadata record {name!r} unreadable ({exc})", off)

    # ------------------------------------------------------------------ records

    def _add_schema(self, b: _Buf, at: int) -> None:
        sid = b.u16()
        name = b.string()
        enc = b.string()
        data = b.blob()
        self._schemas.setdefault(sid, _Schema(sid, name, enc, data, at))

    def _add_channel(self, b: _Buf, at: int) -> None:
        cid = b.u16()
        sid = b.u16()
        topic = b.string()
        enc = b.string()
        meta = b.str_map()
        self._channels.setdefault(cid, _Channel(cid, sid, topic, enc, meta, at))

    def _add_metadata(self, b: _Buf, at: int) -> None:
        name = b.string()
        data = b.str_map()
        if name not in self._metadata:
            self._metadata[name] = data
            self._metadata_at[name] = at

    # ------------------------------------------------------------------ linear scan

    def _scan(self) -> tuple[str, int] | None:
        """Record-by-record scan of the data section. None if it reached the end cleanly, else why
        and where it stopped."""
        pos, size = 8, self.size
        self._data_end = size
        while pos < size:
            head = self._pread(pos, 9)
            if len(head) < 9:
                return "truncated record header", pos
            op, length = _REC.unpack(head)
            problem = None
            if op not in _KNOWN_OPS and op < 0x80:
                problem = f"invalid record opcode 0x{op:02x}"
            elif length > size - pos - 9:
                problem = f"record (opcode 0x{op:02x}) of {length} bytes runs past the end of the file"
            elif op in (0x02, 0x0F):  # footer / data end: the summary follows, not data
                self._data_end = pos
                return None
            else:
                try:
                    self._scan_record(op, pos, length)
                except (_Corrupt, struct.error) as exc:
                    problem = f"corrupt record (opcode 0x{op:02x}: {exc})"
            if problem is not None:
                nxt = self._resync(pos + 1)
                if nxt is None:
                    return problem, pos
                self._warn(f"{problem}; skipped {nxt - pos} bytes up to the next chunk record (byte {nxt}); "
                           "the damage starts", pos)
                pos = nxt
                continue
            pos += 9 + length
        return None

    def _scan_record(self, op: int, pos: int, length: int) -> None:
        if op == 0x06:
            self._chunks.append(self._chunk_header(pos, length))
        elif op in (0x03, 0x04, 0x0C, 0x05):
            if length > _MAX_SMALL_RECORD and op != 0x05:
                raise _Corrupt(f"implausible record length {length}", pos)
            b = _Buf(self._pread(pos + 9, length), pos + 9)
            if op == 0x03:
                self._add_schema(b, pos)
            elif op == 0x04:
                self._add_channel(b, pos)
            elif op == 0x0C:
                self._add_metadata(b, pos)
            else:
                cid, _seq, log, pub = _MSG.unpack(b.take(_MSG.size))
                self._loose.append((cid, log, pub, pos, b.take(b.end - b.pos)))

    def _chunk_header(self, pos: int, length: int) -> _ChunkRef:
        """Parse a chunk record's header (not its data); _Corrupt if inconsistent."""
        head = self._pread(pos + 9, min(length, _CHUNK_HEAD.size + 16 + 8))
        if len(head) < _CHUNK_HEAD.size:
            raise _Corrupt("truncated chunk header", pos)
        start, end, usize, crc, clen = _CHUNK_HEAD.unpack_from(head)
        if clen > 16 or len(head) < _CHUNK_HEAD.size + clen + 8:
            raise _Corrupt("bad chunk compression field", pos)
        try:
            comp = head[_CHUNK_HEAD.size:_CHUNK_HEAD.size + clen].decode("ascii")
        except UnicodeDecodeError:
            raise _Corrupt("bad chunk compression field", pos) from None
        rlen = _U64.unpack_from(head, _CHUNK_HEAD.size + clen)[0]
        hl = _CHUNK_HEAD.size + clen + 8
        if comp not in _COMPRESSIONS or rlen != length - hl or usize > _MAX_CHUNK:
            raise _Corrupt("inconsistent chunk header", pos)
        return _ChunkRef(offset=pos, start=start, end=end, compression=comp, uncompressed_size=usize, crc=crc,
                         data_offset=pos + 9 + hl, data_length=rlen)

    def _resync(self, start: int) -> int | None:
        """Offset of the next plausible chunk record at or after ``start`` (bounded search), or None."""
        block = 1 << 20
        pos = start
        while pos < self.size:
            data = self._pread(pos, block + 64)
            if not data:
                return None
            i = data.find(b"\x06")
            while 0 <= i < min(block, len(data)):
                q = pos + i
                try:
                    length = _U64.unpack(self._pread(q + 1, 8))[0] if q + 9 <= self.size else None
                    if length is not None and length <= self.size - q - 9:
                        self._chunk_header(q, length)
                        return q
                except (_Corrupt, struct.error):
                    pass
                i = data.find(b"\x06", i + 1)
            pos += block
        return None

    # ------------------------------------------------------------------ chunks

    def _decode_chunk(self, ref: _ChunkRef) -> list[tuple[int, int, int, bytes]] | None:
        """Messages (channel, log, publish, data) of a chunk, in file order; None (with a warning) if bad."""
        if ref.bad:
            return None
        try:
            if ref.verify_header:
                head = self._pread(ref.offset, 9)
                if len(head) < 9 or head[0] != 0x06:
                    raise _Corrupt("no chunk record where the index points")
                length = _U64.unpack_from(head, 1)[0]
                if length > self.size - ref.offset - 9:
                    raise _Corrupt("chunk record runs past the end of the file")
                actual = self._chunk_header(ref.offset, length)
                if (actual.compression, actual.data_offset, actual.data_length, actual.uncompressed_size) != (
                        ref.compression, ref.data_offset, ref.data_length, ref.uncompressed_size):
                    raise _Corrupt("chunk record does not match its index")
                ref.crc = actual.crc
                ref.verify_header = False
            raw = self._pread(ref.data_offset, ref.data_length)
            if len(raw) != ref.data_length:
                raise _Corrupt("chunk data truncated")
            data = _decompress(raw, ref.compression, ref.uncompressed_size)
            if ref.crc and zlib.crc32(data) != ref.crc:
                raise _Corrupt("chunk CRC mismatch")
            out = []
            pos, n = 0, len(data)
            while pos < n:
                if n - pos < 9:
                    raise _Corrupt("truncated record inside the chunk")
                op, length = _REC.unpack_from(data, pos)
                if length > n - pos - 9:
                    raise _Corrupt("record runs past the end of the chunk")
                if op == 0x05:
                    if length < _MSG.size:
                        raise _Corrupt("message record too short")
                    cid, _seq, log, pub = _MSG.unpack_from(data, pos + 9)
                    out.append((cid, log, pub, data[pos + 9 + _MSG.size:pos + 9 + length]))
                elif op in (0x03, 0x04):
                    b = _Buf(data[pos + 9:pos + 9 + length])
                    (self._add_schema if op == 0x03 else self._add_channel)(b, ref.offset)
                pos += 9 + length
        except (_Corrupt, struct.error) as exc:
            ref.bad = True
            self._warn(f"skipped a corrupt chunk ({exc})", ref.offset)
            return None
        except Exception as exc:  # noqa: BLE001 - decompressor errors of any kind
            ref.bad = True
            self._warn(f"skipped a corrupt chunk ({type(exc).__name__}: {exc})", ref.offset)
            return None
        if out:
            lo = min(m[1] for m in out)
            hi = max(m[1] for m in out)
            if lo < ref.start or hi > ref.end:
                self._warn("chunk header times do not cover its messages (log-time order may be off)", ref.offset)
        ref.counts = {}
        for m in out:
            ref.counts[m[0]] = ref.counts.get(m[0], 0) + 1
        return out

    # ------------------------------------------------------------------ public API

    def _channel_names(self) -> dict[int, tuple[str, str]]:
        out = {}
        for cid, ch in self._channels.items():
            s = self._schemas.get(ch.schema_id)
            out[cid] = (ch.topic, s.name if s is not None else "")
        return out

    def _count(self) -> dict[int, int]:
        if self._counts is None:
            counts: dict[int, int] = {}
            for ref in self._chunks:
                if ref.counts is None and not ref.bad:
                    self._decode_chunk(ref)
                for cid, c in (ref.counts or {}).items():
                    counts[cid] = counts.get(cid, 0) + c
            for cid, *_ in self._loose:
                counts[cid] = counts.get(cid, 0) + 1
            self._counts = counts
        return self._counts

    def topics(self) -> dict[str, TopicInfo]:
        """Topic -> TopicInfo; message counts are of the readable messages (every chunk is checked)."""
        self._check_open()
        counts = self._count()
        out: dict[str, TopicInfo] = {}
        for cid, ch in sorted(self._channels.items()):
            s = self._schemas.get(ch.schema_id)
            if s is None and ch.schema_id != 0:
                self._warn(f"topic {ch.topic!r}: its schema (id {ch.schema_id}) is missing; channel record",
                           ch.offset)
            prev = out.get(ch.topic)
            n = counts.get(cid, 0) + (prev.message_count if prev else 0)
            out[ch.topic] = TopicInfo(
                topic=ch.topic, type_name=s.name if s else "", message_count=n,
                schema_text=s.data.decode("utf-8", errors="replace") if s else "",
                qos_yaml=ch.metadata.get("offered_qos_profiles", ""), type_hash=ch.metadata.get("topic_type_hash", ""),
                schema_encoding=s.encoding if s else "", message_encoding=ch.message_encoding)
        return out

    def message_count(self) -> int:
        """Readable messages in the bag."""
        self._check_open()
        return sum(self._count().values())

    def messages(self, topics: Iterable[str] | None = None, *, start_ns: int | None = None,
                 end_ns: int | None = None) -> Iterator[BagMessage]:
        """Messages in log-time order (ties in file order), optionally of ``topics`` only and with
        ``start_ns <= log_time_ns <= end_ns``. Corrupt chunks are skipped with a warning."""
        self._check_open()
        wanted = None if topics is None else set([topics] if isinstance(topics, str) else topics)
        lo = -1 if start_ns is None else start_ns
        hi = 2**64 if end_ns is None else end_ns
        return self._iter(wanted, lo, hi)

    def _iter(self, wanted: set[str] | None, lo: int, hi: int) -> Iterator[BagMessage]:
        names = self._channel_names()
        unknown_warned: set[int] = set()

        def keep(cid: int, log: int, offset: int) -> tuple[str, str] | None:
            if not lo <= log <= hi:
                return None
            tn = names.get(cid)
            if tn is None:
                if cid not in self._channels:
                    if cid not in unknown_warned:
                        unknown_warned.add(cid)
                        self._warn(f"messages of unknown channel id {cid} skipped", offset)
                    return None
                names.update(self._channel_names())
                tn = names[cid]
            if wanted is not None and tn[0] not in wanted:
                return None
            return tn

        heap: list[tuple[int, int, int, BagMessage]] = []
        for i, (cid, log, pub, off, data) in enumerate(sorted(self._loose, key=lambda m: (m[1], m[3]))):
            tn = keep(cid, log, off)
            if tn is not None:
                heapq.heappush(heap, (log, -1, i, BagMessage(tn[0], tn[1], log, pub, data)))
        refs = sorted(self._chunks, key=lambda r: (r.start, r.offset))
        wanted_cids = None
        if wanted is not None:
            wanted_cids = {cid for cid, ch in self._channels.items() if ch.topic in wanted}
        for seq, ref in enumerate(refs):
            if ref.bad or ref.end < lo or ref.start > hi:
                continue
            if wanted_cids is not None and ref.counts is not None and not (set(ref.counts) & wanted_cids):
                continue
            while heap and heap[0][0] <= ref.start:
                yield heapq.heappop(heap)[3]
            self._check_open()
            msgs = self._decode_chunk(ref)
            if msgs is None:
                continue
            names.update(self._channel_names())  # a chunk may carry channels of its own
            for i, (cid, log, pub, data) in enumerate(msgs):
                tn = keep(cid, log, ref.offset)
                if tn is not None:
                    heapq.heappush(heap, (log, seq, i, BagMessage(tn[0], tn[1], log, pub, data)))
        while heap:
            yield heapq.heappop(heap)[3]

    def metadata(self) -> dict[str, dict[str, str]]:
        """Every MCAP metadata record by name (the first of each name)."""
        self._check_open()
        return {k: dict(v) for k, v in self._metadata.items()}

    def manifest(self) -> dict | None:
        """The run manifest (record ``oedipus_ros.manifest``), or None if absent or unreadable (warning)."""
        self._check_open()
        record = self._metadata.get(MANIFEST_RECORD, {})
        text = record.get(MANIFEST_KEY)
        if text is None:
            return None
        at = self._metadata_at.get(MANIFEST_RECORD)
        crc = record.get(MANIFEST_CRC_KEY)
        if crc is not None and crc != f"{zlib.crc32(text.encode('utf-8', errors='surrogateescape')):08x}":
            self._warn("manifest record damaged (CRC mismatch), ignored; metadata record", at)
            return None
        try:
            value = json.loads(text)
        except ValueError as exc:
            self._warn(f"manifest record is not valid JSON ({exc}), ignored; metadata record", at)
            return None
        if not isinstance(value, dict):
            self._warn("manifest record is not a JSON object, ignored; metadata record", at)
            return None
        return value

    def rosbag2_metadata(self) -> dict[str, Any] | None:
        """The parsed ``serialized_metadata`` of the ``rosbag2`` record, or None if absent/unreadable."""
        self._check_open()
        text = self._metadata.get("rosbag2", {}).get("serialized_metadata")
        if text is None:
            return None
        try:
            import yaml

            value = yaml.safe_load(text)
        except Exception as exc:  # noqa: BLE001
            self._warn(f"rosbag2 metadata record is not valid YAML ({exc}); metadata record",
                       self._metadata_at.get("rosbag2"))
            return None
        return value if isinstance(value, dict) else None

    def _check_open(self) -> None:
        if self._fd is None:
            raise BagError(f"{self.path}: the reader is closed", path=self.path)

    def close(self) -> None:
        fd, self._fd = self._fd, None
        if fd is not None:
            try:
                os.close(fd)
            except OSError:
                pass

    def __enter__(self) -> "BagReader":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001
            pass

    def __repr__(self) -> str:
        return f"<BagReader {self.path} {'complete' if self.complete else 'partial'}>"


def _decompress(raw: bytes, compression: str, size: int) -> bytes:
    """Decompress a chunk, never producing more than ``size`` + 1 bytes; _Corrupt on a size mismatch."""
    if compression == "":
        data = raw
    elif compression == "zstd":
        import zstandard

        reader = zstandard.ZstdDecompressor().stream_reader(raw, read_across_frames=True)
        parts, total = [], 0
        while total <= size:
            piece = reader.read(min(1 << 20, size + 1 - total))
            if not piece:
                break
            parts.append(piece)
            total += len(piece)
        data = b"".join(parts)
    elif compression == "lz4":
        import lz4.frame

        d = lz4.frame.LZ4FrameDecompressor()
        data = d.decompress(raw, max_length=size + 1)
    else:
        raise _Corrupt(f"unsupported chunk compression {compression!r}")
    if len(data) != size:
        raise _Corrupt(f"chunk decompresses to {len(data)} bytes, its header says {size}")
    return data
