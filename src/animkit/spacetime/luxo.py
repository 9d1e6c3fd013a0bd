"""The Luxo lamp of Witkin & Kass (1988), and its jumps.

The lamp is planar: a base (the root: x, z translation and pitch about y), a lower arm
hinged on it, an upper arm, and a head. It stands on the two ends of its base.
Lengths in metres, masses in kilograms.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.skeleton.joints import BVHChannels, Revolute
from animkit.spacetime.model import PlanarBody
from animkit.spacetime.problem import Problem

__all__ = ["LUXO_STAND", "hop_sequence", "luxo_bodies", "luxo_jump", "luxo_skeleton"]

BASE_HALF = 0.1  # half the base's length: heel at -0.1, toe at +0.1
BASE_HEIGHT = 0.04
ARM = 0.25
#: The standing pose: base flat, lower arm leaning forward, upper arm back, head down.
LUXO_STAND = np.array([0.0, 0.0, 0.0, 0.45, -1.1, 1.0])
HEEL_TOE = ((-BASE_HALF, 0.0, 0.0), (BASE_HALF, 0.0, 0.0))


def luxo_skeleton() -> Skeleton:
    """The lamp: base (tx, tz, pitch), lower, upper, head hinges about y; P = 6."""
    hinge = Revolute((0.0, 1.0, 0.0))
    lower = np.array([-np.inf, -np.inf, -np.inf, -1.4, -2.6, -1.2])
    upper = np.array([np.inf, np.inf, np.inf, 1.4, 0.2, 2.2])
    return Skeleton(
        ["base", "lower", "upper", "head"],
        [-1, 0, 1, 2],
        [(0.0, 0.0, 0.0), (0.0, 0.0, BASE_HEIGHT), (0.0, 0.0, ARM), (0.0, 0.0, ARM)],
        [BVHChannels(["Xposition", "Zposition", "Yrotation"]), hinge, hinge, hinge],
        lower=lower,
        upper=upper,
        rest=LUXO_STAND,
    )


def luxo_bodies(base_mass_scale: float = 1.0) -> dict[str, PlanarBody]:
    """Masses (kg), centres of mass and inertias (kg m^2) of the lamp's four parts."""
    if not base_mass_scale > 0:
        raise InputError(f"luxo base_mass_scale: expected > 0, found {base_mass_scale}")
    mb = 0.5 * base_mass_scale
    rod = 0.25
    return {
        "base": PlanarBody(mb, (0.0, 0.0, 0.02), mb * ((2 * BASE_HALF) ** 2 + 0.04**2) / 12),
        "lower": PlanarBody(rod, (0.0, 0.0, ARM / 2), rod * ARM**2 / 12),
        "upper": PlanarBody(rod, (0.0, 0.0, ARM / 2), rod * ARM**2 / 12),
        "head": PlanarBody(0.3, (0.06, 0.0, 0.0), 0.3 * 0.12**2 / 12),
    }


def _clearance(prob: Problem) -> None:
    prob.clearance(
        [
            ("base", (0.0, 0.0, 0.0)),
            ("upper", (0.0, 0.0, 0.0)),
            ("head", (0.0, 0.0, 0.0)),
            ("head", (0.12, 0.0, 0.0)),
            ("head", (0.12, 0.0, -0.06)),
        ]
    )


def hop_sequence(
    marks: list[float],
    heights: list[float] | None = None,
    duration: float | None = None,
    samples: int | None = None,
    base_mass_scale: float = 1.0,
    friction: float = 0.8,
    smoothness: float = 1e-3,
) -> Problem:
    """Hops from mark to mark (x of the base centre, metres), each stance and flight with
    free timing; ``heights`` of the ground under each mark (default 0). The objective is
    the effort plus ``smoothness`` times the mean squared acceleration (see
    :meth:`Problem.objective`)."""
    hops = len(marks) - 1
    if hops < 1:
        raise InputError("hop_sequence: expected at least two marks")
    heights = [0.0] * len(marks) if heights is None else list(heights)
    duration = 1.0 * hops if duration is None else duration
    samples = 50 * hops if samples is None else samples
    sk = luxo_skeleton()
    prob = Problem(
        sk,
        duration,
        samples,
        bodies=luxo_bodies(base_mass_scale),
        free_timing=True,
        min_phase=0.08 * duration / (2 * hops + 1),
    )
    hinges = ["lower.angle", "upper.angle", "head.angle"]
    stand = LUXO_STAND[3:]
    # phases: stance 0.35, flight 0.35, stance 0.3 of each hop's share
    unit = duration / hops
    cuts = [0.0]
    for i in range(hops):
        cuts += [i * unit + 0.35 * unit, i * unit + 0.7 * unit]
    cuts.append(duration)
    for i in range(hops + 1):
        prob.contact(
            "base",
            HEEL_TOE,
            during=(cuts[2 * i], cuts[2 * i + 1]),
            friction=friction,
            height=heights[i],
        )
        if i < hops:
            prob.free(during=(cuts[2 * i + 1], cuts[2 * i + 2]))
    prob.pose(0.0, stand, velocity=0.0, params=hinges)
    prob.position("base", 0.0, (marks[0], 0.0, heights[0]), axes="x")
    prob.pose(duration, stand, velocity=0.0, params=hinges)
    prob.position("base", duration, (marks[-1], 0.0, heights[-1]), axes="x")
    for i in range(1, hops):
        mid = 0.5 * (cuts[2 * i] + cuts[2 * i + 1])
        prob.position("base", mid, (marks[i], 0.0, heights[i]), axes="x")
    _clearance(prob)
    prob.objective(effort=1.0, smoothness=smoothness)
    return prob


def luxo_jump(
    distance: float = 0.6,
    height: float | None = None,
    base_mass_scale: float = 1.0,
    *,
    duration: float = 1.0,
    samples: int = 50,
    friction: float = 0.8,
    smoothness: float = 1e-3,
    face: float | None = None,
) -> Problem:
    """The Luxo jump: stand at x = 0, land at x = ``distance`` (metres) on ground raised by
    ``height`` (a step; None or 0 for flat ground), minimizing effort. Take-off and landing
    times are free (stance, flight, stance start at 0.35 / 0.35 / 0.3 of ``duration``).

    ``face``: x (metres) of the step's vertical face, which the lamp must clear: two discs
    of radius height / 3 stacked against it from the ground to the step's top (see
    :meth:`Problem.obstacle`) keep every clearance point out of the step's front. Solve
    the step without its face first and continue from that motion (``initial=``).

    Returns:
        the :class:`Problem` (add obstacles, change the objective, then solve it).
    """
    prob = hop_sequence(
        [0.0, float(distance)],
        [0.0, float(height or 0.0)],
        duration,
        samples,
        base_mass_scale,
        friction,
        smoothness,
    )
    h = float(height or 0.0)
    if face is not None:
        if not (h > 0 and 0.0 < face < distance - BASE_HALF):
            raise InputError(
                f"luxo_jump face: expected a step (height > 0) with its face between the "
                f"start and the landing heel (0 < face < {distance - BASE_HALF}), found "
                f"height {height}, face {face}"
            )
        r = h / 3
        for k in (1, 2):
            prob.obstacle((face + r, k * r), r)
    return prob


def base_positions(prob: Problem, params: NDArray[np.float64]) -> NDArray[np.float64]:
    """World (x, z) of the base centre for poses (..., P)."""
    return prob.model.point_set(["base"], [(0.0, 0.0)]).positions(params)[..., 0, :]
