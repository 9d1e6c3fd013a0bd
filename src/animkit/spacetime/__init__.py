"""Spacetime Constraints (Witkin & Kass 1988): say where and when, get the whole motion.

A :class:`Problem` states what the animator wants (poses and positions at given times,
contact phases with friction, flight phases, an effort objective); :func:`solve`
transcribes it by direct collocation and solves the sparse nonlinear program by an
interior-point SQP; the :class:`Result` gives the motion, torques and contact forces at
the knots and, by the collocation polynomials, at any time. :func:`luxo_jump` builds the
classic problem on a planar Luxo lamp.
"""

from __future__ import annotations

from animkit.spacetime.luxo import hop_sequence, luxo_bodies, luxo_jump, luxo_skeleton
from animkit.spacetime.model import PlanarBody, PlanarModel, PointSet
from animkit.spacetime.problem import Contact, Obstacle, Problem
from animkit.spacetime.result import Result, Sample, initial_guess, solve
from animkit.spacetime.solver import SolverOptions, SolverResult, interior_point
from animkit.spacetime.transcription import Transcription

__all__ = [
    "Contact",
    "Obstacle",
    "PlanarBody",
    "PlanarModel",
    "PointSet",
    "Problem",
    "Result",
    "Sample",
    "SolverOptions",
    "SolverResult",
    "Transcription",
    "hop_sequence",
    "initial_guess",
    "interior_point",
    "luxo_bodies",
    "luxo_jump",
    "luxo_skeleton",
    "solve",
]
