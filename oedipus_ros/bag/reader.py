"""BagReader: read an MCAP bag (ours or rosbag2's), tolerating truncated and corrupt files (no rclpy).

Strategy: the summary (footer -> summary section, CRC-checked) gives schemas, channels, chunk and
metadata indexes. Without a valid summary (a killed or truncated recording, a damaged summary) the
file is scanned record by record from the start; the scan stops at the first record that does not
fit in the file, or, after a damaged stretch, resumes at the next record that is a plausible chunk.
Every chunk is checked (record header, decompression, size, CRC) before its messages are used; a
bad chunk is skipped. Each problem becomes an entry of :attr:`BagReader.warnings` naming the file
and the byte offset ("<file>: ... at byte offset N"); anything that makes the file unreadable as a
whole raises :class:`BagError` (:class:`BagError`) naming it. Loops are bounded by the file
size: no hang, no read past the end of the file.

Records are parsed with mcap's own record classes (``mcap.records``: ``Header.read``,
``Schema.read``, ``ChunkIndex.read``, ...) over its ``ReadDataStream``; this module adds only what
mcap's readers do not do: bounds (a field may not run past its record, :class:`_Exact`), the
consistency checks between a record and the index that points to it, and the resynchronising scan.
A chunk record's header is read field by field with the same stream functions, in ``Chunk.read``'s
order, without loading its data (the scan must not read every candidate chunk whole).
"""

from __future__ import annotations

from dataclasses import dataclass
import heapq
import io
import json
import os
from pathlib import Path
import struct
from typing import Any, Iterable, Iterator, NamedTuple
import zlib

import lz4.frame
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.records import (Channel as ChannelRecord, ChunkIndex, DataEnd, Footer, Header, Message, Metadata,
                          MetadataIndex, Schema)
import yaml
import zstandard

from ..errors import BagError
from .manifest import MANIFEST_CRC_KEY, MANIFEST_KEY, MANIFEST_RECORD

MAGIC = b"\x89MCAP0\r\n"
_FOOTER_LEN = 1 + 8 + 20  # opcode, length (20), summary start, summary offset start, crc
_CHUNK_FIXED = 8 + 8 + 8 + 4 + 4  # start, end, uncompressed size, crc, compression length
_MSG_FIXED = 2 + 4 + 8 + 8  # channel, sequence, log time, publish time
#: Message record head inside a verified chunk (opcode, length, then Message.read's fixed fields):
#: the one place not parsed by mcap.records. Reading 150k messages (benchmarks/bench_bag_write.py's
#: bag, best of 5, old and new reader interleaved): Message.read per message took 1.08 s against
#: 0.51 s for the earlier hand-written reader; this unpack 0.27 s against 0.26 s (a quieter moment
#: of the shared machine). tests/bag/test_bag_interop.py checks the result against mcap's reader.
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_OP_MESSAGE = int(Opcode.MESSAGE)  # a plain int: compared once per message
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


class _Exact(io.BytesIO):
    """A record body for mcap's ReadDataStream whose ``read(n)`` returns exactly ``n`` bytes or
    raises _Corrupt (ReadDataStream accepts a short read of a length-prefixed field silently)."""

    def read(self, n: int | None = -1) -> bytes:
        out = super().read(n)
        if n is not None and 0 <= n != len(out):
            raise _Corrupt(f"a field of {n} bytes runs past the end of its record")
        return out


def _stream(data: bytes) -> ReadDataStream:
    return ReadDataStream(_Exact(data))


def _frame(head: bytes) -> tuple[int, int]:
    """(opcode, length) of the 9-byte record head ``head``."""
    st = _stream(head)
    return st.read1(), st.read8()


