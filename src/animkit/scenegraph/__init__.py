"""The scene graph: parenting and constraints, evaluated per frame over batches of times.

Nodes carry ``node_to_parent`` transforms and parents (a node or a skeleton joint);
constraints (child-of, copy, aim / look-at, limits, follow-path, pole) rewrite a node's
``node_to_world`` in dependency order, each blended by its ``influence``. Transforms are
rigid (..., 4, 4); times are seconds of any shape.
"""

from __future__ import annotations

from animkit.scenegraph import constraints
from animkit.scenegraph.constraints import *  # noqa: F403  (the constraint classes)
from animkit.scenegraph.constraints import two_bone_ik
from animkit.scenegraph.graph import JointParent, Node, SceneGraph
from animkit.scenegraph.path import ArcLength

__all__ = ["ArcLength", "JointParent", "Node", "SceneGraph", "two_bone_ik"]
__all__ += constraints.__all__
