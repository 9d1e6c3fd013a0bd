"""Keyframe curves: the classical interpolations and those of the animators' tools.

Each constructor takes key ``times`` (K,) in seconds, strictly increasing, and ``values``
(K,) or (K, D), and returns a :class:`Curve`: ``c(t)`` evaluates at ``t`` of any shape,
``c.derivative(t, order)`` differentiates, ``c.overshoot()`` reports where the curve
leaves the range of the keys around it. Vector values are interpolated component by
component.
"""

from __future__ import annotations

from animkit.curves._validate import KEY_GAP, first_close_step
from animkit.curves.base import EXTRAPOLATIONS, Curve, Overshoot
from animkit.curves.fcurve import FCurve, Key, fcurve
from animkit.curves.lagrange import Lagrange, lagrange
from animkit.curves.piecewise import (
    SPLINE_BCS,
    PiecewiseCubic,
    StepCurve,
    cardinal,
    catmull_rom,
    cubic_spline,
    hermite,
    kochanek_bartels,
    linear,
    monotone,
    step,
)
from animkit.curves.quaternion import QuaternionCurve, slerp, squad

__all__ = [
    "EXTRAPOLATIONS",
    "KEY_GAP",
    "SPLINE_BCS",
    "Curve",
    "FCurve",
    "Key",
    "Lagrange",
    "Overshoot",
    "PiecewiseCubic",
    "QuaternionCurve",
    "StepCurve",
    "cardinal",
    "catmull_rom",
    "cubic_spline",
    "fcurve",
    "first_close_step",
    "hermite",
    "kochanek_bartels",
    "lagrange",
    "linear",
    "monotone",
    "slerp",
    "squad",
    "step",
]
