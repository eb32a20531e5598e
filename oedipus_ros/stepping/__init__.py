"""Integration: two compiled integrators (explicit DOP853, IMEX) and scipy's methods behind one stepper interface.

:mod:`.jit` (the calling convention of every compiled model, numba's cache check) ->
:mod:`.dop853` (the compiled DOP853 loop with events) -> :mod:`.imex` (the compiled IMEX loop, its event
location the same) and :mod:`.ivp` (scipy's methods) ->
:mod:`.stepper` (:class:`Stepper`, the :class:`Model` protocol). No physics here: the bodies
(:mod:`oedipus_ros.dynamics`, :mod:`oedipus_ros.coupled`) provide the models.
"""

from .stepper import COMPILED, IMEX, METHODS, Advance, Event, Model, Segment, Stepper, no_events

__all__ = ["COMPILED", "IMEX", "METHODS", "Advance", "Event", "Model", "Segment", "Stepper", "no_events"]