def _parse(cls: Any, body: bytes, at: int, *args: Any) -> Any:
    """``cls.read`` (an ``mcap.records`` class) over ``body``; _Corrupt naming the record at ``at``."""
    try:
        return cls.read(_stream(body), *args)
    except _Corrupt as exc:
        raise _Corrupt(f"{cls.__name__} record: {exc}", at) from None
    except (EndOfFile, struct.error):
        raise _Corrupt(f"{cls.__name__} record truncated", at) from None
    except UnicodeDecodeError:
        raise _Corrupt(f"{cls.__name__} record: a string is not valid UTF-8", at) from None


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
            raise BagError(f"{self.path}: unreadable MCAP file: {type(exc).__name__}: {exc}",
                                 path=self.path) from None

    # ------------------------------------------------------------------ opening

    @staticmethod
    def _resolve(p: Path) -> Path:
        if p.is_dir():
            found: list[Path] = []
            meta = p / "metadata.yaml"
            if meta.is_file():
                try:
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
            raise BagError(f"{self.path}: empty file, not an MCAP bag", path=self.path, offset=0)
        if self._pread(0, 8) != MAGIC:
            raise BagError(f"{self.path}: not an MCAP file (bad magic at byte offset 0)", path=self.path,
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
        if len(head) == 9:
            op, length = _frame(head)
            if op == Opcode.HEADER and length <= _MAX_SMALL_RECORD:
                try:
                    header = _parse(Header, self._pread(17, length), 8)
                    self.profile, self.library = header.profile, header.library
                except _Corrupt:
                    pass

    # ------------------------------------------------------------------ summary (indexed) path

    def _read_summary(self) -> tuple[str, int] | None:
        """Load from the summary; None on success, else (problem, offset) for the fallback warning."""
        size = self.size
        if size < 8 + 9 + _FOOTER_LEN + 8 or self._pread(size - 8, 8) != MAGIC:
            return "no MCAP footer (recording not finished: killed or truncated file)", size
        foot_at = size - 8 - _FOOTER_LEN
        raw_footer = self._pread(foot_at, _FOOTER_LEN)
        op, length = _frame(raw_footer[:9])
        if op != Opcode.FOOTER or length != 20:
            return "corrupt MCAP footer", foot_at
        footer = _parse(Footer, raw_footer[9:], foot_at)
        summary_start, crc = footer.summary_start, footer.summary_crc
        if summary_start == 0:
            return "file has no summary section", foot_at
        if not 8 < summary_start <= foot_at or foot_at - summary_start > _MAX_SMALL_RECORD * 4:
            return "MCAP footer points to an invalid summary offset", foot_at
        summary = self._pread(summary_start, foot_at - summary_start)
        if crc:
            actual = zlib.crc32(summary)
            actual = zlib.crc32(raw_footer[:-4], actual)  # the footer up to its CRC field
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
        if len(rec) != 13 or _frame(rec[:9]) != (Opcode.DATA_END, 4):
            return
        expected = _parse(DataEnd, rec[9:], at).data_section_crc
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
        metadata_indexes: list[MetadataIndex] = []
        while pos < n:
            if n - pos < 9:
                raise _Corrupt("truncated summary record", base + pos)
            op, length = _frame(summary[pos:pos + 9])
            if pos + 9 + length > n:
                raise _Corrupt("summary record runs past the summary", base + pos)
            body = summary[pos + 9:pos + 9 + length]
            at = base + pos
            if op == Opcode.SCHEMA:
                self._add_schema(_parse(Schema, body, at), at)
            elif op == Opcode.CHANNEL:
                self._add_channel(_parse(ChannelRecord, body, at), at)
            elif op == Opcode.CHUNK_INDEX:
                ci = _parse(ChunkIndex, body, at)
                comp, coff, clen, usize = ci.compression, ci.chunk_start_offset, ci.chunk_length, ci.uncompressed_size
                head = _CHUNK_FIXED + len(comp.encode()) + 8
                if (comp not in _COMPRESSIONS or not 8 <= coff < base or coff + clen > base
                        or clen != 9 + head + ci.compressed_size or usize > _MAX_CHUNK):
                    raise _Corrupt("inconsistent chunk index", at)
                self._chunks.append(_ChunkRef(offset=coff, start=ci.message_start_time, end=ci.message_end_time,
                                              compression=comp, uncompressed_size=usize, crc=0,
                                              data_offset=coff + 9 + head, data_length=ci.compressed_size,
                                              verify_header=True))
            elif op == Opcode.METADATA_INDEX:
                metadata_indexes.append(_parse(MetadataIndex, body, at))
            pos += 9 + length
        for mi in metadata_indexes:
            off, ln = mi.offset, mi.length
            rec = self._pread(off, ln) if 8 <= off < base and 9 <= ln <= _MAX_SMALL_RECORD else b""
            try:
                if len(rec) != ln or _frame(rec[:9]) != (Opcode.METADATA, ln - 9):
                    raise _Corrupt("metadata record does not match its index", off)
                self._add_metadata(_parse(Metadata, rec[9:], off), off)
            except _Corrupt as exc:
                self._warn(f"metadata record {mi.name!r} unreadable ({exc})", off)

    # ------------------------------------------------------------------ records

    def _add_schema(self, r: Schema, at: int) -> None:
        self._schemas.setdefault(r.id, _Schema(r.id, r.name, r.encoding, r.data, at))

    def _add_channel(self, r: ChannelRecord, at: int) -> None:
        self._channels.setdefault(r.id, _Channel(r.id, r.schema_id, r.topic, r.message_encoding, r.metadata, at))

    def _add_metadata(self, r: Metadata, at: int) -> None:
        if r.name not in self._metadata:
            self._metadata[r.name] = r.metadata
            self._metadata_at[r.name] = at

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
            op, length = _frame(head)
            problem = None
            if op not in _KNOWN_OPS and op < 0x80:
                problem = f"invalid record opcode 0x{op:02x}"
            elif length > size - pos - 9:
                problem = f"record (opcode 0x{op:02x}) of {length} bytes runs past the end of the file"
            elif op in (Opcode.FOOTER, Opcode.DATA_END):  # the summary follows, not data
                self._data_end = pos
                return None
            else:
                try:
                    self._scan_record(op, pos, length)
                except _Corrupt as exc:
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
        if op == Opcode.CHUNK:
            self._chunks.append(self._chunk_header(pos, length))
        elif op in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.METADATA, Opcode.MESSAGE):
            if length > _MAX_SMALL_RECORD and op != Opcode.MESSAGE:
                raise _Corrupt(f"implausible record length {length}", pos)
            body = self._pread(pos + 9, length)
            if op == Opcode.SCHEMA:
                self._add_schema(_parse(Schema, body, pos), pos)
            elif op == Opcode.CHANNEL:
                self._add_channel(_parse(ChannelRecord, body, pos), pos)
            elif op == Opcode.METADATA:
                self._add_metadata(_parse(Metadata, body, pos), pos)
            else:
                if length < _MSG_FIXED:
                    raise _Corrupt("message record too short", pos)
                m = _parse(Message, body, pos, length)
                self._loose.append((m.channel_id, m.log_time, m.publish_time, pos, m.data))

    def _chunk_header(self, pos: int, length: int) -> _ChunkRef:
        """A chunk record's header (not its data): ``Chunk.read``'s fields up to the data length, read
        with the same ReadDataStream functions; _Corrupt if inconsistent."""
        head = self._pread(pos + 9, min(length, _CHUNK_FIXED + 16 + 8))
        st = _stream(head)
        try:
            start, end, usize, crc = st.read8(), st.read8(), st.read8(), st.read4()
            clen = st.read4()
            if clen > 16:
                raise _Corrupt("bad chunk compression field", pos)
            comp = str(st.read(clen), "ascii")
            rlen = st.read8()
        except (_Corrupt, EndOfFile, struct.error, UnicodeDecodeError):
            raise _Corrupt("truncated or bad chunk header", pos) from None
        hl = _CHUNK_FIXED + clen + 8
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
            i = data.find(bytes([Opcode.CHUNK]))
            while 0 <= i < min(block, len(data)):
                q = pos + i
                try:
                    length = _stream(self._pread(q + 1, 8)).read8() if q + 9 <= self.size else None
                    if length is not None and length <= self.size - q - 9:
                        self._chunk_header(q, length)
                        return q
                except _Corrupt:
                    pass
                i = data.find(bytes([Opcode.CHUNK]), i + 1)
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
                if len(head) < 9 or head[0] != Opcode.CHUNK:
                    raise _Corrupt("no chunk record where the index points")
                length = _frame(head)[1]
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
            unpack = _MESSAGE_HEAD.unpack_from
            while pos < n:
                if n - pos >= _MESSAGE_HEAD.size:
                    op, length, cid, _seq, log, pub = unpack(data, pos)
                elif n - pos >= 9:
                    (op, length), cid, log, pub = _frame(data[pos:pos + 9]), 0, 0, 0
                else:
                    raise _Corrupt("truncated record inside the chunk")
                if length > n - pos - 9:
                    raise _Corrupt("record runs past the end of the chunk")
                if op == _OP_MESSAGE:
                    if length < _MSG_FIXED:
                        raise _Corrupt("message record too short")
                    out.append((cid, log, pub, data[pos + 9 + _MSG_FIXED:pos + 9 + length]))
                elif op in (Opcode.SCHEMA, Opcode.CHANNEL):
                    body = data[pos + 9:pos + 9 + length]
                    if op == Opcode.SCHEMA:
                        self._add_schema(_parse(Schema, body, ref.offset), ref.offset)
                    else:
                        self._add_channel(_parse(ChannelRecord, body, ref.offset), ref.offset)
                pos += 9 + length
        except (_Corrupt, EndOfFile, struct.error) as exc:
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
        d = lz4.frame.LZ4FrameDecompressor()
        data = d.decompress(raw, max_length=size + 1)
    else:
        raise _Corrupt(f"unsupported chunk compression {compression!r}")
    if len(data) != size:
        raise _Corrupt(f"chunk decompresses to {len(data)} bytes, its header says {size}")
    return data
