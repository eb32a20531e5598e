"""BagWriter: one MCAP file written like rosbag2's MCAP storage plugin, crash-safe (no rclpy).

File layout (MCAP, profile ``ros2``)::

    magic, Header(profile "ros2")
    Metadata "oedipus_ros.manifest"            (at open: a killed run still has it)
    Schema / Channel records                   (top level, outside chunks, as topics are added)
    Chunk + MessageIndex records ...           (each written and flushed as soon as it is full)
    Metadata "rosbag2" {serialized_metadata}   (at close)
    DataEnd, summary (schemas, channels, statistics, chunk and metadata indexes, offsets), Footer, magic

Schemas: name ``pkg/msg/Type``, encoding ``ros2msg``, data = rosbag2's complete definition text
(:mod:`.definitions`). Channels: message encoding ``cdr``, metadata ``offered_qos_profiles``
(rosbag2 v9 YAML, :mod:`.qos`) and ``topic_type_hash`` (RIHS01 from the type's ``.json``).

Crash safety: every record reaches the OS (unbuffered writes) when it is complete, so a
SIGKILL loses at most the chunk being built (``chunk_size`` bounds the loss); the reader
recovers every complete chunk of such a file. Ctrl-C / SIGTERM: close the writer from the
program's shutdown path (``with BagWriter(...)`` / ``try: ... finally: writer.close()``), or call
:meth:`BagWriter.close_on_signals` to have SIGINT/SIGTERM finish the file before the previous
handler runs. I/O errors raise :class:`BagWriteError` naming the file, the offset and the OS error.
"""

from __future__ import annotations

import os
import signal
import struct
import threading
import zlib
from pathlib import Path
from typing import Any, Callable, Iterable, Literal

from mcap.data_stream import RecordBuilder
from mcap.records import (Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Metadata, MetadataIndex,
                          MessageIndex, Schema, Statistics, SummaryOffset)

from .definitions import DefinitionNotFoundError, full_definition, normalize_type_name, type_hash
from .errors import BagError, BagWriteError
from .manifest import MANIFEST_RECORD, manifest_record
from .metadata_yaml import TopicEntry, serialized_metadata, write_metadata_yaml
from .qos import QosProfileInfo, as_list, qos_yaml

MAGIC = b"\x89MCAP0\r\n"
PROFILE = "ros2"
_U64 = 2**64 - 1
_MSG_HEAD = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log time, publish time
_OP_SCHEMA, _OP_CHANNEL, _OP_CHUNK_INDEX, _OP_ATTACHMENT_INDEX, _OP_STATISTICS, _OP_METADATA_INDEX = (
    0x03, 0x04, 0x08, 0x0A, 0x0B, 0x0D)


def _library() -> str:
    from .. import __version__

    return f"oedipus_ros/{__version__} (rosbag2_storage_mcap layout)"


def _compressor(kind: str) -> tuple[str, Callable[[bytes], bytes]]:
    if kind == "zstd":
        import zstandard

        c = zstandard.ZstdCompressor(level=3)
        return "zstd", c.compress
    if kind == "lz4":
        import lz4.frame

        return "lz4", lz4.frame.compress
    if kind == "none":
        return "", bytes
    raise ValueError(f"compression: expected 'zstd', 'lz4' or 'none', got {kind!r}")


class _ChannelInfo:
    __slots__ = ("id", "topic", "type_name", "type_hash", "qos", "count", "sequence")

    def __init__(self, cid: int, topic: str, type_name: str, thash: str, qos: list[QosProfileInfo]) -> None:
        self.id, self.topic, self.type_name, self.type_hash, self.qos = cid, topic, type_name, thash, qos
        self.count = 0
        self.sequence = 0


