"""rosbag2 bag metadata, version 9 (Jazzy): the MCAP ``rosbag2`` record and ``metadata.yaml``.

The same mapping rosbag2's ``YAML::convert<BagMetadata>::encode`` produces, in its key order,
emitted with PyYAML (block style): ``serialized_metadata`` (MCAP metadata record ``rosbag2``) is the bare
mapping; ``metadata.yaml`` (bag-directory layout, for ``ros2 bag play`` / ``rosbags``) wraps it in
``rosbag2_bagfile_information:``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
from typing import Any, Mapping

from ..errors import BagError
from .qos import dump_yaml, profile_dict, QosProfileInfo

VERSION = 9
STORAGE_IDENTIFIER = "mcap"
TOP_KEY = "rosbag2_bagfile_information"
_EMPTY_START = 2**63 - 1  # rosbag2: starting_time stays time_point::max() without messages


@dataclass
class TopicEntry:
    name: str
    type: str
    type_hash: str
    qos: list[QosProfileInfo] = field(default_factory=list)
    message_count: int = 0
    serialization_format: str = "cdr"


def bag_metadata(*, topics: list[TopicEntry], relative_file: str, ros_distro: str = "jazzy",
                 custom_data: Mapping[str, str] | None = None, starting_time_ns: int | None = None,
                 duration_ns: int = 0) -> dict[str, Any]:
    """The BagMetadata mapping, keys in rosbag2's order. ``starting_time_ns`` None = no messages."""
    count = sum(t.message_count for t in topics)
    start = _EMPTY_START if starting_time_ns is None else starting_time_ns
    duration = 0 if starting_time_ns is None else duration_ns
    topic_items = [{"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": t.serialization_format,
                                       "offered_qos_profiles": [profile_dict(q) for q in t.qos],
                                       "type_description_hash": t.type_hash},
                    "message_count": t.message_count} for t in topics]
    return {
        "version": VERSION,
        "storage_identifier": STORAGE_IDENTIFIER,
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": topic_items,
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [relative_file],
        "files": [{"path": relative_file, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": count}],
        "custom_data": {str(k): str(v) for k, v in custom_data.items()} if custom_data else None,
        "ros_distro": ros_distro,
    }


def serialized_metadata(**kwargs: Any) -> str:
    """The ``serialized_metadata`` value of the MCAP ``rosbag2`` record (no final newline, as yaml-cpp's Dump)."""
    return dump_yaml(bag_metadata(**kwargs)).rstrip("\n")


def metadata_yaml_text(**kwargs: Any) -> str:
    """The text of a bag directory's ``metadata.yaml``."""
    return dump_yaml({TOP_KEY: bag_metadata(**kwargs)})


def write_metadata_yaml(directory: str | os.PathLike[str], **kwargs: Any) -> Path:
    """Write ``<directory>/metadata.yaml`` atomically (temporary file + rename); BagError on failure."""
    path = Path(directory) / "metadata.yaml"
    tmp = path.with_name(".metadata.yaml.tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(metadata_yaml_text(**kwargs))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise BagError(f"{path}: cannot write the bag metadata: {exc.strerror or exc}", path=path) from None
    return path
