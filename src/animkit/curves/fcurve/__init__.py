"""Blender-style F-curves: per-key interpolation, Bézier handles, easing, cycles.

:func:`fcurve` builds an :class:`FCurve` from :class:`Key` records and evaluates it the way
Blender 5.0 evaluates an F-curve (checked against it): the same handle recalculation as
when keys are inserted or ``fcurve.update()`` is called, the same segment interpolation,
and the same extrapolation and Cycles-modifier behaviour. Times are in the curve's own
unit (seconds in animkit); Blender's frames map onto them one to one.

Keys
    A key's ``interpolation`` governs the segment that starts at it: ``"constant"``,
    ``"linear"``, ``"bezier"`` or an easing kind (``"sine"`` ... ``"elastic"``, see
    :mod:`animkit.easing`) with ``easing`` ``"auto"``, ``"in"``, ``"out"`` or ``"in_out"``.
    ``"auto"`` means ``"out"`` for back, bounce and elastic and ``"in"`` for the others,
    as in Blender. ``back`` is the overshoot of back easing; ``amplitude`` (value units)
    and ``period`` (time units; 0 means 0.3 of the segment, 0.45 for ``in_out``) shape
    elastic easing. The defaults 1.70158, 0.8 and 4.1 are those of a new Blender key.

Handles
    Each key has a left and a right handle, a (time, value) point, of type ``"free"``,
    ``"aligned"``, ``"vector"``, ``"auto"`` or ``"auto_clamped"`` (Blender's default for
    new keys). Free and aligned handles need their points; auto and vector handles are
    computed (a point given for one only matters when both handles of the key are on the
    wrong side of it: Blender then swaps the two points before recomputing). As in
    Blender 5.0, a handle's time is kept more than 0.001 time units on its side of the
    key (Blender 4.x only kept it on its side); where both handles of a key are aligned
    the right one is turned to line up with the left one (Blender's rule for a key whose
    left handle is selected, as after inserting it), and an aligned handle keeps its
    length; auto-clamped handles are flat at local extremes and never overshoot the
    neighbouring key values; with ``extrapolation`` other than linear the auto handles of
    the first and last keys are flat; with cycles on both sides the end keys' auto
    handles see the keys of the neighbouring cycle.

Smoothing
    ``smoothing="cont_accel"`` (Blender's "Continuous Acceleration", the smoothing of a
    new F-curve: ``U.auto_smoothing_new`` defaults to it) makes the auto handles one
    third of the key interval long and, over every run of auto keys between fixed ones
    (other handle types, flat extremes of auto-clamped keys, flat end keys), solves for
    the handle heights that make the acceleration continuous, auto-clamped ones within
    their limits; vector handles next to such a run are solved with it.
    ``smoothing="none"`` is Blender's classic local rule (handles along the mean of the
    neighbouring slopes, 1 / 2.5614 of the key interval long).

Vector keys
    A key's ``value`` may have D components; each is interpolated as a separate Blender
    F-curve sharing the key times, interpolation and easing. Handles of a vector key are
    arrays of shape (D, 2): one (time, value) point per component (shape (2,) for scalar
    keys); a handle type may be one name for every component or a sequence of D names.

Extrapolation (before the first key and after the last)
    ``"constant"`` and ``"linear"`` are Blender's F-curve extrapolation; linear uses the
    slope of the end key's outer handle, or the line to the neighbouring key when the end
    key's interpolation is linear, and stays constant when it is constant. ``"cycle"``,
    ``"cycle_offset"`` and ``"mirror"`` are the Cycles modifier's repeat, repeat with
    offset and repeat mirrored. Blender has one extrapolation mode per curve: the handles
    are computed as for linear when either side is linear, and a curve of one key, which
    cycles cannot repeat, extrapolates linearly on its cyclic sides too then.

Precision
    ``precision="blender"`` (the default) computes as Blender does, in single precision:
    keys and handles are stored as float32, the handles are recalculated with Blender's
    operations in Blender's order (``calchandleNurb_intern``, the continuous-acceleration
    solve with its double-precision Thomas elimination), and values come from Blender's
    own evaluation: the Bézier time solved with its ``findzero``/``solve_cubic`` (its
    epsilons and branches) and ``berekeny``, the ``BLI_easing`` functions, the
    extrapolation slopes and the Cycles modifier's time mapping, all in float32. On
    random key sets of every kind this reproduces Blender 5.0's ``fcurve.evaluate`` to
    1.2e-7 (bit for bit nearly everywhere). ``precision="float64"`` evaluates the exact
    curve in double precision, which is off Blender's float32 numbers by Blender's own
    rounding (up to a few 1e-5, more far out in cycles of large values). Derivatives
    are computed in double precision in both modes (from the handles of the mode).

Blender quirks kept, so that values agree with Blender to single precision
    - a time within ``key_snap`` (default 1e-4, Blender's threshold in frames) of a key
      evaluates to the key's value (compared in single precision, as Blender does);
      derivatives ignore this snap. Pass ``key_snap=0`` for the exact curve.
    - Bézier handles longer than their segment are shortened (keeping their direction),
      so that the curve is a function of time.

Differences from Blender
    - Blender merges keys closer than 0.01 frames when an F-curve is updated; here key
      times need only increase strictly.
    - With ``precision="float64"``: Blender computes in single precision, this mode in
      double; and Blender returns the start value of a segment whose four Bézier points
      differ by less than 1.2e-7 in value, this mode evaluates the exact curve there
      (the difference is below 1.2e-7).
"""

from __future__ import annotations

from animkit.curves.fcurve._curve import FCurve, fcurve
from animkit.curves.fcurve._keys import (
    DEFAULT_SMOOTHING,
    EASING_MODES,
    HANDLE_TYPES,
    INTERPOLATIONS,
    KEY_SNAP,
    PRECISIONS,
    SMOOTHINGS,
    Key,
)

__all__ = [
    "DEFAULT_SMOOTHING",
    "EASING_MODES",
    "HANDLE_TYPES",
    "INTERPOLATIONS",
    "KEY_SNAP",
    "PRECISIONS",
    "SMOOTHINGS",
    "FCurve",
    "Key",
    "fcurve",
]
