"""URDF visual geometry: the ``<visual>`` meshes (STL, OBJ, DAE, read by ``trimesh``; DAE
through ``pycollada``) and primitives (box, cylinder, sphere) of every link, in the link's
frame, for the renderer and the glTF exporter.

    visuals = ak.io.load_urdf_visuals("panda.urdf")     # () when no visual file is present
    {v.link for v in visuals}                            # the links that have geometry

Where mesh files may be (hostile-input rule: nothing outside the model's folder is opened):

- ``package://NAME/path``: ``path`` inside the nearest folder named ``NAME`` that holds the
  URDF (example-robot-data's ``package://example-robot-data/robots/...``); a package not
  among the URDF's folders is not present.
- a relative file name (or ``file:`` URI): inside the URDF's own folder.

An absolute path, a ``..`` component, a NUL, another URI scheme, a symlink leading out of
that folder, a device, FIFO or folder, or a file larger than :data:`MAX_MESH_BYTES` is
refused with a :class:`~animkit.errors.FileFormatError` ``panda.urdf:12: link 'l0':
visual mesh 'x.stl': ...``; so is a mesh the reader cannot read, and more than
:data:`MAX_VISUAL_FACES` triangles in all. A mesh file that is not there is skipped (the
figure is then drawn as a stick figure where it has no geometry). The file's bytes are read
by animkit and handed to the reader as a stream, so a mesh cannot make it open another
file (textures are not loaded). The ``scale`` attribute and the visual's ``<origin>`` are
applied; the colour is the mesh's material's, else the URDF ``<material><color rgba>``.
"""

from __future__ import annotations

import functools
import io
import math
import os
import re
import urllib.parse
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from animkit.errors import FileFormatError, InputError
from animkit.io.urdf import URDFDocument, rpy_matrix
from animkit.typing import FloatArray

__all__ = ["MAX_MESH_BYTES", "MAX_VISUAL_FACES", "LinkVisual", "load_urdf_visuals"]

#: Largest mesh file read.
MAX_MESH_BYTES = 64 * 1024 * 1024
#: Most triangles of all the visual meshes of one URDF.
MAX_VISUAL_FACES = 4_000_000
_MAX_URDF_BYTES = 64 * 1024 * 1024
_DEFAULT_COLOR = (0.72, 0.72, 0.75)
_SUFFIXES = {".stl": "stl", ".obj": "obj", ".dae": "dae"}


@dataclass(frozen=True)
class LinkVisual:
    """One visual of a link, as a triangle mesh in the link's frame.

    Attributes:
        link: the link's name (the skeleton joint of :func:`animkit.io.load_urdf`).
        vertices: (V, 3) positions in the link's frame, metres (scale and origin applied).
        normals: (V, 3) unit vertex normals.
        faces: (F, 3) int64 vertex indices, counter-clockwise seen from outside.
        color: (3,) RGB in [0, 1].
        source: the mesh file (or ``"box"``, ``"cylinder"``, ``"sphere"``).
    """

    link: str
    vertices: FloatArray
    normals: FloatArray
    faces: NDArray[np.int64]
    color: tuple[float, float, float]
    source: str


def _numbers(doc: URDFDocument, el: ET.Element, attr: str, default: str, count: int) -> FloatArray:
    text = el.get(attr, default)
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) and abs(v) <= 1e12 for v in values):
        raise doc.error(el, f"{attr}={text[:40]!r}: expected {count} finite numbers")
    return np.array(values)


def _origin(doc: URDFDocument, visual: ET.Element) -> FloatArray:

    m = np.eye(4)
    origin = visual.find("origin")
    if origin is not None:
        rpy = _numbers(doc, origin, "rpy", "0 0 0", 3)
        m[:3, :3] = rpy_matrix(*rpy)
        m[:3, 3] = _numbers(doc, origin, "xyz", "0 0 0", 3)
    return m


def _package_root(urdf_dir: Path, name: str) -> Path | None:
    for folder in (urdf_dir, *urdf_dir.parents):
        if folder.name == name:
            return folder
    return None


