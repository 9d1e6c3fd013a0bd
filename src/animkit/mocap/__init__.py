"""Motion capture: retargeting clips onto other skeletons by whole-clip IK, joint maps, foot
contacts and foot skate.

    import animkit as ak
    src = ak.io.load_bvh("walk.bvh")
    out = ak.mocap.retarget(src, ak.io.load_urdf("human.urdf"))   # a Motion of the target
    m = ak.mocap.joint_map(src.skeleton, other)     # {"left_knee": ("LeftLeg", "l_knee"), ...}
    c = ak.mocap.foot_contacts(src)                 # (F, C) bool: ankles and toes planted
    ak.mocap.foot_skate(out, c)                     # (C,) mm per frame while planted

Frames and units: each figure's up and forward axes are its skeleton's ``up_axis`` when set,
else read from the figure (ankles to head, left x up); its unit is ``sk.unit`` when set, else
the one its size implies (see :mod:`animkit.mocap._figure`). Solves are scale-aware: lengths
are measured in leg lengths.
"""

from __future__ import annotations

from animkit.mocap._names import CHAINS, ORIENTED, ROLES, find_roles, joint_map, load_map
from animkit.mocap._retarget import RetargetReport, retarget
from animkit.mocap.contacts import foot_contacts, foot_joints, foot_skate

__all__ = [
    "CHAINS",
    "ORIENTED",
    "ROLES",
    "RetargetReport",
    "find_roles",
    "foot_contacts",
    "foot_joints",
    "foot_skate",
    "joint_map",
    "load_map",
    "retarget",
]
