"""The Table 1 payloads of Tyc & Han: the keys whose default depends on ``payload.preset``.

Those keys are declared with ``preset=True`` in their section; the dataclass
defaults are the aft payload's, and :meth:`Scenario.from_flat
<oedipus_ros.scenario.Scenario.from_flat>` substitutes the chosen preset's
before applying what the file sets. A new preset-dependent key needs its
value for every preset here.
"""

from __future__ import annotations

from typing import Any


PRESET_NAMES = ("aft", "forward")

#: Table 1 of Tyc & Han, per preset (the keys whose default depends on the preset).
#: Must agree with :func:`oedipus_ros.dynamics.payload.oedipus_aft` / ``oedipus_forward``
#: (tests hold them to it).
PRESETS: dict[str, dict[str, Any]] = {
    "aft": {
        "payload.inertia": (36.59, 39.24, 5.88),
        "payload.mass": 131.0,
        "booms.length": 2.57,
        "booms.root_offset": 0.18,
        "booms.density": 0.134,
        "booms.EI": 57.4,
        "booms.tip_mass": 0.054,
        "booms.loss_per_cycle": 0.10,
        "initial.coning_deg": 3.5,
    },
    "forward": {
        "payload.inertia": (24.27, 24.39, 1.84),
        "payload.mass": 84.0,
        "booms.length": 0.88,
        "booms.root_offset": 0.146,
        "booms.density": 0.367,
        "booms.EI": 3750.0,
        "booms.tip_mass": 0.015,
        "booms.loss_per_cycle": 0.0,
        "initial.coning_deg": 7.0,
    },
}
