"""tf_node: where tf2_msgs is missing (every package registry: it is not built here) the node
refuses with one line and exit 2, naming the package and the bag route; the transforms it would
publish are those of the bag's /tf_static, written once (oedipus_ros.viz.tf).

The live path (a ROS 2 installation with tf2_msgs) is checked by hand: docs/PROTOCOL.md, "tf".
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

from oedipus_ros.scenario import load_scenario
from oedipus_ros.viz.tf import scenario_static_transforms, static_transforms

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.skipif(importlib.util.find_spec("tf2_msgs") is not None, reason="tf2_msgs is installed here")
def test_without_tf2_msgs_the_node_refuses_with_one_line():
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    res = subprocess.run([sys.executable, "-m", "oedipus_ros.nodes.tf_node", "--ros-args", "-r", "__ns:=/aft",
                          "--params-file", str(REPO / "config" / "aft_tether.yaml")],
                         env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr[-2000:]
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "tf2_msgs" in lines[0] and "--tf" in lines[0], res.stderr[-2000:]


def test_live_static_frames_are_the_bags():
    """The node's static frames equal those the bag route derives from the run manifest."""
    sc = load_scenario("aft_tether")
    live = scenario_static_transforms(sc, "aft")
    assert live == static_transforms(sc.to_flat(), "aft")
    assert live[0][:2] == ("aft/body", "aft/magnetometer")
    assert {c for _, c, _, _ in live[1:]} and all(c.startswith("aft/") and c.endswith("_root") for _, c, _, _ in live[1:])
