"""The bag layer: MCAP files written and read like rosbag2's MCAP storage, in plain Python (no rclpy).

- :class:`BagWriter` writes one run through ``mcap.writer.Writer`` (schemas ``ros2msg``, channels
  ``cdr`` with rosbag2's QoS and type-hash metadata, zstd chunks handed to the OS as they close,
  the run manifest at open, rosbag2's ``serialized_metadata`` and the summary at close; optional
  bag-directory layout with ``metadata.yaml`` v9); :func:`default_bag_path` names a run's bag.
- :class:`BagReader` reads it back (or any ``ros2`` MCAP), indexed when the summary is intact,
  else by a linear scan that recovers every complete, valid chunk, with warnings naming the file
  and byte offset.
- :func:`message_definition` / :func:`type_hash`: definition text and RIHS01 hash of a type, as
  rosbag2 finds them; :func:`build_manifest`: the run manifest (``msgs_json/manifest.json``).
"""

from .definitions import default_share_dirs, full_definition, message_definition, MessageDefinition, type_hash
from .manifest import build_manifest, git_commit, MANIFEST_KEY, MANIFEST_RECORD
from .metadata_yaml import metadata_yaml_text, serialized_metadata
from .names import default_bag_path
from .qos import qos_yaml, QosProfileInfo
from .reader import BagMessage, BagReader, TopicInfo
from .writer import BagWriter

__all__ = [
    "MANIFEST_KEY", "MANIFEST_RECORD", "BagMessage", "BagReader", "BagWriter",
    "MessageDefinition", "QosProfileInfo", "TopicInfo", "build_manifest", "default_bag_path",
    "default_share_dirs", "full_definition", "git_commit", "message_definition", "metadata_yaml_text",
    "qos_yaml", "serialized_metadata", "type_hash"
]
