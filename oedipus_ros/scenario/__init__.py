"""Scenario configuration: one schema, validated on load, no ROS imports.

A scenario file is a ROS 2 parameter file (``/**: ros__parameters: ...``) in
``config/``; :func:`load_scenario` reads it (or a bare name, or a plain mapping)
into a frozen :class:`Scenario`, applying command-line overrides, and
:func:`build` turns that into the dynamics core's objects. Every problem is a
:class:`ScenarioError` whose message names the file, line, dotted key and the
allowed values. :func:`describe_keys` lists every key.
"""

from .build import Simulation, build, build_magnetometer, build_options, build_payload, build_tether
from .errors import ScenarioError
from .loader import (
    CONFIG_ENV,
    IGNORED_ROS_KEYS,
    config_dirs,
    dumps,
    from_ros_parameters,
    load_scenario,
    loads_scenario,
    parse_override,
    parse_set_args,
    resolve_scenario_path,
    scenario_names,
)
from .schema import (
    PRESET_NAMES,
    PRESETS,
    SECTIONS,
    BoomsConfig,
    DampingConfig,
    FieldConfig,
    FlightConfig,
    GraphConfig,
    MagnetometerSection,
    ConingSection,
    RecordSection,
    InitialConfig,
    IntegratorOptionsConfig,
    KeyInfo,
    KeySpec,
    OutputConfig,
    PayloadConfig,
    Scenario,
    ScenarioInfo,
    SpinConfig,
    TetherConfig,
    all_keys,
    describe_keys,
    format_keys,
    key_spec,
    preset_defaults,
)

__all__ = [
    "CONFIG_ENV", "IGNORED_ROS_KEYS", "PRESETS", "PRESET_NAMES", "SECTIONS",
    "BoomsConfig", "DampingConfig", "FieldConfig", "FlightConfig", "GraphConfig", "MagnetometerSection", "ConingSection", "RecordSection", "InitialConfig", "IntegratorOptionsConfig",
    "KeyInfo", "KeySpec", "OutputConfig", "PayloadConfig", "Scenario", "ScenarioError", "ScenarioInfo",
    "Simulation", "SpinConfig", "TetherConfig",
    "all_keys", "build", "build_magnetometer", "build_options", "build_payload", "build_tether", "config_dirs", "describe_keys",
    "dumps", "format_keys", "from_ros_parameters", "key_spec", "load_scenario", "loads_scenario", "parse_override", "parse_set_args",
    "preset_defaults", "resolve_scenario_path", "scenario_names",
]
