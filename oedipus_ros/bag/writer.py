"""BagWriter: one MCAP file written like rosbag2's MCAP storage plugin, on mcap's public record classes (no rclpy).

File layout (MCAP, profile ``ros2``)::

    magic, Header(profile "ros2")
    Metadata "oedipus_ros.manifest"            (at open: a killed run still has it)
    Schema / Channel records                   (top level, outside chunks, as topics are added)
    Chunk + MessageIndex records ...           (each handed to the OS as soon as it is full)
    Metadata "rosbag2" {serialized_metadata}   (at close)
    DataEnd, summary (schemas, channels, statistics, chunk and metadata indexes, offsets), Footer, magic

The records are ``mcap.records``' own (their ``write`` into ``mcap.data_stream.RecordBuilder``),
in the order, with the summary groups and CRCs (chunk, data section, summary) of
``mcap.writer.Writer`` -- except, as rosbag2's C++ writer does, Schema and Channel records at the
top level (before the chunk that first uses them), not in the chunk being built, so every chunk
decodes on its own and a killed recording still lists all its topics. mcap's Writer has no
public way to place them so, nor to hand it a chunk laid out in bulk, hence :class:`_McapFile`
(the same bytes as the subclass of ``mcap.writer.Writer`` it replaces, for every compression:
checked on multi-chunk bags with a flush and a late topic). The per-message part, the Message
and MessageIndex records of a chunk, is laid out in bulk with numpy (:func:`_pack_chunk`:
``tests/nodes/test_fast_paths.py`` holds it to ``Message.write`` / ``MessageIndex.write`` byte for
byte), instead of one ``Writer.add_message`` per message (a Message object and seven record
writes each): 1.16 us per message through :meth:`BagWriter.appender` against 4.99 us
(``python benchmarks/bench_bag_write.py --mcap-writer``, 200k messages, best of 5, load 2.7;
the recorder writes ~117 k per flight). ``tests/bag/test_bag_format.py`` checks the layout.

Schemas: name ``pkg/msg/Type``, encoding ``ros2msg``, data = rosbag2's complete definition text
(:mod:`.definitions`). Channels: message encoding ``cdr``, metadata ``offered_qos_profiles``
(rosbag2 v9 YAML, :mod:`.qos`) and ``topic_type_hash`` (RIHS01 from the type's ``.json``).

Crash safety: the output stream (:class:`_DiskStream`) is unbuffered: every record is
handed to the OS (``os.write``) at once, so a SIGKILL loses at most the chunk being built
(``chunk_size`` bounds the loss) and the reader recovers every complete chunk. ``fsync=True``
also fsyncs each chunk as it closes (survives power loss too). Ctrl-C / SIGTERM: close the writer
from the program's shutdown path (``with BagWriter(...)`` / node teardown). :meth:`close` is
idempotent and safe to call from a signal handler: called while this thread is inside
:meth:`write` (the handler interrupted it), the close happens at the end of that write.

One writer per file: the writer holds an exclusive ``fcntl.flock`` on the bag file itself while
it is open (the mechanism of the sweep table's lock, on the file instead of a ``.lock`` beside
it, so nothing is left behind), taken *before* an overwrite truncates: a second run recording to
the same path (both with ``--overwrite``) fails at open with one line, and the first run's bag
is untouched. The kernel drops the lock with the process, so a killed run leaves no stale lock.

Errors: I/O errors raise :class:`BagError` naming the file, the byte offset and the OS error;
after one, the writer refuses further writes and :meth:`close` only releases the file. A writer
that cannot write its header and manifest at open (disk full) removes the file it created.
"""

from __future__ import annotations

import fcntl
from operator import itemgetter
import os
from pathlib import Path
import stat
import struct
import threading
from typing import Any, Callable, Literal, NamedTuple
import zlib

import lz4.frame
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, McapRecord, Metadata,
                          MetadataIndex, Schema, Statistics, SummaryOffset)
import numpy as np
from numpy.typing import NDArray
import zstandard

from .. import __version__
from ..errors import BagError
from .definitions import DefinitionNotFoundError, full_definition, normalize_type_name, type_hash
from .manifest import MANIFEST_RECORD, manifest_record
from .metadata_yaml import serialized_metadata, TopicEntry, write_metadata_yaml
from .qos import as_list, qos_yaml, QosProfileInfo

