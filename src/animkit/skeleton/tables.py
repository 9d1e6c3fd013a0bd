"""The skeleton's compiled, read-only kinematic tables: the one description every kernel reads.

A :class:`~animkit.skeleton.Skeleton` is validated once and flattened into a
:class:`KinematicTables` (``sk.tables``): forward kinematics, Jacobians, inverse kinematics,
the renderer and the dynamics all walk these arrays, and none rebuilds them.

A joint's local transform (child_to_parent) is ``offsets[j] @ prim(k0) @ prim(k0 + 1) ...``
over its primitives ``k`` in ``prim_start[j]:prim_start[j + 1]``. Primitive ``k`` is a
rotation about, or a translation along, the unit axis ``axes[k]`` (in the joint frame after
the primitives before it) by ``scales[k] * p[params[k]] + biases[k]``, or (kind ``EXP``) a
rotation by the rotation vector ``p[params[k]:params[k] + 3]``. Scales and biases are 1 and 0
except for mimic joints and axes given with a negative sign.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from animkit.errors import UnknownNameError

if TYPE_CHECKING:
    from animkit.skeleton.joints import JointType

__all__ = [
    "EXP",
    "PRIMITIVE_KINDS",
    "ROT",
    "ROTX",
    "ROTY",
    "ROTZ",
    "TRANS",
    "TX",
    "TY",
    "TZ",
    "ChainTables",
    "KinematicTables",
    "chain_tables",
]

ROT = 0  # rotation about an arbitrary unit axis
TRANS = 1  # translation along an arbitrary unit axis
EXP = 2  # rotation by a rotation vector of three parameters
ROTX = 3  # rotation about the joint frame's x axis (fast path of ROT)
ROTY = 4
ROTZ = 5
TX = 6  # translation along the joint frame's x axis (fast path of TRANS)
TY = 7
TZ = 8

PRIMITIVE_KINDS = {
    ROT: "rotate",
    TRANS: "translate",
    EXP: "exp",
    ROTX: "rotate_x",
    ROTY: "rotate_y",
    ROTZ: "rotate_z",
    TX: "translate_x",
    TY: "translate_y",
    TZ: "translate_z",
}


class KinematicTables(NamedTuple):
    """Read-only arrays describing J joints, K primitives and P parameters (numba-friendly).

    Attributes:
        parents: (J,) int64 parent index, -1 for a root; ``parents[j] < j``.
        offsets: (J, 4, 4) float64 rigid child_to_parent rest transforms.
        prim_start: (J + 1,) int64; joint j owns primitives ``prim_start[j]:prim_start[j+1]``.
        kinds: (K,) int64 primitive kinds (the module constants ``ROT`` ... ``TZ``).
        axes: (K, 3) float64 unit axes in the frame after the joint's earlier primitives.
        params: (K,) int64 parameter index (the first of three for ``EXP``).
        scales: (K,) float64 and
        biases: (K,) float64: the primitive's value is ``scales[k] * p[params[k]] + biases[k]``.
        param_start: (J + 1,) int64; joint j owns parameters ``param_start[j]:param_start[j+1]``
            (a mimic joint owns none and reads its masters' through ``params``).
    """

    parents: NDArray[np.int64]
    offsets: NDArray[np.float64]
    prim_start: NDArray[np.int64]
    kinds: NDArray[np.int64]
    axes: NDArray[np.float64]
    params: NDArray[np.int64]
    scales: NDArray[np.float64]
    biases: NDArray[np.float64]
    param_start: NDArray[np.int64]

    @property
    def num_joints(self) -> int:
        """J, the number of joints."""
        return int(self.parents.shape[0])

    @property
    def num_primitives(self) -> int:
        """K, the number of primitives."""
        return int(self.kinds.shape[0])

    @property
    def num_params(self) -> int:
        """P, the number of parameters."""
        return int(self.param_start[-1])


class ChainTables(NamedTuple):
    """The sub-tables of the chains from the roots to some joints (:meth:`Skeleton.chains`),
    gathered from :class:`KinematicTables`: what a solver on those joints walks.

    Attributes:
        joints: (R,) the requested joints, sorted.
        slots: (S,) the joints on their chains, in topological order; slot s is joint
            ``slots[s]``.
        slot_of: (J,) int64 slot of each joint, -1 off the chains.
        slot_parent: (S,) slot of the parent, -1 for a root.
        slot_offset: (S, 3, 4) the rigid child_to_parent rest transforms (upper rows).
        prim_start: (S + 1,) slot s owns primitives ``prim_start[s]:prim_start[s + 1]``.
        prim_i: (K, 3) int64 kind, parameter index (``params`` of the skeleton's tables),
            slot.
        prim_f: (K, 5) float64 axis (3), scale, bias.
        params: (n,) sorted indices of the parameters that move the requested joints
            (their chains' own parameters and the masters of mimic joints on them).
        on_chain: (R, S) int8, 1 where slot s is on the chain of requested joint r.
        reach: (R,) the largest |rest offset| on each requested joint's chain.
    """

    joints: NDArray[np.int64]
    slots: NDArray[np.int64]
    slot_of: NDArray[np.int64]
    slot_parent: NDArray[np.int64]
    slot_offset: NDArray[np.float64]
    prim_start: NDArray[np.int64]
    prim_i: NDArray[np.int64]
    prim_f: NDArray[np.float64]
    params: NDArray[np.int64]
    on_chain: NDArray[np.int8]
    reach: NDArray[np.float64]


def chain_tables(
    t: KinematicTables, joints: tuple[int, ...], chains: list[NDArray[np.int64]], dof: int
) -> ChainTables:
    """The :class:`ChainTables` of ``joints`` (sorted, unique) whose root-to-joint chains
    (joint indices) are ``chains``."""
    mark = np.zeros(t.num_joints, dtype=bool)
    for chain in chains:
        mark[chain] = True
    slots = np.flatnonzero(mark).astype(np.int64)
    slot_of = np.full(t.num_joints, -1, dtype=np.int64)
    slot_of[slots] = np.arange(slots.size)
    par = t.parents[slots]
    slot_parent = np.where(par >= 0, slot_of[np.maximum(par, 0)], -1).astype(np.int64)
    counts = t.prim_start[slots + 1] - t.prim_start[slots]
    starts = np.concatenate(([0], np.cumsum(counts))).astype(np.int64)
    prims = np.repeat(t.prim_start[slots] - starts[:-1], counts) + np.arange(starts[-1])
    prim_slot = np.repeat(np.arange(slots.size), counts)
    prim_i = np.stack((t.kinds[prims], t.params[prims], prim_slot), axis=1).astype(np.int64)
    prim_f = np.concatenate((t.axes[prims], t.scales[prims, None], t.biases[prims, None]), axis=1)
    moves = np.zeros(dof, dtype=bool)
    for s in slots:
        moves[t.param_start[s] : t.param_start[s + 1]] = True
    moves[t.params[prims]] = True  # a mimic primitive reads its master parameter
    on_chain = np.zeros((len(joints), slots.size), dtype=np.int8)
    reach = np.zeros(len(joints))
    for r, chain in enumerate(chains):
        on_chain[r, slot_of[chain]] = 1
        reach[r] = float(np.abs(t.offsets[chain, :3, 3]).max(initial=0.0))
    out = ChainTables(
        np.array(joints, dtype=np.int64),
        slots,
        slot_of,
        slot_parent,
        np.ascontiguousarray(t.offsets[slots][:, :3, :]),
        starts,
        np.ascontiguousarray(prim_i.reshape(-1, 3)),
        np.ascontiguousarray(prim_f.reshape(-1, 5)),
        np.flatnonzero(moves).astype(np.int64),
        on_chain,
        reach,
    )
    for a in out:
        a.flags.writeable = False
    return out


_COORD_KIND = {"rotate": (ROTX, ROTY, ROTZ), "translate": (TX, TY, TZ)}


def _frozen(a: Any, dtype: Any) -> Any:
    """A read-only C-contiguous copy whose flag cannot be turned back (its base is frozen)."""
    base = np.array(a, dtype=dtype, order="C", copy=True)
    base.flags.writeable = False
    return base.view()


def flatten_primitives(
    joints: Sequence[JointType],
    param_start: NDArray[np.int64],
    parents: NDArray[np.int64],
    offsets: NDArray[np.float64],
    param_lookup: Mapping[str, int],
    names: Sequence[str],
) -> KinematicTables:
    """Every joint's primitives flattened into one read-only :class:`KinematicTables`.

    Args:
        joints: J joint types; param_start (J + 1,) their parameter ranges; parents (J,) and
            offsets (J, 4, 4) as validated by the skeleton; param_lookup: parameter name ->
            index (mimic masters are found there); names: the J joint names (for errors).

    A rotation or translation about a coordinate axis (either sign) gets that axis's fast
    kind, its sign folded into the scale and bias.

    Raises:
        UnknownNameError: for a Mimic master that is no parameter name.
    """
    from animkit.skeleton.joints import Mimic

    kinds: list[int] = []
    axes: list[tuple[float, ...]] = []
    params: list[int] = []
    scales: list[float] = []
    biases: list[float] = []
    prim_start = np.zeros(len(joints) + 1, dtype=np.int64)
    for j, jt in enumerate(joints):
        for prim in jt.primitives:
            if prim.kind == "exp":
                kinds.append(EXP)
                axes.append((0.0, 0.0, 0.0))
                params.append(int(param_start[j]) + prim.param)
                scales.append(1.0)
                biases.append(0.0)
                continue
            if isinstance(jt, Mimic):
                master = jt.master[prim.param]
                if master not in param_lookup:
                    known = list(param_lookup)
                    shown = ", ".join(known[:60]) + (
                        f", ... ({len(known)} in all)" if len(known) > 60 else ""
                    )
                    raise UnknownNameError(
                        f"unknown Mimic master parameter of joint {names[j]!r}: {master!r}; "
                        f"known: {shown}"
                    )
                index = param_lookup[master]
                scale, bias = jt.multiplier[prim.param], jt.offset[prim.param]
            else:
                index, scale, bias = int(param_start[j]) + prim.param, 1.0, 0.0
            axis: tuple[float, ...] = tuple(prim.axis)
            kind = ROT if prim.kind == "rotate" else TRANS
            for c in range(3):
                if abs(abs(axis[c]) - 1.0) < 1e-15 and all(
                    axis[d] == 0.0 for d in range(3) if d != c
                ):
                    kind = _COORD_KIND[prim.kind][c]
                    if axis[c] < 0.0:
                        scale, bias = -scale, -bias
                    axis = tuple(float(d == c) for d in range(3))
            kinds.append(kind)
            axes.append(axis)
            params.append(index)
            scales.append(scale)
            biases.append(bias)
        prim_start[j + 1] = len(kinds)
    return KinematicTables(
        parents,
        offsets,
        _frozen(prim_start, np.int64),
        _frozen(kinds, np.int64),
        _frozen(np.array(axes, dtype=np.float64).reshape(-1, 3), np.float64),
        _frozen(params, np.int64),
        _frozen(scales, np.float64),
        _frozen(biases, np.float64),
        param_start,
    )