def _mesh_file(doc: URDFDocument, el: ET.Element, where: str, urdf_dir: Path) -> Path | None:
    """The mesh file ``filename`` names, inside its allowed folder; None when absent."""
    name = el.get("filename")
    if not name:
        raise doc.error(el, f"{where}: <mesh> needs a filename")
    shown = name[:80]
    if "\x00" in name:
        raise doc.error(el, f"{where}: {shown!r}: a file name cannot hold a NUL character")
    if name.startswith("package://"):
        package, _, rest = name[len("package://") :].partition("/")
        root = _package_root(urdf_dir.resolve(), package)
        if root is None:
            return None  # a package that is not installed around this URDF: not present
    else:
        rest = name[len("file://") :] if name.startswith("file://") else name
        if re.match(r"[A-Za-z][A-Za-z0-9+.-]*:", rest):
            raise doc.error(el, f"{where}: {shown!r}: only package:// and relative paths are read")
        root = urdf_dir.resolve()
    rest = urllib.parse.unquote(rest)
    if Path(rest).is_absolute() or rest.startswith(("/", "\\")):
        raise doc.error(el, f"{where}: {shown!r}: an absolute path; expected one inside {root}")
    if any(part == ".." for part in re.split(r"[\\/]", rest)):
        raise doc.error(el, f"{where}: {shown!r}: '..' leads out of {root}")
    try:
        resolved = (root / rest).resolve(strict=True)
    except FileNotFoundError:
        return None
    except (OSError, RuntimeError) as exc:
        raise doc.error(el, f"{where}: {shown!r}: cannot read: {exc}") from None
    if not resolved.is_relative_to(root):
        raise doc.error(el, f"{where}: {shown!r} leads out of {root} (a symlink)")
    return resolved


