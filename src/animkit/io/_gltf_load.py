"""glTF 2.0 import: :func:`load_gltf` and :class:`GLTFAnimation` (see :mod:`animkit.io.gltf`)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from animkit.errors import CurveError, FileFormatError, InputError
from animkit.io import _gltf_import as imp
from animkit.io._gltf_files import MAX_FRAMES, MAX_VALUES
from animkit.rotations import euler_from_quat, matrix_from_quat, quat_from_matrix
from animkit.skeleton import BVHChannels, Fixed, JointType, Motion, Skeleton
from animkit.typing import FloatArray

if TYPE_CHECKING:
    from animkit.channels import Clip

__all__ = ["GLTFAnimation", "GLTFCamera", "load_gltf"]


def positive_number(value: object, what: str) -> float:
    """``value`` as a finite positive float, or an InputError naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise InputError(f"{what}: expected a positive number, found {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{what}: expected a positive number, found {value!r}")
    return v


_POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")


def _joint_layout(
    node: imp.Node, translates: bool, rotates: bool, order: str
) -> tuple[list[str], str]:
    """The BVH-style channel list of an imported joint and its rotation order."""
    hint = node.extras.get("channels")
    if isinstance(hint, list) and all(isinstance(c, str) for c in hint):
        pos = [c for c in hint if c in _POSITION_CHANNELS]
        rot = [c for c in hint if c not in _POSITION_CHANNELS]
        letters = "".join(c[:1] for c in rot)
        good = (
            hint == pos + rot
            and len(pos) in (0, 3)
            and sorted(letters) == ["X", "Y", "Z"]
            and all(c[1:] == "rotation" for c in rot)
        )
        if good and (len(pos) == 3 or not translates):
            return list(hint), letters
    channels: list[str] = list(_POSITION_CHANNELS) if translates else []
    if rotates:
        channels += [f"{c}rotation" for c in order]
    return channels, order


@dataclass(frozen=True)
class _JointPlan:
    node: int
    name: str
    parent: int  # node index or -1
    channels: tuple[str, ...]
    order: str


@dataclass(frozen=True)
class GLTFCamera:
    """A camera of a glTF file, on its node (it looks along the node's -Z, +Y up).

    Attributes:
        name: the camera's name; node: the index of the node that holds it.
        projection: ``"perspective"`` or ``"orthographic"``.
        yfov: vertical field of view, radians (perspective), or None.
        aspect: width / height, or None when the file leaves it to the viewer.
        znear, zfar: clipping distances (zfar None: infinite), length unit.
        xmag, ymag: half the orthographic view's width and height, or None.
        yfov_times, yfov_values: an animated field of view as animkit writes it
            (``extras.animkit.yfov``; core glTF cannot animate it), or None.
    """

    name: str
    node: int
    projection: str
    yfov: float | None
    aspect: float | None
    znear: float
    zfar: float | None
    xmag: float | None = None
    ymag: float | None = None
    yfov_times: FloatArray | None = None
    yfov_values: FloatArray | None = None


def _cameras(scene: imp.Scene) -> tuple[GLTFCamera, ...]:
    out = []
    for n, node in enumerate(scene.nodes):
        if node.camera is None:
            continue
        c = scene.cameras[node.camera]
        times = values = None
        keys = c.get("yfov_keys")
        if isinstance(keys, tuple):
            times, values = keys
        out.append(
            GLTFCamera(
                c["name"],
                n,
                c["type"],
                c["yfov"],
                c["aspect"],
                c["znear"],
                c["zfar"],
                c["xmag"],
                c["ymag"],
                times,
                values,
            )
        )
    return tuple(out)


_NO_SCALE = imp.Track(-1, "scale", "STEP", np.zeros(1), np.ones((1, 3)), None, None, "")


