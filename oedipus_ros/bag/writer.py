"""BagWriter: one MCAP file written like rosbag2's MCAP storage plugin, on ``mcap.writer.Writer`` (no rclpy).

File layout (MCAP, profile ``ros2``)::

    magic, Header(profile "ros2")
    Metadata "oedipus_ros.manifest"            (at open: a killed run still has it)
    Schema / Channel records                   (top level, outside chunks, as topics are added)
    Chunk + MessageIndex records ...           (each handed to the OS as soon as it is full)
    Metadata "rosbag2" {serialized_metadata}   (at close)
    DataEnd, summary (schemas, channels, statistics, chunk and metadata indexes, offsets), Footer, magic

Records, chunking, compression, CRCs (chunk, data section, summary) and the summary are
``mcap.writer.Writer``'s. One difference from it, kept from rosbag2's C++ writer: Schema and Channel
records go to the top level (before the chunk that first uses them), not into the chunk being built,
so every chunk decodes on its own and a killed recording still lists all its topics
(:class:`_Rosbag2McapWriter`; it touches mcap's private ``_Writer__chunk_builder`` and
``_Writer__flush`` and subclasses ``mcap._chunk_builder.ChunkBuilder``: mcap is pinned to 1.6.0 in
pyproject.toml and ``tests/test_bag_format.py`` checks the layout).

Schemas: name ``pkg/msg/Type``, encoding ``ros2msg``, data = rosbag2's complete definition text
(:mod:`.definitions`). Channels: message encoding ``cdr``, metadata ``offered_qos_profiles``
(rosbag2 v9 YAML, :mod:`.qos`) and ``topic_type_hash`` (RIHS01 from the type's ``.json``).

Crash safety: the output stream (:class:`_DiskStream`) is unbuffered: every record mcap writes is
handed to the OS (``os.write``) at once, so a SIGKILL loses at most the chunk being built
(``chunk_size`` bounds the loss) and the reader recovers every complete chunk. ``fsync=True``
also fsyncs each chunk as it closes (survives power loss too). Ctrl-C / SIGTERM: close the writer
from the program's shutdown path (``with BagWriter(...)`` / node teardown). :meth:`close` is
idempotent and safe to call from a signal handler: called while this thread is inside
:meth:`write` (the handler interrupted it), the close happens at the end of that write.

Errors: I/O errors raise :class:`BagWriteError` naming the file, the byte offset and the OS error;
after one, the writer refuses further writes and :meth:`close` only releases the file. A writer
that cannot write its header and manifest at open (disk full) removes the file it created.
"""

from __future__ import annotations

import os
import stat
import struct
import threading
from pathlib import Path
from typing import Any, Literal

from mcap._chunk_builder import ChunkBuilder
from mcap.opcode import Opcode
from mcap.records import Message, MessageIndex
from mcap.writer import CompressionType, Writer

from .definitions import DefinitionNotFoundError, full_definition, normalize_type_name, type_hash
from .errors import BagError, BagWriteError
from .manifest import MANIFEST_RECORD, manifest_record
from .metadata_yaml import TopicEntry, serialized_metadata, write_metadata_yaml
from .qos import QosProfileInfo, as_list, qos_yaml

PROFILE = "ros2"
_U64 = 2**64 - 1
_MSG_HEAD = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log time, publish time
_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}


def _library() -> str:
    from .. import __version__

    return f"oedipus_ros/{__version__} (rosbag2_storage_mcap layout)"


class _DiskStream:
    """The binary output mcap's Writer writes to: unbuffered (each ``write`` goes to the OS with
    ``os.write``, looping over partial writes), ``tell`` = bytes written. Not an ``io.RawIOBase``
    on purpose (the Writer would wrap that in a BufferedWriter and hold chunks back). An OSError
    propagates; ``offset`` then counts the bytes that did reach the file."""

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

    def flush(self) -> None:  # nothing buffered here
        pass

    def sync(self) -> None:
        os.fsync(self.fd)


