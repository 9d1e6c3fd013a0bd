"""The interactive viewer and IK editor: ``animkit view FILE`` in a browser (viser).

    from animkit.viewer import Editor, load_document, main
    main("walk.bvh", host="127.0.0.1", port=8080)      # serves until Ctrl+C

    ed = Editor(load_document("walk.bvh"))             # the same logic, no browser
    ed.set_frame(40); ed.pin("LeftToeBase_end")
    ed.select("LeftHandIndex1_end")
    ed.drag(target)                                    # one differential IK step
    ed.set_key(); ed.save()                            # FILE.bak keeps the original

- :mod:`~animkit.viewer.document`: reading a file (BVH, URDF) into a :class:`Document`.
- :mod:`~animkit.viewer.editor`: :class:`Editor`, the state and operations (timeline,
  effectors, pins, IK drags, keys, saving), testable without a browser.
- :mod:`~animkit.viewer.app`: the viser layer (:class:`ViewerApp`).
- :mod:`~animkit.viewer.server`: :func:`serve` and :func:`main`, a server that only the
  browser given its printed address (a per-launch token) can drive;
  ``python -m animkit.viewer FILE [--host H] [--port N]``.

viser is imported only when a viewer is served.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from animkit.viewer.document import Document, Figure, load_document
from animkit.viewer.editor import Editor, StepReport

if TYPE_CHECKING:
    from animkit.viewer.app import ViewerApp
    from animkit.viewer.server import main, serve

__all__ = [
    "Document",
    "Editor",
    "Figure",
    "StepReport",
    "ViewerApp",
    "load_document",
    "main",
    "serve",
]


def __getattr__(name: str) -> Any:
    if name == "ViewerApp":
        from animkit.viewer import app

        return app.ViewerApp
    if name in ("main", "serve"):
        from animkit.viewer import server

        return getattr(server, name)
    raise AttributeError(f"module 'animkit.viewer' has no attribute {name!r}")
