"""The dynamics model of a skeleton: its kinematic tables plus node links and bodies.

Built once per (tables, bodies) and kept inside the :class:`~.bodies.Bodies` object, so a
figure's dynamics reuse it; nothing here re-checks what the skeleton and bodies checked.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.dynamics.bodies import Bodies
from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.skeleton.tables import EXP
from animkit.typing import FloatArray, IntArray

STANDARD_GRAVITY = 9.81  # m/s²
BALL = 20
"""Node kinds BALL, BALL + 1, BALL + 2: the three nodes of an exp-map ball (see
:mod:`animkit.dynamics._kernels_ball`); the others are the tables' primitive kinds."""

_METRES_PER_UNIT = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "inch": 0.0254, "ft": 0.3048}
_AXES = {"x": 0, "y": 1, "z": 2}
# A figure without a unit is taken to be in metres when its size (root to farthest joint)
# lies in this range; outside it (a BVH file in centimetres or inches) gravity needs a unit.
_METRE_SIZES = (0.05, 5.0)


class Model(NamedTuple):
    """Arrays the kernels read (see :mod:`animkit.dynamics._kernels`)."""

    parents: IntArray
    offsets: FloatArray
    prim_start: IntArray
    kinds: IntArray
    axes: FloatArray
    params: IntArray
    scales: FloatArray
    biases: FloatArray
    node_parent: IntArray  # (K,) parent node, -1 for the world
    attach: IntArray  # (J,) node a joint's body hangs on, -1 for the world
    body_mass: FloatArray
    body_com: FloatArray
    body_inertia: FloatArray
    pre_rot: FloatArray  # (K, 3, 3) node k's frame before its primitive, in its parent node's
    pre_org: FloatArray  # (K, 3) frame (the world's for a root node)
    turned: NDArray[np.bool_]  # (K,) pre_rot[k] is not the identity
    node_mass: FloatArray  # (K,) the bodies hanging on node k, merged into one:
    node_com: FloatArray  # (K, 3) centre of mass in the node's frame (after its primitive)
    node_inertia: FloatArray  # (K, 3, 3) about that centre of mass, node axes
    ancestors: IntArray  # the nodes above node k, nearest first, are
    ancestor_start: IntArray  # ancestors[ancestor_start[k]:ancestor_start[k + 1]] (K + 1,)
    params_are_nodes: bool  # params[k] == k for every node (no mimic, no reordering)
    has_ball: bool  # some node is an exp-map ball's (kinds BALL, BALL + 1, BALL + 2)


class Compiled(NamedTuple):
    model: Model
    one_node_per_param: bool  # the articulated-body algorithm applies
    massless_params: tuple[int, ...]  # parameters that move no mass (M is singular)
    mass: float  # total mass of the bodies that hang on some node or on the world


def compile_model(sk: Skeleton, bodies: Bodies) -> Compiled:
    t = sk.tables
    arrays = bodies.arrays(sk.names)
    nodes_of = expanded_nodes(t.prim_start, t.kinds, t.axes, t.params, t.scales, t.biases)
    prim_start, kinds, axes, params, scales, biases = nodes_of
    n_nodes = int(prim_start[-1])
    node_parent = np.full(n_nodes, -1, dtype=np.int64)
    attach = np.full(t.num_joints, -1, dtype=np.int64)
    for j in range(t.num_joints):
        par = int(t.parents[j])
        above = attach[par] if par >= 0 else -1
        k0, k1 = int(prim_start[j]), int(prim_start[j + 1])
        for k in range(k0, k1):
            node_parent[k] = above if k == k0 else k - 1
        attach[j] = k1 - 1 if k1 > k0 else above
    node_mass = np.zeros(n_nodes)
    for j in range(t.num_joints):
        if attach[j] >= 0:
            node_mass[attach[j]] += arrays.mass[j]
    for k in range(n_nodes - 1, -1, -1):
        if node_parent[k] >= 0:
            node_mass[node_parent[k]] += node_mass[k]
    moved = np.zeros(t.num_params, dtype=bool)
    np.logical_or.at(moved, params, node_mass > 0.0)
    counts = np.bincount(params, minlength=t.num_params)
    nodes = node_tables(
        t.parents, t.offsets, prim_start, attach, arrays.mass, arrays.com, arrays.inertia
    )
    ancestors, ancestor_start = ancestor_lists(node_parent)
    for a in (*nodes_of, node_parent, attach, *nodes, ancestors, ancestor_start):
        a.flags.writeable = False
    model = Model(
        t.parents, t.offsets, prim_start, kinds, axes, params, scales, biases,
        node_parent, attach, arrays.mass, arrays.com, arrays.inertia, *nodes,
        ancestors, ancestor_start,
        bool(np.array_equal(params, np.arange(n_nodes))),
        bool(np.any(kinds >= BALL)),
    )  # fmt: skip
    return Compiled(
        model,
        bool(np.all(counts == 1)),
        tuple(int(i) for i in np.flatnonzero(~moved)),
        float(arrays.mass.sum()),
    )


