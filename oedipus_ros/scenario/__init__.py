"""Scenario configuration: one schema, validated on load, no ROS imports.

A scenario file is a ROS 2 parameter file (``/**: ros__parameters: ...``) in
``config/``; :func:`load_scenario` reads it (or a bare name, or a plain mapping)
into a frozen :class:`Scenario`, applying command-line overrides, and
:func:`build` turns that into the dynamics core's objects. Every problem is a
:class:`ScenarioError` whose message names the file, line, dotted key and the
allowed values. :func:`describe_keys` lists every key.

Modules, by role: :mod:`.keys` the key type system (:class:`KeySpec`, the
``key`` field, the :class:`Section` base), :mod:`.sections` one module per
section (adding a section is one new file there; see that package's
docstring), :mod:`.presets` the Table 1 payload defaults, :mod:`.catalogue`
the look-up and documentation of every dotted key, :mod:`.aggregate` the
:class:`Scenario` made of the sections, :mod:`.loader` files and overrides,
:mod:`.build` the dynamics core's objects.
"""

from .build import Simulation, build, build_magnetometer, build_options, build_payload, build_tether
from .errors import ScenarioError
from .loader import (
    CONFIG_ENV,
    IGNORED_ROS_KEYS,
    config_dirs,
    dumps,
    from_ros_parameters,
    scenario_from_ros_arguments,
    load_scenario,
    loads_scenario,
    parse_override,
    parse_set_args,
    read_scenario_file,
    ScenarioFile,
    resolve_scenario_path,
    scenario_names,
)
from .aggregate import Scenario
from .catalogue import KeyInfo, all_keys, describe_keys, format_keys, is_key, key_spec, preset_defaults
from .keys import KeySpec, Section
from .presets import PRESET_NAMES, PRESETS
from .sections import (
    SECTIONS,
    BoomsConfig,
    ConingSection,
    DampingConfig,
    FieldConfig,
    FlightConfig,
    GraphConfig,
    InitialConfig,
    IntegratorOptionsConfig,
    MagnetometerSection,
    OutputConfig,
    PayloadConfig,
    RecordSection,
    ScenarioInfo,
    SpinConfig,
    TetherConfig,
)

__all__ = [
    "CONFIG_ENV", "IGNORED_ROS_KEYS", "PRESETS", "PRESET_NAMES", "SECTIONS",
    "BoomsConfig", "DampingConfig", "FieldConfig", "FlightConfig", "GraphConfig", "MagnetometerSection", "ConingSection", "RecordSection", "InitialConfig", "IntegratorOptionsConfig",
    "KeyInfo", "KeySpec", "Section", "OutputConfig", "PayloadConfig", "Scenario", "ScenarioError", "ScenarioInfo",
    "Simulation", "SpinConfig", "TetherConfig",
    "all_keys", "build", "build_magnetometer", "build_options", "build_payload", "build_tether", "config_dirs", "describe_keys",
    "dumps", "format_keys", "from_ros_parameters", "scenario_from_ros_arguments", "is_key", "key_spec", "load_scenario", "loads_scenario", "parse_override", "parse_set_args", "read_scenario_file", "ScenarioFile",
    "preset_defaults", "resolve_scenario_path", "scenario_names",
]