class _ChunkBuilder(ChunkBuilder):
    """mcap's ChunkBuilder with a faster ``add_message`` and a hook when the Writer has written a
    chunk out (``reset``). ``add_message`` writes the same bytes as ``Message.write`` with one
    ``struct.pack`` and one write instead of seven RecordBuilder calls: profiling
    ``benchmarks/bench_bag_write.py`` (100k messages), the chunk builder's share went from 1.09 s
    to 0.36 s. ``size`` tracks the chunk's bytes (the Writer's rule reads it for every message)."""

    def __init__(self, on_chunk_written: Any) -> None:
        super().__init__()
        self._on_chunk_written = on_chunk_written
        self.size = 0  # bytes in the chunk (= count; messages only: schemas and channels stay outside)

    def add_message(self, message: Message) -> None:
        self.add(message.channel_id, message.sequence, message.log_time, message.publish_time, message.data)

    def add(self, channel_id: int, sequence: int, log: int, publish: int, data: bytes) -> None:
        """``add_message`` without a Message object."""
        at = self.size
        # one write per record: an exception (KeyboardInterrupt) between two writes cannot tear it
        self.record_writer.write(_MSG_HEAD.pack(Opcode.MESSAGE, 22 + len(data), channel_id, sequence, log, publish)
                                 + data)
        self.size = at + 31 + len(data)
        if self.num_messages == 0:
            self.message_start_time = self.message_end_time = log
        elif log < self.message_start_time:
            self.message_start_time = log
        elif log > self.message_end_time:
            self.message_end_time = log
        index = self.message_indices.get(channel_id)
        if index is None:
            index = self.message_indices[channel_id] = MessageIndex(channel_id=channel_id, records=[])
        index.records.append((log, at))
        self.num_messages += 1

    def reset(self) -> None:
        written = self.num_messages
        super().reset()
        self.size = 0
        if written:
            self._on_chunk_written(written)


