"""The software renderer: frames of drawables in, (H, W, 3) uint8 images out.

No GPU and no display: triangles are z-buffered on the CPU by the compiled loops of
:mod:`animkit.render.raster`, at ``supersample x supersample`` samples per pixel and then
averaged down (antialiasing). The sky and the ground of a still camera are drawn once and
reused; each frame only redraws the 16 x 16-pixel tiles that its objects and their contact
shadows touch, so the cost of a frame follows what is in it, not the image size.

Shapes and units: images are (H, W, 3) uint8 RGB with row 0 at the top; sizes are
``(W, H)`` in pixels; positions are (..., 3) in the world's length unit; colours are RGB
in [0, 1] or colour strings. See :mod:`animkit.render.camera` for the camera conventions.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError
from animkit.render import _paths as raster
from animkit.render._settings import Ground, Lighting, OnionSkin, Sky, direction, unit_interval
from animkit.render._triangles import Triangles, as_items, gather, spans_of, to_screen
from animkit.render.camera import Camera, check_size
from animkit.render.image import draw_images, image_boxes, split_images
from animkit.render.shapes import (
    Drawable,
    SkeletonPose,
    SkeletonStyle,
    as_color,
    check_parents,
    resolve_style,
)

__all__ = [
    "Ground",
    "Lighting",
    "OnionSkin",
    "Renderer",
    "Sky",
    "render_frames",
]

Image: TypeAlias = NDArray[np.uint8]
_GROUND, _SKY, _LIGHTING = Ground(), Sky(), Lighting()  # the defaults (immutable)
_TILE = 16  # output pixels per side of the tiles that a frame redraws
FloatArray: TypeAlias = NDArray[np.float64]
Frame: TypeAlias = Drawable | Sequence[Drawable]


@dataclass
class _Ghost:
    drawables: Sequence[Drawable]
    alpha: float
    tint: NDArray[np.float32]
    amount: float


@dataclass
class _Background:
    key: tuple[object, ...]
    color: NDArray[np.float32]
    depth_key: NDArray[np.float32]
    uv: NDArray[np.float32]
    mask: NDArray[np.uint8]
    final: Image
    proj: FloatArray
    world_to_camera: FloatArray


@dataclass
class _Caches:
    """What a renderer derives from its settings once, and the buffers it draws into."""

    ground_params: FloatArray
    colors: NDArray[np.float32]
    key: FloatArray
    cast: float
    light: FloatArray
    work_c: NDArray[np.float32]
    work_k: NDArray[np.float32]
    dark: NDArray[np.float32]
    tiles: NDArray[np.uint8]
    shadow_c: NDArray[np.float32]  # one sample per pixel: the cast shadow's coverage
    shadow_k: NDArray[np.float32]
    ghost_c: NDArray[np.float32] | None = None  # allocated with the first ghost
    ghost_k: NDArray[np.float32] | None = None
    bg: _Background | None = None


@dataclass(frozen=True)
class Renderer:
    """Renders frames of drawables at one image size; keeps the background between frames.

    Immutable: its settings are fixed when it is made (what it derives from them and its
    buffers are made then too).

    Attributes:
        size: the image ``(W, H)`` in pixels.
        supersample: samples per pixel along each axis (1 = no antialiasing, 2 = 2x2, ...).
        ground: the ground plane, or None for none.
        sky: the background gradient.
        lighting: the lights.
    """

    size: tuple[int, int] = (640, 480)
    supersample: int = 2
    ground: Ground | None = field(default_factory=Ground)
    sky: Sky = field(default_factory=Sky)
    lighting: Lighting = field(default_factory=Lighting)
    _c: _Caches = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "size", check_size(self.size))
        s = self.supersample
        if not (isinstance(s, int | np.integer) and 1 <= int(s) <= 8):
            raise InputError(f"supersample: expected a whole number in 1..8, found {s!r}")
        s = int(s)
        object.__setattr__(self, "supersample", s)
        w, h = self.size
        if w * h * s * s > 64_000_000:
            raise InputError(
                f"size {w}x{h} with supersample {s}: expected at most 64 million samples"
            )
        ground_params, colors = self._pack_scene()
        li = self.lighting
        key = direction(li.key, "lighting.key")
        fill = direction(li.fill, "lighting.fill")
        if li.key_space not in ("world", "camera"):
            raise InputError(
                f"lighting.key_space: expected 'world' or 'camera', found {li.key_space!r}"
            )
        light = np.array(
            [*key, li.ambient, li.key_intensity, *fill, li.fill_intensity, li.specular],
            dtype=np.float64,
        )
        hs, ws = h * s, w * s
        caches = _Caches(
            ground_params,
            colors,
            key,
            unit_interval(li.shadow, "lighting.shadow"),
            light,
            np.empty((hs, ws, 3), np.float32),
            np.empty((hs, ws), np.float32),
            np.empty((h, w), np.float32),
            np.zeros((-(-h // _TILE), -(-w // _TILE)), np.uint8),
            np.empty((h, w, 3), np.float32),
            np.empty((h, w), np.float32),
        )
        object.__setattr__(self, "_c", caches)

    def _pack_scene(self) -> tuple[FloatArray, NDArray[np.float32]]:
        g = self.ground
        sky_top = as_color(self.sky.top, "sky.top")
        sky_hor = as_color(self.sky.horizon, "sky.horizon")
        if g is None:
            params = np.zeros(15)
            params[0:3] = (0.0, 1.0, 0.0)
            params[10] = 1.0
            return params, np.stack([sky_top, sky_hor, sky_hor, sky_hor, sky_hor])
        n = direction(g.up, "ground.up")
        ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
        t1 = ref - n * (ref @ n)
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(t1, n)  # for +y up: (t1, t2) = (x, z)
        if g.kind not in ("checker", "grid"):
            raise InputError(f"ground.kind: expected 'checker' or 'grid', found {g.kind!r}")
        tile = float(g.tile)
        if not (tile > 0.0 and math.isfinite(tile)):
            raise InputError(f"ground.tile: expected a positive length, found {g.tile!r}")
        if not math.isfinite(float(g.height)):
            raise InputError(f"ground.height: expected a finite number, found {g.height!r}")
        extent = 0.0 if g.extent is None else float(g.extent)
        if g.extent is not None and not (extent > 0.0 and math.isfinite(extent)):
            raise InputError(f"ground.extent: expected a positive length, found {g.extent!r}")
        line = unit_interval(g.line_width, "ground.line_width")
        unit_interval(g.shadow, "ground.shadow")
        if len(g.colors) != 2:
            raise InputError(f"ground.colors: expected two colours, found {g.colors!r}")
        a = as_color(g.colors[0], "ground.colors[0]")
        b = as_color(g.colors[1], "ground.colors[1]")
        params = np.array(
            [*n, float(g.height), *t1, *t2, tile, 0.0 if g.kind == "checker" else 1.0,
             extent, line, 1.0]
        )  # fmt: skip
        return params, np.stack([sky_top, sky_hor, a, b, b])

    # ------------------------------------------------------------------ background
    def _background(self, camera: Camera) -> _Background:
        key = camera.key()
        if self._c.bg is not None and self._c.bg.key == key:
            return self._c.bg
        w, h = self.size
        s = self.supersample
        right, up, fwd = camera.basis()
        f = camera.focal_pixels(self.size) * s
        proj = np.array(
            [f, 0.5 * w * s, 0.5 * h * s, 1.0 if camera.projection == "orthographic" else 0.0,
             camera.near]
        )  # fmt: skip
        cam = np.stack([right, up, fwd, camera.position]).astype(np.float64)
        if self._c.bg is not None:  # a moving camera: reuse the buffers
            color, depth_key, uv = self._c.bg.color, self._c.bg.depth_key, self._c.bg.uv
            mask, final = self._c.bg.mask, self._c.bg.final
        else:
            color = np.empty((h * s, w * s, 3), np.float32)
            depth_key = np.empty((h * s, w * s), np.float32)
            uv = np.empty((h * s, w * s, 2), np.float32)
            mask = np.empty((h * s, w * s), np.uint8)
            final = np.empty((h, w, 3), np.uint8)
        raster.ground_and_sky(
            cam, proj, self._c.ground_params, self._c.colors, color, depth_key, uv, mask
        )
        raster.downsample(color, s, final)
        self._c.bg = _Background(
            key, color, depth_key, uv, mask, final, proj, camera.world_to_camera()
        )
        return self._c.bg

    # ---------------------------------------------------------------------- frame
    def render(
        self,
        drawables: Frame,
        camera: Camera,
        *,
        ghosts: Sequence[_Ghost] = (),
    ) -> Image:
        """One image (H, W, 3) uint8 of ``drawables`` seen by a still ``camera``.

        ``drawables`` is one :class:`Mesh`, :class:`SkeletonPose` or :class:`ImagePlane`
        or a sequence of them.
        """
        if camera.animated:
            raise InputError("render: expected a still camera; use camera.at(frame)")
        others, images = split_images(drawables)
        items = as_items(others, "drawables")
        bg = self._background(camera)
        s = self.supersample
        tile = _TILE * s
        light = self._camera_light(bg.world_to_camera)
        frame = gather(items, bg.world_to_camera, bg.proj)
        ghost_sets = []
        for g in ghosts:
            gf = gather(as_items(g.drawables, "ghost"), bg.world_to_camera, bg.proj)
            if gf.tris.shape[0]:
                gf.colors[:, :3] = gf.colors[:, :3] * (1.0 - g.amount) + g.tint * g.amount
                ghost_sets.append((gf, np.float32(g.alpha)))
        blobs, boxes = self._shadows(items, bg)
        cast = self._cast_triangles(items, bg.world_to_camera, light)
        tiles = self._c.tiles
        tiles.fill(0)
        raster.mark_triangles(frame.tris, bg.proj, tiles, tile)
        for gf, _ in ghost_sets:
            raster.mark_triangles(gf.tris, bg.proj, tiles, tile)
        raster.mark_boxes(boxes, tiles, tile)
        raster.mark_triangles(cast, bg.proj, tiles, tile)
        planes = image_boxes(images, bg.world_to_camera, bg.proj, self._c.work_k.shape)
        if planes:
            raster.mark_boxes(np.stack([p[2] for p in planes]), tiles, tile)
        out = bg.final.copy()
        if not tiles.any():
            return out
        cw, kw = self._c.work_c, self._c.work_k
        spans = spans_of(tiles, tile, s)
        for y0, y1, x0, x1 in spans:
            np.copyto(cw[y0:y1, x0:x1], bg.color[y0:y1, x0:x1])
            np.copyto(kw[y0:y1, x0:x1], bg.depth_key[y0:y1, x0:x1])
            self._c.dark[y0 // s : y1 // s, x0 // s : x1 // s] = 0.0
        if blobs.shape[0]:
            raster.shadow_blobs(blobs, boxes, s, bg.uv, bg.mask, self._c.dark)
        if cast.shape[0]:
            self._cast_shadow(cast, light, bg.proj, spans, s)
        if blobs.shape[0] or cast.shape[0]:
            raster.apply_darkness(tiles, tile, s, cw, bg.mask, self._c.dark)
        if ghost_sets and (self._c.ghost_c is None or self._c.ghost_k is None):
            self._c.ghost_c = np.empty_like(cw)
            self._c.ghost_k = np.empty_like(kw)
        frame.draw(light, bg.proj, cw, kw)
        draw_images(planes, bg.proj, cw, kw)
        for gf, alpha in ghost_sets:
            assert self._c.ghost_c is not None and self._c.ghost_k is not None
            for y0, y1, x0, x1 in spans:
                self._c.ghost_k[y0:y1, x0:x1] = -np.inf
            gf.draw(light, bg.proj, self._c.ghost_c, self._c.ghost_k)
            raster.composite_ghost(tiles, tile, cw, kw, self._c.ghost_c, self._c.ghost_k, alpha)
        raster.downsample_tiles(tiles, tile, cw, s, out)
        return out

    def _cast_shadow(
        self,
        cast: FloatArray,
        light: FloatArray,
        proj: FloatArray,
        spans: list[tuple[int, int, int, int]],
        s: int,
    ) -> None:
        """Darken (in ``dark``, per output pixel) the ground that the projected casters
        cover: drawn at one sample per pixel, as the contact shadows are."""
        c = self._c
        for y0, y1, x0, x1 in spans:
            c.shadow_k[y0 // s : y1 // s, x0 // s : x1 // s] = -np.inf
        pixel_proj = proj.copy()
        pixel_proj[0:3] /= s
        Triangles.flat(cast).draw(light, pixel_proj, c.shadow_c, c.shadow_k, shade=False)
        for y0, y1, x0, x1 in spans:
            rows, cols = slice(y0 // s, y1 // s), slice(x0 // s, x1 // s)
            covered = c.shadow_k[rows, cols] > -np.inf
            np.maximum(c.dark[rows, cols], np.where(covered, c.cast, 0.0), out=c.dark[rows, cols])

    def _camera_light(self, world_to_camera: FloatArray) -> FloatArray:
        """The packed lights with the key's direction in camera space."""
        if self.lighting.key_space == "camera":
            return self._c.light
        light = self._c.light.copy()
        light[0:3] = world_to_camera[:3, :3] @ self._c.key
        return light

    def _cast_triangles(
        self, items: Sequence[Drawable], world_to_camera: FloatArray, light: FloatArray
    ) -> FloatArray:
        """The shadow casters' triangles projected along the key light onto the ground
        (camera space, (T, 3, 3)); none without a ground, a key light or casters."""
        none = np.zeros((0, 3, 3))
        g = self.ground
        if g is None or self._c.cast <= 0.0 or self.lighting.key_intensity <= 0.0:
            return none
        rot, off = world_to_camera[:3, :3], world_to_camera[:3, 3]
        n = rot @ self._c.ground_params[0:3]
        d = float(self._c.ground_params[3]) + float(n @ off)  # the plane n . x = d
        to_light = light[0:3]
        rise = float(n @ to_light)
        if rise < 0.05:  # the light at (or under) the horizon casts no usable shadow
            return none
        parts = [it.shadow_triangles(world_to_camera) for it in items]
        parts = [p for p in parts if p.shape[0]]
        if not parts:
            return none
        tris = np.concatenate(parts) if len(parts) > 1 else parts[0]
        # each corner slides down the light's ray onto the plane (corners below it stay)
        height = np.maximum(tris @ n - d, 0.0)
        out: FloatArray = tris - (height / rise)[..., None] * to_light
        return np.ascontiguousarray(out)

    def _shadows(
        self, items: Sequence[Drawable], bg: _Background
    ) -> tuple[FloatArray, NDArray[np.int64]]:
        g = self.ground
        none = np.zeros((0, 4)), np.zeros((0, 4), np.int64)
        if g is None or g.shadow <= 0.0:
            return none
        n = self._c.ground_params[0:3]
        height = float(self._c.ground_params[3])
        parts = [it.shadow_casters(n, height) for it in items]
        if not parts:
            return none
        centres = np.concatenate([p[0] for p in parts])
        if centres.shape[0] == 0:
            return none
        radius = np.concatenate([p[1] for p in parts])
        clear = np.maximum(np.concatenate([p[2] for p in parts]), 0.0)
        reach = np.concatenate([p[3] for p in parts])
        fade = np.clip(1.0 - clear / reach, 0.0, 1.0)
        strength = g.shadow * fade * fade
        keep = strength > 2e-3
        if not keep.any():
            return none
        centres, radius, clear, strength = centres[keep], radius[keep], clear[keep], strength[keep]
        radius = radius + 0.35 * clear
        t1 = self._c.ground_params[4:7]
        t2 = self._c.ground_params[7:10]
        u = centres @ t1
        v = centres @ t2
        blobs = np.stack([u, v, radius, strength], axis=1)
        # Screen boxes: the four corners of each blob's square on the ground.
        on_plane = u[:, None] * t1 + v[:, None] * t2 + height * n
        corners = on_plane[:, None, :] + radius[:, None, None] * np.array(
            [t1 + t2, t1 - t2, -t1 + t2, -t1 - t2]
        )
        w2c = bg.world_to_camera
        cc = corners @ w2c[:3, :3].T + w2c[:3, 3]
        ws, hs = self.size[0] * self.supersample, self.size[1] * self.supersample
        xy, behind = to_screen(cc, bg.proj)
        boxes = np.empty((blobs.shape[0], 4), np.int64)
        with np.errstate(invalid="ignore"):
            boxes[:, 0] = np.floor(np.clip(xy[..., 0].min(axis=1), -1, ws + 1)) - 1
            boxes[:, 1] = np.ceil(np.clip(xy[..., 0].max(axis=1), -1, ws + 1)) + 1
            boxes[:, 2] = np.floor(np.clip(xy[..., 1].min(axis=1), -1, hs + 1)) - 1
            boxes[:, 3] = np.ceil(np.clip(xy[..., 1].max(axis=1), -1, hs + 1)) + 1
        full = behind.any(axis=1)
        boxes[full] = (0, ws, 0, hs)
        np.clip(boxes[:, 0:2], 0, ws, out=boxes[:, 0:2])
        np.clip(boxes[:, 2:4], 0, hs, out=boxes[:, 2:4])
        visible = (boxes[:, 1] > boxes[:, 0]) & (boxes[:, 3] > boxes[:, 2])
        return np.ascontiguousarray(blobs[visible]), np.ascontiguousarray(boxes[visible])