class BagWriter:
    """Write one run to an MCAP file; see the module doc. Context manager; options keyword-only.

    ``layout="file"``: ``path`` is the ``.mcap`` file. ``layout="directory"``: ``path`` is a rosbag2
    bag directory (created; must not exist or be empty): the data go to ``<dir>/<dirname>_0.mcap``
    and :meth:`close` writes ``<dir>/metadata.yaml`` (rosbag2 version 9). An existing file is not
    overwritten unless ``overwrite=True``. ``share_dirs``: where message definitions are looked up
    (default: ``AMENT_PREFIX_PATH``/share entries, then ``sys.prefix/share``). ``manifest``: the run
    manifest (:func:`build_manifest`), written at open as the metadata record ``oedipus_ros.manifest``.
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
        self._compression, self._compress = _compressor(compression)
        self.layout = layout
        self.chunk_size = chunk_size
        self.share_dirs = None if share_dirs is None else [Path(d) for d in share_dirs]
        self.fsync = fsync
        self.ros_distro = ros_distro or os.environ.get("ROS_DISTRO") or "jazzy"
        self.warnings: list[str] = []
        self.message_count = 0
        #: messages in chunks already handed to the OS (what a SIGKILL cannot lose)
        self.flushed_message_count = 0
        self.closed = False
        self.error: BagWriteError | None = None
        self._lock = threading.RLock()
        self._busy_thread: int | None = None
        self._pending_signal: int | None = None
        self._prev_handlers: dict[int, Any] = {}
        self._fd: int | None = None
        self._offset = 0
        self._crc = 0
        self._schemas: dict[str, Schema] = {}
        self._channels: dict[str, _ChannelInfo] = {}
        self._channel_records: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._chunk_count = 0
        self._t_min: int | None = None
        self._t_max = 0
        self._reset_chunk()

        target = Path(path)
        if layout == "directory":
            self.directory: Path | None = target
            self.path = target / f"{target.name}_0.mcap"
            try:
                if target.exists() and (not target.is_dir() or any(target.iterdir())) and not overwrite:
                    raise BagWriteError(f"{target}: bag directory already exists and is not empty "
                                        "(choose another path or remove it)", path=target)
                target.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise BagWriteError(f"{target}: cannot create the bag directory: {exc.strerror or exc}",
                                    path=target) from None
        else:
            self.directory = None
            self.path = target
            try:
                target.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise BagWriteError(f"{target}: cannot create the directory {target.parent}: "
                                    f"{exc.strerror or exc}", path=target) from None
        flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL) | getattr(os, "O_CLOEXEC", 0)
        try:
            self._fd = os.open(self.path, flags, 0o644)
        except FileExistsError:
            raise BagWriteError(f"{self.path}: file already exists (not overwritten; choose another path "
                                "or pass overwrite=True)", path=self.path) from None
        except OSError as exc:
            raise BagWriteError(f"{self.path}: cannot create the bag file: {exc.strerror or exc}",
                                path=self.path) from None
        try:
            b = RecordBuilder()
            Header(profile=PROFILE, library=_library()).write(b)
            self._emit(MAGIC + b.end(), "the file header")
            if manifest is not None:
                self._add_metadata(MANIFEST_RECORD, manifest_record(manifest))
            self._sync()
        except BaseException:
            self._abort()
            raise

    # ------------------------------------------------------------------ low level

    def _reset_chunk(self) -> None:
        self._chunk = bytearray()
        self._chunk_index: dict[int, list[tuple[int, int]]] = {}
        self._chunk_start = 0
        self._chunk_end = 0
        self._chunk_messages = 0

    def _fail(self, what: str, exc: OSError) -> BagWriteError:
        err = BagWriteError(f"{self.path}: writing {what} failed at byte offset {self._offset}: "
                            f"{exc.strerror or exc} (errno {exc.errno})", path=self.path, offset=self._offset)
        self.error = err
        return err

    def _emit(self, data: bytes | bytearray, what: str) -> None:
        """Write ``data`` completely at the end of the file (loops over partial writes)."""
        if self.error is not None:
            raise BagWriteError(f"{self.path}: the writer failed earlier ({self.error}); nothing more is written",
                                path=self.path, offset=self._offset)
        view = memoryview(data)
        try:
            while view:
                n = os.write(self._fd, view)
                if n <= 0:
                    raise OSError(0, "write returned 0 bytes")
                self._crc = zlib.crc32(view[:n], self._crc)
                self._offset += n
                view = view[n:]
        except OSError as exc:
            raise self._fail(what, exc) from None

    def _sync(self) -> None:
        if self.fsync:
            try:
                os.fsync(self._fd)
            except OSError as exc:
                raise self._fail("(fsync)", exc) from None

    def _add_metadata(self, name: str, data: dict[str, str]) -> None:
        b = RecordBuilder()
        Metadata(name=name, metadata=data).write(b)
        raw = b.end()
        self._metadata_indexes.append(MetadataIndex(offset=self._offset, length=len(raw), name=name))
        self._emit(raw, f"the metadata record {name!r}")

    def _finish_chunk(self) -> None:
        if not self._chunk_messages:
            return
        raw = bytes(self._chunk)
        compressed = self._compress(raw)
        b = RecordBuilder()
        Chunk(compression=self._compression, data=compressed, message_start_time=self._chunk_start,
              message_end_time=self._chunk_end, uncompressed_crc=zlib.crc32(raw), uncompressed_size=len(raw)).write(b)
        chunk_len = b.count
        chunk_offset = self._offset
        offsets: dict[int, int] = {}
        for cid, entries in self._chunk_index.items():
            offsets[cid] = chunk_offset + b.count
            MessageIndex(channel_id=cid, records=entries).write(b)
        data = b.end()
        index = ChunkIndex(message_start_time=self._chunk_start, message_end_time=self._chunk_end,
                           chunk_start_offset=chunk_offset, chunk_length=chunk_len, message_index_offsets=offsets,
                           message_index_length=len(data) - chunk_len, compression=self._compression,
                           compressed_size=len(compressed), uncompressed_size=len(raw))
        n = self._chunk_messages
        self._emit(data, f"a chunk of {n} messages")
        self._chunk_indexes.append(index)
        self._chunk_count += 1
        self.flushed_message_count += n
        self._reset_chunk()
        self._sync()

    def _abort(self) -> None:
        if self._fd is not None:
            try:
                os.close(self._fd)
            except OSError:
                pass
            self._fd = None
        self.closed = True

    # ------------------------------------------------------------------ concurrency / signals

    def _enter(self, op: str) -> None:
        self._lock.acquire()
        self._busy_thread = threading.get_ident()
        if self.closed or self.error is not None:
            self._leave()
            if self.error is not None:
                raise BagWriteError(f"{self.path}: {op} after an earlier write error ({self.error})",
                                    path=self.path, offset=self.error.offset)
            raise BagWriteError(f"{self.path}: {op} on a closed BagWriter", path=self.path)

    def _leave(self) -> None:
        self._busy_thread = None
        pending, self._pending_signal = self._pending_signal, None
        self._lock.release()
        if pending is not None:
            self._on_signal(pending, None)

    def close_on_signals(self, signals: Iterable[int] = (signal.SIGINT, signal.SIGTERM)) -> None:
        """Finish the file on these signals (main thread only), then run the previous handler.

        A signal arriving while this writer is inside :meth:`write` is deferred to the end of that
        call. After closing, the previous handler runs: a Python handler is called, the default
        SIGINT handler raises KeyboardInterrupt, ``SIG_DFL`` re-delivers the signal (the process
        ends with it), ``SIG_IGN`` does nothing. :meth:`close` restores the previous handlers.
        """
        for sig in signals:
            sig = signal.Signals(sig)
            if sig in self._prev_handlers:
                continue
            self._prev_handlers[sig] = signal.signal(sig, self._on_signal)

    def _restore_signals(self) -> None:
        if not self._prev_handlers or threading.current_thread() is not threading.main_thread():
            return
        for sig, prev in self._prev_handlers.items():
            try:
                if signal.getsignal(sig) == self._on_signal:
                    signal.signal(sig, prev if prev is not None else signal.SIG_DFL)
            except (ValueError, OSError, TypeError):
                pass

    def _on_signal(self, signum: int, frame: Any) -> None:
        if self._busy_thread == threading.get_ident():  # interrupted inside write(): finish it first
            self._pending_signal = signum
            return
        prev = self._prev_handlers.get(signum, signal.SIG_DFL)
        try:
            self.close()
        finally:
            if callable(prev):
                prev(signum, frame)
            elif prev == signal.SIG_IGN:
                pass
            elif signum == signal.SIGINT and prev is None:
                raise KeyboardInterrupt
            else:
                signal.signal(signum, signal.SIG_DFL)
                os.kill(os.getpid(), signum)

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
            schema = self._schemas.get(name)
            records = RecordBuilder()
            if schema is None:
                d = full_definition(name, share_dirs=self.share_dirs)
                schema = Schema(id=len(self._schemas) + 1, name=name, encoding=d.encoding,
                                data=d.text.encode("utf-8", errors="surrogateescape"))
                schema.write(records)
            try:
                thash = type_hash(name, share_dirs=self.share_dirs)
            except DefinitionNotFoundError as exc:
                thash = ""
                self.warnings.append(f"{self.path}: topic {topic!r}: no type hash recorded ({exc})")
            cid = len(self._channel_records) + 1
            channel = Channel(id=cid, topic=topic, message_encoding="cdr", schema_id=schema.id,
                              metadata={"offered_qos_profiles": qos_yaml(profiles), "topic_type_hash": thash})
            channel.write(records)
            self._emit(records.end(), f"the schema/channel of {topic!r}")
            self._schemas[name] = schema
            self._channels[topic] = _ChannelInfo(cid, topic, name, thash, profiles)
            self._channel_records.append(channel)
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
            for label, t in (("log_time_ns", log_time_ns), ("publish_time_ns", publish_time_ns)):
                if isinstance(t, bool) or not isinstance(t, int) or not 0 <= t <= _U64:
                    raise BagError(f"{self.path}: {label} must be an integer in [0, 2^64), got {t!r}", path=self.path)
            payload = bytes(data)
            if not self._chunk_messages:
                self._chunk_start = self._chunk_end = log_time_ns
            else:
                self._chunk_start = min(self._chunk_start, log_time_ns)
                self._chunk_end = max(self._chunk_end, log_time_ns)
            self._chunk_index.setdefault(ch.id, []).append((log_time_ns, len(self._chunk)))
            self._chunk += _MSG_HEAD.pack(0x05, 22 + len(payload), ch.id, ch.sequence, log_time_ns, publish_time_ns)
            self._chunk += payload
            ch.sequence = (ch.sequence + 1) & 0xFFFFFFFF
            ch.count += 1
            self._chunk_messages += 1
            self.message_count += 1
            self._t_min = log_time_ns if self._t_min is None else min(self._t_min, log_time_ns)
            self._t_max = max(self._t_max, log_time_ns)
            if len(self._chunk) >= self.chunk_size:
                self._finish_chunk()
        finally:
            self._leave()

    def flush(self) -> None:
        """Write the chunk being built now (a smaller chunk; everything so far survives a kill)."""
        self._enter("flush")
        try:
            self._finish_chunk()
        finally:
            self._leave()

    def counts(self) -> dict[str, int]:
        """Messages written per topic, in registration order."""
        return {t: c.count for t, c in self._channels.items()}

    def _topic_entries(self) -> list[TopicEntry]:
        return [TopicEntry(name=c.topic, type=c.type_name, type_hash=c.type_hash, qos=c.qos, message_count=c.count)
                for c in self._channels.values()]

    def _metadata_kwargs(self) -> dict[str, Any]:
        start = self._t_min
        return {"topics": self._topic_entries(), "relative_file": self.path.name, "ros_distro": self.ros_distro,
                "starting_time_ns": start, "duration_ns": 0 if start is None else self._t_max - start}

    def _write_summary(self) -> None:
        self._finish_chunk()
        self._add_metadata("rosbag2", {"serialized_metadata": serialized_metadata(**self._metadata_kwargs())})
        b = RecordBuilder()
        DataEnd(data_section_crc=self._crc).write(b)
        self._emit(b.end(), "the data end record")

        summary_start = self._offset
        s = RecordBuilder()
        groups: list[SummaryOffset] = []

        def group(opcode: int, records: Iterable[Any]) -> None:
            start = s.count
            for r in records:
                r.write(s)
            if s.count > start:
                groups.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                            group_length=s.count - start))

        counts = {c.id: c.count for c in self._channels.values()}
        stats = Statistics(attachment_count=0, channel_count=len(self._channel_records),
                           channel_message_counts=counts, chunk_count=self._chunk_count,
                           message_count=self.message_count, message_end_time=self._t_max,
                           message_start_time=self._t_min or 0, metadata_count=len(self._metadata_indexes),
                           schema_count=len(self._schemas))
        group(_OP_SCHEMA, self._schemas.values())
        group(_OP_CHANNEL, self._channel_records)
        group(_OP_STATISTICS, [stats])
        group(_OP_CHUNK_INDEX, self._chunk_indexes)
        group(_OP_METADATA_INDEX, self._metadata_indexes)
        offset_start = summary_start + s.count
        for g in groups:
            g.write(s)
        summary = s.end()
        crc = zlib.crc32(summary)
        crc = zlib.crc32(struct.pack("<BQQQ", 0x02, 20, summary_start, offset_start), crc)
        f = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc).write(f)
        self._emit(summary + f.end() + MAGIC, "the summary")
        try:
            os.fsync(self._fd)
        except OSError as exc:
            raise self._fail("(fsync at close)", exc) from None

    def close(self) -> None:
        """Finish the file: last chunk, rosbag2 ``serialized_metadata`` record, summary, footer; then
        ``metadata.yaml`` for the directory layout. Idempotent. After a write error it only releases
        the file (the error was raised where it happened and is kept in ``.error``)."""
        self._lock.acquire()
        self._busy_thread = threading.get_ident()  # a signal during close waits for its end
        try:
            if self.closed:
                return
            try:
                if self.error is None:
                    self._write_summary()
            finally:
                fd, self._fd = self._fd, None
                self.closed = True
                if fd is not None:
                    try:
                        os.close(fd)
                    except OSError as exc:
                        if self.error is None:
                            raise self._fail("(close)", exc) from None
                self._restore_signals()
            if self.directory is not None and self.error is None:
                write_metadata_yaml(self.directory, **self._metadata_kwargs())
        finally:
            self._leave()

    def __del__(self) -> None:  # a writer dropped without close(): finish the file anyway
        if getattr(self, "_fd", None) is not None and not getattr(self, "closed", True):
            self.close()

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self.closed else "open"
        return f"<BagWriter {self.path} {state}, {self.message_count} messages>"
