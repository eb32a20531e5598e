"""Bags written before the bag layer moved onto ``mcap.writer.Writer`` read exactly as before.

``tests/bag/data/legacy_v1.mcap`` was written by the hand-assembled writer of commit d388642 and
``legacy_v1.json`` holds what that commit's reader read from it (whole, and cut at 60 % of its
length like a killed recording; the message list as a SHA-256 of every message's topic, type,
times and bytes); ``tests/bag/data/make_legacy_bag.py`` made both. This is a
regression test: the reference is the earlier code's own output, frozen. The second test writes
the same content with today's writer and checks that the reader gets the same topics, messages
and metadata (the byte layout may differ; what is read may not).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml

DATA = Path(__file__).resolve().parent / "data"
sys.path.insert(0, str(DATA))

from make_legacy_bag import expected_read, write  # noqa: E402

def _expected() -> dict:
    """What the legacy reader read (legacy_v1.json), parsed afresh for each test: a test may change
    its copy (the third one normalises the manifest and YAML texts in place) without touching the others'."""
    return json.loads((DATA / "legacy_v1.json").read_text())


def _plain(d: dict) -> dict:
    return json.loads(json.dumps(d))


def test_legacy_bag_reads_as_before() -> None:
    got = _plain(expected_read(DATA / "legacy_v1.mcap"))
    want = {k: v for k, v in _expected().items() if k not in ("cut", "cut_at")}
    assert got == want
    assert got["complete"] and got["messages"]["count"] == 804 and got["topics"]["/aft/coning_window"][2] == 0


def test_cut_legacy_bag_recovers_as_before(tmp_path) -> None:
    cut = tmp_path / "legacy_v1.mcap"
    expected = _expected()
    cut.write_bytes((DATA / "legacy_v1.mcap").read_bytes()[:expected["cut_at"]])
    got = _plain(expected_read(cut))
    assert got == expected["cut"]
    assert not got["complete"] and 0 < got["messages"]["count"] < 804


def test_todays_writer_reads_like_the_legacy_bag(tmp_path) -> None:
    path = tmp_path / "legacy_v1.mcap"
    write(path)
    got = _plain(expected_read(path))
    want = {k: v for k, v in _expected().items() if k not in ("cut", "cut_at")}
    # the package version in the manifest is the running one
    for d in (got, want):
        d["manifest"]["package"].pop("version")
        d["metadata"]["oedipus_ros.manifest"] = {k: v for k, v in d["metadata"]["oedipus_ros.manifest"].items()
                                                 if k not in ("manifest", "manifest_crc32", "package_version")}
        # YAML texts (QoS profiles, rosbag2 metadata): the same documents, the layout may differ
        d["metadata"]["rosbag2"] = yaml.safe_load(d["metadata"]["rosbag2"]["serialized_metadata"])
        for info in d["topics"].values():
            info[4] = yaml.safe_load(info[4])
    assert got == want