def _skeleton_frames(
    positions: FloatArray, parents: NDArray[np.int64], style: SkeletonStyle
) -> Iterator[Sequence[Drawable]]:
    resolved = resolve_style(style, positions[0], parents)
    for f in range(positions.shape[0]):
        yield (SkeletonPose._trusted(positions[f], parents, style, resolved),)


def _frame_source(
    frames: object, parents: ArrayLike | None, style: SkeletonStyle | None
) -> tuple[Iterable[Any], int | None]:
    """The frames as an iterable of drawables (lazy) and their count when known."""
    if hasattr(frames, "skeleton") and hasattr(frames, "params"):
        motion: Any = frames
        sk = motion.skeleton
        pos = np.asarray(sk.fk(np.asarray(motion.params))[..., :3, 3], dtype=np.float64)
        return _frame_source(pos, sk.parents if parents is None else parents, style)
    if isinstance(frames, np.ndarray):
        arr = np.asarray(frames, dtype=np.float64)
        if arr.ndim == 4 and arr.shape[2:] == (4, 4):
            arr = arr[..., :3, 3]
        if arr.ndim != 3 or arr.shape[2] != 3:
            raise InputError(
                "frames: expected joint positions (F, J, 3), joint_to_world transforms "
                f"(F, J, 4, 4), or an iterable of drawables; found an array of shape {arr.shape}"
            )
        if arr.shape[0] == 0 or arr.shape[1] == 0:
            raise InputError(
                "frames: expected at least one frame of at least one joint, "
                f"found shape {arr.shape}"
            )
        if not np.isfinite(arr).all():
            f, j = (int(i) for i in np.argwhere(~np.isfinite(arr))[0, :2])
            raise InputError(
                f"frames[{f}][{j}]: expected finite joint positions, found {arr[f, j]}"
            )
        if parents is None:
            raise InputError(
                "parents: expected the (J,) parent indices that go with joint positions"
            )
        par = check_parents(parents, arr.shape[1])
        return _skeleton_frames(arr, par, style or SkeletonStyle()), arr.shape[0]
    if isinstance(frames, Iterable) and not isinstance(frames, str | bytes):
        n = len(frames) if isinstance(frames, Sequence) else None
        if n == 0:
            raise InputError("frames: expected at least one frame, found none")
        return frames, n
    raise InputError(
        "frames: expected joint positions (F, J, 3), transforms (F, J, 4, 4), a Motion, or an "
        f"iterable of frames of drawables; found {type(frames).__name__}"
    )


