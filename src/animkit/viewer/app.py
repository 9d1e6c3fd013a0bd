"""The browser face of the editor (viser): drawing, the gizmo, the timeline and the panel.

This layer holds no editing logic: it forwards browser events to an
:class:`~animkit.viewer.editor.Editor` (under one lock, since viser calls back from worker
threads) and draws what the editor reports. :mod:`animkit.viewer.server` starts the server
(and guards it) and serves a file.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from animkit.errors import InputError
from animkit.rotations import matrix_from_quat, quat_from_matrix
from animkit.typing import FloatArray
from animkit.viewer import _drawing
from animkit.viewer._drawing import bone_instances, unit_cylinder, unit_sphere
from animkit.viewer.editor import Editor, StepReport

__all__ = ["ViewerApp"]


JOINT_COLOR = (92, 140, 200)
EFFECTOR_COLOR = (255, 190, 30)
PIN_COLOR = (220, 50, 60)
BONE_COLOR = (200, 200, 210)
MAX_DRAW_RATE = 60.0  # playback redraws per second, at most
REFINE_STEPS = 30  # differential steps at the end of a drag


def _wxyz(rotation: FloatArray) -> tuple[float, float, float, float]:
    q = np.asarray(quat_from_matrix(rotation), dtype=np.float64)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def _vec(x: FloatArray) -> tuple[float, float, float]:
    return (float(x[0]), float(x[1]), float(x[2]))


class ViewerApp:
    """Binds an editor to a viser server: builds the scene and the panel, handles events.

    Args:
        editor: the editor (its document is what is drawn).
        server: a running ``viser.ViserServer``.

    The methods named ``on_*`` are the event handlers; they take plain values, so a test
    (or a script) can drive the viewer from Python exactly as the browser does. The scene
    handles ``joints`` (spheres), ``bones`` (cylinders) and ``gizmo`` (the effector's
    transform control) hold what was last sent to the browsers.
    """

    def __init__(self, editor: Editor, server: Any) -> None:
        self.editor = editor
        self.server = server
        self.lock = threading.RLock()
        self._playing = False
        self._play_fps = editor.fps
        self._play_origin = (0.0, 0)  # (wall time, frame) when playback started
        self._stop = threading.Event()
        self._dragging = False
        self._message = ""
        size, points = self._extent()
        self._size = size
        self._radius = 0.011 * size
        self._build_scene(size, points)
        self._build_panel()
        self._redraw()

    @property
    def joints(self) -> Any:
        """The edited figure's joint spheres (a batched mesh handle)."""
        return self.figure_joints[self.editor.active]

    @property
    def bones(self) -> Any:
        """The edited figure's bones (a batched mesh handle)."""
        return self.figure_bones[self.editor.active]

    # --- scene ------------------------------------------------------------------------------

    def _extent(self) -> tuple[float, FloatArray]:
        """A size for drawing and the points (N, 3) to frame: joints over the first, middle
        and last frames, the objects' vertices over every frame."""
        ed = self.editor
        doc = ed.document
        frames = np.unique([0, ed.num_frames // 2, ed.num_frames - 1])
        points = [np.zeros((0, 3))]
        for figure in doc.figures:
            x = figure.skeleton.fk(figure.params[frames])[..., :3, 3]
            points.append(x.reshape(-1, 3))
        for item in doc.objects:
            m = item.object_to_world[item.visible] if item.visible.any() else item.object_to_world
            v = m[:, None, :3, :3] @ item.vertices[None, :, :, None]
            points.append((v[..., 0] + m[:, None, :3, 3]).reshape(-1, 3))
        x = np.concatenate(points)
        if x.shape[0] == 0:
            return 1.0, np.zeros((1, 3))
        return max(float(np.linalg.norm(x.max(axis=0) - x.min(axis=0))), 1e-6), x

    def _build_scene(self, size: float, points: FloatArray) -> None:
        ed = self.editor
        scene = self.server.scene
        up = ed.document.up
        scene.set_up_direction(up)
        axis = 1 if up == "+y" else 2
        low, high = points.min(axis=0), points.max(axis=0)
        center = 0.5 * (low + high)
        floor = center.copy()
        floor[axis] = (
            min(float(low[axis]), 0.0)
            if ed.document.kind in ("urdf", "scene")
            else float(low[axis])
        )
        cell = float(10.0 ** np.floor(np.log10(size / 4.0)))
        scene.add_grid(
            "/ground",
            width=4.0 * size,
            height=4.0 * size,
            plane="xz" if up == "+y" else "xy",
            cell_size=cell,
            section_size=5.0 * cell,
            position=_vec(floor),
        )
        view = np.array([0.35, 0.25, 1.0]) if up == "+y" else np.array([1.0, -0.6, 0.35])
        camera = self.server.initial_camera
        camera.position = _vec(center + 1.3 * size * view / np.linalg.norm(view))
        camera.look_at = _vec(center)
        camera.fov = np.deg2rad(50.0)
        camera.near = 1e-3 * size
        camera.far = 100.0 * size

        sv, sf = unit_sphere()
        cv, cf = unit_cylinder()
        self.figure_joints: list[Any] = []
        self.figure_bones: list[Any] = []
        self._bone_pairs: list[NDArray[np.int64]] = []
        for i, figure in enumerate(ed.document.figures):
            j = figure.skeleton.num_joints
            joints = scene.add_batched_meshes_simple(
                f"/figures/{i}/joints",
                sv * self._radius,
                sf,
                batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (j, 1)),
                batched_positions=np.zeros((j, 3)),
                batched_colors=np.tile(JOINT_COLOR, (j, 1)).astype(np.uint8),
                lod="off",
            )
            joints.on_click(lambda event, i=i: self._clicked_joint(event, i))
            self.figure_joints.append(joints)
            pairs = ed.bones(i)
            self._bone_pairs.append(pairs)
            b = max(len(pairs), 1)
            self.figure_bones.append(
                scene.add_batched_meshes_simple(
                    f"/figures/{i}/bones",
                    cv,
                    cf,
                    batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (b, 1)),
                    batched_positions=np.zeros((b, 3)),
                    batched_scales=np.zeros((b, 3)),
                    batched_colors=BONE_COLOR,
                    lod="off",
                )
            )
        self.objects: list[Any] = []
        for k, item in enumerate(ed.document.objects):
            if item.image is not None and item.image_size is not None:
                self.objects.append(_drawing.add_image(scene, f"/objects/{k}", item))
                continue
            self.objects.append(
                scene.add_mesh_simple(
                    f"/objects/{k}",
                    item.vertices.astype(np.float32),
                    item.faces.astype(np.uint32),
                    color=tuple(int(c) for c in np.round(255 * np.clip(item.color, 0, 1))),
                    flat_shading=True,
                )
            )
        self.gizmo = scene.add_transform_controls(
            "/effector",
            scale=0.18 * size,
            disable_rotations=not ed.orientation,
            depth_test=False,
            visible=bool(ed.figures),
        )
        self.gizmo.on_update(self._gizmo_event)

    def _joint_colors(self) -> NDArray[np.uint8]:
        ed = self.editor
        names = ed.skeleton.names
        colors = np.tile(np.array(JOINT_COLOR, dtype=np.uint8), (len(names), 1))
        for name in ed.pins:
            colors[names.index(name)] = PIN_COLOR
        colors[names.index(ed.effector)] = EFFECTOR_COLOR
        return colors

    def _redraw(self, *, move_gizmo: bool = True) -> None:
        """Send the shown frame: every figure's joints and bones, the objects, the gizmo
        (unless it is being dragged), the panel's readouts."""
        ed = self.editor
        for i, (joints, bones) in enumerate(
            zip(self.figure_joints, self.figure_bones, strict=True)
        ):
            x = ed.figure_positions(i)
            joints.batched_positions = x.astype(np.float32)
            pairs = self._bone_pairs[i]
            if len(pairs):
                q, pos, scales = bone_instances(x[pairs[:, 0]], x[pairs[:, 1]], 0.45 * self._radius)
                bones.batched_wxyzs = q.astype(np.float32)
                bones.batched_positions = pos.astype(np.float32)
                bones.batched_scales = scales.astype(np.float32)
        f = ed.frame
        for handle, item in zip(self.objects, ed.document.objects, strict=True):
            if item.image_to_world is not None and item.image is not None:
                _drawing.place_image(handle, item.image_to_world[f])
            else:
                m = item.object_to_world[f]
                handle.vertices = (item.vertices @ m[:3, :3].T + m[:3, 3]).astype(np.float32)
            handle.visible = bool(item.visible[f])
        if ed.figures:
            self.joints.batched_colors = self._joint_colors()
            if move_gizmo:
                # The gizmo sits on the effector: world-aligned for position drags, turned
                # with the effector when its orientation is constrained too.
                effector = ed.figure_to_world() @ ed.effector_to_world()
                effector[:3, :3] /= np.cbrt(np.linalg.det(effector[:3, :3]))
                self.gizmo.position = _vec(effector[:3, 3])
                self.gizmo.wxyz = (
                    _wxyz(effector[:3, :3]) if ed.orientation else (1.0, 0.0, 0.0, 0.0)
                )
                self._target.value = _vec(ed.effector_to_world()[:3, 3])  # the figure's frame
            self._pin.label = "Unpin effector" if ed.effector in ed.pins else "Pin effector"
        self._frame_slider.value = ed.frame
        self._status.content = self._status_text()

    def _status_text(self) -> str:
        ed = self.editor
        lines = [
            f"**Frame** {ed.frame} of {ed.num_frames - 1} · {ed.time:.3f} s · "
            f"file {ed.fps:g} fps, playing at {self._play_fps:g} fps",
        ]
        if ed.figures:
            if len(ed.figures) > 1:
                lines.append(f"**Figure** `{ed.figures[ed.active]}`")
            lines.append(f"**Effector** `{ed.effector}`")
            pins = ", ".join(f"`{n}`" for n in ed.pins) or "none"
            lines.append(f"**Pinned** {pins}")
        r = ed.last_report
        if r is not None:
            text = (
                f"**IK** {r.steps} step(s) in {1e3 * r.seconds:.2f} ms · "
                f"error {r.position_error:.3g}"
            )
            if r.orientation_error is not None:
                text += f", {r.orientation_error:.3g} rad"
            text += f" · pins {r.pin_error:.3g}"
            lines.append(text)
        state = []
        if ed.edited:
            state.append("pose edited (not keyed)")
        if ed.dirty:
            state.append("unsaved keys")
        lines.append("**State** " + (", ".join(state) if state else "saved"))
        if self._message:
            lines.append(self._message)
        return "\n\n".join(lines)

    # --- panel ------------------------------------------------------------------------------

    def _build_panel(self) -> None:
        ed = self.editor
        gui = self.server.gui
        gui.configure_theme(control_width="large", show_share_button=False)
        gui.add_markdown(f"**animkit** · `{ed.document.path.name}`")
        with gui.add_folder("Timeline"):
            self._play = gui.add_button("Play", disabled=ed.num_frames < 2)
            self._play.on_click(lambda e: self.on_play(not self._playing))
            last = max(ed.num_frames - 1, 1)
            self._frame_slider = gui.add_slider(
                "Frame", min=0, max=last, step=1, initial_value=0, disabled=ed.num_frames < 2
            )
            self._frame_slider.on_update(self._user(lambda v: self.on_frame(int(v))))
            self._fps = gui.add_number(
                "Play fps", initial_value=round(float(ed.fps), 3), min=0.01, step=0.001
            )
            self._fps.on_update(self._user(lambda v: self.on_fps(float(v))))
        if ed.figures:
            self._build_ik_panel()
        with gui.add_folder("Keys"):
            self._key = gui.add_button("Set key", disabled=not ed.figures)
            self._key.on_click(lambda e: self.on_key())
            self._reset = gui.add_button("Reset pose")
            self._reset.on_click(lambda e: self.on_reset())
            refusal = ed.document.save_refusal
            self._save = gui.add_button(
                "Save",
                disabled=refusal is not None,
                hint=refusal or f"write {ed.document.path.name}",
            )
            self._save.on_click(lambda e: self.on_save())
        self._status = gui.add_markdown("")

    def _build_ik_panel(self) -> None:
        ed = self.editor
        gui = self.server.gui
        if len(ed.figures) > 1:
            self._figure = gui.add_dropdown("Figure", ed.figures, initial_value=ed.figures[0])
            self._figure.on_update(self._user(lambda v: self.on_figure(str(v))))
        with gui.add_folder("IK"):
            self._effector = gui.add_dropdown(
                "Effector", self._effector_options(), initial_value=ed.effector
            )
            self._effector.on_update(self._user(lambda v: self.on_select(str(v))))
            self._target = gui.add_vector3(
                "Target", (0.0, 0.0, 0.0), step=float(10.0 ** np.floor(np.log10(self._size) - 4))
            )
            self._target.on_update(self._user(lambda v: self.on_target(np.asarray(v, float))))
            self._orientation = gui.add_checkbox("Orientation", initial_value=ed.orientation)
            self._orientation.on_update(self._user(lambda v: self.on_orientation(bool(v))))
            self._pin = gui.add_button("Pin effector")
            self._pin.on_click(lambda e: self.on_pin())
            self._unpin_all = gui.add_button("Unpin all")
            self._unpin_all.on_click(lambda e: self.on_unpin_all())
        with gui.add_folder("IK settings", expand_by_default=False):
            self._pin_orientation = gui.add_checkbox(
                "Pins hold orientation", initial_value=ed.pin_orientation
            )
            self._pin_orientation.on_update(
                self._user(lambda v: setattr(self.editor, "pin_orientation", bool(v)))
            )
            self._lock_root = gui.add_checkbox("Lock root", initial_value=ed.lock_root)
            self._lock_root.on_update(
                self._user(lambda v: setattr(self.editor, "lock_root", bool(v)))
            )
            root = ed.skeleton.roots[0]
            self._root_stiffness = gui.add_number(
                "Root stiffness",
                initial_value=float(ed.stiffness[ed.skeleton.param_slice(root)].max(initial=1.0)),
                min=1e-3,
                step=1.0,
            )
            self._root_stiffness.on_update(self._user(lambda v: self.on_root_stiffness(float(v))))
            self._gain = gui.add_number(
                "Natural pull", initial_value=float(ed.nullspace_gain), min=0.0, max=1.0, step=0.05
            )
            self._gain.on_update(
                self._user(lambda v: setattr(self.editor, "nullspace_gain", float(v)))
            )
            self._natural = gui.add_dropdown(
                "Natural pose", ("frame", "rest"), initial_value=ed.natural
            )
            self._natural.on_update(self._user(lambda v: setattr(self.editor, "natural", str(v))))

    def _effector_options(self) -> tuple[str, ...]:
        """The edited figure's joints, end joints first."""
        ed = self.editor
        rest = tuple(n for n in ed.skeleton.names if n not in ed.effectors)
        return ed.effectors + rest

    def _user(self, handler: Any) -> Any:
        """A GUI callback that runs ``handler(value)`` for changes made in the browser only
        (values the viewer sets itself also fire callbacks, with no client)."""

        def callback(event: Any) -> None:
            if event.client is None:
                return
            handler(event.target.value)

        return callback

    # --- events (plain values in, drawing out) ----------------------------------------------

    def _guard(self, action: Any) -> None:
        """Run an editing action; show an input error in the panel instead of raising."""
        try:
            action()
            self._message = ""
        except InputError as exc:
            self._message = f"**Error** {exc}"

    def on_frame(self, frame: int) -> None:
        """Show a frame (the slider)."""
        with self.lock:
            self._guard(lambda: self.editor.set_frame(min(frame, self.editor.num_frames - 1)))
            self._redraw()

    def on_play(self, playing: bool) -> None:
        """Start or pause playback."""
        with self.lock:
            self._playing = playing and self.editor.num_frames > 1
            self._play_origin = (time.perf_counter(), self.editor.frame)
            self._play.label = "Pause" if self._playing else "Play"

    def on_fps(self, fps: float) -> None:
        """Set the playback rate (frames per second, > 0)."""
        with self.lock:
            if np.isfinite(fps) and fps > 0.0:
                self._play_fps = fps
                self._play_origin = (time.perf_counter(), self.editor.frame)
            self._status.content = self._status_text()

    def on_select(self, joint: str) -> None:
        """Choose the dragged effector."""
        with self.lock:
            self._guard(lambda: self.editor.select(joint))
            self._effector.value = self.editor.effector
            self._redraw()

    def on_figure(self, name: str) -> None:
        """Edit another figure (a scene with several skeletons)."""
        with self.lock:
            self._guard(lambda: self.editor.select_figure(name))
            self._effector.options = self._effector_options()
            self._effector.value = self.editor.effector
            self._redraw()

    def on_orientation(self, enabled: bool) -> None:
        """Constrain the effector's orientation too (and let the gizmo rotate)."""
        with self.lock:
            self.editor.orientation = enabled
            self.gizmo.disable_rotations = not enabled
            self._redraw()

    def on_pin(self) -> None:
        """Pin the effector where it is, or release it when it is pinned."""
        with self.lock:
            ed = self.editor
            if ed.effector in ed.pins:
                ed.unpin()
            else:
                ed.pin()
            self._redraw()

    def on_unpin_all(self) -> None:
        """Release every pin."""
        with self.lock:
            self.editor.clear_pins()
            self._redraw()

    def on_root_stiffness(self, value: float) -> None:
        """Set the stiffness of the root joints' parameters."""
        with self.lock:
            ed = self.editor
            for root in ed.skeleton.roots:
                self._guard(lambda r=root: ed.set_stiffness(r, value))
            self._status.content = self._status_text()

    def on_drag(
        self,
        position: FloatArray,
        wxyz: FloatArray | None,
        phase: str,
    ) -> StepReport | None:
        """A gizmo event: "start" pauses playback, "update" takes one differential IK step
        toward the gizmo, "end" refines the pose and puts the gizmo back on the effector."""
        with self.lock:
            ed = self.editor
            rotation = None if wxyz is None else np.asarray(matrix_from_quat(wxyz))
            if phase == "start":
                self._dragging = True
                if self._playing:
                    self.on_play(False)
                return None
            report: StepReport | None = None
            try:
                if phase == "end":
                    self._dragging = False
                    report = ed.reach(position, rotation, max_steps=REFINE_STEPS)
                else:
                    report = ed.drag(position, rotation)
                self._message = ""
            except InputError as exc:
                self._message = f"**Error** {exc}"
            self._redraw(move_gizmo=phase == "end")
            if phase != "end":
                self._target.value = _vec(position)
            return report

    def on_target(self, position: FloatArray) -> StepReport | None:
        """A typed target (the panel's Target field): step until the effector reaches it."""
        with self.lock:
            rotation = np.asarray(matrix_from_quat(np.asarray(self.gizmo.wxyz, float)))
            report: StepReport | None = None
            try:
                report = self.editor.reach(position, rotation)
                self._message = ""
            except InputError as exc:
                self._message = f"**Error** {exc}"
            self._redraw()
            return report

    def on_key(self) -> None:
        """Set a key at the current frame from the shown pose."""
        with self.lock:
            try:
                frame = self.editor.set_key()
                self._message = f"key set at frame {frame}"
            except InputError as exc:
                self._message = f"**Error** no key: {exc}"
            self._redraw()

    def on_reset(self) -> None:
        """Drop the unkeyed edit."""
        with self.lock:
            self.editor.reset_pose()
            self._redraw()

    def on_save(self) -> None:
        """Save the file (the original kept as FILE.bak on the first save)."""
        with self.lock:
            try:
                if not self.editor.dirty:
                    self._message = "nothing to save: set a key first"
                else:
                    path = self.editor.save()
                    self._message = f"saved {path.name} (original kept as {path.name}.bak)"
            except (InputError, OSError) as exc:
                self._message = f"**Error** not saved: {exc}"
            self._status.content = self._status_text()

    # --- viser callbacks --------------------------------------------------------------------

    def _gizmo_event(self, event: Any) -> None:
        handle = event.target
        # the gizmo is drawn where the figure stands: back into the figure's own frame
        place = np.linalg.inv(self.editor.figure_to_world())
        position = place[:3, :3] @ np.asarray(handle.position, dtype=np.float64) + place[:3, 3]
        wxyz = None
        if self.editor.orientation:
            turn = place[:3, :3] / np.cbrt(np.linalg.det(place[:3, :3]))
            wxyz = np.asarray(_wxyz(turn @ matrix_from_quat(handle.wxyz)), dtype=np.float64)
        self.on_drag(position, wxyz, event.phase)

    def _clicked_joint(self, event: Any, figure: int) -> None:
        """A click on a figure's joints: edit that figure, drag the joint nearest to the
        click's ray."""
        origin = np.asarray(event.ray_origin, dtype=np.float64)
        direction = np.asarray(event.ray_direction, dtype=np.float64)
        direction /= max(float(np.linalg.norm(direction)), 1e-12)
        with self.lock:
            x = self.editor.figure_positions(figure)
            rel = x - origin
            along = rel @ direction
            dist = np.linalg.norm(rel - along[:, None] * direction, axis=1)
            dist[along < 0.0] = np.inf
            if figure != self.editor.active:
                self.on_figure(self.editor.figures[figure])
            self.on_select(self.editor.skeleton.names[int(np.argmin(dist))])

    # --- playback ---------------------------------------------------------------------------

    def tick(self) -> None:
        """Advance playback to the frame due now (wall clock), wrapping at the end."""
        with self.lock:
            if not self._playing or self._dragging:
                return
            start, first = self._play_origin
            frames = self.editor.num_frames
            due = (first + int((time.perf_counter() - start) * self._play_fps)) % frames
            if due != self.editor.frame:
                self.editor.set_frame(due)
                self._redraw()

    def run(self) -> None:
        """Play while asked, until :meth:`stop` (blocks)."""
        while not self._stop.is_set():
            self.tick()
            self._stop.wait(1.0 / MAX_DRAW_RATE)

    def stop(self) -> None:
        """Make :meth:`run` return."""
        self._stop.set()
