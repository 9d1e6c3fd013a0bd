"""Nodes, parenting and the per-frame evaluation of a scene graph.

A :class:`Node` has a local transform (``node_to_parent``, static (4, 4) or a function of
time), an optional parent (another node, or a :class:`JointParent` that gives a skeleton
joint's ``joint_to_world`` per frame) and a list of constraints. :meth:`SceneGraph.evaluate`
computes, for times ``t`` (T...,), every node's ``node_to_world`` (T..., 4, 4):
``parent_to_world @ node_to_parent``, then each constraint in order, nodes visited in
dependency order (parents and constraint targets first). Cycles are refused by name.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import CycleError, InputError, UnknownNameError
from animkit.scenegraph.constraints import Constraint, target_name

FloatArray: TypeAlias = NDArray[np.float64]
TransformSource: TypeAlias = "ArrayLike | Callable[[FloatArray], ArrayLike]"

__all__ = ["JointParent", "Node", "SceneGraph"]


def _transforms(source: object, t: FloatArray, where: str) -> FloatArray:
    """A static (4, 4) matrix, a (T..., 4, 4) array, or a function of ``t`` -> (T..., 4, 4)."""
    raw = source(t) if callable(source) else source
    m = np.asarray(raw, dtype=np.float64)
    try:
        out = np.broadcast_to(m, (*t.shape, 4, 4))
    except ValueError as exc:
        raise InputError(
            f"{where}: expected transforms of shape {(*t.shape, 4, 4)} (or (4, 4)), found {m.shape}"
        ) from exc
    if not np.all(np.isfinite(out)):
        raise InputError(f"{where}: expected finite transforms")
    return out


class JointParent:
    """A skeleton joint as a parent: ``joint_to_world`` is a function of time
    ``t (T...,) -> (T..., 4, 4)`` or an array (T..., 4, 4) given for the evaluated times
    (e.g. ``sk.fk(params)[:, j]``). ``name`` (``"walker/LeftHand"``) names it in messages."""

    def __init__(self, joint_to_world: object, name: str = "joint") -> None:
        if not callable(joint_to_world):
            m = np.asarray(joint_to_world, dtype=np.float64)
            if m.shape[-2:] != (4, 4):
                raise InputError(f"{name}: expected joint_to_world (..., 4, 4), found {m.shape}")
            joint_to_world = m
        self.joint_to_world = joint_to_world
        self.name = name

    def world(self, t: FloatArray) -> FloatArray:
        """``joint_to_world`` at ``t`` (T...,) -> (T..., 4, 4)."""
        return _transforms(self.joint_to_world, t, f"{self.name}.joint_to_world")


class Node:
    """One object of the scene graph.

    Args:
        name: unique within the graph.
        local: ``node_to_parent`` (the world transform without a parent): (4, 4), (T..., 4, 4)
            for the evaluated times, or a function of time ``t -> (T..., 4, 4)``.
        parent: None, a node, a node name, or a :class:`JointParent`.
        constraints: evaluated in order after parenting.
    """

    def __init__(
        self,
        name: str,
        local: object = None,
        parent: object = None,
        constraints: Sequence[Constraint] = (),
    ) -> None:
        if not isinstance(name, str) or not name:
            raise InputError(f"node name: expected a non-empty string, found {name!r}")
        self.name = name
        self.local = np.eye(4) if local is None else local
        self.parent: str | JointParent | None
        if parent is None or isinstance(parent, JointParent):
            self.parent = parent
        else:
            self.parent = target_name(parent, f"{name}.parent")
        for i, c in enumerate(constraints):
            if not isinstance(c, Constraint):
                raise InputError(f"{name}.constraints[{i}]: expected a Constraint, found {c!r}")
        self.constraints = tuple(constraints)

    def dependencies(self) -> tuple[str, ...]:
        """Names of the nodes evaluated before this one (parent, then constraint targets)."""
        deps = [self.parent] if isinstance(self.parent, str) else []
        for c in self.constraints:
            deps.extend(c.targets())
        return tuple(dict.fromkeys(deps))


def _order(nodes: dict[str, Node]) -> list[str]:
    """Nodes in dependency order; a cycle raises :class:`CycleError` naming it."""
    state: dict[str, int] = {}  # 1 visiting, 2 done
    order: list[str] = []
    for start in nodes:
        if start in state:
            continue
        stack: list[tuple[str, Iterable[str]]] = [(start, iter(nodes[start].dependencies()))]
        state[start] = 1
        while stack:
            name, deps = stack[-1]
            for dep in deps:
                if dep not in nodes:
                    known = ", ".join(nodes)
                    raise UnknownNameError(f"{name}: unknown node {dep!r}; known: {known}")
                if state.get(dep) == 1:
                    path = [n for n, _ in stack]
                    cycle = [*path[path.index(dep) :], dep]
                    raise CycleError(
                        f"scene graph: parent/constraint cycle {' -> '.join(cycle)}", cycle
                    )
                if dep not in state:
                    state[dep] = 1
                    stack.append((dep, iter(nodes[dep].dependencies())))
                    break
            else:
                stack.pop()
                state[name] = 2
                order.append(name)
    return order


class SceneGraph:
    """Nodes with parents and constraints, evaluated over batches of times.

    Attributes:
        nodes: the nodes by name, in the order given.
        order: node names in evaluation (dependency) order.
    """

    def __init__(self, nodes: Iterable[Node]) -> None:
        self.nodes: dict[str, Node] = {}
        for node in nodes:
            if not isinstance(node, Node):
                raise InputError(f"scene graph: expected Node objects, found {node!r}")
            if node.name in self.nodes:
                raise InputError(f"scene graph: node name {node.name!r} used twice")
            self.nodes[node.name] = node
        self.order = _order(self.nodes)

    def evaluate(self, t: ArrayLike) -> dict[str, FloatArray]:
        """``node_to_world`` (T..., 4, 4) of every node at times ``t`` (T..., seconds)."""
        times = np.asarray(t, dtype=np.float64)
        if not np.all(np.isfinite(times)):
            raise InputError("scene graph times: expected finite seconds")
        world: dict[str, FloatArray] = {}
        for name in self.order:
            node = self.nodes[name]
            local = _transforms(node.local, times, f"{name}.local")
            if node.parent is None:
                x = np.array(local)
            elif isinstance(node.parent, JointParent):
                x = node.parent.world(times) @ local
            else:
                x = world[node.parent] @ local
            for c in node.constraints:
                x = c.evaluate(x, times, world.__getitem__)
            world[name] = x
        return world
