"""Bodies from a URDF file's ``<inertial>`` elements.

Each link's ``<inertial>`` gives its mass, the centre of mass and the inertia frame
(``<origin xyz rpy>`` in the link frame; URDF rpy is R = Rz(yaw) Ry(pitch) Rx(roll)) and the
inertia about the centre of mass in that frame (``ixx ixy ixz iyy iyz izz``). The body is
put on the joint named by the link (as :func:`animkit.io.load_urdf` names them), with the
inertia turned into the link frame: R I Rᵀ. A link without ``<inertial>``, or with mass 0,
is massless.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from animkit.dynamics.bodies import Bodies, Body
from animkit.errors import FileFormatError, InputError
from animkit.io import load_urdf
from animkit.skeleton import Skeleton

__all__ = ["load_urdf_with_bodies", "parse_urdf_bodies", "urdf_bodies"]


def _rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def _numbers(el: ET.Element, name: str, count: int, where: str, source: str) -> list[float]:
    text = el.get(name)
    if text is None:
        raise FileFormatError(f"{source}: {where}: <{el.tag}> has no {name!r} attribute")
    try:
        values = [float(t) for t in text.split()]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise FileFormatError(
            f"{source}: {where}: <{el.tag} {name}>: expected {count} finite number(s), "
            f"found {text!r}"
        )
    return values


def parse_urdf_bodies(data: bytes | str, source: str = "<string>") -> Bodies:
    """:class:`Bodies` from URDF text (see :mod:`animkit.dynamics.urdf`).

    Raises:
        FileFormatError: ``source: link 'name': ...`` for a missing or malformed number, a
            negative mass or an inertia that is no rigid body's.
    """
    try:
        root = ET.fromstring(data)
    except ET.ParseError as e:
        raise FileFormatError(f"{source}:{e.position[0]}: malformed XML") from None
    out: dict[str, Body] = {}
    for link in root.findall("link"):
        name = link.get("name", "")
        inertial = link.find("inertial")
        if inertial is None:
            continue
        where = f"link {name!r}: <inertial>"
        mass_el = inertial.find("mass")
        inertia_el = inertial.find("inertia")
        if mass_el is None or inertia_el is None:
            raise FileFormatError(f"{source}: {where}: expected <mass> and <inertia>")
        (mass,) = _numbers(mass_el, "value", 1, where, source)
        if mass == 0.0:
            continue
        xyz, rpy = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        origin = inertial.find("origin")
        if origin is not None:
            if origin.get("xyz") is not None:
                xyz = _numbers(origin, "xyz", 3, where, source)
            if origin.get("rpy") is not None:
                rpy = _numbers(origin, "rpy", 3, where, source)
        ixx, ixy, ixz, iyy, iyz, izz = (
            _numbers(inertia_el, key, 1, where, source)[0]
            for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        )
        r = _rpy(*rpy)
        inertia = r @ np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]) @ r.T
        try:
            out[name] = Body(mass, xyz, inertia)
        except InputError as e:
            raise FileFormatError(f"{source}: {where}: {e}") from None
    return Bodies(out)


def urdf_bodies(path: str | os.PathLike[str]) -> Bodies:
    """:class:`Bodies` read from a URDF file's ``<inertial>`` elements, by link name."""
    p = Path(path)
    return parse_urdf_bodies(p.read_bytes(), str(p))


def load_urdf_with_bodies(path: str | os.PathLike[str]) -> Skeleton:
    """``load_urdf(path).with_bodies(urdf_bodies(path))``: a URDF figure ready for dynamics."""
    return load_urdf(path).with_bodies(urdf_bodies(path))
