"""The run manifest: what a bag needs to be reproduced (scenario, parameters, code version, seed, start).

Stored in the bag as the MCAP metadata record ``oedipus_ros.manifest`` (key ``manifest``: JSON
text); its JSON Schema is ``msgs_json/manifest.json``.
"""

from __future__ import annotations

from datetime import datetime, timedelta, timezone
import json
import math
from pathlib import Path
import subprocess
from typing import Any, Mapping
import zlib

from .. import __version__

MANIFEST_RECORD = "oedipus_ros.manifest"
MANIFEST_KEY = "manifest"
MANIFEST_CRC_KEY = "manifest_crc32"  # hex CRC-32 of the JSON text (metadata records have no CRC of their own)
FORMAT = "oedipus_ros.manifest"
FORMAT_VERSION = 1
_AUTO: Any = object()
_EPOCH = datetime(1970, 1, 1, tzinfo=timezone.utc)


def _package_dir() -> Path:
    return Path(__file__).resolve().parents[1]


def git_commit(path: str | Path | None = None, *, timeout: float = 5.0) -> tuple[str | None, bool | None]:
    """(HEAD commit, working tree has changes to tracked files) of the repository holding ``path``
    (default: this package's source); (None, None) when it is not in a git work tree or git is absent."""
    cwd = Path(path) if path is not None else _package_dir()
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True,
                              timeout=timeout, check=False)
        if head.returncode != 0:
            return None, None
        commit = head.stdout.strip()
        if len(commit) < 40 or any(c not in "0123456789abcdef" for c in commit):
            return None, None
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=cwd,
                                capture_output=True, text=True, timeout=timeout, check=False)
        dirty = bool(status.stdout.strip()) if status.returncode == 0 else None
        return commit, dirty
    except (OSError, subprocess.SubprocessError):
        return None, None


def _plain(value: Any) -> Any:
    """JSON-safe copy: tuples -> lists, numpy scalars -> Python, non-finite floats -> strings."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):  # numpy array / scalar
        return _plain(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def build_manifest(scenario: Any = None, *, name: str | None = None, scenario_file: str | Path | None = _AUTO,
                   parameters: Mapping[str, Any] | None = None, seed: int | None = _AUTO,
                   wall_clock_start: datetime | None = None, commit: str | None = _AUTO,
                   extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The manifest dict of a run.

    ``scenario``: an :class:`oedipus_ros.scenario.Scenario` (name, ``source`` file, ``to_flat()``
    parameters, ``magnetometer.seed``); the keywords override or replace it. ``commit``: default
    ``git rev-parse HEAD`` of this package's source tree (None outside a repository).
    ``wall_clock_start``: default now (UTC). ``extra``: more JSON-able entries under ``extra``.
    """
    if parameters is None:
        parameters = scenario.to_flat() if scenario is not None else {}
    params = _plain(dict(parameters))
    if name is None:
        name = getattr(scenario, "name", None) or str(params.get("scenario.name", "unnamed"))
    if scenario_file is _AUTO:
        scenario_file = getattr(scenario, "source", None)
    if seed is _AUTO:
        seed = params.get("magnetometer.seed")
        if scenario is not None and getattr(scenario, "magnetometer", None) is not None:
            seed = getattr(scenario.magnetometer, "seed", seed)
    if commit is _AUTO:
        commit, dirty = git_commit()
    else:
        dirty = None
    start = wall_clock_start or datetime.now(timezone.utc)
    if start.tzinfo is None:
        start = start.replace(tzinfo=timezone.utc)
    start = start.astimezone(timezone.utc)
    out: dict[str, Any] = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "scenario": {"name": str(name), "file": None if scenario_file is None else str(scenario_file)},
        "parameters": params,
        "package": {"name": "oedipus_ros", "version": __version__},
        "git": {"commit": commit, "dirty": dirty},
        "seed": None if seed is None else int(seed),
        "wall_clock_start": start.isoformat(timespec="microseconds").replace("+00:00", "Z"),
        "wall_clock_start_ns": (start - _EPOCH) // timedelta(microseconds=1) * 1000,
    }
    if extra:
        out["extra"] = _plain(dict(extra))
    return out


def manifest_record(manifest: Mapping[str, Any]) -> dict[str, str]:
    """The MCAP metadata map of the manifest record: ``manifest`` -> JSON, ``manifest_crc32`` -> its
    CRC-32 (hex; the reader checks it), plus flat string copies of a few entries."""
    manifest = _plain(manifest)
    text = json.dumps(manifest, sort_keys=False, allow_nan=False, ensure_ascii=False)
    rec = {MANIFEST_KEY: text, MANIFEST_CRC_KEY: f"{zlib.crc32(text.encode('utf-8')):08x}"}
    scen = manifest.get("scenario") if isinstance(manifest.get("scenario"), Mapping) else {}
    pkg = manifest.get("package") if isinstance(manifest.get("package"), Mapping) else {}
    git = manifest.get("git") if isinstance(manifest.get("git"), Mapping) else {}
    flat = {"scenario": scen.get("name"), "scenario_file": scen.get("file"), "package_version": pkg.get("version"),
            "git_commit": git.get("commit"), "seed": manifest.get("seed"),
            "wall_clock_start": manifest.get("wall_clock_start")}
    for k, v in flat.items():
        rec[k] = "" if v is None else str(v)
    return rec
