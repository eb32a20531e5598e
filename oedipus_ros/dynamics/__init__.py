"""Flexible spinning-payload dynamics: plain numpy/scipy, no ROS.

Layers: :mod:`.beam_modes` (clamped-free shapes) -> :mod:`.boom` (boom data and
modal integrals) -> :mod:`.payload` (hub + booms, reference configurations) ->
:mod:`.assembly` (coefficient tensors of T and V) -> :mod:`.equations` (the
equations of motion, in matrix form) and :mod:`.kernel` (the one compiled
right-hand side, with its external inputs and effectors) -> :mod:`.integrate`
(whole-run and stepping APIs, through :mod:`oedipus_ros.stepping`) and
:mod:`.modal` (linearised frequencies and eigenvalues).
"""

from .assembly import assemble, Coefficients, ModalLabel, zeta_from_loss
from .beam_modes import clamped_free_eigenvalues, clamped_free_shapes
from .boom import Boom, boom_integrals, BoomIntegrals, PointMass
from .integrate import (build_model, initial_state, IntegratorOptions, PayloadModel, PayloadState, simulate,
                        Stepper, Trajectory)
from .payload import axial_boom, oedipus_aft, oedipus_forward, Payload, radial_pair, three_orthogonal_pairs

__all__ = [
    "Boom", "BoomIntegrals", "Coefficients", "IntegratorOptions", "ModalLabel", "Payload", "PayloadModel",
    "PayloadState", "PointMass", "Stepper", "Trajectory", "assemble", "axial_boom", "boom_integrals",
    "build_model", "clamped_free_eigenvalues", "clamped_free_shapes", "initial_state", "oedipus_aft",
    "oedipus_forward", "radial_pair", "simulate", "three_orthogonal_pairs", "zeta_from_loss"
]
