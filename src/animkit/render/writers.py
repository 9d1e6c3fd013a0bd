"""Writing rendered frames: a folder of PNG images, an animated GIF, an MP4 video.

Frames are (H, W, 3) uint8 RGB images, row 0 at the top, all of one size. They stream:
each frame is encoded and written as it arrives and then dropped, so memory does not grow
with the number of frames. Output goes to a temporary name beside the target (a hidden
``.NAME.*`` file or folder) and is moved onto the real name only when the last frame is
written; an exception or a KeyboardInterrupt in between removes the temporary output, so
a partial video or an incomplete folder never appears under the real name.

The kind of output follows the path: ``.mp4`` (H.264 through the ffmpeg binary that the
``imageio-ffmpeg`` wheel ships), ``.gif`` (palette per frame, looping), or a path with no
suffix (or an existing folder) for a folder of ``frame_000000.png``, ``frame_000001.png``...
"""

from __future__ import annotations

import collections
import contextlib
import fractions
import importlib
import io
import math
import os
import re
import shutil
import struct
import subprocess
import tempfile
import threading
import zlib
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType
from typing import IO, Any, Literal

import numpy as np
from numpy.typing import NDArray

from animkit._files import keep_attributes, write_target
from animkit.errors import AnimkitError, InputError
from animkit.render.progress import Progress

__all__ = [
    "FrameWriter",
    "GifWriter",
    "Mp4Writer",
    "PngFolderWriter",
    "Progress",
    "encode_png",
    "open_writer",
    "output_kind",
    "write_video",
]

OutputKind = Literal["mp4", "gif", "png"]
PngEncoder = Literal["zlib", "pillow"]
FRAME_NAME = "frame_{:06d}.png"
_FRAME_RE = re.compile(r"frame_\d{6,}\.png")


# ------------------------------------------------------------------------------ PNG
def encode_png(
    image: NDArray[np.uint8], *, compress_level: int = 1, encoder: PngEncoder = "zlib"
) -> bytes:
    """The bytes of a PNG file (8-bit RGB) holding ``image`` (H, W, 3) uint8.

    ``encoder="zlib"`` filters every row with PNG's *Sub* filter (each byte minus the
    byte one pixel to its left, which turns the flat colours of a rendering into zeros)
    and deflates with ``zlib`` at ``compress_level``: about twice as fast as Pillow's
    encoder on rendered frames, and a little smaller at level 1. ``encoder="pillow"``
    uses Pillow, which tries four filters on every row.
    """
    if encoder == "pillow":
        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(image).save(buf, format="PNG", compress_level=compress_level)
        return buf.getvalue()
    h, w, _ = image.shape
    rows = image.reshape(h, w * 3)
    filtered = np.empty((h, w * 3 + 1), np.uint8)
    filtered[:, 0] = 1  # filter type Sub
    filtered[:, 1:4] = rows[:, :3]
    np.subtract(rows[:, 3:], rows[:, :-3], out=filtered[:, 4:])
    idat = zlib.compress(filtered.data, compress_level)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data))
            + kind
            + data
            + struct.pack(">I", zlib.crc32(data, zlib.crc32(kind)) & 0xFFFFFFFF)
        )

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)  # 8-bit RGB, no interlace
    return (
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")
    )


