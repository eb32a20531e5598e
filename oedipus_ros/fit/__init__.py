"""Calibration: fit scenario parameters to a reference coning or deviation history (no rclpy).

    from oedipus_ros.fit import calibrate, load_reference
    res = calibrate("aft_tether", load_reference("flight.csv"), ["tether.tension", "booms.loss_per_cycle"])
    print(res.estimates, res.sigmas, res.residual_rms_deg)

:mod:`.reference` loads references (CSV now; bags through a loader hook) and
defines the residual; :mod:`.calibrate` runs :func:`scipy.optimize.least_squares`
and derives 1-sigma uncertainties from the Jacobian. The command is
``oedipus-fit`` (:mod:`oedipus_ros.cli.fit`).
"""

from .calibrate import calibrate, fit_bounds, FitResult
from .reference import (load_reference, load_reference_csv, LOADERS, model_history, QUANTITIES, Reference,
                        register_loader, residual)

__all__ = [
    "LOADERS", "QUANTITIES", "FitResult", "Reference", "calibrate", "fit_bounds", "load_reference",
    "load_reference_csv", "model_history", "register_loader", "residual"
]
