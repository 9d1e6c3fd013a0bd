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

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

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
    "KinematicTables",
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