# -------------------------------------------------------------------------- writers
def output_kind(path: str | os.PathLike[str]) -> OutputKind:
    """``"mp4"``, ``"gif"`` or ``"png"`` (a folder) for an output path; InputError otherwise."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".mp4":
        return "mp4"
    if suffix == ".gif":
        return "gif"
    if suffix == "" or p.is_dir() or str(path).endswith(("/", os.sep)):
        return "png"
    raise InputError(
        f"{p}: expected an output ending in .mp4 or .gif, or a folder (no suffix) for PNG "
        f"frames; found the suffix {p.suffix!r}"
    )


def _check_fps(fps: float) -> float:
    try:
        f = float(fps)
    except (TypeError, ValueError):
        f = math.nan
    if not (f > 0.0 and math.isfinite(f) and f <= 1000.0):
        raise InputError(f"fps: expected frames per second in (0, 1000], found {fps!r}")
    return f


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _parent(path: Path) -> Path:
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{path}: the folder {folder} does not exist")
    return folder


class FrameWriter:
    """Base of the writers: validates frames, writes to a temporary name, commits at the end.

    Use as a context manager, or call :meth:`write` for each frame and then :meth:`close`
    (or :meth:`abort` to throw everything away)::

        with open_writer("walk.mp4", fps=30) as out:
            for image in render_frames(...):
                out.write(image)
    """

    def __init__(self, path: str | os.PathLike[str], fps: float) -> None:
        self.path = Path(path)
        self.fps = _check_fps(fps)
        self.frames = 0
        self.shape: tuple[int, int, int] | None = None
        self._finished = False

    # subclass hooks
    def _begin(self, height: int, width: int) -> None:
        raise NotImplementedError

    def _write(self, frame: NDArray[np.uint8]) -> None:
        raise NotImplementedError

    def _commit(self) -> None:
        raise NotImplementedError

    def _discard(self) -> None:
        raise NotImplementedError

    def write(self, frame: object) -> None:
        """Encode and write one (H, W, 3) uint8 frame (the same size as the first one)."""
        if self._finished:
            raise AnimkitError(f"{self.path}: the writer is already closed")
        a = np.asarray(frame)
        if self.shape is None:
            if a.dtype != np.uint8 or a.ndim != 3 or a.shape[2] != 3 or 0 in a.shape:
                raise InputError(
                    f"frames[0]: expected an (H, W, 3) uint8 RGB image, found shape {a.shape} "
                    f"of {a.dtype}"
                )
            self._begin(a.shape[0], a.shape[1])
            self.shape = (a.shape[0], a.shape[1], 3)
        elif a.shape != self.shape or a.dtype != np.uint8:
            raise InputError(
                f"frames[{self.frames}]: expected an {self.shape} uint8 image like the first "
                f"frame, found shape {a.shape} of {a.dtype}"
            )
        self._write(np.ascontiguousarray(a))
        self.frames += 1

    def close(self) -> Path:
        """Finish the file and move it onto its real name; returns that path.

        A writer that received no frame writes nothing and raises InputError.
        """
        if self._finished:
            return self.path
        if self.frames == 0:
            self.abort()
            raise InputError(f"{self.path}: expected at least one frame, found none")
        try:
            self._commit()
        except BaseException:
            self.abort()
            raise
        self._finished = True
        return self.path

    def abort(self) -> None:
        """Remove the temporary output; the real name is left as it was."""
        if not self._finished:
            self._finished = True
            self._discard()

    def __enter__(self) -> FrameWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


class _TempFile(FrameWriter):
    """A writer whose output is one file: written to ``.NAME.XXXX.suffix`` beside it."""

    def __init__(self, path: str | os.PathLike[str], fps: float) -> None:
        super().__init__(path, fps)
        _parent(self.path)
        if self.path.is_dir():
            raise InputError(f"{self.path}: expected a file name, found a folder")
        self.target = write_target(self.path)  # a symlink: the file it points to
        fd, tmp = tempfile.mkstemp(
            prefix=f".{self.target.name}.", suffix=self.path.suffix, dir=_parent(self.target)
        )
        os.close(fd)
        self.tmp = Path(tmp)  # private (0600) until it is complete

    def _move(self) -> None:
        try:
            old: os.stat_result | None = self.target.stat()
        except FileNotFoundError:
            old = None
        keep_attributes(self.tmp, old)  # the mode (and owner) of the file it replaces
        os.replace(self.tmp, self.target)

    def _discard(self) -> None:
        self.tmp.unlink(missing_ok=True)


class PngFolderWriter(FrameWriter):
    """A folder of ``frame_000000.png``, ``frame_000001.png``, ... (8-bit RGB).

    The frames go into a hidden temporary folder beside the target, renamed onto it at the
    end. An existing target folder is replaced only if it is empty or holds nothing but
    frame files of this form; anything else there is refused before rendering starts.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        fps: float = 24.0,
        *,
        compress_level: int = 1,
        encoder: PngEncoder = "zlib",
    ) -> None:
        super().__init__(path, fps)
        if not (isinstance(compress_level, int) and 0 <= compress_level <= 9):
            raise InputError(f"compress_level: expected 0..9, found {compress_level!r}")
        if encoder not in ("zlib", "pillow"):
            raise InputError(f"encoder: expected 'zlib' or 'pillow', found {encoder!r}")
        self.compress_level = compress_level
        self.encoder: PngEncoder = encoder
        folder = _parent(self.path)
        self._check_target()
        self.tmp = Path(
            tempfile.mkdtemp(prefix=f".{self.path.name}.", suffix=".partial", dir=folder)
        )
        os.chmod(self.tmp, 0o777 & ~_umask())

    def _check_target(self) -> None:
        p = self.path
        if p.exists() and not p.is_dir():
            raise InputError(f"{p}: expected a folder for PNG frames, found a file")
        if p.is_dir():
            others = [e.name for e in os.scandir(p) if not _FRAME_RE.fullmatch(e.name)]
            if others:
                shown = ", ".join(sorted(others)[:3]) + (" ..." if len(others) > 3 else "")
                raise InputError(
                    f"{p}: expected an empty folder or one of frame_NNNNNN.png files to "
                    f"replace, found other entries ({shown})"
                )

    def _begin(self, height: int, width: int) -> None:
        pass

    def _write(self, frame: NDArray[np.uint8]) -> None:
        data = encode_png(frame, compress_level=self.compress_level, encoder=self.encoder)
        (self.tmp / FRAME_NAME.format(self.frames)).write_bytes(data)

    def _commit(self) -> None:
        self._check_target()
        if self.path.is_dir():
            old = Path(
                tempfile.mkdtemp(prefix=f".{self.path.name}.", suffix=".old", dir=self.path.parent)
            )
            os.rmdir(old)
            os.rename(self.path, old)
            os.rename(self.tmp, self.path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(self.tmp, self.path)

    def _discard(self) -> None:
        shutil.rmtree(self.tmp, ignore_errors=True)


class GifWriter(_TempFile):
    """An animated, looping GIF; each frame gets its own 256-colour palette (Pillow).

    Frame delays are whole hundredths of a second, rounded so that the average rate is
    ``fps``. Browsers slow delays below 2/100 s down, so keep GIFs at 50 fps or less.
    """

    def __init__(self, path: str | os.PathLike[str], fps: float = 24.0, *, loop: int = 0) -> None:
        if not (isinstance(loop, int) and 0 <= loop <= 65535):
            raise InputError(f"loop: expected 0 (forever) .. 65535, found {loop!r}")
        super().__init__(path, fps)
        self.loop = loop
        self._fh: IO[bytes] | None = None

    def _begin(self, height: int, width: int) -> None:
        if width > 65535 or height > 65535:
            raise InputError(f"GIF: expected a size up to 65535 pixels, found {width}x{height}")
        self._fh = open(self.tmp, "wb")  # noqa: SIM115 - closed in _commit/_discard
        screen = struct.pack("<HHBBB", width, height, 0x70, 0, 0)  # no global palette
        loop = b"\x21\xff\x0bNETSCAPE2.0\x03\x01" + struct.pack("<H", self.loop) + b"\x00"
        self._fh.write(b"GIF89a" + screen + loop)

    def _write(self, frame: NDArray[np.uint8]) -> None:
        from PIL import Image

        assert self._fh is not None
        img = Image.fromarray(frame).quantize(256, method=Image.Quantize.MEDIANCUT)
        buf = io.BytesIO()
        img.save(buf, format="GIF")
        k = self.frames
        delay = round(100 * (k + 1) / self.fps) - round(100 * k / self.fps)
        control = b"\x21\xf9\x04\x04" + struct.pack("<H", max(delay, 1)) + b"\x00\x00"
        self._fh.write(control + _gif_image_block(buf.getvalue()))

    def _commit(self) -> None:
        assert self._fh is not None
        self._fh.write(b"\x3b")
        self._fh.close()
        self._move()

    def _discard(self) -> None:
        fh, self._fh = self._fh, None
        try:
            if fh is not None:
                with contextlib.suppress(OSError):  # a failed flush: the file goes anyway
                    fh.close()
        finally:
            super()._discard()


def _gif_image_block(data: bytes) -> bytes:
    """From a one-frame GIF file: its image descriptor with the palette as a local colour
    table, followed by the LZW image data (everything a frame of an animation needs)."""
    if data[:6] not in (b"GIF87a", b"GIF89a"):
        raise AnimkitError("GIF: Pillow wrote an unexpected file header")
    packed = data[10]
    pos = 13
    table = b""
    bits = 0
    if packed & 0x80:
        bits = packed & 0x07
        n = 3 << (bits + 1)
        table = data[pos : pos + n]
        pos += n
    while pos < len(data):
        kind = data[pos]
        if kind == 0x21:  # an extension: skip its sub-blocks
            pos += 2
            while data[pos]:
                pos += data[pos] + 1
            pos += 1
        elif kind == 0x2C:
            left, top, w, h, ipacked = struct.unpack("<HHHHB", data[pos + 1 : pos + 10])
            pos += 10
            if ipacked & 0x80:  # the frame carries its own table: keep it
                bits = ipacked & 0x07
                n = 3 << (bits + 1)
                table = data[pos : pos + n]
                pos += n
            start = pos
            pos += 1  # LZW minimum code size
            while data[pos]:
                pos += data[pos] + 1
            pos += 1
            flags = 0x80 | (ipacked & 0x40) | bits
            return b"\x2c" + struct.pack("<HHHHB", left, top, w, h, flags) + table + data[start:pos]
        else:
            break
    raise AnimkitError("GIF: Pillow wrote a file without an image")


class Mp4Writer(_TempFile):
    """An H.264 MP4 (yuv420p, playable everywhere), encoded by the ffmpeg binary that the
    ``imageio-ffmpeg`` wheel ships (or ``$IMAGEIO_FFMPEG_EXE``); frames are piped to it
    as they come.

    Args:
        quality: 0 (smallest) .. 10 (best), imageio-ffmpeg's scale.
    H.264 in yuv420p needs an even width and height; other sizes are refused. The video
    is moved onto its name only when ffmpeg exits with success: a failure to finish it
    (a full disk: "Error writing trailer") raises AnimkitError with ffmpeg's last message
    and leaves the old file as it was.
    """

    def __init__(
        self, path: str | os.PathLike[str], fps: float = 24.0, *, quality: float = 7.0
    ) -> None:
        q = float(quality)
        if not 0.0 <= q <= 10.0:
            raise InputError(f"quality: expected 0..10, found {quality!r}")
        try:
            self._ffmpeg: Any = importlib.import_module("imageio_ffmpeg")
        except ImportError:  # pragma: no cover - a core dependency
            raise AnimkitError("MP4 output needs the imageio-ffmpeg package") from None
        super().__init__(path, fps)
        self.quality = q
        self._proc: subprocess.Popen[bytes] | None = None
        self._log: collections.deque[str] = collections.deque(maxlen=20)
        self._reader: threading.Thread | None = None

    def _command(self, width: int, height: int) -> list[str]:
        rate = fractions.Fraction(self.fps).limit_denominator(1_000_000)
        crf = int((1.0 - self.quality / 10.0) * 51)  # libx264: 0 best .. 51 worst
        return [
            self._ffmpeg.get_ffmpeg_exe(),
            "-y", "-f", "rawvideo", "-vcodec", "rawvideo", "-s", f"{width}x{height}",
            "-pix_fmt", "rgb24", "-r", str(rate), "-i", "-", "-an",
            "-vcodec", "libx264", "-pix_fmt", "yuv420p", "-crf", str(crf),
            "-v", "error", "-movflags", "+faststart", str(self.tmp),
        ]  # fmt: skip

    def _begin(self, height: int, width: int) -> None:
        if width % 2 or height % 2:
            raise InputError(
                f"{self.path}: MP4 (H.264, yuv420p) expected an even width and height, "
                f"found {width}x{height}"
            )
        try:
            self._proc = subprocess.Popen(
                self._command(width, height),
                stdin=subprocess.PIPE,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                process_group=0,  # the terminal's Ctrl-C is ours to handle, not ffmpeg's
            )
        except (OSError, RuntimeError) as exc:
            raise AnimkitError(f"{self.path}: cannot start ffmpeg: {exc}") from None
        self._reader = threading.Thread(target=self._read_log, daemon=True)
        self._reader.start()

    def _read_log(self) -> None:
        assert self._proc is not None and self._proc.stderr is not None
        for line in self._proc.stderr:
            text = line.decode("utf-8", "replace").strip()
            if text:
                self._log.append(text)

    def _end_log(self, proc: subprocess.Popen[bytes]) -> None:
        """After ffmpeg exited: the rest of its messages read, its pipe closed."""
        if self._reader is not None:
            self._reader.join(timeout=5.0)
            self._reader = None
        if proc.stderr is not None:
            proc.stderr.close()

    def _failure(self, what: str) -> AnimkitError:
        errors = [m for m in self._log if "rror" in m and not m.startswith("Conversion failed")]
        said = f": {(errors or list(self._log))[-1]}" if self._log else ""
        return AnimkitError(f"{self.path}: {what}{said}; the video was not written")

    def _write(self, frame: NDArray[np.uint8]) -> None:
        assert self._proc is not None and self._proc.stdin is not None
        try:
            self._proc.stdin.write(frame.data)
        except OSError:
            proc, self._proc = self._proc, None
            code = proc.wait()
            with contextlib.suppress(OSError):
                if proc.stdin is not None:
                    proc.stdin.close()
            self._end_log(proc)
            raise self._failure(f"ffmpeg stopped (exit status {code})") from None

    def _commit(self) -> None:
        proc, self._proc = self._proc, None
        assert proc is not None and proc.stdin is not None
        with contextlib.suppress(OSError):  # it stopped reading: its exit status says why
            proc.stdin.close()
        code = proc.wait()
        self._end_log(proc)
        if code != 0:
            raise self._failure(f"ffmpeg could not finish the video (exit status {code})")
        self._move()

    def _discard(self) -> None:
        proc, self._proc = self._proc, None
        if proc is not None:
            with contextlib.suppress(OSError):
                proc.kill()
            with contextlib.suppress(OSError):
                if proc.stdin is not None:
                    proc.stdin.close()
            proc.wait()
            self._end_log(proc)
        super()._discard()


def open_writer(path: str | os.PathLike[str], fps: float = 24.0, **options: Any) -> FrameWriter:
    """The writer that ``path`` asks for (see :func:`output_kind`); nothing is rendered yet.

    ``options`` go to the writer: ``compress_level``, ``encoder`` (PNG folder), ``loop``
    (GIF), ``quality`` (MP4). Bad paths and options raise InputError here.
    """
    kind = output_kind(path)
    cls = {"mp4": Mp4Writer, "gif": GifWriter, "png": PngFolderWriter}[kind]
    try:
        return cls(path, fps, **options)
    except TypeError as exc:
        raise InputError(f"{path}: bad option for a {kind} writer: {exc}") from None


def write_video(
    path: str | os.PathLike[str],
    frames: Iterable[NDArray[np.uint8]],
    fps: float = 24.0,
    *,
    total: int | None = None,
    progress: bool | None = None,
    **options: Any,
) -> Path:
    """Write frames to ``path``: ``.mp4``, ``.gif``, or a folder of PNG files.

    Args:
        path: the output; its suffix chooses the writer (see :func:`output_kind`).
        frames: (H, W, 3) uint8 images, consumed one at a time (a generator such as
            :func:`~animkit.render.render_frames` streams without holding the frames).
        fps: frames per second of the video.
        total: the number of frames, when known, for the progress bar.
        progress: True shows a progress bar on stderr, False never; None (the default)
            shows it on a terminal once the render has taken more than half a second.
        options: passed to the writer (see :func:`open_writer`).

    Returns the path written. Nothing appears under ``path`` unless every frame was
    written: an exception (or Ctrl-C) while rendering or writing removes the temporary
    output and is re-raised. No frames at all raises InputError.
    """
    writer = open_writer(path, fps, **options)
    bar = Progress(total, progress)
    try:
        for frame in frames:
            writer.write(frame)
            bar.update()
        return writer.close()
    except BaseException:
        writer.abort()
        raise
    finally:
        bar.close()
