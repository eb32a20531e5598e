"""Load a recorded run (MCAP bag) into numpy arrays per topic, by sim time.

ROS-free: messages are decoded from the ``ros2msg`` schema text stored in the
bag, never with rclpy. ROS time in these bags IS flight time T (s after
launch), so every :class:`TopicArrays` has ``t`` = header stamp in seconds of
flight time, and named float arrays of the fields::

    run = load_run("bags/aft_tether_damped.mcap")
    run.namespace                 # 'aft' (detected from the topic names)
    c = run.coning_true           # ConingSeries: t, deviation, coning, momentum_offset (rad)
    run.coning_measured           # magnetometer only: deviation per sample, latest window fit
    run.coning_window             # WindowSeries: t (window centre), coning, momentum_offset, residual
    run.angular_momentum          # MomentumSeries: t, H (N, 3) inertial, N m s
    run["magnetometer"].x         # any topic, by short key or full name

Field names per message type: Vector3Stamped -> x, y, z; QuaternionStamped ->
x, y, z, w; MagneticField -> x, y, z, covariance (N, 9); JointState ->
position, velocity, effort (N, n) and ``names``; String -> data; Clock -> (its
time is ``t``); anything else -> dotted leaf names (``vector.x``).

Decoding has two paths that give the same arrays (a test holds them to it):

* fixed layout (default): :func:`oedipus_ros.cdr.decode_fixed` reads a topic
  whose messages share one layout (same lengths, same string and sequence
  lengths, same string bytes -- e.g. a constant ``frame_id``) in one
  ``numpy.frombuffer``. This covers every topic of this project
  (Vector3Stamped, QuaternionStamped, MagneticField, JointState with a fixed
  joint list, Clock, Header).
* generic: ``mcap_ros2.decoder.DecoderFactory`` per message, used when the
  layout check fails or the schema has something the fixed path does not
  handle (wstring, nested sequences of varying length).

Reading goes through one adapter, :func:`_open_reader`, onto
:class:`oedipus_ros.bag.BagReader` (indexed read, or a linear scan of a
truncated / corrupt file with warnings naming the file and byte offset).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
import math
from pathlib import Path
import re
from typing import Any, Iterable, Mapping, Sequence

from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
import numpy as np
from numpy.typing import NDArray

from .. import graph_names as _names
from ..bag import BagReader
from ..cdr import decode_fixed, leaf_dtype, norm_type, parse_msgdefs
from ..errors import BagError

NAMESPACES = ("aft", "forward")
#: Short keys (see :func:`oedipus_ros.graph_names.ns_topics`) the summary and plots use.
ANALYSIS_KEYS = ("coning_true", "coning_measured", "coning_window", "angular_momentum")


# =========================================================================== arrays


@dataclass
class TopicArrays:
    """One topic as arrays over its N messages, in bag (log-time) order, sorted by ``t``.

    ``t``: flight time of each sample, s (header stamp; for rosgraph_msgs/Clock its
    clock; for messages without a stamp the recorder's log time -- see ``t_source``).
    ``fields``: name -> array with first dimension N. ``names``: JointState joint names.
    """

    topic: str
    type_name: str
    t: NDArray[np.float64]
    fields: dict[str, np.ndarray]
    log_time_ns: NDArray[np.int64]
    frame_id: str | None = None
    names: tuple[str, ...] | None = None
    t_source: str = "header"
    decoder: str = "fixed"  # "fixed" | "generic" | "empty"

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name]

    def __getattr__(self, name: str) -> np.ndarray:
        # only called when normal lookup fails: expose fields as attributes (x, y, z, ...)
        fields = self.__dict__.get("fields")
        if fields is not None and name in fields:
            return fields[name]
        raise AttributeError(f"{type(self).__name__} of {self.__dict__.get('topic')!r} has no field {name!r}")

    def stack(self, *names: str) -> NDArray[np.float64]:
        """Columns ``names`` (default x, y, z) as an (N, k) array."""
        return np.column_stack([self.fields[n] for n in (names or ("x", "y", "z"))])


@dataclass(frozen=True)
class ConingSeries:
    """Deviation of the spin axis from the field, coning half-angle, momentum offset (rad) at ``t``."""

    t: NDArray[np.float64]
    deviation: NDArray[np.float64]
    coning: NDArray[np.float64]
    momentum_offset: NDArray[np.float64]


@dataclass(frozen=True)
class WindowSeries:
    """Windowed magnetometer-only fits, stamped at the window centre (rad)."""

    t: NDArray[np.float64]
    coning: NDArray[np.float64]
    momentum_offset: NDArray[np.float64]
    residual: NDArray[np.float64]


@dataclass(frozen=True)
class MomentumSeries:
    """Total angular momentum H, inertial components (N m s), at ``t``."""

    t: NDArray[np.float64]
    H: NDArray[np.float64]

    @property
    def unit(self) -> NDArray[np.float64]:
        n = np.linalg.norm(self.H, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.H / n[:, None]


@dataclass
class RunData:
    """A loaded run: arrays per topic plus what the bag says about itself."""

    path: Path
    topics: dict[str, TopicArrays]
    namespace: str | None
    manifest: dict | None = None
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    available: dict[str, tuple[str, int]] = field(default_factory=dict)  # every topic: (type, count)
    missing: list[str] = field(default_factory=list)  # requested but not in the bag

    # ---------------------------------------------------------------- lookup
    def resolve(self, key: str) -> str:
        """Full topic name for a short key (``coning_true``), relative name (``coning/true``) or name."""
        return resolve_topic(key, self.namespace)

    def get(self, key: str) -> TopicArrays | None:
        return self.topics.get(self.resolve(key))

    def __getitem__(self, key: str) -> TopicArrays:
        name = self.resolve(key)
        if name not in self.topics:
            raise KeyError(f"{self.path}: topic {name} not loaded (bag has: {', '.join(sorted(self.available)) or 'none'})")
        return self.topics[name]

    def __contains__(self, key: str) -> bool:
        return self.resolve(key) in self.topics

    # ---------------------------------------------------------------- identity
    @property
    def scenario(self) -> str | None:
        """Scenario name from the manifest (or the bag's metadata records), else None."""
        m = self.manifest or {}
        s = m.get("scenario")
        if isinstance(s, Mapping):
            s = s.get("name")
        if not s:
            s = self.parameter("scenario.name")
        return str(s) if s else None

    @property
    def label(self) -> str:
        """Legend label: the scenario name, else the file stem."""
        return self.scenario or (self.path.stem if self.path.suffix else self.path.name)

    def parameter(self, key: str, default: Any = None) -> Any:
        """A scenario parameter (dotted key, e.g. ``flight.separation_end``) from the manifest or metadata."""
        return find_parameter(self.manifest, self.metadata, key, default)

    # ---------------------------------------------------------------- series
    def _series(self, key: str) -> TopicArrays | None:
        """The topic of ``key`` if it was loaded and holds messages (a recorded topic can be empty:
        a flight that ends before the first coning window), else None."""
        a = self.get(key)
        return a if a is not None and len(a) else None

    @property
    def coning_true(self) -> ConingSeries | None:
        a = self._series("coning_true")
        if a is None:
            return None
        return ConingSeries(a.t, a["x"], a["y"], a["z"])

    @property
    def coning_measured(self) -> ConingSeries | None:
        """Magnetometer only: x = deviation per sample, y/z = latest completed window fit (NaN before)."""
        a = self._series("coning_measured")
        if a is None:
            return None
        return ConingSeries(a.t, a["x"], a["y"], a["z"])

    @property
    def coning_window(self) -> WindowSeries | None:
        a = self._series("coning_window")
        if a is None:
            return None
        return WindowSeries(a.t, a["x"], a["y"], a["z"])

    @property
    def angular_momentum(self) -> MomentumSeries | None:
        a = self._series("angular_momentum")
        if a is None:
            return None
        return MomentumSeries(a.t, a.stack("x", "y", "z"))

    @property
    def phases(self) -> list[tuple[str, float]]:
        """``/flight/phase`` announcements as (phase, flight time s); time NaN when unknown."""
        a = self.topics.get(_names.PHASE)
        if a is None or not len(a):
            return []
        return [(str(p), float(t)) for p, t in zip(a["data"], a.t)]


def find_parameter(manifest: Mapping | None, metadata: Mapping[str, Mapping[str, str]] | None,
                   key: str, default: Any = None) -> Any:
    """Look ``key`` (dotted) up in a manifest -- ``parameters`` flat or nested, or top level --
    then in metadata records (flat keys, string values parsed as JSON where they parse)."""
    sec, _, name = key.partition(".")
    for src in ((manifest or {}).get("parameters"), (manifest or {}).get("scenario"), manifest):
        if not isinstance(src, Mapping):
            continue
        if key in src:
            return src[key]
        sub = src.get(sec)
        if isinstance(sub, Mapping) and name in sub:
            return sub[name]
    for rec in (metadata or {}).values():
        if isinstance(rec, Mapping) and key in rec:
            v = rec[key]
            if isinstance(v, str):
                try:
                    return json.loads(v)
                except ValueError:
                    return v
            return v
    return default


def resolve_topic(key: str, namespace: str | None) -> str:
    if key.startswith("/"):
        return key
    if namespace:
        short = _names.ns_topics(namespace)
        if key in short:
            return short[key]
        return f"/{namespace}/{key}"
    return "/" + key


def analysis_topics(namespace: str) -> list[str]:
    """Topics the summary and plots need: the coning series, H, phases and /clock."""
    t = _names.ns_topics(namespace)
    return [t[k] for k in ANALYSIS_KEYS] + [_names.PHASE, _names.CLOCK]


def detect_namespace(topic_names: Iterable[str], preset: Any = None) -> str | None:
    found = sorted({n.split("/")[1] for n in topic_names if n.count("/") >= 2 and n.split("/")[1] in NAMESPACES})
    if len(found) == 1:
        return found[0]
    if preset in found:
        return str(preset)
    return found[0] if found else None


# =========================================================================== generic decoding


def _flatten(obj: Any, prefix: str, out: dict[str, Any]) -> None:
    slots = getattr(type(obj), "__slots__", None)
    if slots and not isinstance(obj, (str, bytes)):
        for s in slots:
            _flatten(getattr(obj, s), prefix + s + ".", out)
        return
    name = prefix[:-1]
    if isinstance(obj, (list, tuple)) and obj and getattr(type(obj[0]), "__slots__", None):
        for i, item in enumerate(obj):
            _flatten(item, f"{name}[{i}].", out)
        return
    out[name] = obj


def _decode_generic(type_name: str, schema_text: str, datas: Sequence[bytes]) -> dict[str, np.ndarray]:
    schema = Schema(id=1, name=type_name, encoding="ros2msg", data=schema_text.encode())
    decode = DecoderFactory().decoder_for("cdr", schema)
    if decode is None:
        raise BagError(f"cannot decode {type_name}")
    columns: dict[str, list[Any]] = {}
    for i, d in enumerate(datas):
        flat: dict[str, Any] = {}
        _flatten(decode(d), "", flat)
        for k, v in flat.items():
            columns.setdefault(k, [None] * i).append(v)
        for k in columns.keys() - flat.keys():
            columns[k].append(None)
    defs = parse_msgdefs(type_name, schema_text) if datas else {}
    out: dict[str, np.ndarray] = {}
    for k, vals in columns.items():
        v0 = vals[0]
        if isinstance(v0, str) or (isinstance(v0, (list, tuple)) and v0 and isinstance(v0[0], str)):
            col = np.empty(len(vals), dtype=object)
            col[:] = [tuple(v) if isinstance(v, list) else v for v in vals]
            out[k] = col
            continue
        try:
            rows = [np.frombuffer(v, np.uint8) if isinstance(v, (bytes, bytearray)) else np.asarray(v) for v in vals]
            arr = np.stack(rows) if rows and rows[0].ndim else np.asarray(vals)
        except (ValueError, TypeError):  # ragged sequences
            arr = np.empty(len(vals), dtype=object)
            arr[:] = [np.asarray(v) for v in vals]
        out[k] = arr.astype(leaf_dtype(defs, type_name, k, arr.dtype), copy=False) if arr.dtype != object else arr
    return out


# =========================================================================== per-type naming

_ALIASES: dict[str, dict[str, str]] = {
    "geometry_msgs/Vector3Stamped": {"vector.x": "x", "vector.y": "y", "vector.z": "z"},
    "geometry_msgs/PointStamped": {"point.x": "x", "point.y": "y", "point.z": "z"},
    "geometry_msgs/QuaternionStamped": {"quaternion.x": "x", "quaternion.y": "y", "quaternion.z": "z",
                                        "quaternion.w": "w"},
    "sensor_msgs/MagneticField": {"magnetic_field.x": "x", "magnetic_field.y": "y", "magnetic_field.z": "z",
                                  "magnetic_field_covariance": "covariance"},
    "sensor_msgs/JointState": {"position": "position", "velocity": "velocity", "effort": "effort"},
    "std_msgs/String": {"data": "data"},
}
_STAMPS = (("header.stamp.sec", "header.stamp.nanosec", "header"), ("stamp.sec", "stamp.nanosec", "header"),
           ("clock.sec", "clock.nanosec", "clock"))


def decode_topic(topic: str, type_name: str, schema_text: str, datas: Sequence[bytes],
                 log_time_ns: Sequence[int] | NDArray[np.int64], *, fast: bool = True) -> TopicArrays:
    """Decode the CDR payloads of one topic into :class:`TopicArrays` (fixed layout, else generic)."""
    log_ns = np.asarray(log_time_ns, dtype=np.int64).reshape(-1)
    if not len(datas):
        return TopicArrays(topic, type_name, np.zeros(0), {}, log_ns, decoder="empty")
    decoder = "generic"
    leaves = None
    if fast:
        try:
            leaves = decode_fixed(type_name, schema_text, datas)
            decoder = "fixed"
        except ValueError:  # LayoutMismatch: decode them one by one
            leaves = None
    if leaves is None:
        try:
            leaves = _decode_generic(type_name, schema_text, datas)
        except BagError:
            raise
        except Exception as exc:  # a schema/data mismatch deep inside the decoder
            raise BagError(f"topic {topic} ({type_name}): cannot decode messages: {exc}") from exc
    t = None
    t_source = "log_time"
    for sec, nsec, src in _STAMPS:
        if sec in leaves and nsec in leaves:
            t = leaves.pop(sec).astype(np.float64) + leaves.pop(nsec).astype(np.float64) * 1e-9
            t_source = src
            break
    if t is None:
        t = log_ns.astype(np.float64) * 1e-9
    frame = leaves.pop("header.frame_id", None)
    if frame is None and "frame_id" in leaves and t_source == "header":
        frame = leaves["frame_id"]
    frame_id = str(frame[0]) if frame is not None and len(frame) and all(f == frame[0] for f in frame) else None
    names = None
    if norm_type(type_name) == "sensor_msgs/JointState" and "name" in leaves:
        names = tuple(leaves.pop("name")[0])
        for k in ("position", "velocity", "effort"):
            if k in leaves and leaves[k].dtype != object:  # object: joint count varies per message
                leaves[k] = np.asarray(leaves[k], dtype=np.float64).reshape(len(t), -1)
    alias = _ALIASES.get(norm_type(type_name))
    fields = {}
    for k, v in leaves.items():
        name = alias.get(k, k) if alias else k
        fields[name] = v.astype(np.float64) if v.dtype.kind == "f" and v.dtype != np.float64 else v
    if alias:
        for k, name in alias.items():  # numeric aliases are float arrays
            if name in fields and fields[name].dtype.kind in "iu":
                fields[name] = fields[name].astype(np.float64)
    if len(t) > 1 and np.any(np.diff(t) < 0):
        order = np.argsort(t, kind="stable")
        t, log_ns = t[order], log_ns[order]
        fields = {k: v[order] for k, v in fields.items()}
    return TopicArrays(topic, type_name, t, fields, log_ns, frame_id, names, t_source, decoder)


# =========================================================================== reader adapter


def _open_reader(path: str | Path) -> Any:
    """The one place that opens a bag: :class:`oedipus_ros.bag.BagReader` (a context manager with
    ``topics()``, ``messages(topics)``, ``metadata()``, ``manifest()``, ``warnings``)."""
    return BagReader(path)


# =========================================================================== loading


def load_run(path: str | Path, *, topics: Iterable[str] | None = None, namespace: str | None = None,
             fast: bool = True) -> RunData:
    """Load a bag (``.mcap`` file or rosbag2 directory) into :class:`RunData`.

    ``topics``: names to decode (full ``/aft/coning/true``, relative ``coning/true`` or short keys
    ``coning_true`` of :func:`oedipus_ros.graph_names.ns_topics`); None = every topic. Only these
    are decoded. ``namespace``: ``aft`` / ``forward``; default detected from the topic names.
    ``fast=False`` forces the generic per-message decoder. Raises :class:`BagError` for a
    missing or unreadable file; a partial read keeps what was read and lists ``warnings`` (so
    does a topic whose messages cannot be decoded with its schema: it is skipped).
    """
    path = Path(path)
    try:
        with _open_reader(path) as r:
            infos = r.topics()
            if not infos and r.warnings:  # valid magic, nothing readable after it
                w0 = str(r.warnings[0])
                prefix = f"{getattr(r, 'path', path)}: "
                raise BagError(f"{path}: no readable topics in the bag "
                                   f"({w0[len(prefix):] if w0.startswith(prefix) else w0})", path=path)
            manifest = r.manifest()
            metadata = r.metadata()
            preset = find_parameter(manifest, metadata, "payload.preset")
            ns = namespace.strip("/") if namespace else detect_namespace(infos, preset)
            if topics is None:
                wanted = list(infos)
                missing: list[str] = []
            else:
                req = [resolve_topic(k, ns) for k in _split_topics(topics)]
                wanted = [n for n in dict.fromkeys(req) if n in infos]
                missing = [n for n in dict.fromkeys(req) if n not in infos]
            datas: dict[str, list[bytes]] = {n: [] for n in wanted}
            logs: dict[str, list[int]] = {n: [] for n in wanted}
            if wanted:
                for m in r.messages(wanted):
                    d = datas.get(m.topic)
                    if d is not None:
                        d.append(m.data)
                        logs[m.topic].append(m.log_time_ns)
            warnings = list(r.warnings)
    except BagError as exc:
        raise BagError(str(exc), path=exc.path if exc.path is not None else path, offset=exc.offset) from exc
    except OSError as exc:
        raise BagError(f"{exc.filename or path}: {exc.strerror or exc}", path=path) from exc
    arrays = {}
    for n in wanted:
        info = infos[n]
        try:
            arrays[n] = decode_topic(n, info.type_name, info.schema_text, datas[n], logs[n], fast=fast)
        except BagError as exc:  # one undecodable topic does not sink the others
            warnings.append(f"{path}: {exc}; topic skipped")
    _phase_times(arrays)
    return RunData(path, arrays, ns, manifest, metadata or {}, warnings,
                   {n: (i.type_name, int(i.message_count)) for n, i in infos.items()}, missing)


def nothing_loaded_reason(run: RunData) -> str | None:
    """Why no topic of ``run`` could be loaded (one line naming the file), or None if one was."""
    if run.topics:
        return None
    path = run.path
    if not run.available:
        return f"{path}: nothing to analyse: the bag holds no topics"
    decode = [w for w in run.warnings if "cannot decode" in w]
    if decode:
        return (f"{path}: nothing could be loaded: no requested topic decodes with its schema "
                f"({len(decode)} skipped; first: {decode[0].removeprefix(f'{path}: ')})")
    has = ", ".join(f"{n} ({ty})" for n, (ty, _) in sorted(run.available.items())[:6])
    more = f" and {len(run.available) - 6} more" if len(run.available) > 6 else ""
    ros = any(_ROS_TYPE.match(ty) for ty, _ in run.available.values())
    why = "none of the requested topics is in the bag" if ros else "it holds no ROS 2 messages"
    asked = f" (looked for {', '.join(run.missing)})" if run.missing else ""
    return f"{path}: nothing could be loaded: {why}{asked}; it has {has}{more}"


_ROS_TYPE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/(msg/)?[A-Za-z][A-Za-z0-9_]*$")


def _split_topics(topics: Iterable[str]) -> list[str]:
    if isinstance(topics, str):
        topics = [topics]
    return [p.strip() for t in topics for p in t.split(",") if p.strip()]


def _phase_times(arrays: dict[str, TopicArrays]) -> None:
    """Give ``/flight/phase`` (no header) flight times: the ``/clock`` value in force at each
    message's log time, else its log time when that looks like sim time, else NaN."""
    ph = arrays.get(_names.PHASE)
    if ph is None or not len(ph):
        return
    clk = arrays.get(_names.CLOCK)
    if clk is not None and len(clk):
        order = np.argsort(clk.log_time_ns, kind="stable")
        lt, ct = clk.log_time_ns[order], clk.t[order]
        i = np.searchsorted(lt, ph.log_time_ns, side="right") - 1
        ph.t = np.where(i >= 0, ct[np.clip(i, 0, None)], ct[0] if len(ct) else math.nan)
        ph.t_source = "clock"
        return
    stamped = [a.t for a in arrays.values() if a.t_source == "header" and len(a)]
    if stamped:
        lo = min(float(s[0]) for s in stamped) - 60.0
        hi = max(float(s[-1]) for s in stamped) + 60.0
        if not np.all((ph.t >= lo) & (ph.t <= hi)):
            ph.t = np.full(len(ph), math.nan)
            ph.t_source = "unknown"
