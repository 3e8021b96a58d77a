"""numba, where it is installed: the one switch and decorator of vizloc's compiled loops.

A few loops (the per-beacon scorer, the particle filter's prediction, resampling and estimate) are
written twice: in numpy, the reference, and as plain loops compiled by numba, which skip numpy's
fixed cost per call (a few microseconds, most of a small particle set's step). The compiled forms
give the same numbers as the numpy ones (bit for bit, or where a sum's order differs to rounding, as
each module says) and their tests hold them to that.

numba is optional: without it, or with ``VIZLOC_NUMBA=0`` in the environment, :data:`AVAILABLE`
is False, :func:`jit` leaves a function as it is, and the callers run the numpy forms. Compiled
code is cached beside the source (numba's ``cache=True``, where that is writable), so a process
compiles a loop once per install rather than at every start.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["AVAILABLE", "jit"]

numba: Any = None
if os.environ.get("VIZLOC_NUMBA", "1") != "0":  # switched off: not even imported (0.3-0.6 s here)
    try:  # pragma: no cover - which branch runs depends on the install
        import numba
    except ImportError:  # pragma: no cover
        numba = None

#: True when numba is importable and not switched off by ``VIZLOC_NUMBA=0``.
AVAILABLE: bool = numba is not None

_F = TypeVar("_F", bound=Callable[..., Any])


def jit(function: _F) -> _F:
    """``function`` compiled by numba (``njit``, cached, no GIL held) when :data:`AVAILABLE`, else itself."""
    if not AVAILABLE:
        return function
    compiled: _F = numba.njit(cache=True, nogil=True, error_model="numpy")(function)
    return compiled
