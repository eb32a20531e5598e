"""Message definition text and type hashes, found as rosbag2 finds them (no rclpy).

:func:`message_definition` reproduces rosbag2's ``LocalMessageDefinitionSource``
(what its MCAP storage writes as the schema data): the type's own ``.msg`` text,
then every dependency once, depth-first in the order rosbag2 visits them (each
definition's dependencies sorted by name), each preceded by a line of 80 ``=``
and ``MSG: <dependency as written in the field, e.g. std_msgs/Header>``; the
texts are the files' bytes unchanged (comments included). A type without a
``.msg`` falls back to its ``.idl`` files (encoding ``ros2idl``, every
definition preceded by the separator and ``IDL: pkg/msg/Type``), as rosbag2
does.

Packages are looked up through the ament index: a share directory ``S`` (a
prefix's ``share/``) provides package ``pkg`` if ``S/ament_index/resource_index/
packages/pkg`` exists (first such prefix wins, like ``ament_index_cpp``); a share
directory without an index entry but with ``S/pkg/`` is used as a fallback (a
plain directory of definitions). Default share directories: every entry of
``AMENT_PREFIX_PATH`` + ``/share``, then ``sys.prefix/share`` (where the PyPI ROS
wheels put their definitions).
"""

from __future__ import annotations

from functools import lru_cache
import json
import os
from pathlib import Path
import re
import sys
from typing import Iterable, NamedTuple

from ..errors import BagError

SEPARATOR = "=" * 80

# rosbag2_cpp local_message_definition_source.cpp, same expressions (ECMAScript there: ASCII classes,
# ``^`` only at the start of the text).
_MSG_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+", re.ASCII)
_IDL_INCLUDE = re.compile(r'(?:^|\n)#include\s+(?:"|<)([a-zA-Z0-9_/]+)\.idl(?:"|>)', re.ASCII)
_PRIMITIVES = frozenset({"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
                         "int32", "uint32", "int64", "uint64", "string"})
_ROS_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_NO_NS = re.compile(rf"^({_ROS_NAME})/({_ROS_NAME})$")
_WITH_NS = re.compile(rf"^({_ROS_NAME})/({_ROS_NAME})/({_ROS_NAME})$")
_MAX_DEPTH = 50


class MessageDefinition(NamedTuple):
    """A type's complete definition as rosbag2 stores it: schema ``encoding`` and ``text``."""

    type_name: str
    encoding: str  # "ros2msg" or "ros2idl"
    text: str


def default_share_dirs() -> list[Path]:
    """``$AMENT_PREFIX_PATH/*/share`` in order, then ``sys.prefix/share`` (duplicates dropped)."""
    out: list[Path] = []
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            out.append(Path(prefix) / "share")
    out.append(Path(sys.prefix) / "share")
    seen: set[str] = set()
    unique = []
    for p in out:
        if str(p) not in seen:
            seen.add(str(p))
            unique.append(p)
    return unique


def _dirs(share_dirs: Iterable[str | os.PathLike[str]] | None) -> tuple[Path, ...]:
    return tuple(Path(d) for d in share_dirs) if share_dirs is not None else tuple(default_share_dirs())


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (pkg, "msg", Type); anything else -> BagError."""
    if not isinstance(type_name, str):
        raise BagError(f"message type must be a string like 'pkg/msg/Type', got {type_name!r}")
    m = _NO_NS.match(type_name)
    if m:
        return m.group(1), "msg", m.group(2)
    m = _WITH_NS.match(type_name)
    if m:
        return m.group(1), m.group(2), m.group(3)
    raise BagError(f"message type {type_name!r} is not a ROS type name like 'pkg/msg/Type'")


def normalize_type_name(type_name: str) -> str:
    pkg, ns, name = split_type_name(type_name)
    return f"{pkg}/{ns}/{name}"


def package_share_dir(pkg: str, share_dirs: tuple[Path, ...]) -> Path | None:
    """The package's share directory: ament index first, then a plain ``<share>/<pkg>/`` directory."""
    for share in share_dirs:
        if (share / "ament_index" / "resource_index" / "packages" / pkg).is_file():
            return share / pkg
    for share in share_dirs:
        if (share / pkg).is_dir():
            return share / pkg
    return None


class DefinitionNotFoundError(BagError):
    """A message type's definition (.msg/.idl) or type hash (.json) is not in the share dirs: a
    :class:`~oedipus_ros.errors.BagError` to callers; the writer catches it to record a channel
    without a type hash."""


class _NotFound(Exception):
    pass


def _searched(share_dirs: tuple[Path, ...]) -> str:
    return ", ".join(str(d) for d in share_dirs) or "(none)"


