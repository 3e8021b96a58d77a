"""Errors raised by the vizloc contract.

Every error carries a one-line message that names the offending file, key or
message and the problem, so command-line tools can print ``str(error)`` and
exit without a traceback.
"""

from __future__ import annotations

__all__ = ["BagError", "ImageError", "MapError", "MessageError", "ParameterError", "VizlocError"]


class VizlocError(Exception):
    """Base class of every error vizloc raises on bad input."""


class MapError(VizlocError):
    """A map file is missing, does not parse, or fails validation."""


class ImageError(VizlocError):
    """An image has the wrong size, encoding or content."""


class MessageError(VizlocError):
    """An incoming message holds NaN/inf, a non-unit quaternion or another impossible value."""


class ParameterError(VizlocError):
    """A parameter is outside its allowed range."""


class BagError(VizlocError):
    """A bag is missing, truncated, corrupted or lacks the needed topics."""
