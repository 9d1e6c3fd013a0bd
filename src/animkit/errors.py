"""The error classes of animkit.

Every error animkit raises on purpose is an :class:`AnimkitError`. Errors caused by bad
input (a key out of order, a malformed file, an unknown joint name) are also
:class:`ValueError`, so code that already catches ``ValueError`` keeps working.
Messages name the place (a key index, ``file:line``, a field path), what was expected
and what was found.
"""

from __future__ import annotations

__all__ = [
    "AnimkitError",
    "CurveError",
    "FileFormatError",
    "InputError",
    "UnknownNameError",
]


class AnimkitError(Exception):
    """Root of every error that animkit raises on purpose."""


class InputError(AnimkitError, ValueError):
    """Bad input: the message says where, what was expected and what was found."""


class CurveError(InputError):
    """Keys, times, tangents or options of a curve that cannot make a curve."""


class FileFormatError(InputError):
    """A file that cannot be read: the message starts with ``path:line:``."""


class UnknownNameError(InputError):
    """A name (joint, channel, kind) that is not known; the message lists the known ones."""
