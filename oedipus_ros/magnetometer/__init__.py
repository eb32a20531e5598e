"""Three-axis magnetometer emulation: field, mounting, sensor errors, sampling. No ROS.

:mod:`.config` (parameters, validated) -> :mod:`.model` (the measurement chain,
counter-based noise, REP 145 covariance) and :mod:`.timing` (sample grid); :mod:`.quaternion`
(the rotations, in numpy with scipy's bits).
"""

from .config import DEFAULT_FIELD_STRENGTH, MagnetometerConfig, noise_std_from_density
from .model import Magnetometer, quantise, standard_normals
from .timing import interpolate_attitude, sample_indices, sample_times

__all__ = [
    "DEFAULT_FIELD_STRENGTH", "Magnetometer", "MagnetometerConfig", "interpolate_attitude",
    "noise_std_from_density", "quantise", "sample_indices", "sample_times", "standard_normals"
]