PROFILE = "ros2"
_U64 = 2**64 - 1
_NS = 1_000_000_000
#: A Message record's fixed part: opcode, length, channel, sequence, log time, publish time (31 bytes).
_RECORD = np.dtype([("op", "u1"), ("len", "<u8"), ("ch", "<u2"), ("seq", "<u4"), ("log", "<u8"), ("pub", "<u8")])
_INDEX_HEAD = struct.Struct("<BQHI")  # MessageIndex: opcode, length, channel, length of the pairs
#: Added to a pending entry's channel id: its publish time is the header stamp in its data.
_FROM_HEADER = 1 << 16
#: A pending message is four consecutive items of the queue: key, log time, publish time, data.
_STRIDE = 4
_FIRST = itemgetter(0)
_HEAD_BYTES = struct.Struct("31s")
_COMPRESSIONS = ("zstd", "lz4", "none")
_MAGIC = b"\x89MCAP0\r\n"  # MCAP format version 0, at the start and the end of the file


def _library() -> str:
    return f"oedipus_ros/{__version__} (rosbag2_storage_mcap layout)"


class _DiskStream:
    """The binary output the records go to: unbuffered (each ``write`` goes to the OS with
    ``os.write``, looping over partial writes, so no chunk is held back), ``tell`` = bytes
    written. An OSError propagates; ``offset`` then counts the bytes that did reach the file."""

    __slots__ = ("fd", "offset")

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.offset = 0

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data)
        total = len(view)
        while view:
            n = os.write(self.fd, view)
            if n <= 0:
                raise OSError(0, "write returned 0 bytes")
            self.offset += n
            view = view[n:]
        return total

    def tell(self) -> int:
        return self.offset

    def sync(self) -> None:
        os.fsync(self.fd)


class _PackedChunk(NamedTuple):
    """A chunk's records laid out in bulk by :func:`_pack_chunk`."""

    data: bytes  # the Message records, back to back (the chunk's uncompressed content)
    start: int  # earliest / latest log time, ns
    end: int
    indices: dict[int, bytes]  # channel id -> its MessageIndex record, in order of first appearance
    counts: NDArray[np.int64]  # messages per channel id (index = channel id)
    n: int


def _pack_chunk(entries: list, sequence: NDArray[np.int64]) -> _PackedChunk:
    """Lay out ``entries`` (flat: key, log time ns, publish time ns, CDR bytes, key, ...) as MCAP
    Message records.

    ``key`` is the channel id, plus :data:`_FROM_HEADER` when the publish time is the message's
    leading ``builtin_interfaces/Time`` (header stamp) rather than the given one. ``sequence``
    (per channel id) is each channel's next sequence number; it is advanced here. The bytes are
    those of ``mcap.records.Message.write`` for each entry in turn (opcode, length, channel,
    sequence, log time, publish time, data) and of ``MessageIndex.write`` per channel: headers
    from one numpy record array, joined with the data, the indexes from the same arrays. Raises
    OverflowError for a time outside [0, 2^64) and ValueError for a channel id outside the table.
    """
    n = len(entries) // _STRIDE
    datas = entries[3::_STRIDE]
    key = np.array(entries[0::_STRIDE], dtype=np.int64)
    log = np.array(entries[1::_STRIDE], dtype=np.uint64)
    pub = np.array(entries[2::_STRIDE], dtype=np.uint64)
    lens = np.fromiter(map(len, datas), dtype=np.int64, count=n)
    body = np.frombuffer(b"".join(datas), dtype=np.uint8)
    cid = key & 0xFFFF
    if cid.max() >= sequence.size:
        raise ValueError(f"channel id {int(cid.max())} is not registered")
    derive = np.flatnonzero((key >= _FROM_HEADER) & (lens >= 12))
    if derive.size:  # header stamp: int32 sec, uint32 nanosec after the 4-byte encapsulation
        at = (np.cumsum(lens) - lens)[derive, None] + np.arange(4, 12)
        raw = body[at]
        sec = raw[:, :4].copy().view("<i4").ravel().astype(np.int64)
        nsec = raw[:, 4:].copy().view("<u4").ravel().astype(np.int64)
        ok = sec >= 0  # a negative stamp is no publish time: the log time stays
        pub[derive[ok]] = (sec[ok] * _NS + nsec[ok]).astype(np.uint64)
    counts = np.bincount(cid, minlength=sequence.size)
    order = np.argsort(cid, kind="stable")
    first = np.cumsum(counts) - counts
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n) - np.repeat(first, counts)
    head = np.empty(n, dtype=_RECORD)
    head["op"] = int(Opcode.MESSAGE)
    head["len"] = 22 + lens
    head["ch"] = cid
    head["seq"] = (sequence[cid] + rank) & 0xFFFFFFFF
    head["log"] = log
    head["pub"] = pub
    sequence += counts
    size = 31 + lens
    offset = np.cumsum(size) - size
    parts: list = [None] * (2 * n)  # header, data, header, ...: one join (a numpy scatter was slower)
    parts[0::2] = list(map(_FIRST, _HEAD_BYTES.iter_unpack(head.tobytes())))
    parts[1::2] = datas
    present = np.flatnonzero(counts)
    present = present[np.argsort(order[first[present]])]  # first appearance in the chunk, as mcap
    indices = {}
    for c in present.tolist():
        sel = order[first[c]:first[c] + counts[c]]
        pairs = np.empty((sel.size, 2), dtype="<u8")
        pairs[:, 0] = log[sel]
        pairs[:, 1] = offset[sel]
        indices[c] = _INDEX_HEAD.pack(int(Opcode.MESSAGE_INDEX), 6 + 16 * sel.size, c, 16 * sel.size) + pairs.tobytes()
    return _PackedChunk(b"".join(parts), int(log.min()), int(log.max()), indices, counts, n)


