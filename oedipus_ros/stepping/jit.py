"""numba for the compiled kernels: the decorator, the one calling convention, the cache check.

Every compiled model writes its right-hand side and its event functions with one signature
(:data:`RHS`, :data:`EVENTS`), so that the compiled integrators (:mod:`.dop853`, :mod:`.imex`, compiled for
that signature) take them as first-class function values and are compiled, and cached, once for
all models; each model function is compiled (or loaded from the cache) for the signature when it is
first passed, so importing compiles nothing::

    rhs(t, y, p, work, dy)      dy/dt at (t, y) into dy
    events(t, y, p, work, g)    the event functions at (t, y) into g

t: time, s. y: state. p: every parameter of the model, its discrete mode included. work: the
model's scratch, where the right-hand side also leaves what its events need (so the events after
an accepted step read the values of the step's last evaluation, at its end). All arrays are
float64, 1-D, contiguous.

``OEDIPUS_NO_NUMBA=1`` (environment) replaces :func:`njit` by the identity: everything then runs
as plain Python (slowly), for debugging and for platforms without a working LLVM.

numba keys a function's on-disk cache on its own source file. A compiled function that calls
compiled functions of other modules is therefore stale when one of those changes:
:func:`purge_stale_cache` is the one place that handles it.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import os
from pathlib import Path

import numpy as np
from numba import types

NUMBA_ENABLED = not os.environ.get("OEDIPUS_NO_NUMBA")

if NUMBA_ENABLED:
    from numba import njit
else:  # pragma: no cover - exercised with OEDIPUS_NO_NUMBA=1

    def njit(*args, **kwargs):  # type: ignore[no-redef]  # noqa: ANN002, ANN003, ANN201
        """The identity decorator (with or without arguments)."""
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


_vector = types.float64[::1]
#: The signature of every compiled right-hand side and of every event function.
RHS = types.void(types.float64, _vector, _vector, _vector, _vector)
EVENTS = RHS
#: The type of such a function as an argument of another compiled function.
RHS_TYPE = types.FunctionType(RHS)


class FirstClass(types.WrapperAddressProtocol):
    """A compiled function of the calling convention as a first-class function value (numba's wrapper
    address protocol), its address and numba type computed once."""

    def __init__(self, dispatcher) -> None:  # noqa: ANN001
        if RHS.args not in dispatcher.overloads:
            dispatcher.compile(RHS.args)
        wap = types.CompileResultWAP(dispatcher.overloads[RHS.args])
        self.address, self.sig = wap.__wrapper_address__(), wap.signature()
        self.numba_type = types.FunctionType(self.sig)

    def __wrapper_address__(self) -> int:
        return self.address

    def signature(self):  # noqa: ANN201
        return self.sig


@functools.cache
def first_class(f):  # noqa: ANN001, ANN201 - a compiled function of the calling convention
    """``f`` as the value the compiled loop takes (:class:`FirstClass`; compiled, or loaded from the
    cache, now if need be). Passing the dispatcher itself makes numba look its compile result up, and
    build its type, again on every call of the loop: ~0.1 ms per call for the two functions, which
    the payload node pays at every 0.5-s lock-step (+4 % of the graph's CPU). Without numba: ``f``."""
    return FirstClass(f) if NUMBA_ENABLED else f


if NUMBA_ENABLED:
    from numba.extending import typeof_impl

    @typeof_impl.register(FirstClass)
    def _typeof_first_class(val: FirstClass, c) -> object:  # noqa: ANN001
        return val.numba_type


def int_bits(values) -> np.ndarray:  # noqa: ANN001 - a sequence of ints
    """Integers stored in a float64 array as the bit patterns of int64, for a parameter vector: the
    compiled code reads them back through ``p.view(np.int64)`` without a float-to-int conversion per
    use. Only copies of the vector (concatenation, slicing) keep them: no arithmetic on it."""
    return np.asarray(values, dtype=np.int64).view(np.float64)


def purge_stale_cache(module_file: str, dependencies: tuple[str, ...]) -> None:
    """Drop the numba cache of ``module_file`` when it or a module it calls into has changed.

    ``dependencies``: the modules whose compiled functions it calls, by name (``"oedipus_ros.coupled.line"``)
    or by source path. The cache files of the module (``<stem>.*.nbi`` / ``.nbc``, in the
    ``__pycache__`` beside it and under ``NUMBA_CACHE_DIR``) are deleted unless a stamp file there holds
    the hash of the module's source and of every dependency's; the stamp is then rewritten. numba
    recompiles (and re-caches) on the next call. A read-only install is left alone (numba then
    compiles in memory or uses its own user cache).
    """
    here = Path(module_file)
    digest = hashlib.sha256(here.read_bytes())
    for dep in dependencies:
        path = dep if dep.endswith(".py") else importlib.util.find_spec(dep).origin
        digest.update(Path(path).read_bytes())
    tag = digest.hexdigest()[:16]
    dirs = [here.parent / "__pycache__"]
    if os.environ.get("NUMBA_CACHE_DIR"):
        dirs.append(Path(os.environ["NUMBA_CACHE_DIR"]))
    for d in dirs:
        stamp = d / f"{here.stem}.deps"
        try:
            if d.is_dir() and (not stamp.exists() or stamp.read_text() != tag):
                for f in d.rglob(f"{here.stem}.*.nb[ic]"):
                    f.unlink(missing_ok=True)
                stamp.write_text(tag)
        except OSError:
            pass
