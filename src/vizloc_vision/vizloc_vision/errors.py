"""Errors raised by the camera front end on bad input (one-line messages, as the contract's).

Each is a :class:`~vizloc_msgs_py.errors.VizlocError`, so the tools print ``str(error)`` and go on.
"""

from __future__ import annotations

from vizloc_msgs_py.errors import ImageError, MessageError, VizlocError

__all__ = ["CameraInfoError", "ColourFileError", "ImageError", "MessageError"]


class CameraInfoError(MessageError):
    """A camera_info that cannot be used: zero focal length, unsupported distortion, another size."""


class ColourFileError(VizlocError):
    """A colour file is missing, does not parse, or does not fit the map's palette."""
