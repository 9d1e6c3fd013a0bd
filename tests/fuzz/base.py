"""What the fuzz targets share: the real files they start from and the judge of an input.

:func:`judge` runs a :class:`Case` and says what happened:

- ``ok``: it loaded and every number that came out is finite;
- ``refused``: an :class:`~animkit.errors.AnimkitError` whose message names the place (the
  file, the option or the expression's field);

and anything else is a failure: ``unlocated`` (an AnimkitError that names no place),
``nonfinite`` (a result with NaN or infinity), ``crash`` (any other exception),
``recursion``, ``memory``, ``timeout``, ``warning`` (a warning that is not animkit's own, such
as numpy's RuntimeWarning) or ``exit`` (the command line's status or stderr was wrong).
"""

from __future__ import annotations

import pickle
import random
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT.parent / "shared" / "data"


class Failure(Exception):
    """A judged failure that is not an exception of the code under test."""

    def __init__(self, kind: str, detail: str) -> None:
        super().__init__(detail)
        self.kind = kind


class Timeout(BaseException):
    """Raised by the runner's timer inside a case that runs too long."""


@dataclass
class Case:
    """One input: files to write into an empty folder and the call that reads them."""

    files: dict[str, bytes]
    run: Callable[[Path], None]
    places: tuple[str, ...]  # an error message must contain one of these
    note: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def finite(what: str, *arrays: Any) -> None:
    for a in arrays:
        v = np.asarray(a, dtype=np.float64)
        if not np.isfinite(v).all():
            raise Failure("nonfinite", f"{what}: not finite")


def _where(exc: BaseException) -> str:
    """``file:line`` of the innermost animkit frame of a traceback."""
    import traceback

    frames = traceback.extract_tb(exc.__traceback__)
    inside = [f for f in frames if "/animkit/" in f.filename] or frames
    return f"{inside[-1].filename.rsplit('/src/', 1)[-1]}:{inside[-1].lineno}" if inside else "?"


def judge(case: Case, folder: Path) -> tuple[str, str]:
    """(outcome, detail) of running ``case`` with its files written in ``folder``."""
    from animkit.errors import AnimkitError

    for name, content in case.files.items():
        (folder / name).write_bytes(content)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            case.run(folder)
    except Failure as exc:
        return exc.kind, str(exc)
    except AnimkitError as exc:
        message = str(exc)
        if any(p in message for p in case.places):
            return "refused", message[:300]
        return "unlocated", f"{type(exc).__name__}: {message[:300]}"
    except RecursionError as exc:
        return "recursion", str(exc)[:300]
    except MemoryError as exc:
        return "memory", f"{type(exc).__name__}: {str(exc)[:200]}"
    except Timeout:
        return "timeout", "over the time limit"
    except Exception as exc:
        return "crash", f"{type(exc).__name__}: {str(exc)[:300]} (at {_where(exc)})"
    foreign = [w for w in caught if not w.category.__module__.startswith("animkit")]
    if foreign:
        w = foreign[0]
        return "warning", f"{w.category.__name__}: {str(w.message)[:200]} ({w.filename})"
    return "ok", ""


# ============================================================================ seeds
def _bvh_head(text: str, frames: int) -> str:
    """A real BVH file cut to its hierarchy and first ``frames`` frames."""
    head, _, motion = text.partition("MOTION")
    lines = [line for line in motion.splitlines() if line.strip()]
    data = lines[2 : 2 + frames]
    return f"{head}MOTION\nFrames: {len(data)}\n{lines[1]}\n" + "\n".join(data) + "\n"


@cache
def bvh_seeds() -> tuple[str, ...]:
    files = [*sorted((DATA / "bvh").glob("*.bvh")), ROOT / "examples/scenes/mocap.bvh"]
    return tuple(_bvh_head(p.read_text(encoding="latin-1"), 4) for p in files)


@cache
def urdf_seeds() -> tuple[bytes, ...]:
    files = [ROOT / "tests/io/scenes/arm.urdf"]
    robots = Path(np.__file__).parents[1] / "cmeel.prefix/share/example-robot-data/robots"
    for name in ("panda_description/urdf/panda.urdf", "ur_description/urdf/ur5_robot.urdf"):
        if (robots / name).is_file():
            files.append(robots / name)
    return tuple(p.read_bytes() for p in files)


@cache
def scene_seeds() -> tuple[tuple[str, str], ...]:
    files = sorted((ROOT / "examples/scenes").glob("*.[yj]*")) + sorted(
        (ROOT / "tests/io/scenes").glob("*.yaml")
    )
    return tuple((p.suffix, p.read_text(encoding="utf-8")) for p in files)


@cache
def scene_files() -> dict[str, bytes]:
    return {
        "mocap.bvh": (ROOT / "examples/scenes/mocap.bvh").read_bytes(),
        "arm.urdf": (ROOT / "tests/io/scenes/arm.urdf").read_bytes(),
    }


@cache
def gltf_seeds() -> tuple[tuple[str, bytes], ...]:
    """.glb and .gltf files written by animkit from a real capture and from a scene."""
    import tempfile

    from animkit.io import load_bvh, load_scene, save_gltf

    out = []
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bvh = Path(tmp) / "seed.bvh"
        bvh.write_text(bvh_seeds()[0])
        motion = load_bvh(bvh)
        scene = load_scene(ROOT / "examples/scenes/bounce.yaml")
        for stem, source in (("walk", motion), ("bounce", scene)):
            for suffix in (".glb", ".gltf"):
                path = Path(tmp) / f"{stem}{suffix}"
                save_gltf(path, source, bones=stem == "walk", fps=4.0 if stem == "bounce" else None)
                out.append((suffix, path.read_bytes()))
    return tuple(out)


# ------------------------------------------------- parsed once, copied for each input
def fresh(value: Any) -> Any:
    """A deep copy of a parsed seed (shared values stay shared, as a fresh parse of YAML
    aliases leaves them), for an input to edit in place."""
    return pickle.loads(pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))


@cache
def scene_seed_data(index: int) -> Any:
    """``yaml.safe_load`` of :func:`scene_seeds` ``[index]`` (copy it with :func:`fresh`)."""
    import yaml

    return yaml.safe_load(scene_seeds()[index][1])


@cache
def gltf_seed_parts(index: int) -> tuple[Any, bytes]:
    """(JSON document, binary buffer) of :func:`gltf_seeds` ``[index]``: a .glb's two
    chunks, a .gltf's JSON and its data URI decoded (copy the document with :func:`fresh`)."""
    import base64
    import json
    import struct

    suffix, data = gltf_seeds()[index]
    if suffix == ".glb":
        length = struct.unpack_from("<I", data, 12)[0]
        rest = data[20 + length :]
        return json.loads(data[20 : 20 + length]), rest[8:] if len(rest) >= 8 else b""
    doc = json.loads(data)
    return doc, base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])


class Target:
    name = ""
    warm_up = True  # whether the runner judges a few inputs before it starts timing

    def make(self, rng: random.Random) -> Case:
        raise NotImplementedError
