"""The skeletons of a scene: from BVH, URDF or joints written inline, with their
parameter channels, modifiers and IK constraints."""

from __future__ import annotations

import math
import stat
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from animkit import curves
from animkit.channels import Channel, Constant
from animkit.channels.adapters import Assembled, InFrame
from animkit.errors import InputError
from animkit.io.scenefile import schema as S
from animkit.io.scenefile.channels import ChannelSection
from animkit.io.scenefile.context import ROTATION, SCALAR, VECTOR3, Context, Section, Slot
from animkit.io.scenefile.messages import (
    DataPath,
    known_list,
    suggest,
    unknown_name,
    unusable_file_name,
)
from animkit.io.scenefile.modifiers import ModifierSection
from animkit.io.scenefile.settings import (
    MAX_FILE_BYTES,
    FloatArray,
    IKConstraintSpec,
    SceneSkeleton,
)
from animkit.rotations import matrix_from_quat
from animkit.skeleton import (
    Ball,
    BallExp,
    Fixed,
    Free,
    JointType,
    Motion,
    Prismatic,
    Revolute,
    Skeleton,
    SkeletonBuilder,
    Universal,
)
from animkit.skeleton.frames import up_to_y, with_frame

__all__ = ["SkeletonSection"]


class SkeletonSection(Section):
    """Builds the scene's skeletons and binds their parameters and IK targets."""

    def __init__(self, ctx: Context, channels: ChannelSection, modifiers: ModifierSection) -> None:
        super().__init__(ctx)
        #: every IK target: (skeleton, clip path, its channel in the world, the object's
        #: property path when it names an object, the figure's frame from the world,
        #: whether it is a rotation), rebound when the scene graph moves either end
        self.ik_targets: list[tuple[str, str, Any, str | None, FloatArray, bool]] = []
        self.channels = channels
        self.modifiers = modifiers

    def file_ref(
        self, value: str, path: DataPath, suffixes: Sequence[str], kind: str
    ) -> Path | None:
        """A referenced file, resolved safely against the scene's folder, or None."""
        if unusable_file_name(value):
            self.add(path, f"expected a {kind} file name, found {value!r}")
            return None
        given = Path(value)
        candidate = given if given.is_absolute() else self.ctx.base_dir / given
        try:
            resolved = candidate.resolve(strict=True)
        except (OSError, RuntimeError):
            self.add(path, f"{kind} file not found: {value!r} (looked for {candidate})")
            return None
        if not self.ctx.allow_outside:
            root = self.ctx.base_dir.resolve()
            if not resolved.is_relative_to(root):
                self.add(
                    path,
                    f"{value!r} is outside the scene's folder {root}, which is not allowed here",
                )
                return None
        try:
            info = resolved.stat()
        except OSError as exc:
            self.add(path, f"cannot read {value!r}: {exc.strerror}")
            return None
        if not stat.S_ISREG(info.st_mode):
            self.add(path, f"{value!r} is not a regular file")
            return None
        if info.st_size > MAX_FILE_BYTES:
            self.add(
                path, f"{value!r} is too large: {info.st_size} bytes, at most {MAX_FILE_BYTES}"
            )
            return None
        if resolved.suffix.lower() not in suffixes:
            self.add(path, f"expected a {kind} file ({', '.join(suffixes)}), found {value!r}")
            return None
        return resolved

    def joint_type(self, js: S.JointSpec, path: DataPath) -> JointType | None:
        needs = {
            "revolute": ("axis",),
            "prismatic": ("axis",),
            "universal": ("axis1", "axis2"),
        }.get(js.type, ())
        takes = set(needs) | ({"order"} if js.type in ("ball", "free") else set())
        ok = True
        for f in ("axis", "axis1", "axis2", "order"):
            if getattr(js, f) is not None and f not in takes:
                self.add((*path, f), f"a {js.type} joint takes no {f}")
                ok = False
        for f in needs:
            if getattr(js, f) is None:
                self.add((*path, f), f"a {js.type} joint needs its {f}")
                ok = False
        if not ok:
            return None
        try:
            if js.type == "revolute":
                return Revolute(tuple(js.axis or ()))  # type: ignore[arg-type]
            if js.type == "prismatic":
                return Prismatic(tuple(js.axis or ()))  # type: ignore[arg-type]
            if js.type == "universal":
                return Universal(tuple(js.axis1 or ()), tuple(js.axis2 or ()))  # type: ignore[arg-type]
            if js.type == "ball":
                return Ball(js.order or "ZXY")
            if js.type == "free":
                return Free(js.order or "ZYX")
            if js.type == "ball_exp":
                return BallExp()
            return Fixed()
        except InputError as exc:
            self.add(path, str(exc))
            return None

    def joint_angles(self, js: S.JointSpec, path: DataPath, jt: JointType) -> dict[str, Any] | None:
        """``lower``, ``upper``, ``rest`` of an inline joint, angles in radians: converted
        from degrees when the joint says ``degrees: true``; refused beyond 2 pi otherwise
        (a limit of 90 in a radians field is a degree meant)."""
        angle = np.ones(jt.dof, dtype=bool)
        for prim in jt.primitives:
            if prim.kind == "translate":
                angle[prim.param] = False
        out: dict[str, Any] = {}
        ok = True
        for name in ("lower", "upper", "rest"):
            raw = getattr(js, name)
            if raw is None or jt.dof == 0:
                out[name] = raw
                continue
            values = np.array(raw, dtype=np.float64).reshape(-1)
            if values.size not in (1, jt.dof):
                out[name] = raw  # the skeleton builder says what is wrong
                continue
            values = np.broadcast_to(values, (jt.dof,)).copy()
            if js.degrees:
                values[angle] = np.radians(values[angle])
            else:
                big = angle & (np.abs(values) > 2.0 * math.pi + 1e-9)
                if big.any():
                    v = float(values[np.flatnonzero(big)[0]])
                    self.add(
                        (*path, name),
                        f"{v:g} is beyond 2 pi radians: it looks like degrees; write "
                        "'degrees: true' on the joint, or give radians",
                    )
                    ok = False
            out[name] = values if isinstance(raw, list) or jt.dof > 1 else float(values[0])
        return out if ok else None

    def inline_skeleton(self, joints: Sequence[S.JointSpec], path: DataPath) -> Skeleton | None:
        start = self.count()
        names: dict[str, int] = {}
        for k, js in enumerate(joints):
            if js.name in names:
                self.add(
                    (*path, k, "name"),
                    f"duplicate joint name {js.name!r} (also joints[{names[js.name]}])",
                )
            else:
                names[js.name] = k
        builder = SkeletonBuilder()
        for k, js in enumerate(joints):
            jp = (*path, k)
            if js.parent is not None and js.parent not in names:
                self.add(
                    (*jp, "parent"),
                    f"unknown parent {js.parent!r}{suggest(js.parent, list(names))}; "
                    f"known joints: {known_list(list(names))}",
                )
            jt = self.joint_type(js, jp)
            if jt is None:
                continue
            limits = self.joint_angles(js, jp, jt)
            if limits is None or self.count() > start:
                continue
            try:
                builder.add(js.name, jt, parent=js.parent, offset=js.offset, **limits)
            except InputError as exc:
                self.add(jp, str(exc))
        if self.count() > start:
            return None
        if not joints:
            self.add(path, "expected at least one joint")
            return None
        try:
            return builder.build()
        except InputError as exc:
            self.add(path, str(exc))
            return None

    def target(self, value: Any, path: DataPath, slot: Slot, clip_path: str) -> Channel | None:
        """An IK target: a constant, a channel, or ``objects/<name>`` (that object's
        position or rotation, as the clip binds them)."""
        if isinstance(value, str):
            return self.object_target(value, path, slot)
        if isinstance(value, list):
            v = self.value(value, path, slot)
            return None if v is None else Constant(v)
        return self.channels.channel(value, path, slot, clip_path)

    def skeleton(self, i: int, spec: S.SkeletonSpec, seen: dict[str, int]) -> SceneSkeleton | None:
        path: DataPath = ("skeletons", i)
        name = spec.name
        if name in seen:
            self.add(
                (*path, "name"), f"duplicate skeleton name {name!r} (also skeletons[{seen[name]}])"
            )
            return None
        seen[name] = i
        sources = [s for s in ("bvh", "urdf", "joints") if getattr(spec, s) is not None]
        if len(sources) != 1:
            self.add(
                path,
                "expected one of bvh (a file), urdf (a file) or joints (written inline); found "
                + (", ".join(sources) if sources else "none"),
            )
            return None
        source = sources[0]
        sk: Skeleton | None = None
        file: Path | None = None
        motion: Motion | None = None
        if source == "joints":
            sk = self.inline_skeleton(spec.joints or [], (*path, "joints"))
        else:
            ref = spec.bvh if source == "bvh" else spec.urdf
            assert ref is not None
            suffixes = (".bvh",) if source == "bvh" else (".urdf", ".xml")
            file = self.file_ref(ref, (*path, source), suffixes, source.upper())
            if file is not None:
                try:
                    if source == "bvh":
                        from animkit.io.bvh import load_bvh

                        motion = load_bvh(file, position_channels=spec.position_channels)
                        sk = motion.skeleton
                    else:
                        from animkit.io.urdf import load_urdf

                        sk = load_urdf(file)
                except (InputError, OSError) as exc:
                    self.add((*path, source), str(exc))
        if sk is None:
            self.ctx.times_unknown = self.ctx.times_unknown or source == "bvh"
            return None
        if spec.up_axis is not None:
            sk = with_frame(sk, up_axis=spec.up_axis)
        to_world = self.placement(spec.transform, (*path, "transform"), sk)
        params = list(sk.param_names)
        bad = [p for p in params if "/" in p]
        if bad:
            self.add(
                path, f"parameter names with '/' cannot be bound in a scene: {known_list(bad)}"
            )
            return None
        table = dict.fromkeys(params, SCALAR)
        chans, slots, origins = self.channels.table(
            spec.channels,
            (*path, "channels"),
            table,
            f"skeletons/{name}",
            f"parameter {{}} of skeleton {name!r}",
            aliases=sk.param_aliases,
        )
        if motion is not None and spec.motion and motion.num_frames > 0:
            times = motion.times
            self.note_time(float(times[-1]))
            for col, pname in enumerate(params):
                if pname not in chans:
                    chans[pname] = curves.linear(times, motion.params[:, col])
                    slots[pname] = SCALAR
                    origins[pname] = (*path, source)
        self.modifiers.apply(
            spec.modifiers,
            (*path, "modifiers"),
            chans,
            slots,
            "skeleton",
            None,
            [sk.param_name(k) if sk.has_param(k) else k for k in spec.channels],
            sk.param_aliases,
        )
        for j, m in enumerate(spec.modifiers):
            for _, sub in m.given():
                if getattr(sub, "channel", None):
                    origins.setdefault(sub.channel, (*path, "modifiers", j))
        paths = {}
        for p, c in chans.items():
            paths[p] = f"skeletons/{name}/{p}"
            self.bind(paths[p], c, origins[p])
        ik = self.ik(spec, path, sk, np.asarray(np.linalg.inv(to_world), dtype=np.float64))
        return SceneSkeleton(
            name, sk, source, file, motion, tuple(ik), spec.ik_method, paths, to_world
        )

    def object_target(self, ref: str, path: DataPath, slot: Slot) -> Channel | None:
        name = ref.split("/", 1)[1]
        prop = "rotation" if slot.kind == "rotation" else "position"
        whole = f"objects/{name}/{prop}"
        if whole not in self.ctx.bindings:
            known = sorted({p.split("/")[1] for p in self.ctx.bindings if p.startswith("objects/")})
            self.add(path, unknown_name("object", name, known))
            return None
        base = self.ctx.bindings[whole]
        if prop == "rotation":
            return base
        parts = {
            i: self.ctx.bindings[f"{whole}.{c}"]
            for i, c in enumerate("xyz")
            if f"{whole}.{c}" in self.ctx.bindings
        }
        return Assembled(base, parts, 3) if parts else base

    def placement(self, tr: S.SkeletonTransformSpec, path: DataPath, sk: Skeleton) -> FloatArray:
        """``T R s U``: the figure's frame in the scene (4, 4) (U turns its up to +Y)."""
        out = np.eye(4)
        out[:3, :3] = matrix_from_quat(self.quaternion(tr.rotation, (*path, "rotation"))) * float(
            tr.scale
        )
        out[:3, 3] = tr.position
        result: FloatArray = out @ up_to_y(sk.up_axis)
        return result

    def ik(
        self, spec: S.SkeletonSpec, path: DataPath, sk: Skeleton, from_world: FloatArray
    ) -> list[IKConstraintSpec]:
        """The IK constraints; their targets (in the scene's frame) bound in the skeleton's
        own frame through ``from_world`` (4, 4)."""
        out: list[IKConstraintSpec] = []
        joints = list(sk.joint_names)
        name = spec.name
        for j, entry in enumerate(spec.ik):
            ep = (*path, "ik", j)
            problem = entry.not_one()
            if problem is not None:
                self.add(ep, problem)
                continue
            kind, c = entry.given()[0]
            kp = (*ep, kind)
            if c.joint not in joints:
                self.add(
                    (*kp, "joint"),
                    f"unknown joint {c.joint!r} of skeleton {name!r}{suggest(c.joint, joints)}; "
                    f"known: {known_list(joints)}",
                )
                continue
            if "/" in c.joint:
                self.add((*kp, "joint"), "joint names with '/' cannot carry IK targets in a scene")
                continue
            pos_path = ori_path = None
            ok = True
            ends = [(f, getattr(c, f)) for f in ("root", "effector") if kind == "pole"]
            for f, jname in ends:
                if jname not in joints:
                    self.add(
                        (*kp, f),
                        f"unknown joint {jname!r} of skeleton {name!r}{suggest(jname, joints)}; "
                        f"known: {known_list(joints)}",
                    )
                    ok = False
            if kind == "pole":
                wanted = [("pole", "target", c.target, VECTOR3)]
            elif kind == "position":
                wanted = [("position", "target", c.target, VECTOR3)]
            elif kind == "orientation":
                wanted = [("orientation", "target", c.target, ROTATION)]
            else:
                wanted = [
                    ("position", "position", c.position, VECTOR3),
                    ("orientation", "orientation", c.orientation, ROTATION),
                ]
            for prop, field, value, slot in wanted:
                cp = f"skeletons/{name}/ik/{c.joint}/{prop}"
                if cp in self.ctx.bindings:
                    self.add((*kp, "joint"), f"a second {prop} target for joint {c.joint!r}")
                    ok = False
                    continue
                chan = self.target(value, (*kp, field), slot, cp)
                if chan is None:
                    ok = False
                    continue
                moved = not np.allclose(from_world, np.eye(4), rtol=0.0, atol=1e-15)
                ref = None
                if isinstance(value, str):  # objects/<name>
                    obj_prop = "rotation" if prop == "orientation" else "position"
                    ref = f"objects/{value.split('/', 1)[1]}/{obj_prop}"
                rot = prop == "orientation"
                self.ik_targets.append((name, cp, chan, ref, from_world, rot))
                if moved:
                    chan = InFrame(chan, from_world, rotation=prop == "orientation")
                self.bind(cp, chan, (*kp, field))
                if prop in ("position", "pole"):
                    pos_path = cp
                else:
                    ori_path = cp
            if ok:
                point = np.array(getattr(c, "point", [0.0, 0.0, 0.0]), dtype=np.float64)
                ends_of = dict(ends)
                out.append(
                    IKConstraintSpec(
                        kind,
                        c.joint,
                        point,
                        c.weight,
                        pos_path,
                        ori_path,
                        ends_of.get("root"),
                        ends_of.get("effector"),
                    )
                )
        return out
