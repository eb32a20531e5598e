"""The sections of a scenario, one module each; :data:`SECTIONS` is found here, not listed by hand.

Adding a section is one file
----------------------------
Create ``oedipus_ros/scenario/sections/<name>.py`` holding one
``@dataclass(frozen=True, kw_only=True)`` subclass of
:class:`~oedipus_ros.scenario.keys.Section`::

    @dataclass(frozen=True, kw_only=True)
    class WinchConfig(Section):
        \"""``winch.*``: the deployment winch.

        brake_torque: N m, [0, 10], brake torque while turning; default 0.5.
        \"""

        SECTION: ClassVar[str] = "winch"     # first part of the dotted keys
        ORDER: ClassVar[int] = 155           # place in files and `oedipus-sim keys` (shipped: 10..150)
        brake_torque: float = key(0.5, "float", "brake torque while turning", unit="N m", lo=0.0, hi=10.0)

        def check(self) -> None: ...                          # optional: checks across its own keys
        def check_scenario(self, scenario) -> None: ...       # optional: checks against other sections

Nothing else changes: this package imports every module in it, the
:class:`~oedipus_ros.scenario.Scenario` aggregate gets a ``winch`` field,
the loader, ``--set``, sweeps, ``oedipus-sim keys`` and every node's
scenario see the new keys. A node that reads them lists the section in its
``SCENARIO_KEYS`` (:mod:`oedipus_ros.ros.params`), which makes them its ROS
parameters; a test fails until it does. Document every key in the
class docstring as ``name: ...`` (a test holds every key to it). Keys whose
default depends on ``payload.preset`` also need their per-preset values in
:mod:`oedipus_ros.scenario.presets`. Modules whose name starts with ``_``
are skipped. (The imports below only give the shipped sections' classes a
name in this package; a new section needs none.)
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

from ..keys import Section
from .booms import BoomsConfig
from .coning import ConingSection
from .damping import DampingConfig
from .field import FieldConfig
from .flight import FlightConfig
from .graph import GraphConfig
from .initial import InitialConfig
from .integrator import IntegratorOptionsConfig
from .magnetometer import MagnetometerSection
from .output import OutputConfig
from .payload import PayloadConfig
from .record import RecordSection
from .scenario_info import ScenarioInfo
from .spin import SpinConfig
from .tether import TetherConfig

__all__ = [
    "SECTIONS", "BoomsConfig", "ConingSection", "DampingConfig", "FieldConfig", "FlightConfig", "GraphConfig",
    "InitialConfig", "IntegratorOptionsConfig", "MagnetometerSection", "OutputConfig", "PayloadConfig",
    "RecordSection", "ScenarioInfo", "SpinConfig", "TetherConfig",
]


def _discover() -> dict[str, type[Section]]:
    """Every Section subclass defined in a module of this package, by ``ORDER``; names and orders unique."""
    found: list[type[Section]] = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        found += [
            obj for obj in vars(module).values()
            if inspect.isclass(obj) and issubclass(obj, Section) and obj is not Section
            and obj.__module__ == module.__name__
        ]
    found.sort(key=lambda cls: cls.ORDER)
    out: dict[str, type[Section]] = {}
    for cls in found:
        if cls.SECTION in out:
            raise ImportError(f"scenario section {cls.SECTION!r} is defined twice "
                              f"({out[cls.SECTION].__module__} and {cls.__module__})")
        same = [c for c in found if c.ORDER == cls.ORDER and c is not cls]
        if same:
            raise ImportError(f"scenario sections {cls.SECTION!r} and {same[0].SECTION!r} share ORDER = {cls.ORDER}")
        out[cls.SECTION] = cls
    return out


#: Section name -> dataclass, in file order.
SECTIONS: dict[str, type[Section]] = _discover()