def expanded_nodes(
    prim_start: IntArray,
    kinds: IntArray,
    axes: FloatArray,
    params: IntArray,
    scales: FloatArray,
    biases: FloatArray,
) -> tuple[IntArray, IntArray, FloatArray, IntArray, FloatArray, FloatArray]:
    """The tables' primitives as one-parameter nodes: an exp-map ball (EXP, three
    parameters) becomes three consecutive nodes of kinds BALL, BALL + 1, BALL + 2 on its
    parameters first, first + 1, first + 2; every other primitive is one node of its own
    kind. Returns the joints' node ranges (J + 1,) and the nodes' kinds, axes (K, 3),
    parameters, scales and biases."""
    count = np.where(kinds == EXP, 3, 1)
    node_start = np.concatenate([[0], np.cumsum(count)]).astype(np.int64)
    new_start = node_start[prim_start]
    which = np.repeat(np.arange(kinds.shape[0]), count)
    sub = np.arange(which.shape[0]) - node_start[which]
    ball = kinds[which] == EXP
    new_kinds = np.where(ball, BALL + sub, kinds[which]).astype(np.int64)
    new_params = (params[which] + np.where(ball, sub, 0)).astype(np.int64)
    new_scales = np.where(ball, 1.0, scales[which])
    new_biases = np.where(ball, 0.0, biases[which])
    new_axes = np.where(ball[:, None], 0.0, axes[which])
    return new_start, new_kinds, np.ascontiguousarray(new_axes), new_params, new_scales, new_biases


def ancestor_lists(node_parent: IntArray) -> tuple[IntArray, IntArray]:
    """Every node's ancestors, nearest first, flattened: (ancestors (A,), start (K + 1,))."""
    chains: list[int] = []
    start = [0]
    for k in range(node_parent.shape[0]):
        node = int(node_parent[k])
        while node >= 0:
            chains.append(node)
            node = int(node_parent[node])
        start.append(len(chains))
    return np.array(chains, dtype=np.int64), np.array(start, dtype=np.int64)


def node_tables(
    parents: IntArray,
    offsets: FloatArray,
    prim_start: IntArray,
    attach: IntArray,
    body_mass: FloatArray,
    body_com: FloatArray,
    body_inertia: FloatArray,
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_], FloatArray, FloatArray, FloatArray]:
    """The fixed parts of the tree folded onto its nodes (what the kernels walk).

    A joint without primitives is rigid on its nearest ancestor node, so its frame is that
    node's frame times a constant transform, ``fixed[j]`` (4, 4), and its body is merged into
    the node's once, here, rather than per state. Returns pre_rot (K, 3, 3), pre_org (K, 3),
    turned (K,), node_mass (K,), node_com (K, 3), node_inertia (K, 3, 3) (see :class:`Model`).
    """
    n_joints = parents.shape[0]
    n_nodes = int(prim_start[-1])
    eye = np.eye(4)
    fixed = np.empty((n_joints, 4, 4))  # joint j's frame in node attach[j]'s (or the world's)
    pre = np.tile(eye, (n_nodes, 1, 1))
    for j in range(n_joints):
        par = int(parents[j])
        before = (fixed[par] if par >= 0 else eye) @ offsets[j]
        k0, k1 = int(prim_start[j]), int(prim_start[j + 1])
        if k1 > k0:
            pre[k0] = before
            fixed[j] = eye
        else:
            fixed[j] = before
    node_mass = np.zeros(n_nodes)
    moment = np.zeros((n_nodes, 3))
    for j in range(n_joints):
        if attach[j] >= 0 and body_mass[j] > 0.0:
            c = fixed[j, :3, :3] @ body_com[j] + fixed[j, :3, 3]
            node_mass[attach[j]] += body_mass[j]
            moment[attach[j]] += body_mass[j] * c
    node_com = np.zeros((n_nodes, 3))
    heavy = node_mass > 0.0
    node_com[heavy] = moment[heavy] / node_mass[heavy, None]
    node_inertia = np.zeros((n_nodes, 3, 3))
    for j in range(n_joints):
        k = int(attach[j])
        if k >= 0 and body_mass[j] > 0.0:
            r = fixed[j, :3, :3]
            d = r @ body_com[j] + fixed[j, :3, 3] - node_com[k]
            shift = body_mass[j] * (d @ d * np.eye(3) - np.outer(d, d))
            node_inertia[k] += r @ body_inertia[j] @ r.T + shift
    node_inertia = 0.5 * (node_inertia + np.swapaxes(node_inertia, 1, 2))
    turned = ~np.all(pre[:, :3, :3] == np.eye(3), axis=(1, 2))
    return (
        np.ascontiguousarray(pre[:, :3, :3]),
        np.ascontiguousarray(pre[:, :3, 3]),
        turned,
        node_mass,
        node_com,
        node_inertia,
    )


