"""Building a scene's graph: ``parent:`` and ``constraints:`` of objects, the camera and
skeletons, as :mod:`animkit.scenegraph` nodes (see :mod:`.evaluate` for the evaluation).

Node names: ``objects/<name>``, ``camera``, ``skeletons/<name>`` (a skeleton's root,
rigid: its placement without the scale) and ``skeletons/<name>/<joint>`` (a joint used as
a parent or a target). A reference in the file is an object's name or ``skeleton/joint``.
Unknown names, bad constraint settings and cycles are problems located at the field that
says them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from animkit import scenegraph as G
from animkit.channels import Channel, Clip
from animkit.channels.adapters import InFrame
from animkit.curves import Curve
from animkit.errors import CycleError, InputError
from animkit.io.scenefile.channels import ChannelSection
from animkit.io.scenefile.context import VECTOR3, Context, Section
from animkit.io.scenefile.evaluate import (
    EvaluatedChannel,
    GraphEntry,
    MovingFrame,
    SceneEvaluation,
    SkeletonPlacement,
)
from animkit.io.scenefile.messages import DataPath, known_list, suggest, unknown_name
from animkit.io.scenefile.schema_graph import ConstraintEntry
from animkit.io.scenefile.settings import SceneObject, SceneSkeleton
from animkit.typing import FloatArray

__all__ = ["GraphSection", "rebind_ik_targets"]


def rebind_ik_targets(
    clip: Clip,
    evaluation: SceneEvaluation,
    targets: Sequence[tuple[str, str, Any, str | None, FloatArray, bool]],
) -> Clip:
    """``clip`` with the IK targets (skeleton, clip path, world channel, the object's
    property path or None, the figure's frame from the world, rotation or not) following
    a named object's evaluated (parented, constrained, layered) value, and seen from the
    skeleton's moving frame where the skeleton has a ``parent``."""
    over: dict[str, Channel] = {}
    graph = evaluation.graph
    for skeleton, cp, world, ref, frame, rotation in targets:
        source: Channel = world
        followed = False
        if ref is not None and ref in clip.bindings:
            followed = isinstance(clip[ref], EvaluatedChannel)
            source = clip[ref] if followed else world
        node = f"skeletons/{skeleton}"
        if graph is not None and node in graph.nodes and graph.nodes[node].parent is not None:
            over[cp] = MovingFrame(source, evaluation, skeleton, rotation)
        elif followed:
            moved = not np.allclose(frame, np.eye(4), rtol=0.0, atol=1e-15)
            over[cp] = InFrame(source, frame, rotation=rotation) if moved else source
    if not over:
        return clip
    return Clip({**{p: ch for p, (_, ch) in clip.bindings.items()}, **over})


class GraphSection(Section):
    """Collects parents and constraints; :meth:`nodes` makes the graph's nodes."""

    def __init__(self, ctx: Context, channels: ChannelSection) -> None:
        super().__init__(ctx)
        self.channels = channels
        # node name -> (parent ref, constraint entries, field path of the owner)
        self.owners: dict[str, tuple[str | None, list[ConstraintEntry], DataPath]] = {}

    def collect(self, node: str, spec: Any, path: DataPath) -> None:
        """Note an owner's ``parent`` and ``constraints`` (``spec`` has both fields or
        only ``parent``)."""
        parent = getattr(spec, "parent", None)
        constraints = list(getattr(spec, "constraints", []) or [])
        self.owners[node] = (parent, constraints, path)

    # --------------------------------------------------------------- references
    def resolve(
        self,
        ref: str,
        path: DataPath,
        objects: Mapping[str, SceneObject],
        skeletons: Mapping[str, SceneSkeleton],
        joints: dict[str, tuple[str, int]],
    ) -> str | None:
        """The node name of a reference (an object, or skeleton/joint), or None (problem
        added); joints used are noted in ``joints``."""
        if "/" not in ref:
            if ref in objects:
                return f"objects/{ref}"
            hint = " (a skeleton joint is skeleton/joint)" if ref in skeletons else ""
            self.add(path, unknown_name("object", ref, list(objects), hint))
            return None
        skel, joint = ref.split("/", 1)
        if skel not in skeletons:
            self.add(path, unknown_name("skeleton", skel, list(skeletons)))
            return None
        names = list(skeletons[skel].skeleton.joint_names)
        if joint not in names:
            self.add(
                path,
                f"unknown joint {joint!r} of skeleton {skel!r}{suggest(joint, names)}; known: "
                f"{known_list(names)}",
            )
            return None
        node = f"skeletons/{skel}/{joint}"
        joints[node] = (skel, names.index(joint))
        return node

    def influence(self, value: Any, path: DataPath) -> object | None:
        out = self.channels.param(value, path)
        if isinstance(out, float) and not 0.0 <= out <= 1.0:
            self.add(path, f"expected an influence in [0, 1], found {out:g}")
            return None
        return out

    def constraint(
        self, entry: ConstraintEntry, path: DataPath, refs: Any
    ) -> tuple[G.Constraint, str] | None:
        """One constraint of the file as a library object and its line for ``info``."""
        problem = entry.not_one()
        if problem is not None:  # a mapping of no kind or several: never an IndexError
            self.add(path, problem)
            return None
        kind, spec = entry.given()[0]
        p = (*path, kind)
        before = self.count()
        influence = self.influence(spec.influence, (*p, "influence"))
        target = None
        if hasattr(spec, "target"):
            target = refs(spec.target, (*p, "target"))
        if self.count() > before:
            return None
        try:
            c = self._make(kind, spec, p, target, influence, refs)
        except InputError as exc:
            self.add(p, str(exc))
            return None
        if c is None:
            return None
        return c, f"{kind} -> {target}" if target is not None else kind

    def _make(
        self, kind: str, spec: Any, p: DataPath, target: str | None, influence: Any, refs: Any
    ) -> G.Constraint | None:
        if kind == "child_of":
            return G.ChildOf(target, influence=influence)
        if kind == "copy_location":
            return G.CopyLocation(target, spec.axes, influence=influence)
        if kind == "copy_rotation":
            return G.CopyRotation(target, influence=influence)
        if kind == "copy_transforms":
            return G.CopyTransforms(target, influence=influence)
        if kind == "aim":
            return G.Aim(target, spec.axis, spec.up, spec.world_up, influence=influence)
        if kind == "look_at":
            return G.LookAt(target, spec.world_up, influence=influence)
        if kind == "limit_location":
            return G.LimitLocation(spec.min, spec.max, influence=influence)
        if kind == "limit_rotation":

            def angles(v: Sequence[float | None] | None) -> list[float | None] | None:
                if v is None or not spec.degrees:
                    return None if v is None else list(v)
                return [None if a is None else math.radians(a) for a in v]

            return G.LimitRotation(
                angles(spec.min), angles(spec.max), spec.order, influence=influence
            )
        assert kind == "follow_path"
        curve = self.path_curve(spec.path, (*p, "path"))
        fraction = None
        if spec.fraction is not None:
            fraction = self.channels.param(spec.fraction, (*p, "fraction"))
            if fraction is None:
                return None
        if curve is None:
            return None
        return G.FollowPath(
            curve,
            start=spec.start,
            duration=spec.duration,
            fraction=fraction,
            follow=spec.follow,
            axis=spec.axis,
            up=spec.up,
            world_up=spec.world_up,
            banking=float(spec.banking),
            influence=influence,
        )

    def path_curve(self, value: Any, path: DataPath) -> Curve | None:
        """A follow_path's path: a keyed 3-vector channel, or an object's keyed position."""
        if isinstance(value, str):
            curve = self.ctx.curves.get(f"objects/{value}/position")
            if isinstance(curve, Curve) and not curve.is_scalar and curve.dim == 3:
                return curve
            self.add(path, f"expected an object whose position is keyed, found {value!r}")
            return None
        c = self.channels.channel(value, path, VECTOR3, None)
        if c is None:
            return None
        if not isinstance(c, Curve) or c.is_scalar or c.dim != 3:
            self.add(path, "expected keys of [x, y, z] (a keyed path)")
            return None
        if c.times.shape[0] < 2:
            self.add(path, "expected a path of 2 keys or more")
            return None
        return c

    # -------------------------------------------------------------------- build
    def evaluation(
        self,
        layers: Sequence[Any],
        objects: Mapping[str, SceneObject],
        skeletons: Mapping[str, SceneSkeleton],
        camera_up: Any,
    ) -> tuple[SceneEvaluation, tuple[GraphEntry, ...]] | None:
        """The scene's evaluation (graph nodes included; the base clip attached later), or
        None when a problem was found."""
        start = self.count()
        joints: dict[str, tuple[str, int]] = {}

        def refs_at(ref: str, where: DataPath) -> str | None:
            return self.resolve(ref, where, objects, skeletons, joints)

        made: dict[str, tuple[str | None, list[G.Constraint], list[str]]] = {}
        for node, (parent, entries, path) in self.owners.items():
            parent_node = None
            if parent is not None:
                parent_node = refs_at(parent, (*path, "parent"))
            cons: list[G.Constraint] = []
            lines: list[str] = []
            for k, item in enumerate(entries):
                out = self.constraint(item, (*path, "constraints", k), refs_at)
                if out is not None:
                    cons.append(out[0])
                    lines.append(out[1])
            made[node] = (parent_node, cons, lines)
        if self.count() > start:
            return None
        active = [n for n, (par, cons, _) in made.items() if par is not None or cons]
        if not active:
            return SceneEvaluation(layers), ()
        evaluation = SceneEvaluation(layers, camera_up=camera_up)
        placements = {}
        for name, entry in skeletons.items():
            lin = entry.to_world[:3, :3]
            scale = float(np.cbrt(abs(np.linalg.det(lin))))
            used = {node: j for node, (skel, j) in joints.items() if skel == name}
            placements[name] = SkeletonPlacement(entry.skeleton, f"skeletons/{name}", scale, used)
        evaluation.skeletons = placements
        nodes = []
        for name in objects:
            node = f"objects/{name}"
            par, cons, _ = made.get(node, (None, [], []))
            nodes.append(G.Node(node, evaluation.object_local(name), par, cons))
        if "camera" in made:
            par, cons, _ = made["camera"]
            nodes.append(G.Node("camera", evaluation.camera_local(), par, cons))
        for name, placement in placements.items():
            node = f"skeletons/{name}"
            rigid = np.array(skeletons[name].to_world)
            rigid[:3, :3] /= placement.scale
            par, _, _ = made.get(node, (None, [], []))
            nodes.append(G.Node(node, rigid, par))
            for jnode, j in placement.joints.items():
                nodes.append(G.Node(jnode, evaluation.joint_local(name, j), node))
        try:
            graph = G.SceneGraph(nodes)
        except CycleError as exc:
            first = next((n for n in exc.cycle if n in self.owners), None)
            owner = self.owners.get(first) if first is not None else None
            where: DataPath = ()
            if owner is not None:
                where = (
                    (*owner[2], "parent") if owner[0] is not None else (*owner[2], "constraints")
                )
            self.add(where, f"{exc} (a parent or constraint target depends on its owner)")
            return None
        evaluation.graph = graph
        evaluation.evaluated = tuple(n for n in active if not n.startswith("skeletons/"))
        listed = tuple(
            GraphEntry(n, made[n][0], tuple(made[n][2])) for n in self.owners if n in active
        )
        return evaluation, listed
