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
    "CycleError",
    "FileFormatError",
    "InputError",
    "UnknownNameError",
]


class AnimkitError(Exception):
    """Root of every error that animkit raises on purpose."""


class InputError(AnimkitError, ValueError):
    """Bad input: the message says where, what was expected and what was found."""


class CurveError(InputError):
    """Keys, times, tangents or options of a curve that cannot make a curve.

    Besides the message, the error says where as fields, so that a caller that built the
    curve from a file can name the place in its own terms (``objects[2].keys[3].time``):

    Attributes:
        field: the argument or key field at fault, dotted for a key's field: ``"times"``,
            ``"values"``, ``"tangents"``, ``"keys.time"``, ``"keys.value"``,
            ``"extrapolation"`` ...; None when the message names no field.
        index: the key index (the first of the keys at fault), or None.
        component: the component of a vector value, or None.
        expected: what was expected, in words (the message's wording), or None.
        found: the offending value (a number, a name, a shape), or None.
    """

    def __init__(
        self,
        message: str,
        *,
        field: str | None = None,
        index: int | None = None,
        component: int | None = None,
        expected: str | None = None,
        found: object = None,
    ) -> None:
        super().__init__(message)
        self.field = field
        self.index = index
        self.component = component
        self.expected = expected
        self.found = found

    def __reduce__(self) -> tuple[object, ...]:
        fields = {
            "field": self.field,
            "index": self.index,
            "component": self.component,
            "expected": self.expected,
            "found": self.found,
        }
        return (_rebuild_curve_error, (str(self), fields))


def _rebuild_curve_error(message: str, fields: dict[str, object]) -> CurveError:
    return CurveError(message, **fields)  # type: ignore[arg-type]


class CycleError(InputError):
    """A cycle of parents or constraint targets; ``cycle`` lists its names, first = last."""

    def __init__(self, message: str, cycle: list[str] | None = None) -> None:
        super().__init__(message)
        self.cycle = list(cycle or [])

    def __reduce__(self) -> tuple[object, ...]:
        return (CycleError, (str(self), self.cycle))


class FileFormatError(InputError):
    """A file that cannot be read: the message starts with ``path:line:``."""


class UnknownNameError(InputError):
    """A name (joint, channel, kind) that is not known; the message lists the known ones."""