class GLTFAnimation:
    """One animation of a glTF file with the nodes it moves (see :func:`load_gltf`).

    Attributes:
        name: the animation's name.
        skeleton: the figure: one joint per skin joint and animated node (and their
            ancestors; in a file without animation or skin, every node that does not
            scale), named after the nodes. A joint whose translation is animated has
            position parameters ``<joint>.tx/.ty/.tz`` (its offset is then a rotation only);
            one whose rotation is animated or not the identity at rest, Euler angles in the
            joint's BVH channel order when the file says it (files from animkit do) or
            ``euler_order``; other joints are Fixed at their rest translation.
        clip: the file's channels as curves, exactly: paths ``objects/<node>/position``,
            ``.../rotation`` (w, x, y, z) and ``.../scale``; STEP channels are step curves,
            LINEAR ones linear curves (rotations: slerp), CUBICSPLINE ones Hermite curves
            with the file's in and out tangents (rotations normalized when sampled).
        node_names: the unique name of every node of the file, in file order.
        node_parents: the parent node index of every node (-1 for a root), in file order.
        animated_nodes: the indices of the nodes that the animation's channels drive.
        joint_nodes: (J,) node index of each skeleton joint.
        start_time, end_time: first and last key time, seconds.
        fps: the file's frame rate when animkit wrote it, else inferred from the key
            spacing (at least 24).
        cameras: the cameras on the file's nodes (:class:`GLTFCamera`), in node order;
            :meth:`camera_to_world` places them.
        frame_range: (first, last) frame of the scene the file was written from
            (``scenes[0].extras.animkit.frame_range``), or None.
    """

    def __init__(
        self,
        scene: imp.Scene,
        path: str,
        euler_order: str,
        up_axis: str = "y",
        unit: str | None = "m",
    ) -> None:
        self._frame = (up_axis, unit)
        self._scene = scene
        rotations = np.array([n.rotation for n in scene.nodes]).reshape(-1, 4)
        self._rest_rot = matrix_from_quat(rotations)  # (N, 3, 3) of every node, at once
        self._path = path
        self.name = scene.animation
        self.node_names = tuple(n.name for n in scene.nodes)
        self._by_node: dict[int, dict[str, imp.Track]] = {}
        for tr in scene.tracks:
            self._by_node.setdefault(tr.node, {})[tr.path] = tr
        # a file without animation is static: one frame at time 0
        self.start_time = min((float(tr.times[0]) for tr in scene.tracks), default=0.0)
        self.end_time = max((float(tr.times[-1]) for tr in scene.tracks), default=0.0)
        self.animated_nodes = frozenset(self._by_node)
        self.node_parents = tuple(n.parent for n in scene.nodes)
        self.fps = self._frame_rate()
        self._plans = self._plan(euler_order)
        self.joint_nodes = tuple(p.node for p in self._plans)
        self.skeleton = self._build()
        self._clip: Clip | None = None
        self.cameras = _cameras(scene)
        rng = (scene.scene_extras or {}).get("frame_range")
        self.frame_range: tuple[int, int] | None = None
        ints = isinstance(rng, list) and all(type(v) is int for v in rng)
        if ints and isinstance(rng, list) and len(rng) == 2:
            self.frame_range = (rng[0], rng[1])

    def camera_to_world(self, t: ArrayLike, camera: int = 0) -> FloatArray:
        """``camera_to_world`` (N, 4, 4) of camera ``camera`` (an index into
        :attr:`cameras`) at times ``t`` (N,), seconds: columns right, up, back, position."""
        if not 0 <= camera < len(self.cameras):
            raise InputError(
                f"camera: index {camera} out of range ({len(self.cameras)} cameras in the file)"
            )
        out: FloatArray = self.node_to_world(t)[:, self.cameras[camera].node]
        return out

    def __repr__(self) -> str:
        return (
            f"GLTFAnimation({self.name!r}, {len(self.node_names)} nodes, "
            f"{self.skeleton.num_joints} joints, {self.start_time:g}..{self.end_time:g} s)"
        )

    # ----------------------------------------------------------------------- building
    def _frame_rate(self) -> float:
        extras = self._scene.extras
        ft = extras.get("frame_time")
        if isinstance(ft, int | float) and not isinstance(ft, bool) and ft > 0:
            rate = 1.0 / float(ft)
            if math.isfinite(rate):
                return rate
        if not self._scene.tracks:
            return 30.0
        longest = max(self._scene.tracks, key=lambda tr: tr.times.shape[0])
        if longest.times.shape[0] < 2:
            return 30.0
        fps = 1.0 / float(np.median(np.diff(longest.times)))
        if not math.isfinite(fps):
            return 30.0
        if abs(fps - round(fps)) < 1e-3 * fps:
            fps = float(round(fps))
        return fps if fps >= 24.0 else 30.0

    def _plan(self, euler_order: str) -> list[_JointPlan]:
        nodes = self._scene.nodes
        wanted: set[int] = set()
        for joints in self._scene.skins:
            wanted.update(joints)
        scales = np.array([node.scale for node in nodes]).reshape(-1, 3)
        rest_scales = np.abs(scales - 1.0).max(axis=1, initial=0.0) > 1e-6  # (N,), at once
        turned = np.abs(self._rest_rot - np.eye(3)).max(axis=(1, 2), initial=0.0) > 1e-12
        scaling = set(np.flatnonzero(rest_scales).tolist()) | {
            n
            for n, props in self._by_node.items()
            if np.abs(props.get("scale", _NO_SCALE).values - 1.0).max() > 1e-6
        }

        under_scale = [False] * len(nodes)  # the node or an ancestor scales
        for n in self._scene.order:  # parents first
            parent = nodes[n].parent
            under_scale[n] = n in scaling or (parent >= 0 and under_scale[parent])
        for n in self._by_node:
            if n not in wanted and not under_scale[n]:
                wanted.add(n)  # scaling objects stay in the clip, out of the rigid skeleton
        if not self._by_node and not wanted:  # a static file without skins: every rigid node
            wanted.update(n for n in range(len(nodes)) if not under_scale[n])
        closed: set[int] = set()
        for n in wanted:
            k = n
            while k >= 0 and k not in closed:
                closed.add(k)
                k = nodes[k].parent
        plans = []
        names: set[str] = set()
        # a uniform rest scale of a joint (save_gltf(scale=)'s frame node) is folded into
        # the translations below it: the joints keep their world positions, frames stay rigid
        uniform = np.abs(scales - scales[:, :1]).max(axis=1, initial=0.0) <= 1e-9 * np.abs(
            scales[:, 0]
        )
        first_scale = scales[:, 0].tolist()  # Python numbers: the loops below run per node
        carry = [1.0] * len(nodes)  # product of the folded scales above each node
        for n in self._scene.order:
            parent = nodes[n].parent
            if parent >= 0 and parent in closed:
                carry[n] = carry[parent] * first_scale[parent]
        self._carry = np.array(carry, dtype=np.float64)
        bad_scale = (rest_scales & ~(uniform & (scales[:, 0] > 0.0))).tolist()
        turns = turned.tolist()
        for n in self._scene.order:
            if n not in closed:
                continue
            node = nodes[n]
            if bad_scale[n]:
                where = f"{self._path}: nodes[{n}] ({node.name!r})"
                raise InputError(
                    f"{where}.scale: {node.scale.tolist()}: a skeleton joint must not scale "
                    "unevenly (animkit skeletons are rigid)"
                )
            scale_track = self._by_node.get(n, {}).get("scale")
            if scale_track is not None and np.abs(scale_track.values - 1.0).max() > 1e-6:
                raise InputError(
                    f"{self._path}: {scale_track.where}: a skeleton joint's scale is animated; "
                    "animkit skeletons are rigid"
                )
            props = self._by_node.get(n, {})
            translates = "translation" in props
            # a joint that turns at rest gets rotation parameters too (constant ones when it
            # is not animated), so that its offset stays a translation, as BVH needs
            rotates = "rotation" in props or turns[n]
            channels, order = _joint_layout(node, translates, rotates, euler_order)
            joint = node.extras.get("joint")
            name = joint if isinstance(joint, str) and joint and joint not in names else node.name
            while name in names:
                name = f"{name}.dup"
            names.add(name)
            plans.append(_JointPlan(n, name, node.parent, tuple(channels), order))
        return plans

    def _build(self) -> Skeleton:
        """The skeleton of the plans, built at once (offsets and rest pose as arrays)."""
        plans = self._plans
        count = len(plans)
        index = np.array([p.node for p in plans], dtype=np.int64)
        nodes = self._scene.nodes
        translation = np.array([nodes[n].translation for n in index.tolist()]).reshape(-1, 3)
        translation = translation * self._carry[index, None]
        moves = np.array(
            [any(c in _POSITION_CHANNELS for c in p.channels) for p in plans], dtype=bool
        )
        turns = np.array(
            [any(c not in _POSITION_CHANNELS for c in p.channels) for p in plans], dtype=bool
        )
        offsets = np.tile(np.eye(4), (count, 1, 1))
        offsets[~moves, :3, 3] = translation[~moves]
        offsets[~turns, :3, :3] = self._rest_rot[index[~turns]]
        # rest pose: translations at the node's, rotations as Euler angles of its rest turn
        angles = np.zeros((count, 3))
        quats = quat_from_matrix(self._rest_rot[index]) if count else np.zeros((0, 4))
        for order in {p.order for p in plans}:
            sel = np.array([turns[j] and p.order == order for j, p in enumerate(plans)])
            if sel.any():
                angles[sel] = euler_from_quat(quats[sel], order)
        rest: list[float] = []
        joints: list[JointType] = []
        for j, p in enumerate(plans):
            joints.append(BVHChannels(list(p.channels)) if p.channels else Fixed())
            for c in p.channels:
                if c in _POSITION_CHANNELS:
                    rest.append(float(translation[j, "XYZ".index(c[0])]))
            if turns[j]:
                rest.extend(float(a) for a in angles[j])
        position = {p.node: j for j, p in enumerate(plans)}
        parents = [position.get(p.parent, -1) for p in plans]
        up_axis, unit = self._frame  # glTF 2.0 section 3.4: Y-up metres, unless told
        return Skeleton(
            [p.name for p in plans],
            parents,
            offsets,
            joints,
            rest=np.array(rest, dtype=np.float64),
            up_axis=up_axis,
            unit=unit,
        )

    def _rest_local(self, n: int) -> FloatArray:
        """Node ``n``'s rest transform (4, 4) as a skeleton joint (see :meth:`_joint_local`)."""
        m = np.eye(4)
        m[:3, :3] = self._rest_rot[n]
        m[:3, 3] = self._scene.nodes[n].translation * self._carry[n]
        return m

    def _params_of(self, plan: _JointPlan, local: FloatArray) -> FloatArray:
        """Parameters (F, dof) of a joint whose local transforms are ``local`` (F, 4, 4)."""
        cols = []
        pos = [c for c in plan.channels if c in _POSITION_CHANNELS]
        for c in pos:
            cols.append(local[:, "XYZ".index(c[0]), 3])
        if len(plan.channels) > len(pos):
            q = quat_from_matrix(local[:, :3, :3])
            angles = euler_from_quat(q, plan.order)
            angles = np.unwrap(angles, axis=0)
            cols.extend(angles[:, i] for i in range(3))
        if not cols:
            return np.zeros((local.shape[0], 0))
        return np.stack(cols, axis=1)

    # ------------------------------------------------------------------------ sampling
    def node_local(self, t: ArrayLike, snap: float = 0.0) -> FloatArray:
        """Local (node_to_parent) transforms of every node at times ``t`` (N,), seconds:
        (N, num_nodes, 4, 4), scale included, as glTF interpolates the channels."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64)).ravel()
        nodes = self._scene.nodes
        rest = np.zeros((len(nodes), 4, 4))  # every node at rest at once, then the animated
        if nodes:
            scales = np.array([n.scale for n in nodes])
            rest[:, :3, :3] = self._rest_rot * scales[:, None, :]
            rest[:, :3, 3] = np.array([n.translation for n in nodes])
            rest[:, 3, 3] = 1.0
        out = np.broadcast_to(rest, (tt.shape[0], *rest.shape)).copy()
        for n in self._by_node:
            out[:, n] = self._local_of(n, tt, snap)
        return out

    def _local_of(self, n: int, tt: FloatArray, snap: float) -> FloatArray:
        """Local transforms (N, 4, 4) of node ``n`` at times ``tt`` (N,)."""
        node = self._scene.nodes[n]
        props = self._by_node.get(n, {})
        tr = imp.sample(props["translation"], tt, snap) if "translation" in props else None
        ro = imp.sample(props["rotation"], tt, snap) if "rotation" in props else None
        sc = imp.sample(props["scale"], tt, snap) if "scale" in props else None
        rot = matrix_from_quat(ro) if ro is not None else self._rest_rot[n]
        scale = sc if sc is not None else node.scale
        m = np.zeros((tt.shape[0], 4, 4))
        m[:, :3, :3] = rot * np.reshape(scale, (-1, 1, 3))
        m[:, :3, 3] = tr if tr is not None else node.translation
        m[:, 3, 3] = 1.0
        return m

    def _joint_local(self, n: int, tt: FloatArray, snap: float) -> FloatArray:
        """Node ``n``'s local transforms (N, 4, 4) as a skeleton joint: its rotation and
        translation, the folded scales of its ancestors (see :meth:`_plan`) applied to it."""
        props = self._by_node.get(n, {})
        node = self._scene.nodes[n]
        m = np.zeros((tt.shape[0], 4, 4))
        if "rotation" in props:
            m[:, :3, :3] = matrix_from_quat(imp.sample(props["rotation"], tt, snap))
        else:
            m[:, :3, :3] = self._rest_rot[n]
        if "translation" in props:
            m[:, :3, 3] = imp.sample(props["translation"], tt, snap) * self._carry[n]
        else:
            m[:, :3, 3] = node.translation * self._carry[n]
        m[:, 3, 3] = 1.0
        return m

    def node_to_world(self, t: ArrayLike) -> FloatArray:
        """World transforms of every node at times ``t`` (N,): (N, num_nodes, 4, 4), parents
        first (one product per node: linear in the number of nodes)."""
        local = self.node_local(t)
        world = np.empty_like(local)
        nodes = self._scene.nodes
        for n in self._scene.order:
            parent = nodes[n].parent
            if parent < 0:
                world[:, n] = local[:, n]
            else:
                np.matmul(world[:, parent], local[:, n], out=world[:, n])
        return world

    def motion(self, fps: float | None = None) -> Motion:
        """The animation sampled from its first to its last key at ``fps`` (default
        :attr:`fps`): a :class:`~animkit.skeleton.Motion` of :attr:`skeleton`.

        Frame times within float32 precision of a key take the key's value exactly, so a
        file written from a Motion reads back to that Motion's poses.
        """
        rate = self.fps if fps is None else positive_number(fps, "fps")
        frame_time = 1.0 / rate
        ft = self._scene.extras.get("frame_time")
        if fps is None and isinstance(ft, int | float) and not isinstance(ft, bool):
            frame_time = float(ft) if 0.0 < ft < math.inf else frame_time
        span = (self.end_time - self.start_time) / frame_time if frame_time > 0 else math.inf
        if not span < MAX_FRAMES:
            raise InputError(
                f"{self._path}: the animation runs from {self.start_time:g} to "
                f"{self.end_time:g} s: {span + 1:.4g} frames at {1.0 / frame_time:.6g} fps, "
                f"more than the limit of {MAX_FRAMES} frames"
            )
        n = max(round(span), 0)
        joints = max(len(self._plans), 1)
        if (n + 1) * joints > MAX_VALUES:
            raise InputError(
                f"{self._path}: {n + 1} frames of {joints} joints: {(n + 1) * joints} samples, "
                f"more than the limit of {MAX_VALUES}"
            )
        times = self.start_time + frame_time * np.arange(n + 1, dtype=np.float64)
        snap = 4.0 * float(np.spacing(np.float32(max(abs(self.end_time), 1.0))))
        # joints the animation does not move stay at rest: only the animated are sampled
        params = np.broadcast_to(self.skeleton.rest, (times.shape[0], self.skeleton.dof)).copy()
        column = 0
        for p in self._plans:
            width = len(p.channels)  # a BVHChannels joint has one parameter per channel
            if p.node in self._by_node and p.channels:
                local = self._joint_local(p.node, times, snap)
                params[:, column : column + width] = self._params_of(p, local)
            column += width
        return Motion(self.skeleton, params, frame_time, self.start_time)

    @property
    def clip(self) -> Clip:
        """The channels as exact curves (see the class docstring)."""
        if self._clip is None:
            self._clip = self._make_clip()
        return self._clip

    def _make_clip(self) -> Clip:
        import animkit.io.scenefile.paths  # noqa: F401  (registers objects/<node>/... paths)
        from animkit.channels import Clip
        from animkit.curves import hermite, linear, slerp, step

        prop = {"translation": "position", "rotation": "rotation", "scale": "scale"}
        bindings: dict[str, Any] = {}
        for tr in self._scene.tracks:
            path = f"objects/{self.node_names[tr.node]}/{prop[tr.path]}"
            try:
                if tr.times.shape[0] == 1 or tr.interpolation == "STEP":
                    curve = step(tr.times, tr.values)
                elif tr.interpolation == "LINEAR":
                    curve = (
                        slerp(tr.times, tr.values)
                        if tr.path == "rotation"
                        else linear(tr.times, tr.values)
                    )
                else:
                    curve = hermite(
                        tr.times,
                        tr.values,
                        in_tangents=tr.in_tangents,
                        out_tangents=tr.out_tangents,
                    )
            except CurveError as exc:  # what the reader's checks let through, located
                raise FileFormatError(f"{self._path}: {tr.where}: {exc}") from None
            bindings[path] = curve
        return Clip(bindings)


def load_gltf(
    path: str | os.PathLike[str],
    *,
    animation: int | str | None = None,
    euler_order: str = "ZYX",
    up_axis: str = "y",
    scale: float = 1.0,
    unit: str | None = None,
) -> GLTFAnimation:
    """Read one animation of a ``.gltf`` or ``.glb`` file with the nodes it moves.

    Args:
        path: the file (the container is recognized by its bytes).
        animation: which animation: an index, a name, or None for the first.
        euler_order: rotation order of the Euler parameters of animated joints that the
            file does not give one for (intrinsic, as BVH channels compose).
        up_axis: the up axis of the file's content, recorded as ``skeleton.up_axis``
            (glTF: ``"y"``; another for a file whose author kept a Z-up scene).
        scale: multiplies every length (node translations, translation keys, camera
            distances), once, as the file is read (100: metres to centimetres).
        unit: the name of the length unit after ``scale``, recorded as ``skeleton.unit``;
            default ``"m"`` (glTF's metres) when ``scale`` is 1, else None.

    Returns:
        A :class:`GLTFAnimation`: ``.skeleton``, ``.clip`` (exact curves), ``.motion(fps)``.
        A file without animations (a static skeleton, camera or model) reads as the
        animation ``"static"``: no channels, one frame at time 0, the nodes at rest.

    Raises:
        FileFormatError: a file that is not glTF 2.0, needs an extension,
            animates morph target weights or a node given by a matrix, points past its
            arrays or buffers, or lacks a buffer; the message names the file and the JSON
            path.
        InputError: a skeleton joint that scales (animkit skeletons are rigid).
        UnknownNameError: an animation name or index the file does not have.
    """
    from animkit.skeleton.joints import EULER_ORDERS

    if euler_order not in EULER_ORDERS[:6]:
        raise InputError(
            f"euler_order: expected one of {', '.join(EULER_ORDERS[:6])}, found {euler_order!r}"
        )
    from animkit.skeleton.frames import UP_AXES

    if up_axis not in UP_AXES:
        raise InputError(f"up_axis: expected one of {', '.join(UP_AXES)}, found {up_axis!r}")
    factor = positive_number(scale, "scale")
    name = os.fspath(path)
    scene = imp.read(name, animation)
    if factor != 1.0:
        scene = imp.scaled(scene, factor)
    return GLTFAnimation(
        scene, name, euler_order, up_axis, unit if unit is not None or factor != 1.0 else "m"
    )
