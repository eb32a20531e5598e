"""Coning measures and estimators, no ROS.

:mod:`.measures`: the true deviation, coning half-angle and momentum offset
from attitude and H. :mod:`.estimators`: the same quantities from the
magnetometer alone (per-sample deviation, windowed cone fit).
"""

from .measures import angle_between, coning_half_angle, deviation, momentum_offset, spin_axis_inertial

__all__ = [
    "angle_between", "coning_half_angle", "deviation", "momentum_offset", "spin_axis_inertial", "ConeFit",
    "ConeFitSeries", "ConeFitStream", "DeviationEnvelope", "SpinPrior", "TrueConingSeries", "WindowConfig",
    "deviation_envelope", "field_deviation", "fit_cone", "windowed_cone_fit", "windowed_truth"
]

_ESTIMATORS = {
    "ConeFit", "ConeFitSeries", "ConeFitStream", "DeviationEnvelope", "SpinPrior", "TrueConingSeries",
    "WindowConfig", "deviation_envelope", "field_deviation", "fit_cone", "windowed_cone_fit", "windowed_truth",
}


def __getattr__(name: str):  # noqa: ANN202 - PEP 562: the estimators (scipy.optimize) load on first use
    if name in _ESTIMATORS:
        from . import estimators  # start-up: scipy.optimize loads on first use (see __getattr__)

        return getattr(estimators, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
