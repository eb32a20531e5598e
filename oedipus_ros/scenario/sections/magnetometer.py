"""The ``magnetometer.*`` section of a scenario (see :class:`MagnetometerSection`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ...errors import ScenarioError
from ..keys import key, Section


@dataclass(frozen=True, kw_only=True)
class MagnetometerSection(Section):
    """``magnetometer.*``: the emulated three-axis magnetometer (graph only).

    See :class:`oedipus_ros.magnetometer.MagnetometerConfig` for the
    measurement chain. The field direction is ``field.direction``; the sample
    rate is ``graph.magnetometer_rate_hz``.

    field_strength: T, (0, 1e-3], |B|; default 5.3e-5 (auroral zone).
    mount_rpy_deg: deg, each in [-180, 180], sensor orientation in the body
        frame as roll, pitch, yaw (sensor -> body); default [0, 0, 0].
    bias: T, each in [-1e-3, 1e-3], additive per sensor axis; default 0.
    scale_factor: each in [0.5, 2], gain per sensor axis; default 1.
    misalignment: each in [-0.1, 0.1], symmetric cross-axis coupling
        (xy, xz, yz); default 0.
    noise_std: T, each in [0, 1e-5], white noise per sample and axis;
        default 5e-9 (5 nT).
    saturation: T, [0, 1e-2], symmetric full scale; 0 = none; default
        6.5536e-5 (+/-65536 nT).
    lsb: T, [0, 1e-5], quantisation step (round half away from zero);
        0 = none; default 2e-9 (16 bits over +/-65536 nT).
    seed: int, [0, 2147483647], noise seed; default 0.
    """

    SECTION: ClassVar[str] = "magnetometer"
    ORDER: ClassVar[int] = 130
    field_strength: float = key(5.3e-5, "float", "field magnitude |B|", unit="T", lo=0.0, hi=1e-3, lo_open=True)
    mount_rpy_deg: tuple[float, float, float] = key(
        (0.0, 0.0, 0.0), "vec3", "sensor orientation in the body frame (roll, pitch, yaw)", unit="deg",
        lo=-180.0, hi=180.0,
    )
    bias: tuple[float, float, float] = key((0.0, 0.0, 0.0), "vec3", "bias per sensor axis", unit="T",
                                            lo=-1e-3, hi=1e-3)
    scale_factor: tuple[float, float, float] = key((1.0, 1.0, 1.0), "vec3", "gain per sensor axis", lo=0.5, hi=2.0)
    misalignment: tuple[float, float, float] = key(
        (0.0, 0.0, 0.0), "vec3", "symmetric cross-axis coupling (xy, xz, yz)", lo=-0.1, hi=0.1
    )
    noise_std: tuple[float, float, float] = key((5e-9, 5e-9, 5e-9), "vec3", "white noise 1-sigma per sample",
                                                 unit="T", lo=0.0, hi=1e-5)
    saturation: float = key(6.5536e-5, "float", "symmetric full scale (0 = none)", unit="T", lo=0.0, hi=1e-2)
    lsb: float = key(2e-9, "float", "quantisation step (0 = none)", unit="T", lo=0.0, hi=1e-5)
    seed: int = key(0, "int", "noise seed", lo=0, hi=2147483647)

    def check(self) -> None:
        if self.saturation and self.lsb > self.saturation:
            raise ScenarioError(f"{self.lsb:g} T exceeds magnetometer.saturation = {self.saturation:g} T",
                                key="magnetometer.lsb")
