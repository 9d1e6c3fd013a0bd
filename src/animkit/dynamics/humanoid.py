"""A 29-degree-of-freedom humanoid as URDF text, for benchmarks, demos and tests.

A floating base made of three prismatic and three revolute joints on light links (so that
every tool that reads URDF sees the same model), a two-joint waist, a neck, arms of
3 + 1 + 1 joints and legs of 3 + 1 + 1 joints; masses and inertias of a 70 kg figure in
metres, Z up, standing with the feet at z = 0 when every parameter is zero.
"""

from __future__ import annotations

__all__ = ["humanoid_urdf"]

_LINK = """  <link name="{name}"><inertial><origin xyz="{com}"/><mass value="{mass}"/>
    <inertia ixx="{i0}" ixy="0" ixz="0" iyy="{i1}" iyz="0" izz="{i2}"/></inertial></link>
"""
_JOINT = """  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{xyz}"/><axis xyz="{axis}"/>
    <limit lower="{lo}" upper="{hi}" effort="500" velocity="20"/></joint>
"""


def _box_inertia(mass: float, size: tuple[float, float, float]) -> tuple[float, float, float]:
    x, y, z = size
    return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)


def humanoid_urdf() -> str:
    """URDF text of the 29-DOF humanoid (see the module docstring)."""
    links: list[str] = []
    joints: list[str] = []

    def link(name: str, mass: float, size: tuple[float, float, float], com: str) -> None:
        i0, i1, i2 = _box_inertia(mass, size)
        links.append(_LINK.format(name=name, com=com, mass=mass, i0=i0, i1=i1, i2=i2))

    def joint(name: str, kind: str, parent: str, child: str, xyz: str, axis: str,
              lo: float = -3.0, hi: float = 3.0) -> None:  # fmt: skip
        joints.append(_JOINT.format(name=name, kind=kind, parent=parent, child=child, xyz=xyz,
                                    axis=axis, lo=lo, hi=hi))  # fmt: skip

    light = (0.05, 0.05, 0.05)

    def ball(prefix: str, parent: str, xyz: str, segment: str, mass: float,
             size: tuple[float, float, float], com: str) -> str:  # fmt: skip
        """Three revolute joints (pitch, roll, yaw) through two light links to ``segment``."""
        for k, axis in enumerate(("0 1 0", "1 0 0", "0 0 1")):
            name = f"{prefix}_{'pry'[k]}"
            child = f"{name}_link" if k < 2 else segment
            if k < 2:
                link(child, 0.1, light, "0 0 0")
            else:
                link(child, mass, size, com)
            joint(name, "revolute", parent, child, xyz if k == 0 else "0 0 0", axis)
            parent = child
        return parent

    link("world_anchor", 0.01, light, "0 0 0")
    previous = "world_anchor"
    root = [("root_x", "prismatic", "1 0 0"), ("root_y", "prismatic", "0 1 0"),
            ("root_z", "prismatic", "0 0 1"), ("root_yaw", "revolute", "0 0 1"),
            ("root_pitch", "revolute", "0 1 0")]  # fmt: skip
    for name, kind, axis in root:
        link(f"{name}_link", 0.01, light, "0 0 0")
        joint(name, kind, previous, f"{name}_link", "0 0 0", axis, -10.0, 10.0)
        previous = f"{name}_link"
    link("pelvis", 10.0, (0.3, 0.2, 0.15), "0 0 0")
    joint("root_roll", "revolute", previous, "pelvis", "0 0 0.95", "1 0 0")
    link("abdomen", 8.0, (0.28, 0.18, 0.2), "0 0 0.1")
    joint("waist_pitch", "revolute", "pelvis", "abdomen", "0 0 0.1", "0 1 0")
    link("chest", 18.0, (0.35, 0.22, 0.3), "0 0 0.15")
    joint("waist_yaw", "revolute", "abdomen", "chest", "0 0 0.2", "0 0 1")
    link("head", 5.0, (0.18, 0.2, 0.22), "0 0 0.12")
    joint("neck_pitch", "revolute", "chest", "head", "0 0 0.35", "0 1 0")
    Segment = tuple[str, str, float, tuple[float, float, float], str, str, str]

    def limb(parent: str, segments: tuple[Segment, ...]) -> None:
        """A ball joint to the first segment, then one revolute joint per further segment;
        a segment is (joint, link, mass, box size, centre of mass, the joint's origin in
        the previous link, the joint's axis)."""
        prefix, name, mass, size, com, xyz, _ = segments[0]
        parent = ball(prefix, parent, xyz, name, mass, size, com)
        for prefix, name, mass, size, com, xyz, axis in segments[1:]:
            link(name, mass, size, com)
            joint(prefix, "revolute", parent, name, xyz, axis)
            parent = name

    for side, y in (("left", 0.2), ("right", -0.2)):
        s = side
        limb("chest", (
            (f"{s}_shoulder", f"{s}_upper_arm", 2.0, (0.08, 0.08, 0.28), "0 0 -0.14",
             f"0 {y} 0.3", ""),
            (f"{s}_elbow", f"{s}_forearm", 1.2, (0.07, 0.07, 0.26), "0 0 -0.13", "0 0 -0.28",
             "0 1 0"),
            (f"{s}_wrist", f"{s}_hand", 0.45, (0.08, 0.03, 0.15), "0 0 -0.07", "0 0 -0.26",
             "1 0 0"),
        ))  # fmt: skip
        limb("pelvis", (
            (f"{s}_hip", f"{s}_thigh", 9.0, (0.14, 0.14, 0.42), "0 0 -0.2", f"0 {y / 2} -0.05",
             ""),
            (f"{s}_knee", f"{s}_shank", 3.5, (0.1, 0.1, 0.42), "0 0 -0.2", "0 0 -0.42",
             "0 1 0"),
            (f"{s}_ankle", f"{s}_foot", 1.0, (0.22, 0.09, 0.06), "0.05 0 -0.03", "0 0 -0.42",
             "0 1 0"),
        ))  # fmt: skip
    return '<robot name="humanoid29">\n' + "".join(links) + "".join(joints) + "</robot>\n"
