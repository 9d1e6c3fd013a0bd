"""Cameras: look-at placement, perspective and orthographic projection onto pixels.

Conventions
-----------
- Camera space is right-handed with the camera at the origin looking down ``-z``, ``+x``
  to the right of the image and ``+y`` up (OpenGL's and Blender's convention). A point's
  *depth* is its distance in front of the camera along the optical axis, ``-z_camera``.
- Pixel coordinates ``(u, v)`` start at the top-left corner of the image; ``u`` grows to
  the right and ``v`` downwards, in pixels. Pixel ``(i, j)`` covers ``[i, i+1) x [j, j+1)``,
  so its centre is at ``(i + 0.5, j + 0.5)`` and the optical axis lands on ``(W/2, H/2)``.
- ``fov`` is the full *vertical* field of view in radians: the angle between the rays
  through the middle of the top edge and of the bottom edge of the image. The horizontal
  field of view follows from the aspect ratio ``W / H``. (Scene files give degrees; they
  are converted where the file is read.)
- Perspective: ``u = W/2 + f x / d``, ``v = H/2 - f y / d`` with ``f = (H/2) / tan(fov/2)``
  pixels and ``d`` the depth. Orthographic: ``u = W/2 + (H / height) x``,
  ``v = H/2 - (H / height) y``, where ``height`` is the world-space height of the view
  (by default the height that the perspective view has at the target's distance, so that
  switching the projection keeps the target framed the same).

A camera is animatable: every parameter may carry a leading frame axis (``position`` of
shape (F, 3), ``fov`` of shape (F,), ...); :meth:`Camera.at` picks one frame's camera, and
parameters without the frame axis hold for every frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from animkit.errors import InputError
from animkit.typing import FloatArray

__all__ = ["Camera", "Projection"]

Projection = Literal["perspective", "orthographic"]
_PROJECTIONS = ("perspective", "orthographic")
_FOV = math.radians(40.0)
_FIT_FOV = math.radians(35.0)


def _param(value: ArrayLike, name: str, tail: tuple[int, ...]) -> FloatArray:
    """A float array of shape ``tail`` or ``(F,) + tail``; refuses anything else."""
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"camera.{name}: expected numbers, could not convert: {exc}") from None
    if a.shape != tail and (a.ndim != len(tail) + 1 or a.shape[1:] != tail):
        want = ", ".join(str(d) for d in tail)
        raise InputError(
            f"camera.{name}: expected shape ({want}) or (frames, {want})".replace(", )", ")")
            + f", found shape {a.shape}"
        )
    if not np.isfinite(a).all():
        raise InputError(f"camera.{name}: expected finite numbers, found {a}")
    a.setflags(write=False)
    return a


def _frames_of(a: FloatArray, tail: int) -> int | None:
    return int(a.shape[0]) if a.ndim > tail else None


@dataclass(frozen=True, eq=False, init=False)
class Camera:
    """A pinhole (perspective) or orthographic camera placed by look-at.

    Attributes:
        position: the camera's centre in world space, (3,) or (F, 3), world length unit.
        target: the point it looks at, (3,) or (F, 3). The optical axis runs from
            ``position`` to ``target``.
        up: the world direction that appears upwards in the image, (3,) or (F, 3); it
            need not be perpendicular to the view direction, only not parallel to it.
        fov: full vertical field of view, radians, () or (F,), in (0, pi).
        projection: ``"perspective"`` or ``"orthographic"``.
        height: orthographic only: the world-space height of the view, () or (F,), or
            None for ``2 * |target - position| * tan(fov / 2)``.
        near: the near clipping distance, world length unit (> 0). Geometry closer to the
            camera than this along the optical axis is cut away.
    """

    position: FloatArray
    target: FloatArray
    up: FloatArray
    fov: FloatArray
    projection: Projection
    height: FloatArray | None
    near: float

    def __init__(
        self,
        position: ArrayLike,
        target: ArrayLike = (0.0, 0.0, 0.0),
        up: ArrayLike = (0.0, 1.0, 0.0),
        fov: ArrayLike = _FOV,
        projection: Projection = "perspective",
        height: ArrayLike | None = None,
        near: float = 1e-3,
    ) -> None:
        pos = _param(position, "position", (3,))
        tgt = _param(target, "target", (3,))
        upv = _param(up, "up", (3,))
        fv = _param(fov, "fov", ())
        if projection not in _PROJECTIONS:
            raise InputError(
                f"camera.projection: expected one of {', '.join(_PROJECTIONS)}, "
                f"found {projection!r}"
            )
        hgt = None if height is None else _param(height, "height", ())
        counts = {
            name: n
            for name, n in (
                ("position", _frames_of(pos, 1)),
                ("target", _frames_of(tgt, 1)),
                ("up", _frames_of(upv, 1)),
                ("fov", _frames_of(fv, 0)),
                ("height", None if hgt is None else _frames_of(hgt, 0)),
            )
            if n is not None
        }
        if len(set(counts.values())) > 1:
            found = ", ".join(f"{k}: {v}" for k, v in counts.items())
            raise InputError(f"camera: animated parameters disagree on the frame count ({found})")
        if not (np.all(fv > 0.0) and np.all(fv < math.pi)):
            raise InputError(f"camera.fov: expected radians in (0, pi), found {fv}")
        if hgt is not None and not np.all(hgt > 0.0):
            raise InputError(f"camera.height: expected a positive world height, found {hgt}")
        near_f = float(near)
        if not (near_f > 0.0 and math.isfinite(near_f)):
            raise InputError(f"camera.near: expected a positive distance, found {near!r}")
        forward = tgt - pos
        dist = np.linalg.norm(forward, axis=-1)
        if np.any(dist <= 1e-12 * np.maximum(1.0, np.linalg.norm(pos, axis=-1))):
            frame = int(np.argmin(np.atleast_1d(dist)))
            raise InputError(
                f"camera: position and target coincide (frame {frame}); expected distinct points"
            )
        fwd = forward / dist[..., None]
        upn = upv / np.maximum(np.linalg.norm(upv, axis=-1), 1e-300)[..., None]
        side = np.linalg.norm(np.cross(fwd, upn), axis=-1)
        if np.any(side < 1e-9):
            frame = int(np.argmin(np.atleast_1d(side)))
            raise InputError(
                f"camera.up: expected a direction not parallel to the view direction "
                f"(frame {frame}), found up={upv if upv.ndim == 1 else upv[frame]}"
            )
        for name, value in (
            ("position", pos),
            ("target", tgt),
            ("up", upv),
            ("fov", fv),
            ("projection", projection),
            ("height", hgt),
            ("near", near_f),
        ):
            object.__setattr__(self, name, value)

    # ----------------------------------------------------------------------- frames
    @property
    def num_frames(self) -> int | None:
        """The length of the frame axis, or None for a camera that does not move."""
        for a, tail in ((self.position, 1), (self.target, 1), (self.up, 1), (self.fov, 0)):
            if a.ndim > tail:
                return int(a.shape[0])
        if self.height is not None and self.height.ndim > 0:
            return int(self.height.shape[0])
        return None

    @property
    def animated(self) -> bool:
        """True when some parameter carries a frame axis."""
        return self.num_frames is not None

    def at(self, frame: int) -> Camera:
        """The camera of one frame (itself when nothing is animated).

        Raises InputError when ``frame`` is outside the camera's frame axis.
        """
        n = self.num_frames
        if n is None:
            return self
        if not 0 <= frame < n:
            raise InputError(f"camera: frame {frame} requested, the camera has frames 0..{n - 1}")

        def pick(a: FloatArray, tail: int) -> FloatArray:
            return a[frame] if a.ndim > tail else a

        return Camera(
            pick(self.position, 1),
            pick(self.target, 1),
            pick(self.up, 1),
            pick(self.fov, 0),
            self.projection,
            None if self.height is None else pick(self.height, 0),
            self.near,
        )

    def key(self) -> tuple[object, ...]:
        """A hashable summary of a still camera's parameters (for caches)."""
        return (
            tuple(self.position.ravel().tolist()),
            tuple(self.target.ravel().tolist()),
            tuple(self.up.ravel().tolist()),
            tuple(self.fov.ravel().tolist()),
            self.projection,
            None if self.height is None else tuple(self.height.ravel().tolist()),
            self.near,
        )

    # ------------------------------------------------------------------- transforms
    def basis(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Unit ``right``, ``up`` and ``forward`` directions in world space, each (..., 3).

        ``forward`` points from the camera to the target; ``right = forward x up``
        normalized; the true up is ``right x forward``.
        """
        fwd = self.target - self.position
        fwd = fwd / np.linalg.norm(fwd, axis=-1, keepdims=True)
        right = np.cross(fwd, self.up)
        right = right / np.linalg.norm(right, axis=-1, keepdims=True)
        true_up = np.cross(right, fwd)
        return right, true_up, fwd

    def camera_to_world(self) -> FloatArray:
        """(..., 4, 4) camera_to_world: columns right, up, back (= -forward), position."""
        right, up, fwd = self.basis()
        pos = np.broadcast_to(self.position, right.shape)
        m = np.zeros((*right.shape[:-1], 4, 4))
        m[..., :3, 0] = right
        m[..., :3, 1] = up
        m[..., :3, 2] = -fwd
        m[..., :3, 3] = pos
        m[..., 3, 3] = 1.0
        return m

    def world_to_camera(self) -> FloatArray:
        """(..., 4, 4) world_to_camera, the inverse of :meth:`camera_to_world`."""
        c2w = self.camera_to_world()
        rot_t = np.swapaxes(c2w[..., :3, :3], -1, -2)
        m = np.zeros_like(c2w)
        m[..., :3, :3] = rot_t
        m[..., :3, 3] = -np.einsum("...ij,...j->...i", rot_t, c2w[..., :3, 3])
        m[..., 3, 3] = 1.0
        return m

    def view_height(self) -> FloatArray:
        """Orthographic view height in world units, () or (F,) (see ``height``)."""
        if self.height is not None:
            return self.height
        dist = np.linalg.norm(self.target - self.position, axis=-1)
        return 2.0 * dist * np.tan(0.5 * self.fov)

    def focal_pixels(self, size: tuple[int, int]) -> float:
        """Perspective focal length in pixels for an image ``size = (W, H)``: (H/2)/tan(fov/2).

        For an orthographic camera: pixels per world unit, ``H / height``. Still camera only.
        """
        h = check_size(size)[1]
        if self.animated:
            raise InputError("camera: focal_pixels needs a still camera; use camera.at(frame)")
        if self.projection == "perspective":
            return 0.5 * h / math.tan(0.5 * float(self.fov))
        return h / float(self.view_height())

    def project(self, points: ArrayLike, size: tuple[int, int]) -> tuple[FloatArray, FloatArray]:
        """Project world points onto the image of a still camera.

        Args:
            points: (..., 3) world positions.
            size: the image ``(W, H)`` in pixels.

        Returns:
            ``(pixels, depth)``: pixel coordinates (..., 2) as ``(u, v)`` (see the module
            notes) and the depth (...,) along the optical axis, world units (negative
            behind the camera; the pixels of such points are meaningless).
        """
        p = np.asarray(points, dtype=np.float64)
        if p.ndim < 1 or p.shape[-1] != 3:
            raise InputError(f"project: expected points of shape (..., 3), found {p.shape}")
        w, h = check_size(size)
        f = self.focal_pixels(size)
        w2c = self.world_to_camera()
        cam = p @ w2c[:3, :3].T + w2c[:3, 3]
        depth = -cam[..., 2]
        if self.projection == "perspective":
            with np.errstate(divide="ignore", invalid="ignore"):
                x = cam[..., 0] / depth
                y = cam[..., 1] / depth
        else:
            x, y = cam[..., 0], cam[..., 1]
        pixels = np.stack([0.5 * w + f * x, 0.5 * h - f * y], axis=-1)
        return pixels, depth

    # -------------------------------------------------------------------- framing
    @classmethod
    def fit(
        cls,
        points: ArrayLike,
        size: tuple[int, int] = (640, 480),
        direction: ArrayLike = (0.55, 0.35, 1.0),
        up: ArrayLike = (0.0, 1.0, 0.0),
        fov: float = _FIT_FOV,
        projection: Projection = "perspective",
        margin: float = 1.1,
    ) -> Camera:
        """A still camera that sees every point, looking along ``-direction``.

        Args:
            points: (..., 3) world points to frame (for example a motion's positions).
            size: the image ``(W, H)``, pixels; the aspect ratio decides the horizontal fit.
            direction: from the points' centre towards the camera (any length).
            up: world up. fov: vertical field of view, radians.
            margin: how much room to leave, >= 1 (1.1 leaves 10 %).

        The target is the centre of the points' bounding box; the camera backs off along
        ``direction`` until every point lies inside the image shrunk by ``margin``.
        """
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if p.shape[0] == 0 or not np.isfinite(p).all():
            raise InputError("Camera.fit: expected at least one finite (x, y, z) point")
        w, h = check_size(size)
        if not margin >= 1.0:
            raise InputError(f"Camera.fit: expected margin >= 1, found {margin}")
        back = np.asarray(direction, dtype=np.float64)
        if back.shape != (3,) or not np.linalg.norm(back) > 0:
            raise InputError(f"Camera.fit: expected a non-zero direction (x, y, z), found {back}")
        back = back / np.linalg.norm(back)
        lo, hi = p.min(axis=0), p.max(axis=0)
        centre = 0.5 * (lo + hi)
        probe = cls(centre + back, centre, up, fov, projection)
        right, true_up, fwd = probe.basis()
        rel = p - centre
        x = rel @ right
        y = rel @ true_up
        z = rel @ (-fwd)  # towards the camera
        tan_v = math.tan(0.5 * fov) / margin
        tan_h = tan_v * w / h
        extent = max(float(np.max(np.abs(y))), float(np.max(np.abs(x))) * h / w, 1e-9)
        if projection == "perspective":
            dist = float(np.max(np.maximum(z + np.abs(x) / tan_h, z + np.abs(y) / tan_v)))
            dist = max(dist, float(np.max(z)) + 1e-6 * extent, 1e-9)
            return cls(centre + dist * back, centre, up, fov, projection)
        dist = float(np.max(z)) + 2.0 * extent + 1e-9
        return cls(centre + dist * back, centre, up, fov, projection, height=2.0 * extent * margin)


def check_size(size: object) -> tuple[int, int]:
    """``(W, H)`` as two positive ints; InputError otherwise."""
    wanted = "size: expected (width, height) as whole numbers of pixels in 1..16384"
    if not isinstance(size, tuple | list) or len(size) != 2:
        raise InputError(f"{wanted}, found {size!r}")
    out = []
    for v in size:
        if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
            raise InputError(f"{wanted}, found {size!r}")
        if v != int(v) or not 1 <= int(v) <= 16384:
            raise InputError(f"{wanted}, found {size!r}")
        out.append(int(v))
    return out[0], out[1]