def _record_bytes(*records: McapRecord) -> bytes:
    """``records`` serialized back to back by their own ``write`` (mcap's public record classes)."""
    builder = RecordBuilder()
    for r in records:
        r.write(builder)
    return builder.end()


class _McapFile:
    """The records of one chunked MCAP file, written with mcap's public record classes
    (``mcap.records``, ``mcap.data_stream.RecordBuilder``) in the order of rosbag2's writer.

    Schema and Channel records go to the top level as they are registered (so a chunk never holds
    them and every chunk decodes on its own); a chunk (:func:`_pack_chunk`) is compressed and
    handed to the stream as one write, its MessageIndex records as the next; the summary (every
    schema and channel again, Statistics, the chunk, attachment and metadata indexes, the
    summary offsets) follows DataEnd at :meth:`finish`. CRCs: each chunk's uncompressed data, the
    data section (magic to DataEnd) and the summary. The record layout, group order and CRCs are
    those of ``mcap.writer.Writer`` (chunked, every index, statistics, summary offsets, CRCs),
    except the place of the Schema and Channel records (mcap-python writes them into the chunk
    being built)."""

    def __init__(self, stream: _DiskStream, compression: str) -> None:
        self._stream = stream
        self._compression = compression
        self._crc = 0  # of the data section so far
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._stats = Statistics(attachment_count=0, channel_count=0, channel_message_counts={}, chunk_count=0,
                                 message_count=0, message_end_time=0, message_start_time=0, metadata_count=0,
                                 schema_count=0)

    def _write(self, data: bytes) -> None:
        self._crc = zlib.crc32(data, self._crc)
        self._stream.write(data)

    def start(self, profile: str, library: str) -> None:
        self._write(_MAGIC)
        self._write(_record_bytes(Header(profile=profile, library=library)))

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        raw = _record_bytes(Metadata(name=name, metadata=data))
        self._metadata_indexes.append(MetadataIndex(offset=self._stream.tell(), length=len(raw), name=name))
        self._stats.metadata_count += 1
        self._write(raw)

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._write(_record_bytes(schema))
        self._schemas.append(schema)
        self._stats.schema_count += 1
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str]) -> int:
        channel = Channel(id=len(self._channels) + 1, topic=topic, message_encoding=message_encoding,
                          metadata=metadata, schema_id=schema_id)
        self._write(_record_bytes(channel))
        self._channels.append(channel)
        self._stats.channel_count += 1
        return channel.id

    def write_chunk(self, chunk: _PackedChunk) -> None:
        """Compress ``chunk`` and write its Chunk record (one write), then its MessageIndex records
        (the next write); count it in the statistics and the chunk indexes."""
        st = self._stats
        if st.message_count == 0 or chunk.start < st.message_start_time:
            st.message_start_time = chunk.start
        st.message_end_time = max(st.message_end_time, chunk.end)
        for c in np.flatnonzero(chunk.counts).tolist():
            st.channel_message_counts[c] = st.channel_message_counts.get(c, 0) + int(chunk.counts[c])
        st.message_count += chunk.n
        st.chunk_count += 1
        compressed = (zstandard.compress(chunk.data) if self._compression == "zstd" else
                      lz4.frame.compress(chunk.data) if self._compression == "lz4" else chunk.data)
        record = _record_bytes(Chunk(compression="" if self._compression == "none" else self._compression,
                                     data=compressed, message_start_time=chunk.start, message_end_time=chunk.end,
                                     uncompressed_crc=zlib.crc32(chunk.data), uncompressed_size=len(chunk.data)))
        chunk_start = self._stream.tell()
        self._write(record)
        at, offsets = chunk_start + len(record), {}
        for c, raw in chunk.indices.items():
            offsets[c] = at
            at += len(raw)
        indexes = b"".join(chunk.indices.values())
        self._write(indexes)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=chunk.start, message_end_time=chunk.end, chunk_start_offset=chunk_start,
            chunk_length=len(record), message_index_offsets=offsets, message_index_length=len(indexes),
            compression="" if self._compression == "none" else self._compression, compressed_size=len(compressed),
            uncompressed_size=len(chunk.data)))

    def finish(self) -> None:
        """DataEnd, the summary with its offsets, the Footer and the closing magic."""
        self._write(_record_bytes(DataEnd(data_section_crc=self._crc)))
        summary_start = self._stream.tell()
        builder = RecordBuilder()
        groups: list[SummaryOffset] = []
        for opcode, records in ((Opcode.SCHEMA, self._schemas), (Opcode.CHANNEL, self._channels),
                                (Opcode.STATISTICS, [self._stats]), (Opcode.CHUNK_INDEX, self._chunk_indexes),
                                (Opcode.ATTACHMENT_INDEX, []), (Opcode.METADATA_INDEX, self._metadata_indexes)):
            group_start = builder.count
            for r in records:
                r.write(builder)
            groups.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + group_start,
                                        group_length=builder.count - group_start))
        offsets_start = summary_start + builder.count
        for g in groups:
            g.write(builder)
        summary = builder.end()
        footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offsets_start)
        self._stream.write(summary)
        self._stream.write(_record_bytes(Footer(summary_start=summary_start, summary_offset_start=offsets_start,
                                                summary_crc=zlib.crc32(footer_head, zlib.crc32(summary)))))
        self._stream.write(_MAGIC)