def _onion_window(
    frames: Iterable[Any], onion: OnionSkin
) -> Iterator[tuple[Any, list[tuple[int, Any]]]]:
    """Each frame with its neighbours ``(offset, frame)``, reading ahead only ``after*step``."""
    back, ahead = onion.before * onion.step, onion.after * onion.step
    window: deque[Any] = deque()
    first = 0  # index of window[0]
    count = 0

    def emit(cur: int) -> tuple[Any, list[tuple[int, Any]]]:
        near: list[tuple[int, Any]] = []
        for k in range(onion.before, 0, -1):
            j = cur - k * onion.step
            if j >= first:
                near.append((-k, window[j - first]))
        for k in range(onion.after, 0, -1):
            j = cur + k * onion.step
            if j < count:
                near.append((k, window[j - first]))
        return window[cur - first], near

    for item in frames:
        window.append(item)
        count += 1
        cur = count - 1 - ahead
        if cur >= 0:
            yield emit(cur)
            while first < cur + 1 - back:
                window.popleft()
                first += 1
    for cur in range(max(count - ahead, 0), count):
        yield emit(cur)
        while first < cur + 1 - back:
            window.popleft()
            first += 1


def _check_onion(onion: OnionSkin) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    for name in ("before", "after", "step"):
        v = getattr(onion, name)
        lo = 1 if name == "step" else 0
        if not (isinstance(v, int) and lo <= v <= 1000):
            raise InputError(f"onion.{name}: expected a whole number in {lo}..1000, found {v!r}")
    unit_interval(onion.opacity, "onion.opacity")
    unit_interval(onion.tint, "onion.tint")
    return as_color(onion.tint_before, "onion.tint_before"), as_color(
        onion.tint_after, "onion.tint_after"
    )


