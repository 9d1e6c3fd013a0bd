"""Image planes (``shape: image``) in glTF: a textured quad and its material.

The quad lies in the object's x-y plane facing +z (``_gltf_mesh.shape("image", (w, h))``),
its texture coordinates putting the image's top row at +y (glTF's UV origin is the
image's top-left corner). The PNG or JPEG file is embedded as it is (a buffer view with
its MIME type; any other file Pillow reads is re-encoded as PNG), sampled bilinearly and
repeated at no edge. The material is unlit (``KHR_materials_unlit``, as the renderer
draws cels), double-sided, its base colour factor white with the object's ``alpha``;
its alpha mode is ``BLEND`` when the image has partial transparency or the object an alpha
below 1, ``MASK`` (cutoff 0.5) when its alpha is only 0 or 1, else ``OPAQUE``.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from animkit.errors import FileFormatError

__all__ = ["ImageSource", "image_source", "texcoords", "textured_material"]

_PNG = b"\x89PNG\r\n\x1a\n"
_JPEG = b"\xff\xd8\xff"
LINEAR, CLAMP_TO_EDGE, LINEAR_MIPMAP_LINEAR = 9729, 33071, 9987
UNLIT = "KHR_materials_unlit"


@dataclass(frozen=True)
class ImageSource:
    """An image as a glTF file embeds it: its bytes, MIME type and alpha mode."""

    data: bytes
    mime: str
    alpha_mode: str  # "OPAQUE", "MASK" or "BLEND"
    alpha: float  # the object's overall opacity in [0, 1]


def image_source(file: str | Path, alpha: float = 1.0) -> ImageSource:
    """The :class:`ImageSource` of a PNG or JPEG file, drawn at opacity ``alpha``."""
    from PIL import Image, UnidentifiedImageError

    path = Path(file)
    try:
        data = path.read_bytes()
        with Image.open(io.BytesIO(data)) as im:
            rgba = np.asarray(im.convert("RGBA"))
            if data.startswith(_PNG) and im.format == "PNG":
                mime = "image/png"
            elif data.startswith(_JPEG) and im.format == "JPEG":
                mime = "image/jpeg"
            else:  # another format behind the suffix: written as PNG
                out = io.BytesIO()
                Image.fromarray(rgba).save(out, format="PNG")
                data, mime = out.getvalue(), "image/png"
    except (OSError, UnidentifiedImageError) as exc:
        raise FileFormatError(f"{path}:1: expected a PNG or JPEG image ({exc})") from exc
    a = rgba[..., 3]
    if float(alpha) < 1.0 or bool(((a > 0) & (a < 255)).any()):
        mode = "BLEND"
    elif bool((a == 0).any()):
        mode = "MASK"
    else:
        mode = "OPAQUE"
    return ImageSource(data, mime, mode, float(alpha))


def texcoords() -> NDArray[np.float64]:
    """UVs (4, 2) of the quad's corners (bottom-left, bottom-right, top-right, top-left)."""
    return np.array([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])


def textured_material(b: Any, name: str, image: ImageSource) -> int:
    """Write ``image`` (an image, a sampler, a texture) and its material into the glTF
    :class:`~animkit.io._gltf_doc.Builder` ``b``; returns the material's index."""
    view = b.blob(image.data)
    img = b.add("images", {"name": name, "bufferView": view, "mimeType": image.mime})
    samplers = b.json.setdefault("samplers", [])
    if not samplers:
        samplers.append(
            {
                "magFilter": LINEAR,
                "minFilter": LINEAR_MIPMAP_LINEAR,
                "wrapS": CLAMP_TO_EDGE,
                "wrapT": CLAMP_TO_EDGE,
            }
        )
    texture = b.add("textures", {"sampler": 0, "source": img})
    used = b.json.setdefault("extensionsUsed", [])
    if UNLIT not in used:
        used.append(UNLIT)
    material: dict[str, Any] = {
        "name": name,
        "pbrMetallicRoughness": {
            "baseColorTexture": {"index": texture},
            "baseColorFactor": [1.0, 1.0, 1.0, image.alpha],
            "metallicFactor": 0.0,
            "roughnessFactor": 1.0,
        },
        "doubleSided": True,
        "extensions": {UNLIT: {}},
    }
    if image.alpha_mode != "OPAQUE":
        material["alphaMode"] = image.alpha_mode
    if image.alpha_mode == "MASK":
        material["alphaCutoff"] = 0.5
    return int(b.add("materials", material))
