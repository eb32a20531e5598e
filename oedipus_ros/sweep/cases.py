"""The deterministic case list of a sweep, each case validated and given a stable id.

Order: a grid is the full factorial product in file order (the last key
varies fastest); random cases are drawn one case at a time from
``numpy.random.default_rng(seed)``, every key in file order, so case i is the
same whatever ``n`` is (raising ``n`` extends the list, and a rerun skips the
cases already done).

Case id: the first 16 hex digits of SHA-256 over the case's *resolved*
scenario (as canonical JSON: every key whose value differs from its default
for the payload preset, except the scenario.* name and description, so
adding a key to the schema later keeps the ids of old tables valid; a changed
default changes them, as it changes results) plus a salt
describing how it is evaluated (runner, report times, reference content).
Given one sweep file this is a hash of the case's overrides; it also changes
when the base scenario or the metrics change, so a rerun never keeps a row
computed under different inputs. Identical cases (random draws from a small
``choices`` list) share an id and run once.
"""

from __future__ import annotations

from dataclasses import dataclass
import itertools
import json
import re
from typing import Any

import numpy as np

from ..scenario import preset_defaults, read_scenario_file, Scenario, ScenarioError, ScenarioFile
from .spec import fingerprint, SweepSpec


@dataclass(frozen=True, eq=False)
class Case:
    """One case: its position in the list, id, the swept values (``params``) and its validated scenario."""

    index: int
    case_id: str
    params: dict[str, Any]
    scenario: Scenario

    def label(self) -> str:
        return ", ".join(f"{k}={_text(v)}" for k, v in self.params.items())


def _text(v: Any) -> str:
    return json.dumps(v) if isinstance(v, (list, tuple, str, bool)) else f"{v:g}" if isinstance(v, float) else str(v)


def _plain(v: Any) -> Any:
    return list(v) if isinstance(v, tuple) else v


def case_id(scenario: Scenario, salt: str = "") -> str:
    """Stable id of a case: hash of its resolved scenario (the keys that differ from their defaults for its
    payload preset, so a key added to the schema later does not change old ids) and the evaluation salt."""
    flat = scenario.to_flat()
    defaults = preset_defaults(flat["payload.preset"])
    diff = {k: v for k, v in flat.items() if not k.startswith("scenario.")  # name, free text: no effect on results
            and (k == "payload.preset" or v != _plain(defaults.get(k, object())))}
    blob = json.dumps({"scenario": diff, "salt": salt}, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return fingerprint(blob.encode())


def case_overrides(spec: SweepSpec) -> list[dict[str, Any]]:
    """The swept values of every case, in order (before validation and de-duplication)."""
    if spec.mode == "grid":
        keys = list(spec.grid)
        return [dict(zip(keys, combo)) for combo in itertools.product(*(spec.grid[k] for k in keys))]
    rng = np.random.default_rng(spec.seed)
    return [{k: d.draw(rng) for k, d in spec.random.items()} for _ in range(spec.n)]


def base_scenario(spec: SweepSpec, source: ScenarioFile | None = None) -> Scenario:
    """The base scenario with ``set:`` applied (validated); ``source``: the base file already read."""
    try:
        return (source or read_scenario_file(spec.scenario_source)).scenario(dict(spec.fixed))
    except ScenarioError as exc:
        if exc.key in spec.fixed:
            raise spec.error(exc.reason, f"set.{exc.key}") from None
        raise spec.error(str(exc), "scenario") from None


def build_cases(spec: SweepSpec, salt: str = "") -> list[Case]:
    """Every case's validated Scenario, built before anything runs; the first invalid case is a LocatedError.

    The error names the sweep-file key (``grid.<key>`` / ``random.<key>`` for
    a swept key, ``set.<key>`` for a fixed one, else the scenario key a
    cross-check failed on) and the case's values.
    """
    try:
        source = read_scenario_file(spec.scenario_source)
    except ScenarioError as exc:
        raise spec.error(str(exc), "scenario") from None
    base_scenario(spec, source)
    where = spec.mode
    cases: list[Case] = []
    seen: set[str] = set()
    for params in case_overrides(spec):
        try:
            scen = source.scenario({**spec.fixed, **params})
        except ScenarioError as exc:
            label = ", ".join(f"{k}={_text(v)}" for k, v in params.items())
            if exc.key in params:
                key = f"{where}.{exc.key}"
            elif exc.key in spec.fixed:
                key = f"set.{exc.key}"
            else:
                key = exc.key
            reason = re.sub(r" \(in override --set [^)]*\)", "", exc.reason)  # the loader's wording for --set
            raise spec.error(f"{reason} (in the case {label})", key) from None
        cid = case_id(scen, salt)
        if cid in seen:
            continue
        seen.add(cid)
        cases.append(Case(len(cases), cid, dict(params), scen))
    return cases