def compiled(sk: Skeleton) -> Compiled:
    """The skeleton's dynamics model, built on first use and kept with its bodies."""
    bodies = sk.bodies
    if not isinstance(bodies, Bodies):
        raise InputError(
            "skeleton has no bodies: give it inertial parameters with sk.with_bodies(...) "
            "(animkit.dynamics.urdf_bodies, anthropometric or bodies_from_bones)"
        )
    return bodies.memo(sk.tables, lambda: compile_model(sk, bodies))


def gravity_vectors(sk: Skeleton, gravity: ArrayLike | None) -> FloatArray:
    """The acceleration of free fall, (3,) or (..., 3), in the figure's frame and unit.

    None: 9.81 m/s² in the figure's length unit against its up axis (``sk.up_axis``: "x",
    "y", "z" with an optional sign, or a 3-vector; "z" when the figure does not say; the unit
    from ``sk.unit``: "m", "cm", "mm", "in", "ft" or metres per unit). A figure without a
    unit counts as metres when it measures 0.05 to 5 units from its root to its farthest
    joint (``sk.characteristic_length``); otherwise (a BVH file in centimetres) InputError
    names the skeleton and asks for its unit or an explicit gravity.
    """
    if gravity is not None:
        try:
            g = np.asarray(gravity, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(f"gravity: expected 3 numbers, found {gravity!r}") from None
        if g.ndim == 0 or g.shape[-1] != 3 or not np.isfinite(g).all():
            raise InputError(f"gravity: expected 3 finite numbers (or (..., 3)), found {g.shape}")
        return g
    unit = getattr(sk, "unit", None)
    if unit is None:
        metres = 1.0
        size = float(getattr(sk, "characteristic_length", 1.0))
        if not _METRE_SIZES[0] <= size <= _METRE_SIZES[1]:
            root = sk.names[0] if sk.names else "?"
            raise InputError(
                f"gravity: the skeleton rooted at {root!r} ({sk.num_joints} joints) has no "
                f"length unit and measures {size:.4g} units from its root to its farthest "
                "joint, which is no figure in metres; give it a unit (sk.unit, e.g. "
                "load_bvh(..., unit='cm') or scale=0.01, unit='m') or pass gravity= in its unit"
            )
    else:
        metres = _METRES_PER_UNIT.get(unit, 1.0) if isinstance(unit, str) else float(unit)
    return -STANDARD_GRAVITY / metres * up_vector(sk)


def up_vector(sk: Skeleton) -> FloatArray:
    """The figure's unit up vector (3,): ``sk.up_axis`` ("x", "y", "z" with an optional
    sign, or a 3-vector), +z when the figure does not say."""
    up_attr = getattr(sk, "up_axis", "z")
    if isinstance(up_attr, str):
        text = up_attr.strip().lower()
        sign = -1.0 if text.startswith("-") else 1.0
        up = np.zeros(3)
        up[_AXES[text.lstrip("+-")]] = sign
        return up
    up = np.asarray(up_attr, dtype=np.float64)
    return up / np.linalg.norm(up)


def batch_states(
    sk: Skeleton, arrays: dict[str, ArrayLike], gravity: FloatArray | None
) -> tuple[list[FloatArray], FloatArray, tuple[int, ...]]:
    """Broadcast state arrays (..., P) and gravity (..., 3) to one batch, flattened to (N, ·)."""
    checked = {}
    for name, value in arrays.items():
        try:
            a = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(f"{name}: expected numbers of shape (..., {sk.dof})") from None
        if a.ndim == 0 or a.shape[-1] != sk.dof:
            raise InputError(
                f"{name}: expected shape (..., {sk.dof}) (one value per parameter), found {a.shape}"
            )
        checked[name] = a
    shapes = [a.shape[:-1] for a in checked.values()]
    g = np.zeros(3) if gravity is None else gravity
    try:
        batch = np.broadcast_shapes(*shapes, g.shape[:-1])
    except ValueError:
        raise InputError(
            "batch shapes do not broadcast: "
            + ", ".join(f"{k} {a.shape}" for k, a in checked.items())
            + f", gravity {g.shape}"
        ) from None
    n = math.prod(batch)
    flat = [
        np.ascontiguousarray(np.broadcast_to(a, (*batch, sk.dof)).reshape(n, sk.dof))
        for a in checked.values()
    ]
    flat = [a if a.flags.writeable else a.copy() for a in flat]
    g_flat = np.ascontiguousarray(np.broadcast_to(g, (*batch, 3)).reshape(n, 3)).copy()
    return flat, g_flat, batch
