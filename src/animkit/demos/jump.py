"""``animkit demo jump``: the Luxo jump found by spacetime optimization, not keyframed.

The lamp of :mod:`animkit.spacetime.luxo` jumps 0.6 m: start and landing marks, contact
phases and the least-effort objective are all that is given; the crouch before take-off,
the stretch in flight and the landing follow from the equations of motion. Drawn side on,
next to the keyframed hop of ``animkit demo luxo``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Unpack

import numpy as np

from animkit.demos._common import OutPath, VideoKeywords, render_to, video_options
from animkit.demos._forces import contact_forces, force_arrows
from animkit.render import Camera, Ground, Mesh, SkeletonPose, SkeletonStyle, box
from animkit.typing import FloatArray

__all__ = ["jump_frames", "jump_solution", "write_jump"]

# the figure drawn as points: heel, toe, base hinge, elbow, head hinge, head tip
_POINTS = [
    ("base", (-0.1, 0.0)),
    ("base", (0.1, 0.0)),
    ("lower", (0.0, 0.0)),
    ("upper", (0.0, 0.0)),
    ("head", (0.0, 0.0)),
    ("head", (0.14, -0.03)),
]
_PARENTS = np.array([-1, 0, 0, 2, 3, 4])


def jump_solution(samples: int = 40) -> tuple[Any, Any]:
    """The jump's problem and its solved result."""
    import animkit.spacetime as st

    prob = st.luxo_jump(0.6, samples=samples)
    return prob, st.solve(prob)


def jump_frames(
    fps: float, samples: int = 40, solution: tuple[Any, Any] | None = None
) -> tuple[FloatArray, FloatArray]:
    """Solve the jump (or take ``solution`` from :func:`jump_solution`); (F, 6, 3) drawn
    points (y up) and (F,) base pitch at ``fps``."""
    prob, res = solution if solution is not None else jump_solution(samples)
    t = np.arange(0.0, prob.duration + 1e-9, 1.0 / fps)
    p = res.sample(np.minimum(t, res.phase_times[-1])).p
    pts = prob.model.point_set([j for j, _ in _POINTS], [o for _, o in _POINTS]).positions(p)
    drawn = np.stack([pts[..., 0], pts[..., 1], np.zeros(pts.shape[:-1])], axis=-1)
    return drawn, p[:, 2]


def write_jump(
    out: OutPath = "jump.mp4",
    *,
    samples: int = 40,
    forces: bool = False,
    **options: Unpack[VideoKeywords],
) -> Path:
    """Solve and render the jump to ``out`` (.mp4, .gif, or a folder of PNGs).

    Args: ``samples``, the knots in time; ``forces``, draw the contact forces as arrows
    (:mod:`animkit.demos._forces`); ``options``, the
    :class:`~animkit.demos._common.VideoKeywords`.
    """
    opts = video_options(**options)
    solution = jump_solution(samples)
    drawn, pitch = jump_frames(opts.fps, samples, solution)
    n = min(opts.count(1.0), len(drawn))
    arrows: list[list[Mesh]] = [[] for _ in range(n)]
    if forces:
        t = np.minimum(np.arange(n) / opts.fps, solution[1].phase_times[-1])
        arrows = force_arrows(*contact_forces(*solution, t))
    style = SkeletonStyle(joint_radius=0.018)

    def frame(i: int) -> list[Mesh | SkeletonPose]:
        centre = 0.5 * (drawn[i, 0] + drawn[i, 1]) + (0.0, 0.02, 0.0)
        half = -0.5 * pitch[i]  # about +y of the lamp's world: -z here
        base = box((0.2, 0.04, 0.12), "#d8b15a").placed(
            position=centre, rotation=(math.cos(half), 0.0, 0.0, math.sin(half))
        )
        return [base, SkeletonPose(drawn[i], _PARENTS, style), *arrows[i]]

    camera = Camera((0.3, 0.45, 2.0), (0.3, 0.25, 0.0), fov=math.radians(42.0))
    ground = Ground(tile=0.2, colors=("#9aa19a", "#8a918a"), shadow=0.55)
    return render_to(out, (frame(i) for i in range(n)), camera, opts, n, ground=ground)