def render_frames(
    frames: object,
    camera: Camera,
    size: tuple[int, int] = (640, 480),
    *,
    parents: ArrayLike | None = None,
    style: SkeletonStyle | None = None,
    supersample: int = 2,
    ground: Ground | None = _GROUND,
    sky: Sky = _SKY,
    lighting: Lighting = _LIGHTING,
    onion: OnionSkin | None = None,
) -> Iterator[Image]:
    """Render frames lazily: one (H, W, 3) uint8 RGB image per frame, row 0 at the top.

    Args:
        frames: one of
            - joint world positions (F, J, 3) or joint_to_world transforms (F, J, 4, 4),
              with ``parents`` (J,) (-1 for a root), drawn as skeletons in ``style``;
            - a Motion (``.skeleton`` with ``fk`` and ``parents``, ``.params`` (F, P));
            - an iterable (a generator is fine) whose items are the frames: each a
              :class:`Mesh`, a :class:`SkeletonPose`, or a sequence of them.
        camera: a still camera, or an animated one whose frame ``i`` draws frame ``i``.
        size: the image ``(W, H)`` in pixels.
        supersample: antialiasing samples per pixel along each axis.
        ground, sky, lighting: the setting (``ground=None`` draws no ground).
        onion: ghosts of neighbouring frames (see :class:`OnionSkin`), or None.

    Frames are rendered one at a time as the iterator is consumed; nothing is kept but
    the onion skin's window of neighbouring frames' drawables. Bad input raises
    :class:`InputError` here, before any frame is drawn; an iterable that turns out to
    be empty raises it when the iterator is exhausted.
    """
    if not isinstance(camera, Camera):
        raise InputError(
            f"camera: expected an animkit.render.Camera, found {type(camera).__name__}"
        )
    renderer = Renderer(check_size(size), supersample, ground, sky, lighting)
    source, count = _frame_source(frames, parents, style)
    n_cam = camera.num_frames
    if n_cam is not None and count is not None and n_cam < count:
        raise InputError(
            f"camera: expected an animated camera with at least {count} frames, "
            f"found {camera.num_frames}"
        )
    tints = _check_onion(onion) if onion is not None else None
    return _render_iter(renderer, source, camera, onion, tints)


def _render_iter(
    renderer: Renderer,
    source: Iterable[Any],
    camera: Camera,
    onion: OnionSkin | None,
    tints: tuple[NDArray[np.float32], NDArray[np.float32]] | None,
) -> Iterator[Image]:
    n = 0
    if onion is None or tints is None:
        for i, frame in enumerate(source):
            yield renderer.render(frame, camera.at(i))
            n += 1
    else:
        for i, (frame, near) in enumerate(_onion_window(source, onion)):
            ghosts = []
            for offset, g in near:
                k = abs(offset)
                total = onion.before if offset < 0 else onion.after
                alpha = onion.opacity * (1.0 - (k - 1) / max(total, 1))
                tint = tints[0] if offset < 0 else tints[1]
                ghosts.append(
                    _Ghost(
                        as_items(split_images(g)[0], f"frames[{i + offset * onion.step}]"),
                        alpha,
                        tint,
                        onion.tint,
                    )
                )
            yield renderer.render(frame, camera.at(i), ghosts=ghosts)
            n += 1
    if n == 0:
        raise InputError("frames: expected at least one frame, found none")
