"""rosbag2 bag metadata, version 9 (Jazzy): the MCAP ``rosbag2`` record and ``metadata.yaml``.

The same mapping rosbag2's ``YAML::convert<BagMetadata>::encode`` produces, in its key order and
yaml-cpp's block layout: ``serialized_metadata`` (MCAP metadata record ``rosbag2``) is the bare
mapping; ``metadata.yaml`` (bag-directory layout, for ``ros2 bag play`` / ``rosbags``) wraps it in
``rosbag2_bagfile_information:``.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from .errors import BagWriteError
from .qos import QosProfileInfo, qos_yaml_lines

VERSION = 9
STORAGE_IDENTIFIER = "mcap"
TOP_KEY = "rosbag2_bagfile_information"
_EMPTY_START = 2**63 - 1  # rosbag2: starting_time stays time_point::max() without messages
_PLAIN = re.compile(r"^[A-Za-z0-9_/][A-Za-z0-9_/.\-]*$")
_RESERVED = re.compile(r"^(?:true|false|yes|no|on|off|null|~|y|n|[-+]?(?:\.?[0-9].*|\.inf|\.nan))$", re.IGNORECASE)


def yaml_str(s: str) -> str:
    """A YAML scalar for the string ``s``: plain when unambiguous, else double-quoted."""
    if s and _PLAIN.match(s) and not _RESERVED.match(s):
        return s
    return json.dumps(s, ensure_ascii=False)  # a JSON string is a valid YAML double-quoted scalar


@dataclass
class TopicEntry:
    name: str
    type: str
    type_hash: str
    qos: list[QosProfileInfo] = field(default_factory=list)
    message_count: int = 0
    serialization_format: str = "cdr"


def _time_block(key: str, sub: str, value: int) -> list[str]:
    return [f"{key}:", f"  {sub}: {value}"]


def _indent(lines: list[str], n: int) -> list[str]:
    pad = " " * n
    return [pad + line for line in lines]


def _seq(key: str, items: list[list[str]]) -> list[str]:
    """``key:`` followed by a block sequence of mappings (each given as its lines), yaml-cpp style."""
    if not items:
        return [f"{key}: []"]
    out = [f"{key}:"]
    for lines in items:
        out.append("  - " + lines[0])
        out.extend("    " + line for line in lines[1:])
    return out


def bag_metadata_lines(*, topics: list[TopicEntry], relative_file: str, ros_distro: str = "jazzy",
                       custom_data: Mapping[str, str] | None = None, starting_time_ns: int | None = None,
                       duration_ns: int = 0) -> list[str]:
    """The BagMetadata mapping as YAML lines. ``starting_time_ns`` None = no messages."""
    count = sum(t.message_count for t in topics)
    start = _EMPTY_START if starting_time_ns is None else starting_time_ns
    duration = 0 if starting_time_ns is None else duration_ns
    topic_items = []
    for t in topics:
        meta = [f"name: {yaml_str(t.name)}", f"type: {yaml_str(t.type)}",
                f"serialization_format: {yaml_str(t.serialization_format)}"]
        qos = qos_yaml_lines(t.qos)
        if qos == ["[]"]:
            meta.append("offered_qos_profiles: []")
        else:
            meta.append("offered_qos_profiles:")
            meta.extend(_indent(qos, 2))
        meta.append(f"type_description_hash: {yaml_str(t.type_hash)}")
        topic_items.append(["topic_metadata:", *_indent(meta, 2), f"message_count: {t.message_count}"])
    file_item = [f"path: {yaml_str(relative_file)}", *_time_block("starting_time", "nanoseconds_since_epoch", start),
                 *_time_block("duration", "nanoseconds", duration), f"message_count: {count}"]
    lines = [
        f"version: {VERSION}",
        f"storage_identifier: {STORAGE_IDENTIFIER}",
        *_time_block("duration", "nanoseconds", duration),
        *_time_block("starting_time", "nanoseconds_since_epoch", start),
        f"message_count: {count}",
        *_seq("topics_with_message_count", topic_items),
        'compression_format: ""',
        'compression_mode: ""',
        *_seq("relative_file_paths", [[yaml_str(relative_file)]]),
        *_seq("files", [file_item]),
    ]
    if custom_data:
        lines.append("custom_data:")
        lines.extend(f"  {yaml_str(str(k))}: {yaml_str(str(v))}" for k, v in custom_data.items())
    else:
        lines.append("custom_data: ~")
    lines.append(f"ros_distro: {yaml_str(ros_distro)}")
    return lines


def serialized_metadata(**kwargs: Any) -> str:
    """The ``serialized_metadata`` value of the MCAP ``rosbag2`` record (yaml-cpp Dump: no final newline)."""
    return "\n".join(bag_metadata_lines(**kwargs))


def metadata_yaml_text(**kwargs: Any) -> str:
    """The text of a bag directory's ``metadata.yaml``."""
    return "\n".join([f"{TOP_KEY}:", *_indent(bag_metadata_lines(**kwargs), 2)]) + "\n"


def write_metadata_yaml(directory: str | os.PathLike[str], **kwargs: Any) -> Path:
    """Write ``<directory>/metadata.yaml`` atomically (temporary file + rename); BagWriteError on failure."""
    path = Path(directory) / "metadata.yaml"
    tmp = path.with_name(".metadata.yaml.tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(metadata_yaml_text(**kwargs))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise BagWriteError(f"{path}: cannot write the bag metadata: {exc.strerror or exc}", path=path) from None
    return path
