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

from ..errors import ScenarioError
from .aggregate import Scenario
from .build import build, build_magnetometer, build_options, build_payload, build_tether, Simulation
from .catalogue import all_keys, describe_keys, format_keys, is_key, key_spec, KeyInfo, preset_defaults
from .keys import KeySpec, Section
from .loader import (config_dirs, CONFIG_ENV, dumps, from_ros_parameters, IGNORED_ROS_KEYS, load_scenario,
                     loads_scenario, node_name_matches, node_parameter_entries, ParamArg, ParamsFileArg,
                     parse_override, parse_set_args, read_scenario_file, resolve_scenario_path,
                     scenario_from_ros_arguments, scenario_names, ScenarioFile)
from .presets import PRESET_NAMES, PRESETS
from .sections import (BoomsConfig, ConingSection, DampingConfig, FieldConfig, FlightConfig, GraphConfig,
                       InitialConfig, IntegratorOptionsConfig, MagnetometerSection, OutputConfig,
                       PayloadConfig, RecordSection, ScenarioInfo, SECTIONS, SpinConfig, TetherConfig)

__all__ = [
    "CONFIG_ENV", "IGNORED_ROS_KEYS", "PRESETS", "PRESET_NAMES", "SECTIONS",
    "BoomsConfig", "DampingConfig", "FieldConfig", "FlightConfig", "GraphConfig", "MagnetometerSection", "ConingSection", "RecordSection", "InitialConfig", "IntegratorOptionsConfig",
    "KeyInfo", "KeySpec", "Section", "OutputConfig", "PayloadConfig", "Scenario", "ScenarioError", "ScenarioInfo",
    "Simulation", "SpinConfig", "TetherConfig",
    "all_keys", "build", "build_magnetometer", "build_options", "build_payload", "build_tether", "config_dirs", "describe_keys",
    "dumps", "format_keys", "from_ros_parameters", "node_name_matches", "node_parameter_entries", "ParamArg",
    "ParamsFileArg", "scenario_from_ros_arguments", "is_key", "key_spec", "load_scenario", "loads_scenario", "parse_override", "parse_set_args", "read_scenario_file", "ScenarioFile",
    "preset_defaults", "resolve_scenario_path", "scenario_names",
]
