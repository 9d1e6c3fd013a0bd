"""The viewer's logic, without a browser: frames, effectors, pins, IK drags, keys, saving.

An :class:`Editor` holds a :class:`~animkit.viewer.document.Document` and the pose being
edited. The browser layer (:mod:`animkit.viewer.app`) only forwards events to it and draws
what it reports, so every behaviour here is testable in plain Python:

- the timeline: :meth:`Editor.set_frame` shows a frame's keyed pose (an unkeyed edit is
  dropped, as in Blender);
- interactive IK (the differential least-norm loop): each drag event of the effector gizmo
  calls :meth:`Editor.drag`, which assembles the wanted change dv (the gizmo's target minus
  the effector's current position, and orientation when enabled) as constraints and runs
  :func:`animkit.ik.differential_step` once: dp = M^-1 J^T (J M^-1 J^T)^-1 dv with M the
  diagonal of joint stiffnesses, joint limits on, damping near singularities, and the
  null-space pull toward the natural pose (the frame's keyed pose, or the rest pose);
- pins: a pinned effector's world transform at the time it was pinned (or when the frame
  changed) becomes a constraint of every step;
- :meth:`Editor.set_key` stores the pose at the current frame; :meth:`Editor.save` writes the
  file (a temporary file renamed over it), keeping the original as ``FILE.bak`` on the
  first save.

The editor reads and writes no file but the document's own and its backup.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit._checks import float_array, positive_number
from animkit._files import atomic_path
from animkit.errors import InputError
from animkit.ik import Constraint, NaturalPose, Orientation, Position, Solver, StepOptions
from animkit.rotations import matrix_from_quat
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray
from animkit.viewer.document import Document, Figure

__all__ = ["Editor", "StepReport"]


Natural = Literal["frame", "rest"]


@dataclass(frozen=True)
class StepReport:
    """What an IK drag did.

    Attributes:
        steps: differential steps taken.
        position_error: |effector - target|, the file's length unit.
        orientation_error: angle between the effector's rotation and the target's, radians
            (None when orientation is not constrained).
        pin_error: the largest position error of a pinned effector (0 without pins).
        pin_orientation_error: the largest orientation error of a pin, radians (0 when pins
            hold positions only).
        seconds: wall time spent in the differential steps (:meth:`animkit.ik.Solver.step`).
    """

    steps: int
    position_error: float
    orientation_error: float | None
    pin_error: float
    pin_orientation_error: float
    seconds: float


def _leaves(sk: Skeleton) -> tuple[str, ...]:
    has_child = np.zeros(sk.num_joints, dtype=bool)
    has_child[sk.parents[sk.parents >= 0]] = True
    return tuple(sk.names[j] for j in range(sk.num_joints) if not has_child[j])


def _rotation_angle(a: FloatArray, b: FloatArray) -> float:
    """Angle between two rotation matrices (3, 3), radians."""
    c = (np.trace(a.T @ b) - 1.0) / 2.0
    return float(math.acos(min(1.0, max(-1.0, c))))


def _vector3(value: ArrayLike, what: str) -> FloatArray:
    a = float_array(value, what, "3 numbers")
    if a.shape != (3,) or not np.isfinite(a).all():
        raise InputError(f"{what}: expected 3 finite numbers, found {a.tolist()}")
    return a


def _rotation(value: ArrayLike, what: str) -> FloatArray:
    """A (3, 3) rotation from a matrix or a quaternion (w, x, y, z)."""
    a = float_array(value, what, "a quaternion or a rotation matrix")
    if not np.isfinite(a).all():
        raise InputError(f"{what}: expected finite numbers, found {a.tolist()}")
    if a.shape == (4,):
        return np.asarray(matrix_from_quat(a), dtype=np.float64)
    if a.shape == (3, 3):
        return a
    raise InputError(
        f"{what}: expected a quaternion (w, x, y, z) or a (3, 3) matrix, found shape {a.shape}"
    )


@dataclass
class _FigureState:
    """What the editor holds for one figure: the shown pose, pins, stiffness, effector."""

    pose: FloatArray
    pins: dict[str, FloatArray]
    stiffness: FloatArray
    effector: str
    effectors: tuple[str, ...]
    size: float
    orientation_weight: float

    @classmethod
    def of(cls, figure: Figure, root_stiffness: float) -> _FigureState:
        sk = figure.skeleton
        stiffness = np.ones(sk.dof)
        for root in sk.roots:
            stiffness[sk.param_slice(root)] = root_stiffness
        leaves = _leaves(sk)
        hands = [n for n in leaves if "hand" in n.lower()]
        n = figure.params.shape[0]
        frames = np.unique([0, n // 2, n - 1])
        x = sk.fk(figure.params[frames])[..., :3, 3].reshape(-1, 3)
        size = max(float(np.linalg.norm(x.max(axis=0) - x.min(axis=0))), 1e-6)
        # Orientation rows (radians) are weighted so that a radian counts like a tenth of
        # the figure's size (the solver divides position rows by the characteristic
        # length): the rows then have comparable scales, and the step's damping (which
        # grows as J M^-1 J^T nears singular) stays off.
        return cls(
            figure.params[0].copy(),
            {},
            stiffness,
            hands[0] if hands else leaves[-1],
            leaves,
            size,
            (0.1 * size / sk.characteristic_length) ** 2,
        )


class Editor:
    """Edits the poses of a document: the state and operations behind the viewer.

    Args:
        document: the opened file (:func:`animkit.viewer.load_document`).
        root_stiffness: stiffness of the root joints' parameters (others: 1). Stiff
            parameters move less in a step (M = diag(stiffness)).
        nullspace_gain: gain of the pull toward the natural pose, >= 0.
        natural: the natural pose: ``"frame"`` (the current frame's keyed pose) or
            ``"rest"`` (the skeleton's rest pose).

    All lengths are in the file's unit, angles in radians, frames are indices 0..F-1.
    """

    #: Drag the effector's orientation too (the gizmo's rotation), not only its position.
    orientation: bool = False
    #: Pins hold their orientation as well as their position.
    pin_orientation: bool = False
    #: The root joints stay where they are while dragging.
    lock_root: bool = False

    def __init__(
        self,
        document: Document,
        *,
        root_stiffness: float = 10.0,
        nullspace_gain: float = 0.1,
        natural: Natural = "frame",
    ) -> None:
        self.document = document
        stiff = positive_number(root_stiffness, "root_stiffness")
        self._states = [_FigureState.of(figure, stiff) for figure in document.figures]
        self._active = 0
        self.nullspace_gain = nullspace_gain
        self.natural = natural
        self._frame = 0
        self._dirty = False
        self._backed_up = False
        self._solver: tuple[Any, Solver] | None = None
        self.last_report: StepReport | None = None

    @property
    def _state(self) -> _FigureState:
        if not self._states:
            raise InputError(f"{self.document.path.name}: has no skeleton to pose")
        return self._states[self._active]

    # --- figures ----------------------------------------------------------------------------

    @property
    def figures(self) -> tuple[str, ...]:
        """Names of the document's figures (skeletons); may be empty (a scene of objects)."""
        return tuple(f.name for f in self.document.figures)

    @property
    def active(self) -> int:
        """Index of the figure being edited."""
        return self._active

    def select_figure(self, figure: int | str) -> None:
        """Edit another figure (by index or name); its pins and effector are kept."""
        names = self.figures
        index = names.index(figure) if isinstance(figure, str) and figure in names else figure
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(names):
            raise InputError(
                f"figure: expected one of {', '.join(names) or 'none'}, found {figure!r}"
            )
        self._active = index

    def figure_positions(self, figure: int) -> FloatArray:
        """(J, 3) world positions of any figure's joints at its shown pose, placed where
        the figure stands at the shown frame (:meth:`figure_to_world`)."""
        fig = self.document.figures[figure]
        x = np.asarray(fig.skeleton.fk(self._states[figure].pose), dtype=np.float64)[:, :3, 3]
        m = self.figure_to_world(figure)
        return np.asarray(x @ m[:3, :3].T + m[:3, 3])

    def figure_to_world(self, figure: int | None = None) -> FloatArray:
        """(4, 4) where a figure (default: the one edited) stands at the shown frame: a
        scene skeleton's placement (following its parent), else the identity. Poses, pins
        and targets stay in the figure's own frame."""
        fig = self.document.figures[self._active if figure is None else figure]
        if fig.placement is None:
            return np.eye(4)
        return np.array(fig.placement[min(self.frame, fig.placement.shape[0] - 1)])

    # --- the document and the timeline ------------------------------------------------------

    @property
    def figure(self) -> Figure:
        """The figure being edited."""
        _ = self._state  # refuses a document without figures
        return self.document.figures[self._active]

    @property
    def skeleton(self) -> Skeleton:
        """The edited figure's skeleton."""
        return self.figure.skeleton

    @property
    def num_frames(self) -> int:
        """F, the number of frames."""
        return self.document.num_frames

    @property
    def fps(self) -> float:
        """The file's frame rate, frames per second."""
        return self.document.fps

    @property
    def frame(self) -> int:
        """The current frame, 0..F-1."""
        return self._frame

    @property
    def time(self) -> float:
        """Time of the current frame, seconds."""
        return self.document.start_time + self._frame / self.document.fps

    @property
    def pose(self) -> FloatArray:
        """The pose shown, (P,) (a copy): the frame's keyed pose plus any unkeyed edit."""
        return self._state.pose.copy()

    @property
    def edited(self) -> bool:
        """Whether a figure's shown pose differs from its keyed pose at the current frame."""
        return any(
            not np.array_equal(state.pose, figure.params[self._frame])
            for figure, state in zip(self.document.figures, self._states, strict=True)
        )

    @property
    def dirty(self) -> bool:
        """Whether keys were set since the file was opened or last saved."""
        return self._dirty

    def set_frame(self, frame: int) -> None:
        """Show frame ``frame`` (0..F-1): every figure's keyed pose; an unkeyed edit is
        dropped and the pins are taken again at the new pose."""
        f = self._frame_index(frame)
        self._frame = f
        for figure, state in zip(self.document.figures, self._states, strict=True):
            state.pose = figure.params[f].copy()
            for name in state.pins:
                state.pins[name] = np.asarray(
                    figure.skeleton.joint_to_world(state.pose, name), dtype=np.float64
                )

    def reset_pose(self) -> None:
        """Drop the unkeyed edit: back to the current frame's keyed pose."""
        self.set_frame(self._frame)

    def _frame_index(self, frame: int) -> int:
        if isinstance(frame, bool) or not isinstance(frame, int | np.integer):
            raise InputError(f"frame: expected a whole number, found {frame!r}")
        if not 0 <= frame < self.num_frames:
            raise InputError(f"frame: expected 0..{self.num_frames - 1}, found {frame}")
        return int(frame)

    # --- kinematics of the shown pose -------------------------------------------------------

    def joint_to_world(self) -> FloatArray:
        """(J, 4, 4) joint_to_world of every joint at the shown pose."""
        return np.asarray(self.skeleton.fk(self._state.pose), dtype=np.float64)

    def joint_positions(self) -> FloatArray:
        """(J, 3) world positions of the joints at the shown pose."""
        return self.joint_to_world()[:, :3, 3]

    def bones(self, figure: int | None = None) -> NDArray[np.int64]:
        """(B, 2) joint index pairs (parent, child) of a figure (default: the edited one),
        one per joint that has a parent."""
        sk = self.skeleton if figure is None else self.document.figures[figure].skeleton
        child = np.flatnonzero(sk.parents >= 0)
        return np.stack((sk.parents[child], child), axis=1).astype(np.int64)

    def size(self) -> float:
        """A length for drawing: the diagonal of the joints' box over the first, middle and
        last frames (at least 1e-6)."""
        return self._state.size

    # --- effectors and pins -----------------------------------------------------------------

    @property
    def effectors(self) -> tuple[str, ...]:
        """The end joints (joints without children), offered as effectors first."""
        return self._state.effectors

    @property
    def effector(self) -> str:
        """The joint that the gizmo drags."""
        return self._state.effector

    def select(self, joint: str | int) -> str:
        """Make ``joint`` (a name or an index; any joint, not only an end joint) the dragged
        effector; returns its name."""
        name = self.skeleton.names[self.skeleton.joint_index(joint)]
        self._state.effector = name
        return name

    def effector_to_world(self, joint: str | int | None = None) -> FloatArray:
        """(4, 4) joint_to_world of ``joint`` (default: the effector) at the shown pose."""
        j = self._state.effector if joint is None else joint
        return np.asarray(self.skeleton.joint_to_world(self._state.pose, j), dtype=np.float64)

    @property
    def pins(self) -> dict[str, FloatArray]:
        """Pinned joints and the (4, 4) world transforms they are held at (copies)."""
        return {name: t.copy() for name, t in self._state.pins.items()}

    def pin(self, joint: str | int | None = None) -> str:
        """Pin ``joint`` (default: the effector) where it is now; returns its name."""
        name = self.skeleton.names[
            self.skeleton.joint_index(self._state.effector if joint is None else joint)
        ]
        self._state.pins[name] = self.effector_to_world(name)
        return name

    def unpin(self, joint: str | int | None = None) -> None:
        """Release a pinned joint (default: the effector); a joint not pinned is ignored."""
        name = self.skeleton.names[
            self.skeleton.joint_index(self._state.effector if joint is None else joint)
        ]
        self._state.pins.pop(name, None)

    def clear_pins(self) -> None:
        """Release every pin."""
        self._state.pins.clear()

    # --- stiffness --------------------------------------------------------------------------

    @property
    def stiffness(self) -> FloatArray:
        """(P,) stiffness of every parameter (the diagonal of M), > 0 (a copy)."""
        return self._state.stiffness.copy()

    def set_stiffness(self, joint: str | int, value: float) -> None:
        """Set the stiffness (> 0) of a joint's parameters: stiff joints move less."""
        self._state.stiffness[self.skeleton.param_slice(joint)] = positive_number(
            value, "stiffness"
        )

    # --- IK ---------------------------------------------------------------------------------

    def natural_pose(self) -> FloatArray:
        """(P,) the pose that the null-space pull draws toward."""
        sk = self.skeleton
        if self.natural == "rest":
            return sk.clamp_to_limits(sk.rest)
        return self.figure.params[self._frame].copy()

    def constraints(
        self, position: ArrayLike, rotation: ArrayLike | None = None
    ) -> list[Constraint]:
        """The constraints of one drag: the effector at ``position`` (and ``rotation``, a
        quaternion (w, x, y, z) or a (3, 3) matrix, when orientation is on), every other pin
        where it is held."""
        target = _vector3(position, "target position")
        weight = self._state.orientation_weight
        out: list[Constraint] = [Position(self._state.effector, target)]
        if self.orientation and rotation is not None:
            wanted = _rotation(rotation, "target rotation")
            out.append(Orientation(self._state.effector, wanted, weight=weight))
        for name, held in self._state.pins.items():
            if name == self._state.effector:
                continue
            out.append(Position(name, held[:3, 3]))
            if self.pin_orientation:
                out.append(Orientation(name, held[:3, :3], weight=weight))
        return out

    def drag(
        self, position: ArrayLike, rotation: ArrayLike | None = None, *, steps: int = 1
    ) -> StepReport:
        """One drag event: ``steps`` differential IK steps toward the gizmo's target.

        Args:
            position: (3,) the gizmo's world position (the effector's target).
            rotation: the gizmo's rotation, a quaternion (w, x, y, z) or (3, 3) matrix; used
                when :attr:`orientation` is on.
            steps: steps to take (>= 1); an interactive drag takes one per event.

        Returns:
            The errors after the step(s) and the time spent.
        """
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
            raise InputError(f"steps: expected a whole number >= 1, found {steps!r}")
        cons = self.constraints(position, rotation)
        sk = self.skeleton
        # the solvers count lengths in characteristic lengths: this metric is M in the file's
        # units, diag(stiffness)
        unit = np.where(sk.length_params, sk.characteristic_length, 1.0) ** 2
        metric = self._state.stiffness * unit
        natural = self.natural_pose()
        # one Solver per figure, constraint layout, natural pose and locking: held across
        # drag events, which bring new targets
        key = (
            self._active,
            tuple((type(c), c.joint, c.point.tobytes(), c.weight) for c in cons),
            natural.tobytes(),
            metric.tobytes(),
            self.lock_root,
        )
        if self._solver is None or self._solver[0] != key:
            locked = [sk.names[r] for r in sk.roots] if self.lock_root else None
            objective = NaturalPose(natural, metric)
            solver = Solver(sk, cons, objective=objective, M=metric, locked=locked, restarts=0)
            self._solver = (key, solver)
        solver = self._solver[1]
        options = StepOptions(nullspace_gain=self.nullspace_gain)
        p = self._state.pose
        seconds = 0.0
        for _ in range(steps):
            start = time.perf_counter()
            p = solver.step(p, cons, options)
            seconds += time.perf_counter() - start
        self._state.pose = np.asarray(p, dtype=np.float64)
        report = self._report(cons, steps, seconds)
        self.last_report = report
        return report

    def reach(
        self,
        position: ArrayLike,
        rotation: ArrayLike | None = None,
        *,
        max_steps: int = 100,
        tolerance: float | None = None,
    ) -> StepReport:
        """Step toward a target until the constraints hold: repeated :meth:`drag` steps,
        stopping when every error is below ``tolerance`` (default 1e-6 of the figure's
        size; radians for orientations) or after ``max_steps``, or when a step no longer
        changes the pose (an unreachable target)."""
        tol = 1e-6 * self.size() if tolerance is None else positive_number(tolerance, "tolerance")
        total = 0.0
        report = self._report(self.constraints(position, rotation), 0, 0.0)
        steps = 0
        while steps < max_steps and not self._holds(report, tol):
            before = self._state.pose
            report = self.drag(position, rotation)
            steps += 1
            total += report.seconds
            if np.array_equal(before, self._state.pose):
                break
        report = StepReport(
            steps,
            report.position_error,
            report.orientation_error,
            report.pin_error,
            report.pin_orientation_error,
            total,
        )
        self.last_report = report
        return report

    @staticmethod
    def _holds(report: StepReport, tol: float) -> bool:
        ori = report.orientation_error or 0.0
        return max(report.position_error, report.pin_error) <= tol and max(
            ori, report.pin_orientation_error
        ) <= max(tol, 1e-9)

    def _report(self, cons: Sequence[Constraint], steps: int, seconds: float) -> StepReport:
        frames = self.joint_to_world()
        sk = self.skeleton
        pos_err = 0.0
        ori_err: float | None = None
        pin_err = 0.0
        pin_ori = 0.0
        for c in cons:
            frame = frames[sk.joint_index(c.joint)]
            is_effector = c.joint == self._state.effector
            if isinstance(c, Position):
                e = float(np.linalg.norm(frame[:3, 3] - c.target))
                if is_effector:
                    pos_err = e
                else:
                    pin_err = max(pin_err, e)
            elif isinstance(c, Orientation):
                a = _rotation_angle(frame[:3, :3], c.rotation)
                if is_effector:
                    ori_err = a
                else:
                    pin_ori = max(pin_ori, a)
        return StepReport(steps, pos_err, ori_err, pin_err, pin_ori, seconds)

    # --- keys and saving --------------------------------------------------------------------

    def set_key(self) -> int:
        """Store the shown pose of every edited figure as its key at the current frame;
        returns the frame.

        Raises:
            InputError: the document cannot store such a key (e.g. a scene parameter that
                an expression or a BVH file's motion drives); nothing is changed then.
        """
        edited = [
            (i, state.pose)
            for i, (figure, state) in enumerate(
                zip(self.document.figures, self._states, strict=True)
            )
            if not np.array_equal(state.pose, figure.params[self._frame])
        ]
        self.document.key(self._frame, edited)
        self._dirty = True
        for figure, state in zip(self.document.figures, self._states, strict=True):
            state.pose = figure.params[self._frame].copy()  # as the document now plays it
        return self._frame

    @property
    def can_save(self) -> bool:
        """Whether the document's format can store its animation."""
        return self.document.save_refusal is None

    def save(self) -> Path:
        """Write the keyed animation to the file it came from.

        The first save keeps the original (the bytes read at open) as ``FILE.bak``, with
        the file's mode and owner; every save writes a temporary file beside the file and
        renames it over it, so a crash never leaves a broken file, keeping the file's mode
        and owner (a symlink FILE: the file it points to is written, the link stays).
        Unkeyed edits are not saved (set a key first); with no key set since the last save
        nothing is written.

        Returns:
            The path written.

        Raises:
            InputError: the document cannot be saved (e.g. a URDF).
        """
        doc = self.document
        if doc.save_refusal is not None:
            raise InputError(f"{doc.path}: cannot save: {doc.save_refusal}")
        if not self._dirty:
            return doc.path
        if not self._backed_up:
            with atomic_path(doc.backup_path, like=doc.path) as tmp:
                tmp.write_bytes(doc.original)
            self._backed_up = True
        doc.write(doc.path)
        self._dirty = False
        return doc.path
