"""numba, where it is installed: the one switch and decorator of vizloc's compiled loops.

A few loops (the per-beacon scorer, the particle filter's prediction, resampling and estimate) are
written twice: in numpy, the reference, and as plain loops compiled by numba, which skip numpy's
fixed cost per call (a few microseconds, most of a small particle set's step). The compiled forms
give the same numbers as the numpy ones (bit for bit, or where a sum's order differs to rounding, as
each module says) and their tests hold them to that.

numba is optional: without it, or with ``VIZLOC_NUMBA=0`` in the environment, :data:`AVAILABLE`
is False, :func:`jit` leaves a function as it is, and the callers run the numpy forms. Compiled
code is cached beside the source (numba's ``cache=True``, where that is writable; else in the
user's cache directory, or ``NUMBA_CACHE_DIR``), so a process compiles a loop once per install rather
than at every start. Where no cache location is writable (a read-only install run by a user without a
writable home), the loops are compiled in each process, with one warning that says how to cache them.
"""

from __future__ import annotations

import os
import warnings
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


#: Whether the warning that compiled code cannot be cached has been given (once per process).
_uncached_warned = False


def jit(function: _F) -> _F:
    """``function`` compiled by numba (``njit``, cached, no GIL held) when :data:`AVAILABLE`, else itself.

    Without a writable cache location, compiled without a cache (numba raises at decoration then).
    """
    if not AVAILABLE:
        return function
    try:
        compiled: _F = numba.njit(cache=True, nogil=True, error_model="numpy")(function)
    except RuntimeError as error:
        if "no locator available" not in str(error):
            raise
        _warn_uncached(function)
        compiled = numba.njit(cache=False, nogil=True, error_model="numpy")(function)
    return compiled


def _warn_uncached(function: Callable[..., Any]) -> None:
    global _uncached_warned  # noqa: PLW0603 - one warning per process, not one per loop
    if not _uncached_warned:
        _uncached_warned = True
        warnings.warn(
            f"vizloc: numba finds no writable cache directory for {function.__module__}; the compiled loops "
            "are compiled in every process (several seconds at start): set NUMBA_CACHE_DIR to a writable "
            "directory, or VIZLOC_NUMBA=0 for the numpy forms",
            RuntimeWarning,
            stacklevel=3,
        )