def _read(doc: URDFDocument, el: ET.Element, where: str, path: Path, limit: int) -> bytes:
    import stat

    try:
        info = os.lstat(path)
    except OSError as exc:
        raise doc.error(el, f"{where}: cannot read {path.name!r}: {exc.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        raise doc.error(el, f"{where}: {path.name!r} is not a regular file")
    if info.st_size > limit:
        raise doc.error(el, f"{where}: {path.name!r}: {info.st_size} bytes, at most {limit}")
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
        with os.fdopen(fd, "rb") as f:
            return f.read(limit + 1)[:limit]
    except OSError as exc:
        raise doc.error(el, f"{where}: cannot read {path.name!r}: {exc.strerror}") from None


def _trimesh_of(doc: URDFDocument, el: ET.Element, where: str, path: Path, data: bytes) -> Any:
    try:
        import trimesh
    except ImportError:
        raise InputError(
            "reading URDF visual meshes needs trimesh (pip install 'animkit[meshes]')"
        ) from None
    kind = _SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise doc.error(
            el,
            f"{where}: {path.name!r}: expected an .stl, .obj or .dae mesh, found {path.suffix!r}",
        )
    try:
        mesh = trimesh.load(io.BytesIO(data), file_type=kind, force="mesh", process=False)
    except Exception as exc:  # the reader's own errors, of any class: located here
        message = str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__
        raise doc.error(el, f"{where}: {path.name!r}: cannot read the mesh: {message}") from None
    if len(getattr(mesh, "faces", ())) == 0:
        raise doc.error(el, f"{where}: {path.name!r}: cannot read the mesh: it has no triangles")
    return mesh


def _color_of(mesh: Any) -> tuple[float, float, float] | None:
    material = getattr(getattr(mesh, "visual", None), "material", None)
    main = getattr(material, "main_color", None)
    if main is None:
        return None
    rgb = np.asarray(main, dtype=np.float64)[:3] / 255.0
    return (float(rgb[0]), float(rgb[1]), float(rgb[2])) if np.isfinite(rgb).all() else None


def _primitive(doc: URDFDocument, geometry: ET.Element, where: str) -> tuple[Any, str] | None:
    import trimesh

    box, cyl, sphere = geometry.find("box"), geometry.find("cylinder"), geometry.find("sphere")
    if box is not None:
        return trimesh.creation.box(extents=_numbers(doc, box, "size", "", 3)), "box"
    if cyl is not None:
        r = _numbers(doc, cyl, "radius", "", 1)[0]
        h = _numbers(doc, cyl, "length", "", 1)[0]
        return trimesh.creation.cylinder(radius=abs(r), height=abs(h), sections=32), "cylinder"
    if sphere is not None:
        r = _numbers(doc, sphere, "radius", "", 1)[0]
        return trimesh.creation.icosphere(subdivisions=2, radius=abs(r)), "sphere"
    return None


def _urdf_colors(doc: URDFDocument) -> dict[str, tuple[float, float, float]]:
    out = {}
    for material in doc.root.iter("material"):
        color = material.find("color")
        if material.get("name") and color is not None and color.get("rgba"):
            rgba = _numbers(doc, color, "rgba", "", 4)
            out[str(material.get("name"))] = (float(rgba[0]), float(rgba[1]), float(rgba[2]))
    return out


def _placed(mesh: Any, m: FloatArray) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """(vertices, unit normals, faces) of ``mesh`` under ``m`` (4, 4), degenerate faces and
    unused vertices left out."""
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    v = v @ m[:3, :3].T + m[:3, 3]
    if np.linalg.det(m[:3, :3]) < 0:
        f = f[:, ::-1]  # a mirroring scale turns the winding
    cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    area = np.linalg.norm(cross, axis=1)
    keep = area > 1e-18
    f, cross = f[keep], cross[keep]
    used, inverse = np.unique(f, return_inverse=True)
    v, f = v[used], inverse.reshape(-1, 3)
    normals = np.zeros_like(v)
    for k in range(3):
        np.add.at(normals, f[:, k], cross)
    length = np.linalg.norm(normals, axis=1)
    normals[length <= 0] = (0.0, 0.0, 1.0)
    normals /= np.maximum(length, 1e-300)[:, None]
    normals[length <= 0] = (0.0, 0.0, 1.0)
    return v, normals, f


def load_urdf_visuals(path: str | os.PathLike[str]) -> tuple[LinkVisual, ...]:
    """The visual geometry of every link of a URDF (see the module docstring).

    Raises:
        FileFormatError: ``file:line: link 'x': visual mesh 'y': ...`` for a mesh file
            outside its folder, unreadable, of an unknown kind or too large; bad numbers.
        InputError: trimesh is not installed.
    """
    p = Path(os.fspath(path))
    info = p.stat()
    return _load(str(p.resolve()), info.st_mtime_ns, info.st_size)


@functools.lru_cache(maxsize=8)
def _load(path: str, mtime: int, size: int) -> tuple[LinkVisual, ...]:
    urdf = Path(path)
    if size > _MAX_URDF_BYTES:
        raise FileFormatError(f"{urdf}: {size} bytes, at most {_MAX_URDF_BYTES}")
    doc = URDFDocument(urdf.read_bytes(), str(urdf), refuse_entities=True)
    colors = _urdf_colors(doc)
    out: list[LinkVisual] = []
    faces = 0
    for link in doc.root.iter("link"):
        name = link.get("name", "")
        for k, visual in enumerate(link.findall("visual")):
            where = f"link {name!r}: visual {k}"
            geometry = visual.find("geometry")
            if geometry is None:
                continue
            mesh_el = geometry.find("mesh")
            color = None
            material = visual.find("material")
            if material is not None:
                rgba = material.find("color")
                if rgba is not None and rgba.get("rgba"):
                    c = _numbers(doc, rgba, "rgba", "", 4)
                    color = (float(c[0]), float(c[1]), float(c[2]))
                elif material.get("name") in colors:
                    color = colors[str(material.get("name"))]
            scale = np.ones(3)
            if mesh_el is not None:
                where = f"link {name!r}: visual mesh {mesh_el.get('filename', '')[:60]!r}"
                file = _mesh_file(doc, mesh_el, where, urdf.parent)
                if file is None:
                    continue
                data = _read(doc, mesh_el, where, file, MAX_MESH_BYTES)
                mesh = _trimesh_of(doc, mesh_el, where, file, data)
                if mesh_el.get("scale"):
                    scale = _numbers(doc, mesh_el, "scale", "", 3)
                color = _color_of(mesh) or color
                source = str(file)
            else:
                made = _primitive(doc, geometry, where)
                if made is None:
                    continue
                mesh, source = made
            faces += len(mesh.faces)
            if faces > MAX_VISUAL_FACES:
                raise doc.error(visual, f"{where}: more than {MAX_VISUAL_FACES} triangles in all")
            m = _origin(doc, visual)
            m[:3, :3] = m[:3, :3] * scale
            v, n, f = _placed(mesh, m)
            if f.shape[0]:
                out.append(LinkVisual(name, v, n, f, color or _DEFAULT_COLOR, source))
    return tuple(out)
