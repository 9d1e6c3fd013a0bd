"""Built-in demos: scenes that the command line runs with no files needed.

``animkit demo [NAME]`` runs :func:`run_demo`; with no name it renders the lamp hop
(:data:`DEFAULT_DEMO`) to ``luxo.mp4`` in the current folder. Every demo is built from
library objects in code:

==========  ============================================================  ===============
name        what it shows                                                 writes
==========  ============================================================  ===============
luxo        a desk lamp hops: anticipation, squash and stretch, timing,   luxo.mp4
            IK keeping its base planted (:mod:`animkit.demos.luxo`)
bounce      a damped bouncing ball with squash and stretch                bounce.mp4
clock       a clock: three hands driven by one parameter                  clock.mp4
reach       an IK arm following a moving target                           reach.mp4
walk        a procedural walk cycle, feet planted by IK                   walk.mp4
multiplane  a pan across a three-layer landscape, each layer moving with  multiplane.mp4
            the parallax of its depth (:mod:`animkit.demos.multiplane`)
curves      every interpolation through one set of keys                   curves.png
ragdoll     a figure with anthropometric masses pushed off a ledge        ragdoll.mp4
            (:mod:`animkit.demos.ragdoll`, :func:`animkit.dynamics.simulate`)
jump        the Luxo jump found by spacetime optimization                 jump.mp4
            (:mod:`animkit.demos.jump`, :func:`animkit.spacetime.solve`)
==========  ============================================================  ===============

The video demos take ``-o`` as an ``.mp4`` or ``.gif`` file or a folder (PNG frames),
and keyword options ``size=(W, H)``, ``fps``, ``frames`` (render only the first ones),
``supersample`` and ``progress``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from animkit.errors import InputError, UnknownNameError

__all__ = ["DEFAULT_DEMO", "DEMOS", "run_demo"]

#: The demo that ``animkit demo`` runs when no name is given.
DEFAULT_DEMO = "luxo"


def _curves(out: Path, **options: Any) -> Path:
    from animkit.demos.curves import write_curves_demo

    if options:
        raise InputError(f"demo 'curves': takes no options, found {', '.join(sorted(options))}")
    return write_curves_demo(out)


def _video(name: str) -> Callable[..., Path]:
    """The writer of the video demo ``name``: ``animkit.demos.<name>.write_<name>``,
    imported when it runs (a demo's imports stay out of ``animkit demo --list``)."""

    def write(out: Path, **options: Any) -> Path:
        module = importlib.import_module(f"animkit.demos.{name}")
        written: Path = getattr(module, f"write_{name}")(out, **options)
        return written

    write.__name__ = f"_{name}"
    return write


#: The video demos, in the order listed: name -> one-line description (each writes
#: ``<name>.mp4`` with ``animkit.demos.<name>.write_<name>``).
_VIDEOS = {
    "luxo": "a desk lamp hops: anticipation, squash and stretch, timing, IK keeps its base down",
    "bounce": "the bouncing ball abs(sin(omega t + theta0)) exp(-k t), squashed on each impact",
    "clock": "a clock whose three hands are driven by one 'seconds' parameter",
    "reach": "an arm reaching for a moving target, solved by IK at every frame",
    "walk": "a procedural walk cycle on a built skeleton, feet planted by IK",
    "ragdoll": "a figure with anthropometric masses pushed off a ledge, simulated onto the ground",
    "jump": "the Luxo jump solved by spacetime optimization: the crouch comes from physics",
    "multiplane": (
        "the multiplane camera: a pan across a three-layer landscape with a figure in front"
    ),
}

#: name -> (default output file, function writing it, one-line description)
DEMOS: dict[str, tuple[str, Callable[..., Path], str]] = {
    **{name: (f"{name}.mp4", _video(name), about) for name, about in _VIDEOS.items()},
    "curves": (
        "curves.png",
        _curves,
        "every interpolation through one set of keys, drawn as a graph editor draws them",
    ),
}


def run_demo(name: str = DEFAULT_DEMO, out: str | Path | None = None, **options: Any) -> Path:
    """Run the demo ``name`` and return the path of what it wrote.

    Args:
        name: one of :data:`DEMOS` (default :data:`DEFAULT_DEMO`, the lamp hop).
        out: where to write; default the demo's own file name in the current folder.
        options: passed to the demo (video demos: ``size``, ``fps``, ``frames``,
            ``supersample``, ``progress``).

    Raises:
        UnknownNameError: an unknown demo (the message lists the known ones).
        InputError: a bad output path or option.
    """
    if name not in DEMOS:
        raise UnknownNameError(f"unknown demo {name!r}; known demos: {', '.join(sorted(DEMOS))}")
    default, fn, _ = DEMOS[name]
    return fn(Path(out) if out is not None else Path(default), **options)