class _Rosbag2McapWriter(Writer):
    """``mcap.writer.Writer`` with Schema and Channel records at the top level, as rosbag2's C++
    writer places them (mcap-python writes them into the chunk being built), and the chunk builder
    above.

    Registration runs with the chunk builder detached, so the Writer puts the record into its own
    record builder, which is then written out at once (it is empty between public calls of a
    chunked Writer). The records count in the data-section CRC and the summary as usual."""

    def __init__(self, output: "_DiskStream", *, on_chunk_written: Any, **kwargs: Any) -> None:
        super().__init__(output, **kwargs)
        self.chunk_builder = self._Writer__chunk_builder = _ChunkBuilder(on_chunk_written)
        self._statistics = self._Writer__statistics
        self._chunk_limit = self._Writer__chunk_size

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0) -> None:
        """``Writer.add_message`` without building a Message object first (the hot path: with
        Writer's own, BagWriter.write was 30-50 % slower than the earlier hand-assembled writer in
        ``benchmarks/bench_bag_write.py``; with this, the same within the noise). The message goes
        into the chunk, the statistics are the Writer's, and the chunk is written out when it holds
        more than ``chunk_size`` bytes, as Writer does."""
        builder = self.chunk_builder
        builder.add(channel_id, sequence, log_time, publish_time, data)
        st = self._statistics
        if st.message_count == 0 or log_time < st.message_start_time:
            st.message_start_time = log_time
        if log_time > st.message_end_time:
            st.message_end_time = log_time
        st.channel_message_counts[channel_id] += 1
        st.message_count += 1
        if builder.size > self._chunk_limit:
            self._Writer__finalize_chunk()

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        builder, self._Writer__chunk_builder = self._Writer__chunk_builder, None
        try:
            sid = super().register_schema(name, encoding, data)
        finally:
            self._Writer__chunk_builder = builder
        self._Writer__flush()
        return sid

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict[str, str] | None = None) -> int:
        builder, self._Writer__chunk_builder = self._Writer__chunk_builder, None
        try:
            cid = super().register_channel(topic, message_encoding, schema_id, metadata or {})
        finally:
            self._Writer__chunk_builder = builder
        self._Writer__flush()
        return cid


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
        if compression not in _COMPRESSION:
            raise ValueError(f"compression: expected 'zstd', 'lz4' or 'none', got {compression!r}")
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
        self._close_pending = False
        self._inflight: threading.Event | None = None  # set when the step run by _atomic has ended
        self._fd: int | None = None
        self._stream: _DiskStream | None = None
        self._mcap: _Rosbag2McapWriter | None = None
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, _ChannelInfo] = {}
        self._chunk_messages = 0  # in the chunk being built
        self._t_min: int | None = None
        self._t_max = 0

        target = Path(path)
        made_dir: Path | None = None
        if layout == "directory":
            self.directory: Path | None = target
            self.path = target / f"{target.name}_0.mcap"
            try:
                if target.exists() and (not target.is_dir() or any(target.iterdir())) and not overwrite:
                    raise BagWriteError(f"{target}: bag directory already exists and is not empty "
                                        "(choose another path, remove it or overwrite)", path=target)
                if not target.exists():
                    made_dir = target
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
                                "or overwrite it: overwrite=True, record.overwrite, oedipus-mission --overwrite)",
                                path=self.path) from None
        except OSError as exc:
            raise BagWriteError(f"{self.path}: cannot create the bag file: {exc.strerror or exc}",
                                path=self.path) from None
        self._stream = _DiskStream(self._fd)
        self._mcap = _Rosbag2McapWriter(self._stream, on_chunk_written=self._chunk_written, chunk_size=chunk_size,
                                        compression=_COMPRESSION[compression], enable_crcs=True,
                                        enable_data_crcs=True)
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
        """Run one mcap Writer call; an OSError becomes BagWriteError (kept in ``.error``)."""
        if self.error is not None:
            raise BagWriteError(f"{self.path}: the writer failed earlier ({self.error}); nothing more is written",
                                path=self.path, offset=self.error.offset)
        try:
            return call()
        except OSError as exc:
            raise self._failed(what, exc) from None

    def _failed(self, what: str, exc: OSError) -> BagWriteError:
        offset = self._stream.offset if self._stream is not None else 0
        self.error = BagWriteError(f"{self.path}: writing {what} failed at byte offset {offset}: "
                                   f"{exc.strerror or exc} (errno {exc.errno})", path=self.path, offset=offset)
        return self.error

    def _sync(self, what: str) -> None:
        if self.fsync:
            self._io(what, self._stream.sync)

    def _release(self) -> OSError | None:
        fd, self._fd = self._fd, None
        self.closed = True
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
                raise BagWriteError(f"{self.path}: {op} after an earlier write error ({self.error})",
                                    path=self.path, offset=self.error.offset)
            raise BagWriteError(f"{self.path}: {op} on a closed BagWriter", path=self.path)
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
            if self._mcap.chunk_builder.size + 31 + len(payload) > self.chunk_size:
                self._atomic(lambda: self._commit(ch, payload, log_time_ns, publish_time_ns))  # writes a chunk
            else:
                self._commit(ch, payload, log_time_ns, publish_time_ns)
        finally:
            self._leave()

    def _commit(self, ch: _ChannelInfo, payload: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        self._chunk_messages += 1
        try:
            self._mcap.add_message(ch.id, log_time_ns, payload, publish_time_ns, ch.sequence)
        except OSError as exc:
            raise self._failed(f"a chunk of {self._chunk_messages} messages", exc) from None
        ch.sequence = (ch.sequence + 1) & 0xFFFFFFFF
        ch.count += 1
        self.message_count += 1
        if log_time_ns > self._t_max:
            self._t_max = log_time_ns
        if self._t_min is None or log_time_ns < self._t_min:
            self._t_min = log_time_ns
        if self._chunk_messages == 0:  # the chunk closed in this call: fsync it if asked
            self._sync("(fsync of a chunk)")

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

    def _chunk_written(self, n: int) -> None:
        """mcap's Writer has handed a chunk of ``n`` messages (and its message indexes) to the OS."""
        self.flushed_message_count += n
        self._chunk_messages = 0

    def flush(self) -> None:
        """Write the chunk being built now (a smaller chunk; everything so far survives a kill)."""
        self._enter("flush")
        try:
            if self._chunk_messages:
                self._atomic(self._flush_chunk)
        finally:
            self._leave()

    def _flush_chunk(self) -> None:
        self._io(f"a chunk of {self._chunk_messages} messages", self._mcap.flush)
        self._sync("(fsync of a chunk)")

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

    def _finish(self) -> None:
        if self._chunk_messages:
            self._io(f"a chunk of {self._chunk_messages} messages", self._mcap.flush)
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
                self.error = BagWriteError(f"{self.path}: closing the file failed: {exc.strerror or exc}",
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
