"""The ``record.*`` section of a scenario (see :class:`RecordSection`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class RecordSection(Section):
    """``record.*``: the MCAP recorder of the node graph.

    enabled: bool, default true (oedipus-mission records every run).
    path: output .mcap file (or directory with layout ``directory``); empty
        (default) = ``bags/<scenario>_<UTC time to the microsecond>Z-p<pid>.mcap``
        (directory layout: the same without ``.mcap``), unique per run.
    layout: ``file`` (default: one .mcap) | ``directory`` (rosbag2 bag
        directory: the .mcap plus metadata.yaml, for ``ros2 bag play``).
    topics: comma-separated topic names to record; empty (default) = every
        data topic of the graph and /clock. A topic named here is recorded even if internal.
    include_internal: bool, default false: also record the graph's coordination topics
        (:func:`oedipus_ros.graph_names.is_internal_topic`: /flight/phase, <ns>/sync/*). Left out by
        default: how many of them a recorder receives depends on discovery (a late reader of a
        latched topic gets only what its history still holds), and a string-terminated message's
        trailing CDR padding on the transport (in one process or across processes), so only
        without them is a bag the same, byte for byte, in every process layout.
    chunk_size_kib: KiB, [1, 65536], uncompressed size at which a chunk is
        compressed, written and flushed; a killed recorder loses at most the
        chunk being built; default 256.
    overwrite: bool, default false: replace an existing file at ``path``
        (``oedipus-mission --overwrite``); otherwise an existing file is an error.
    """

    SECTION: ClassVar[str] = "record"
    ORDER: ClassVar[int] = 150
    enabled: bool = key(True, "bool", "record the run to MCAP")
    path: str = key("", "str", "output file or directory (empty = bags/<scenario>_<UTC>.mcap)")
    layout: Literal["file", "directory"] = key("file", "enum", "bag layout", choices=("file", "directory"))
    topics: str = key("", "str", "comma-separated topics to record (empty = all)")
    include_internal: bool = key(False, "bool", "also record /flight/phase and <ns>/sync/* (coordination topics)")
    chunk_size_kib: int = key(256, "int", "chunk size before compression", unit="KiB", lo=1, hi=65536)
    overwrite: bool = key(False, "bool", "replace an existing bag at record.path")