class _ChannelInfo:
    __slots__ = ("id", "topic", "type_name", "type_hash", "qos", "count")

    def __init__(self, cid: int, topic: str, type_name: str, thash: str, qos: list[QosProfileInfo]) -> None:
        self.id, self.topic, self.type_name, self.type_hash, self.qos = cid, topic, type_name, thash, qos
        self.count = 0  # messages in chunks written


class BagWriter:
    """Write one run to an MCAP file; see the module doc. Context manager; options keyword-only.

    ``layout="file"``: ``path`` is the ``.mcap`` file. ``layout="directory"``: ``path`` is a rosbag2
    bag directory (created; must not exist or be empty): the data go to ``<dir>/<dirname>_0.mcap``
    and :meth:`close` writes ``<dir>/metadata.yaml`` (rosbag2 version 9). An existing file is not
    overwritten unless ``overwrite=True``. ``chunk_size``: uncompressed bytes at which a chunk is
    compressed and written. ``share_dirs``: where message definitions are looked up (default:
    ``AMENT_PREFIX_PATH``/share entries, then ``sys.prefix/share``). ``manifest``: the run manifest
    (:func:`build_manifest`), written at open as the metadata record ``oedipus_ros.manifest``.
    ``fsync=True`` also fsyncs after every chunk (survives power loss, not only a killed process).
    """

    def __init__(self, path: str | os.PathLike[str], *, layout: Literal["file", "directory"] = "file",
                 chunk_size: int = 256 * 1024, compression: Literal["zstd", "lz4", "none"] = "zstd",
                 share_dirs: list[Path] | None = None, manifest: dict | None = None, overwrite: bool = False,
                 fsync: bool = False, ros_distro: str | None = None) -> None:
        if layout not in ("file", "directory"):
            raise ValueError(f"layout: expected 'file' or 'directory', got {layout!r}")
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise ValueError(f"chunk_size: expected an integer >= 1 (bytes), got {chunk_size!r}")
        if compression not in _COMPRESSIONS:
            raise ValueError(f"compression: expected 'zstd', 'lz4' or 'none', got {compression!r}")
        self.layout = layout
        self.chunk_size = chunk_size
        self.share_dirs = None if share_dirs is None else [Path(d) for d in share_dirs]
        self.fsync = fsync
        self.ros_distro = ros_distro or os.environ.get("ROS_DISTRO") or "jazzy"
        self.warnings: list[str] = []
        #: messages in chunks already handed to the OS (what a SIGKILL cannot lose)
        self.flushed_message_count = 0
        self.closed = False
        self.error: BagError | None = None
        self._lock = threading.RLock()
        self._busy_thread: int | None = None
        self._close_pending = False
        self._inflight: threading.Event | None = None  # set when the step run by _atomic has ended
        self._fd: int | None = None
        self._stream: _DiskStream | None = None
        self._mcap: _McapFile | None = None
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, _ChannelInfo] = {}
        # The chunk being built: (key, log ns, publish ns, data) per message, key = channel id
        # (+ _FROM_HEADER); laid out and written in bulk when it holds more than chunk_size bytes.
        # One list object for the writer's life (appenders hold its bound append).
        self._pending: list = []  # flat, _STRIDE items per message
        self._sized = 0  # leading items of _pending whose record bytes are in _size
        self._size = 0
        self._max_len = 0  # the largest message data seen, bytes
        self._check_at = 0  # len(_pending) at which the size is next looked at
        self._sequence = np.zeros(1, dtype=np.int64)  # next sequence number per channel id
        self._written = 0  # messages in chunks written
        self._t_min: int | None = None
        self._t_max = 0

        target = Path(path)
        made_dir: Path | None = None
        if layout == "directory":
            self.directory: Path | None = target
            self.path = target / f"{target.name}_0.mcap"
            try:
                if target.exists() and (not target.is_dir() or any(target.iterdir())) and not overwrite:
                    raise BagError(f"{target}: bag directory already exists and is not empty "
                                        "(choose another path, remove it or overwrite)", path=target)
                if not target.exists():
                    made_dir = target
                target.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise BagError(f"{target}: cannot create the bag directory: {exc.strerror or exc}",
                                    path=target) from None
        else:
            self.directory = None
            self.path = target
            try:
                target.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise BagError(f"{target}: cannot create the directory {target.parent}: "
                                    f"{exc.strerror or exc}", path=target) from None
        # No O_TRUNC: the file is truncated only once this writer holds its lock (below).
        flags = os.O_WRONLY | os.O_CREAT | (0 if overwrite else os.O_EXCL) | getattr(os, "O_CLOEXEC", 0)
        try:
            fd = os.open(self.path, flags, 0o644)
        except FileExistsError:
            raise BagError(f"{self.path}: file already exists (not overwritten; choose another path "
                                "or overwrite it: overwrite=True, record.overwrite, oedipus-mission --overwrite)",
                                path=self.path) from None
        except OSError as exc:
            raise BagError(f"{self.path}: cannot create the bag file: {exc.strerror or exc}",
                                path=self.path) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise BagError(f"{self.path}: is being recorded by another run (it holds the file's lock); not "
                                "overwritten: wait for that run to end, or choose another record.path",
                                path=self.path) from None
        except OSError:  # a file system without flock: record unlocked, as before
            pass
        self._fd = fd
        try:
            if overwrite and stat.S_ISREG(os.fstat(fd).st_mode):
                os.ftruncate(fd, 0)
        except OSError as exc:
            self._discard(made_dir)
            raise BagError(f"{self.path}: cannot truncate the bag file: {exc.strerror or exc}",
                                path=self.path) from None
        self._stream = _DiskStream(self._fd)
        self._mcap = _McapFile(self._stream, compression)
        try:
            self._io("the file header", lambda: self._mcap.start(profile=PROFILE, library=_library()))
            if manifest is not None:
                record = manifest_record(manifest)
                self._io(f"the metadata record {MANIFEST_RECORD!r}", lambda: self._mcap.add_metadata(MANIFEST_RECORD,
                                                                                                       record))
            self._sync("(fsync)")
        except BaseException:
            self._discard(made_dir)
            raise

    # ------------------------------------------------------------------ low level

    def _io(self, what: str, call: Any) -> Any:
        """Run one call that writes records; an OSError becomes BagError (kept in ``.error``)."""
        if self.error is not None:
            raise BagError(f"{self.path}: the writer failed earlier ({self.error}); nothing more is written",
                                path=self.path, offset=self.error.offset)
        try:
            return call()
        except OSError as exc:
            raise self._failed(what, exc) from None

    def _failed(self, what: str, exc: OSError) -> BagError:
        offset = self._stream.offset if self._stream is not None else 0
        self.error = BagError(f"{self.path}: writing {what} failed at byte offset {offset}: "
                                   f"{exc.strerror or exc} (errno {exc.errno})", path=self.path, offset=offset)
        return self.error

    def _sync(self, what: str) -> None:
        if self.fsync:
            self._io(what, self._stream.sync)

    def _release(self) -> OSError | None:
        fd, self._fd = self._fd, None
        self.closed = True
        self._check_at = 0  # an appender's next message looks, and is refused (closed)
        if fd is not None:
            try:
                os.close(fd)
            except OSError as exc:
                return exc
        return None

    def _discard(self, made_dir: Path | None) -> None:
        """Open failed: close and remove the (partial or empty) file created here; never a device."""
        regular = False
        if self._fd is not None:
            try:
                regular = stat.S_ISREG(os.fstat(self._fd).st_mode)
            except OSError:
                regular = False
        self._release()
        if regular:
            try:
                self.path.unlink()
            except OSError:
                pass
        if made_dir is not None:
            try:
                made_dir.rmdir()
            except OSError:
                pass

    # ------------------------------------------------------------------ concurrency

    def _enter(self, op: str) -> None:
        self._lock.acquire()
        if self._inflight is not None:
            self._wait_inflight()
        if self.closed or self.error is not None:
            self._lock.release()
            if self.error is not None:
                raise BagError(f"{self.path}: {op} after an earlier write error ({self.error})",
                                    path=self.path, offset=self.error.offset)
            raise BagError(f"{self.path}: {op} on a closed BagWriter", path=self.path)
        self._busy_thread = threading.get_ident()

    def _leave(self) -> None:
        self._busy_thread = None
        pending, self._close_pending = self._close_pending, False
        try:
            if pending:
                self.close()
        finally:
            self._lock.release()

    # ------------------------------------------------------------------ public API

    def add_topic(self, topic: str, type_name: str, *,
                  qos: QosProfileInfo | list[QosProfileInfo] = QosProfileInfo()) -> None:
        """Register ``topic`` of ROS type ``type_name`` (``pkg/msg/Type``): its schema (once per type)
        and channel. Registering a topic again with the same type is a no-op; another type is a BagError."""
        if not isinstance(topic, str) or not topic:
            raise BagError(f"{self.path}: topic must be a non-empty string, got {topic!r}", path=self.path)
        profiles = as_list(qos)
        self._enter("add_topic")
        try:
            known = self._channels.get(topic)
            if known is not None:
                if normalize_type_name(type_name) != known.type_name:
                    raise BagError(f"{self.path}: topic {topic!r} is already recorded with type "
                                   f"{known.type_name!r}, not {type_name!r}", path=self.path)
                return
            name = normalize_type_name(type_name)
            sid = self._schemas.get(name)
            if sid is None:
                d = full_definition(name, share_dirs=self.share_dirs)
                data = d.text.encode("utf-8", errors="surrogateescape")
                sid = self._io(f"the schema of {topic!r}", lambda: self._mcap.register_schema(name, d.encoding, data))
                self._schemas[name] = sid
            try:
                thash = type_hash(name, share_dirs=self.share_dirs)
            except DefinitionNotFoundError as exc:
                thash = ""
                self.warnings.append(f"{self.path}: topic {topic!r}: no type hash recorded ({exc})")
            metadata = {"offered_qos_profiles": qos_yaml(profiles), "topic_type_hash": thash}
            cid = self._io(f"the channel of {topic!r}",
                           lambda: self._mcap.register_channel(topic, "cdr", sid, metadata))
            self._channels[topic] = _ChannelInfo(cid, topic, name, thash, profiles)
            if cid >= self._sequence.size:
                self._sequence = np.concatenate([self._sequence, np.zeros(cid + 1 - self._sequence.size, np.int64)])
        finally:
            self._leave()

    def write(self, topic: str, data: bytes, *, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """Append one CDR-serialized message (bytes as received). ``log_time_ns``: receive time (sim
        clock); ``publish_time_ns``: header stamp (None -> ``log_time_ns``)."""
        self._enter("write")
        try:
            ch = self._channels.get(topic)
            if ch is None:
                raise BagError(f"{self.path}: write to unknown topic {topic!r} (call add_topic first; known: "
                               f"{', '.join(self._channels) or 'none'})", path=self.path)
            if publish_time_ns is None:
                publish_time_ns = log_time_ns
            if type(log_time_ns) is not int or not 0 <= log_time_ns <= _U64:  # bool is not an int here
                raise BagError(f"{self.path}: log_time_ns must be an integer in [0, 2^64), got {log_time_ns!r}",
                               path=self.path)
            if type(publish_time_ns) is not int or not 0 <= publish_time_ns <= _U64:
                raise BagError(f"{self.path}: publish_time_ns must be an integer in [0, 2^64), got "
                               f"{publish_time_ns!r}", path=self.path)
            payload = data if type(data) is bytes else bytes(data)
            self._pending += (ch.id, log_time_ns, publish_time_ns, payload)
            if len(payload) > self._max_len:
                self._max_len = len(payload)
                self._check_at = 0  # the chunk may be full already: look now
            if len(self._pending) >= self._check_at:
                self._check()
        finally:
            self._leave()

    def appender(self, topic: str, *, stamped: bool = False) -> Callable[[bytes, int], None]:
        """A fast ``append(data, log_time_ns)`` for ``topic`` (registered), for a recorder's hot path.

        The same records as :meth:`write`, without its per-message checks and bookkeeping: the
        message is queued in the chunk being built (one list append); the chunk's size is looked
        at only when enough messages have arrived that it could exceed ``chunk_size`` (from the
        largest message seen), and a full chunk is laid out, written and counted in bulk. The
        chunk boundaries are the same as with :meth:`write` (a chunk closes with the message that
        takes it past ``chunk_size``); a message larger than any before may delay the write of
        a full chunk to the next look. The caller guarantees ``data`` is ``bytes`` and
        ``log_time_ns`` an int in [0, 2^64) (checked in bulk: a time out of range raises
        BagError at the next look, and that message is dropped). ``stamped=True``: the message
        starts with a ``builtin_interfaces/Time`` (a Header or a Clock) and its publish time is
        that stamp (a negative stamp, or data shorter than a stamp, leave the log time); else
        the publish time is the log time. Safe to call from one thread at a time per writer (a
        node's callbacks); after :meth:`close` the next look raises BagError."""
        self._enter("appender")
        try:
            ch = self._channels.get(topic)
            if ch is None:
                raise BagError(f"{self.path}: appender for unknown topic {topic!r} (call add_topic first; known: "
                               f"{', '.join(self._channels) or 'none'})", path=self.path)
        finally:
            self._leave()
        key = ch.id + (_FROM_HEADER if stamped else 0)
        pending = self._pending
        push = pending.append
        look = self._look

        def append(data: bytes, log_time_ns: int) -> None:
            push(key)
            push(log_time_ns)
            push(log_time_ns)
            push(data)
            if len(pending) >= self._check_at:
                look()

        return append

    def _look(self) -> None:
        self._enter("write")
        try:
            self._check()
        finally:
            self._leave()

    def _check(self) -> None:
        """Account the messages queued since the last look; write every full chunk (lock held)."""
        p = self._pending
        if self._sized < len(p):
            logs = p[self._sized + 1::_STRIDE]
            if not (0 <= min(logs) and max(logs) <= _U64):
                k = next(k for k, t in enumerate(logs) if not 0 <= t <= _U64)
                at = self._sized + _STRIDE * k
                key, t = p[at], p[at + 1]
                del p[at:at + _STRIDE]
                topic = next((c.topic for c in self._channels.values() if c.id == key & 0xFFFF), "?")
                raise BagError(f"{self.path}: log_time_ns must be an integer in [0, 2^64), got {t!r} "
                               f"(topic {topic!r})", path=self.path)
            lens = list(map(len, p[self._sized + 3::_STRIDE]))
            self._size += 31 * len(lens) + sum(lens)
            self._max_len = max(self._max_len, max(lens))
            self._sized = len(p)
        if self._size > self.chunk_size:
            self._atomic(self._write_full_chunks)
        self._check_at = len(p) + _STRIDE * ((self.chunk_size - self._size) // (31 + self._max_len) + 1)

    def _write_full_chunks(self) -> None:
        """Write the chunks the queue fills (each closes with the message that takes it past chunk_size)."""
        p = self._pending
        ends = np.cumsum(np.fromiter(map(len, p[3:self._sized:_STRIDE]), dtype=np.int64) + 31)
        done = 0
        while ends.size and ends[-1] - done > self.chunk_size:
            cut = int(np.searchsorted(ends, done + self.chunk_size, side="right")) + 1  # messages in this chunk
            self._write_chunk(p[:_STRIDE * cut])
            del p[:_STRIDE * cut]
            self._sized -= _STRIDE * cut
            done = int(ends[cut - 1])
            ends = ends[cut:]
        self._size = int(ends[-1] - done) if ends.size else 0

    def _write_chunk(self, entries: list) -> None:
        """Lay out, compress and write one chunk (and its indexes); count it (lock held)."""
        chunk = _pack_chunk(entries, self._sequence)
        try:
            self._mcap.write_chunk(chunk)
        except OSError as exc:
            raise self._failed(f"a chunk of {chunk.n} messages", exc) from None
        self._written += chunk.n
        self.flushed_message_count += chunk.n  # the chunk and its indexes are with the OS
        for ch in self._channels.values():
            if ch.id < chunk.counts.size:
                ch.count += int(chunk.counts[ch.id])
        if self._t_min is None or chunk.start < self._t_min:
            self._t_min = chunk.start
        if chunk.end > self._t_max:
            self._t_max = chunk.end
        self._sync("(fsync of a chunk)")

    def _write_pending(self) -> None:
        """Write everything queued: the full chunks, then the rest as one smaller chunk."""
        self._check()
        if self._pending:
            n = len(self._pending)
            self._write_chunk(self._pending[:n])
            del self._pending[:n]
            self._sized = self._size = 0

    @property
    def message_count(self) -> int:
        """Messages written so far (those of the chunk being built included)."""
        return self._written + len(self._pending) // _STRIDE

    def _atomic(self, call: Any) -> Any:
        """Run ``call`` (a step that writes records to the file) so that a signal handler's exception
        cannot cut it in half. Python runs signal handlers in the main thread only: there the step
        runs in a helper thread that the main thread joins; if a handler raises during the join, the
        step still completes, and the next operation (``close`` from ``with`` / teardown) waits for
        it. The helper is not a daemon: interpreter exit waits for it too. Elsewhere: run directly."""
        if threading.current_thread() is not threading.main_thread():
            return call()
        box: dict[str, Any] = {}
        done = threading.Event()  # not Thread.join: an interrupted join marks a running thread stopped

        def run() -> None:
            try:
                box["result"] = call()
            except BaseException as exc:  # noqa: BLE001 - handed to the caller below
                box["error"] = exc
            finally:
                done.set()

        try:
            worker = threading.Thread(target=run, name="bag-writer", daemon=False)
            self._inflight = done
            worker.start()
        except RuntimeError:  # no new threads (interpreter shutdown, __del__): run it here
            self._inflight = None
            return call()
        done.wait()
        self._inflight = None
        if "error" in box:
            raise box["error"]
        return box.get("result")

    def _wait_inflight(self) -> None:
        done = self._inflight
        if done is not None:
            done.wait()
            self._inflight = None

    def flush(self) -> None:
        """Write the chunk being built now (a smaller chunk; everything so far survives a kill)."""
        self._enter("flush")
        try:
            if self._pending:
                self._atomic(self._write_pending)
        finally:
            self._leave()

    def counts(self) -> dict[str, int]:
        """Messages written per topic, in registration order."""
        queued = np.bincount(np.array(self._pending[0::_STRIDE], dtype=np.int64) & 0xFFFF,
                             minlength=self._sequence.size)
        return {t: c.count + int(queued[c.id]) for t, c in self._channels.items()}

    def _topic_entries(self) -> list[TopicEntry]:
        return [TopicEntry(name=c.topic, type=c.type_name, type_hash=c.type_hash, qos=c.qos, message_count=c.count)
                for c in self._channels.values()]

    def _metadata_kwargs(self) -> dict[str, Any]:
        start = self._t_min
        return {"topics": self._topic_entries(), "relative_file": self.path.name, "ros_distro": self.ros_distro,
                "starting_time_ns": start, "duration_ns": 0 if start is None else self._t_max - start}

    def _finish(self) -> None:
        self._write_pending()
        meta = {"serialized_metadata": serialized_metadata(**self._metadata_kwargs())}
        self._io("the metadata record 'rosbag2'", lambda: self._mcap.add_metadata("rosbag2", meta))
        self._io("the summary", self._mcap.finish)
        self._io("(fsync at close)", self._stream.sync)

    def close(self) -> None:
        """Finish the file: last chunk, rosbag2 ``serialized_metadata`` record, summary, footer; then
        ``metadata.yaml`` for the directory layout. Idempotent. Called while this thread is inside
        :meth:`write` / :meth:`add_topic` (from a signal handler), it runs when that call ends. After a
        write error it only releases the file (the error was raised where it happened, kept in ``.error``)."""
        if self._busy_thread is not None and self._busy_thread == threading.get_ident():
            self._close_pending = True  # interrupted inside write(): finish that first
            return
        with self._lock:
            self._wait_inflight()
            if self.closed:
                return
            self._busy_thread = threading.get_ident()  # a signal during close: the close in progress wins
            try:
                self._atomic(self._close_file)  # interrupted, the helper still finishes and releases the file
            finally:
                self._busy_thread = None
                self._close_pending = False

    def _close_file(self) -> None:
        try:
            if self.error is None:
                self._finish()
        finally:
            exc = self._release()
            if exc is not None and self.error is None:
                self.error = BagError(f"{self.path}: closing the file failed: {exc.strerror or exc}",
                                           path=self.path, offset=self._stream.offset)
                raise self.error from None
        if self.directory is not None and self.error is None:
            write_metadata_yaml(self.directory, **self._metadata_kwargs())

    def __del__(self) -> None:  # a writer dropped without close(): finish the file anyway
        if getattr(self, "_fd", None) is not None and not getattr(self, "closed", True):
            try:
                self.close()
            except BagError:
                pass

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self.closed else "open"
        return f"<BagWriter {self.path} {state}, {self.message_count} messages>"
