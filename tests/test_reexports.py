"""The packages that re-export a submodule's ``__all__`` keep their public names.

``animkit.skeleton`` takes the joint types from ``skeleton.joints``, ``animkit.scenegraph``
the constraints from ``scenegraph.constraints`` and ``animkit.io.scene`` the scene's data
classes from ``io.scenefile.settings``: each name below must be listed, reachable from
``import animkit as ak`` and be the submodule's own object.
"""

from __future__ import annotations

import importlib

import pytest

import animkit as ak

PUBLIC = {
    "skeleton": (
        "Ball BallExp BVHChannels Fixed Free JointType KinematicTables Mimic Motion Primitive "
        "Prismatic Revolute Skeleton SkeletonBuilder Universal"
    ),
    "scenegraph": (
        "Aim ArcLength ChildOf Constraint CopyLocation CopyRotation CopyTransforms FollowPath "
        "JointParent LimitLocation LimitRotation LookAt Node Pole SceneGraph two_bone_ik"
    ),
    "io.scene": (
        "FORMATS MAX_FILE_BYTES CameraFrames CameraSettings GroundSettings IKConstraintSpec "
        "OnionSkinSettings RenderSettings Scene SceneError SceneObject SceneProblem "
        "SceneSkeleton SceneWarning load_scene parse_scene save_scene scene_json_schema"
    ),
}
SOURCES = {
    "skeleton": "animkit.skeleton.joints",
    "scenegraph": "animkit.scenegraph.constraints",
    "io.scene": "animkit.io.scenefile.settings",
}


@pytest.mark.parametrize("package", sorted(PUBLIC))
def test_public_names_are_listed_and_reachable(package: str) -> None:
    names = PUBLIC[package].split()
    module = importlib.import_module(f"animkit.{package}")
    assert sorted(module.__all__) == sorted(names)
    assert len(set(module.__all__)) == len(module.__all__)
    reached = ak
    for part in package.split("."):
        reached = getattr(reached, part)
    for name in names:
        assert getattr(reached, name) is getattr(module, name)


@pytest.mark.parametrize("package", sorted(SOURCES))
def test_reexported_names_are_the_submodules_own(package: str) -> None:
    source = importlib.import_module(SOURCES[package])
    module = importlib.import_module(f"animkit.{package}")
    assert set(source.__all__) <= set(module.__all__)
    for name in source.__all__:
        assert getattr(module, name) is getattr(source, name)


def test_internal_names_stay_out_of_the_packages() -> None:
    assert not hasattr(ak.skeleton, "AXIS_NAMES")
    assert not hasattr(ak.skeleton, "EULER_ORDERS")
    assert not hasattr(ak.io.scene, "RGB")
    assert ak.skeleton.joints.EULER_ORDERS == ak.rotations.EULER_ORDERS