def _read_definition(type_name: str, ext: str, share_dirs: tuple[Path, ...]) -> tuple[str, str]:
    """(text, package) of ``type_name``'s ``.msg``/``.idl``; _NotFound if absent."""
    pkg, ns, name = split_type_name(type_name)
    share = package_share_dir(pkg, share_dirs)
    if share is None:
        raise _NotFound(f"package {pkg!r} not found")
    path = share / ns / f"{name}{ext}"
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise _NotFound(f"{path} does not exist") from None
    except OSError as exc:
        raise DefinitionNotFoundError(f"{path}: cannot read the definition of {type_name!r}: {exc}",
                                      path=path) from None
    return data.decode("utf-8", errors="surrogateescape"), pkg


def _dependencies(fmt: str, text: str, pkg: str) -> list[str]:
    deps: set[str] = set()
    if fmt == "MSG":
        for m in _MSG_FIELD_TYPE.finditer(text):
            t = m.group(1)
            if t in _PRIMITIVES:
                continue
            deps.add(t if "/" in t else f"{pkg}/{t}")
    else:
        deps.update(m.group(1) for m in _IDL_INCLUDE.finditer(text))
    return sorted(deps)  # std::set<std::string>: byte-wise order


def _full_text(root: str, fmt: str, share_dirs: tuple[Path, ...]) -> str:
    ext = ".msg" if fmt == "MSG" else ".idl"
    seen: set[str] = set()
    cache: dict[str, tuple[str, str]] = {}

    def load(t: str) -> tuple[str, str]:
        if t not in cache:
            cache[t] = _read_definition(t, ext, share_dirs)
        return cache[t]

    def append(t: str, depth: int) -> str:
        if depth <= 0:
            raise BagError(f"message type {root!r}: definitions nested too deeply (a cycle?)")
        text, pkg = load(t)
        out = [text]
        for dep in _dependencies(fmt, text, pkg):
            if dep not in seen:
                seen.add(dep)
                out.append("\n" + SEPARATOR + "\n" + f"{fmt}: {dep}\n")
                out.append(append(dep, depth - 1))
        return "".join(out)

    if fmt == "MSG":
        return append(root, _MAX_DEPTH)
    return SEPARATOR + "\n" + f"IDL: {root}\n" + append(root, _MAX_DEPTH)


@lru_cache(maxsize=256)
def _definition_cached(type_name: str, share_dirs: tuple[Path, ...]) -> MessageDefinition:
    split_type_name(type_name)
    try:
        return MessageDefinition(type_name, "ros2msg", _full_text(type_name, "MSG", share_dirs))
    except _NotFound as msg_err:
        try:
            return MessageDefinition(type_name, "ros2idl", _full_text(type_name, "IDL", share_dirs))
        except _NotFound:
            raise DefinitionNotFoundError(
                f"message type {type_name!r}: definition not found ({msg_err}); searched the share "
                f"directories {_searched(share_dirs)} (AMENT_PREFIX_PATH/*/share, then {sys.prefix}/share)"
            ) from None


def full_definition(type_name: str, *, share_dirs: Iterable[str | os.PathLike[str]] | None = None) -> MessageDefinition:
    """Schema encoding and complete text of ``type_name`` (``pkg/msg/Type``), exactly as rosbag2 writes them."""
    return _definition_cached(type_name, _dirs(share_dirs))


def message_definition(type_name: str, *, share_dirs: Iterable[str | os.PathLike[str]] | None = None) -> str:
    """The complete definition text of ``type_name`` (see the module doc); BagError if not found."""
    return full_definition(type_name, share_dirs=share_dirs).text


@lru_cache(maxsize=256)
def _hash_cached(type_name: str, share_dirs: tuple[Path, ...]) -> str:
    pkg, ns, name = split_type_name(type_name)
    full = f"{pkg}/{ns}/{name}"
    share = package_share_dir(pkg, share_dirs)
    if share is None:
        raise DefinitionNotFoundError(
            f"message type {full!r}: package {pkg!r} not found; searched {_searched(share_dirs)}")
    path = share / ns / f"{name}.json"
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DefinitionNotFoundError(f"message type {full!r}: no type hash file {path}", path=path) from None
    except (OSError, ValueError) as exc:
        raise DefinitionNotFoundError(f"{path}: cannot read the type hash of {full!r}: {exc}", path=path) from None
    try:
        for entry in doc["type_hashes"]:
            if entry.get("type_name") == full:
                h = entry["hash_string"]
                if isinstance(h, str) and h.startswith("RIHS01_"):
                    return h
    except (KeyError, TypeError, AttributeError):
        pass
    raise DefinitionNotFoundError(f"{path}: no RIHS01 hash for {full!r} in 'type_hashes'", path=path)


def type_hash(type_name: str, *, share_dirs: Iterable[str | os.PathLike[str]] | None = None) -> str:
    """The ``RIHS01_...`` type hash of ``type_name`` shipped in its ``.json``; BagError if absent."""
    return _hash_cached(type_name, _dirs(share_dirs))
