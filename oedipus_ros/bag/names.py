"""Default bag names: unique per run even when runs start in the same second in one directory."""

from __future__ import annotations

import os
from datetime import datetime, timezone
from pathlib import Path


def default_bag_path(scenario_name: str, layout: str, *, now: datetime | None = None, pid: int | None = None,
                     root: str | os.PathLike[str] = "bags") -> Path:
    """``<root>/<scenario>_<UTC yyyymmddThhmmss>_<microseconds>Z-p<pid>.mcap`` (``layout="file"``) or
    the same name without ``.mcap`` (``layout="directory"``, a rosbag2 bag directory). No dot in the
    stem: the plot and summary written beside the bag replace its suffix.

    Microsecond UTC time plus the process id: two runs in one directory get different names unless
    one process starts two in the same microsecond; the writer's exclusive create (no overwrite)
    still refuses a clash rather than mixing two runs. ``now`` (default: the current time) and
    ``pid`` (default: this process) are for tests.
    """
    t = (now or datetime.now(timezone.utc)).astimezone(timezone.utc)
    stem = f"{scenario_name}_{t.strftime('%Y%m%dT%H%M%S_%f')}Z-p{os.getpid() if pid is None else pid}"
    return Path(root) / (stem if layout == "directory" else stem + ".mcap")
