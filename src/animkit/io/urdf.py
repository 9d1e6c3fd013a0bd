"""URDF robot models in: :func:`load_urdf` turns a ``<robot>`` into a :class:`Skeleton`.

The skeleton has one joint per URDF link, named by the link, in depth-first order from the
root link (children in the order their joints appear in the file). A link's joint carries
the URDF joint that connects it to its parent link:

- ``revolute`` and ``continuous``: :class:`~animkit.skeleton.Revolute` about ``<axis>``
  (default x, normalized), limits from ``<limit lower upper>`` (continuous: unlimited);
- ``prismatic``: :class:`~animkit.skeleton.Prismatic` along ``<axis>``, limits from
  ``<limit>``. Revolute and prismatic joints need a ``<limit>`` with ``effort`` and
  ``velocity`` (as URDF and its reference parser, urdfdom, require); ``lower`` and ``upper``
  default to 0;
- ``fixed``: :class:`~animkit.skeleton.Fixed` (a ``<mimic>`` on it moves nothing and is
  ignored, as urdfdom does);
- a joint with ``<mimic joint multiplier offset>`` becomes a
  :class:`~animkit.skeleton.Mimic`: it follows its master (q = multiplier * q_master +
  offset) and owns no parameter; a mimic of a mimic is resolved to the first master.

The root link's joint is Fixed at the identity. Each link's offset is its joint's
``<origin xyz rpy>``; URDF's rpy is extrinsic roll-pitch-yaw, R = Rz(yaw) Ry(pitch) Rx(roll).
Parameters are named by the rule every source follows (:mod:`animkit.skeleton.joints`):
``<link>.<channel>``, a revolute joint about +Z moving link ``panda_link1`` giving
``panda_link1.rz``, one about another axis ``<link>.r``, a prismatic one along +X
``<link>.tx``; the URDF joint's own name (``panda_joint1``, as Pinocchio's ``model.names``
has it) is an alias that every API taking a parameter name accepts
(:attr:`Skeleton.param_aliases <animkit.skeleton.Skeleton.param_aliases>`). Lengths in
metres, angles in radians, as in the file. The rest pose is zero for every parameter (the
URDF's own zero configuration, which may lie outside a joint's limits).

Refused with a :class:`~animkit.errors.FileFormatError` that starts with ``file:line:`` and
names the joint or link: malformed XML, a missing attribute, a number that does not parse, an
unknown link or mimic master, a link with two parents, several roots or none, a cycle, a zero
axis, lower > upper, an ``<origin xyz>`` or a mimic multiplier or offset (followed through a
chain of mimics) larger than :data:`MAX_NUMBER`, and the joint types animkit does not support
(``planar``, ``floating``). Loading costs O(n) in the number of links and joints.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from xml.parsers import expat

import numpy as np
from numpy.typing import NDArray

from animkit.errors import FileFormatError, InputError
from animkit.skeleton import Fixed, JointType, Mimic, Prismatic, Revolute, Skeleton

__all__ = ["MAX_NUMBER", "load_urdf", "parse_urdf", "rpy_matrix"]

#: Largest length (``<origin xyz>``) and mimic multiplier or offset, absolute.
MAX_NUMBER = 1e12
_SUPPORTED = ("revolute", "continuous", "prismatic", "fixed")
_UNSUPPORTED = ("planar", "floating")


@dataclass
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    line: int
    origin: NDArray[np.float64]  # (4, 4) child_to_parent at zero
    axis: tuple[float, float, float]
    lower: float
    upper: float
    mimic: tuple[str, float, float, int] | None  # master, multiplier, offset, line


class URDFDocument:
    """The parsed XML of a URDF and the line where each element starts (for the messages of
    :func:`load_urdf` and :func:`animkit.io.load_urdf_visuals`).

    ``refuse_entities``: an XML entity declaration is refused (FileFormatError) instead of
    expanded."""

    def __init__(self, data: bytes, source: str, refuse_entities: bool = False) -> None:
        self.source = source
        self._lines: dict[int, int] = {}
        builder = ET.TreeBuilder()
        parser = expat.ParserCreate()

        def start(tag: str, attrs: dict[str, str]) -> None:
            element = builder.start(tag, attrs)
            self._lines[id(element)] = parser.CurrentLineNumber

        def no_entities(*args: object) -> None:
            raise FileFormatError(f"{source}: XML entity declarations are not read")

        parser.StartElementHandler = start
        parser.EndElementHandler = builder.end
        parser.CharacterDataHandler = builder.data
        if refuse_entities:
            parser.EntityDeclHandler = no_entities
        try:
            parser.Parse(data, True)
        except expat.ExpatError as e:
            raise FileFormatError(
                f"{source}:{e.lineno}: malformed XML: {expat.errors.messages[e.code]} "
                f"(column {e.offset + 1})"
            ) from None
        except (LookupError, UnicodeError, ValueError) as e:
            if isinstance(e, FileFormatError):
                raise
            # the XML declaration names an encoding that expat hands to Python's codecs
            # (unknown, not a text encoding, multi-byte, or one that fails to decode)
            found = str(e)
            found = found if len(found) <= 80 else found[:77] + "..."
            raise FileFormatError(
                f"{source}:1: the XML declaration's encoding is not readable ({found}): "
                "expected UTF-8, UTF-16, ISO-8859-1, US-ASCII or a single-byte text encoding"
            ) from None
        self.root = builder.close()

    def line(self, element: ET.Element) -> int:
        return self._lines.get(id(element), 0)

    def error(self, element: ET.Element | int | None, message: str) -> FileFormatError:
        if element is None:
            return FileFormatError(f"{self.source}: {message}")
        line = element if isinstance(element, int) else self.line(element)
        return FileFormatError(f"{self.source}:{line}: {message}")

    def attribute(self, element: ET.Element, name: str, where: str) -> str:
        value = element.get(name)
        if value is None:
            raise self.error(element, f"{where}: <{element.tag}> has no {name!r} attribute")
        return value

    def numbers(
        self,
        element: ET.Element,
        name: str,
        count: int,
        default: tuple[float, ...],
        where: str,
        largest: float = math.inf,
    ) -> tuple[float, ...]:
        """``count`` finite numbers of at most ``largest`` in size, or ``default``."""
        text = element.get(name)
        if text is None:
            return default
        try:
            values = tuple(float(t) for t in text.split())
        except ValueError:
            values = ()
        if len(values) != count or not all(math.isfinite(v) and abs(v) <= largest for v in values):
            finite = len(values) == count and all(math.isfinite(v) for v in values)
            size = f" of at most {largest:g} in size" if finite else ""
            shown = text if len(text) <= 80 else text[:77] + "..."
            raise self.error(
                element,
                f"{where}: <{element.tag} {name}>: expected {count} finite number(s){size}, "
                f"found {shown!r}",
            )
        return values


def rpy_matrix(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    """URDF rpy: R = Rz(yaw) @ Ry(pitch) @ Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _read_joint(doc: URDFDocument, el: ET.Element) -> _Joint:
    name = doc.attribute(el, "name", "joint")
    where = f"joint {name!r}"
    jtype = doc.attribute(el, "type", where)
    if jtype in _UNSUPPORTED:
        raise doc.error(
            el,
            f"{where} is of type {jtype!r}, which animkit does not support (supported: "
            f"{', '.join(_SUPPORTED)})",
        )
    if jtype not in _SUPPORTED:
        raise doc.error(
            el, f"{where}: unknown joint type {jtype!r}; expected one of {', '.join(_SUPPORTED)}"
        )
    links = {}
    for tag in ("parent", "child"):
        sub = el.find(tag)
        if sub is None:
            raise doc.error(el, f"{where}: no <{tag} link=...> element")
        links[tag] = doc.attribute(sub, "link", where)
    origin = np.eye(4)
    sub = el.find("origin")
    if sub is not None:
        origin[:3, 3] = doc.numbers(sub, "xyz", 3, (0.0, 0.0, 0.0), where, MAX_NUMBER)
        origin[:3, :3] = rpy_matrix(*doc.numbers(sub, "rpy", 3, (0.0, 0.0, 0.0), where))
    axis = (1.0, 0.0, 0.0)
    sub = el.find("axis")
    if sub is not None and jtype != "fixed":
        given = doc.numbers(sub, "xyz", 3, axis, where)
        scale = max(abs(v) for v in given)  # scaled first, so that 1e300 does not overflow
        if scale == 0.0 or math.hypot(*(v / scale for v in given)) * scale < 1e-12:
            raise doc.error(sub, f"{where}: expected a non-zero axis, found {sub.get('xyz')!r}")
        axis = (given[0] / scale, given[1] / scale, given[2] / scale)
    lower, upper = -math.inf, math.inf
    if jtype in ("revolute", "prismatic"):
        sub = el.find("limit")
        if sub is None:
            raise doc.error(el, f"{where} ({jtype}): no <limit> element (URDF requires one)")
        for required in ("effort", "velocity"):  # unused here, but URDF requires them
            doc.attribute(sub, required, where)
            doc.numbers(sub, required, 1, (0.0,), where)
        (lower,) = doc.numbers(sub, "lower", 1, (0.0,), where)
        (upper,) = doc.numbers(sub, "upper", 1, (0.0,), where)
        if lower > upper:
            raise doc.error(sub, f"{where}: expected lower <= upper, found {lower} > {upper}")
    mimic = None
    sub = el.find("mimic")
    if sub is not None and jtype != "fixed":  # a mimic on a fixed joint moves nothing
        master = doc.attribute(sub, "joint", f"{where}: mimic")
        (mult,) = doc.numbers(sub, "multiplier", 1, (1.0,), where, MAX_NUMBER)
        (off,) = doc.numbers(sub, "offset", 1, (0.0,), where, MAX_NUMBER)
        mimic = (master, mult, off, doc.line(sub))
    return _Joint(
        name,
        jtype,
        links["parent"],
        links["child"],
        doc.line(el),
        origin,
        axis,
        lower,
        upper,
        mimic,
    )


def _names(names: list[str], limit: int = 40) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f", ... ({len(names)} in all)" if len(names) > limit else "")


def parse_urdf(data: bytes | str, source: str = "<string>") -> Skeleton:
    """A :class:`Skeleton` from URDF text; ``source`` names it in error messages.

    See :mod:`animkit.io.urdf` for what is read and what is refused.
    """
    doc = URDFDocument(data.encode() if isinstance(data, str) else data, source)
    root = doc.root
    if root.tag != "robot":
        raise doc.error(root, f"expected a <robot> root element, found <{root.tag}>")

    link_lines: dict[str, int] = {}
    for el in root.findall("link"):
        name = doc.attribute(el, "name", "link")
        if name in link_lines:
            raise doc.error(el, f"link {name!r} defined twice (first at line {link_lines[name]})")
        link_lines[name] = doc.line(el)
    if not link_lines:
        raise doc.error(root, "<robot> has no <link>")
    link_names = list(link_lines)

    joints: dict[str, _Joint] = {}
    parent_joint: dict[str, _Joint] = {}  # child link -> its joint
    children: dict[str, list[_Joint]] = {name: [] for name in link_names}
    for el in root.findall("joint"):
        joint = _read_joint(doc, el)
        where = f"joint {joint.name!r}"
        if joint.name in joints:
            raise doc.error(el, f"{where} defined twice (first at line {joints[joint.name].line})")
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in link_lines:
                raise doc.error(
                    el, f"{where}: unknown {role} link {link!r}; links: {_names(link_names)}"
                )
        if joint.child in parent_joint:
            other = parent_joint[joint.child]
            raise doc.error(
                el,
                f"{where}: link {joint.child!r} already has parent joint {other.name!r} "
                f"(line {other.line}); a link has one parent",
            )
        joints[joint.name] = joint
        parent_joint[joint.child] = joint
        children[joint.parent].append(joint)

    roots = [name for name in link_names if name not in parent_joint]
    if len(roots) > 1:
        raise doc.error(
            link_lines[roots[1]],
            f"expected one root link (a link that is no joint's child), found {len(roots)}: "
            f"{_names(roots)}",
        )
    if not roots:
        raise doc.error(root, "no root link: every link is some joint's child (a cycle)")

    order: list[str] = []
    stack = [roots[0]]
    while stack:
        link = stack.pop()
        order.append(link)
        stack.extend(j.child for j in reversed(children[link]))
    if len(order) != len(link_names):
        reached = set(order)
        lost = [name for name in link_names if name not in reached]
        raise doc.error(
            link_lines[lost[0]],
            f"links not reachable from root link {roots[0]!r} (a cycle): {_names(lost)}",
        )

    resolved: dict[str, tuple[str, float, float]] = {}

    def resolve(joint: _Joint) -> tuple[str, float, float]:
        """The first non-mimic master of a mimic joint, its multiplier and offset.

        Each joint of a chain of mimics is resolved once (O(n) for any chain)."""
        chain: list[_Joint] = []
        on_chain: set[str] = set()
        j = joint
        while j.name not in resolved:
            assert j.mimic is not None
            master, _, _, line = j.mimic
            where = f"joint {j.name!r}: mimic"
            if master not in joints:
                raise doc.error(
                    line, f"{where}: unknown joint {master!r}; joints: {_names(list(joints))}"
                )
            m = joints[master]
            if m.type == "fixed":
                raise doc.error(line, f"{where}: master joint {master!r} is fixed; it has no value")
            chain.append(j)
            on_chain.add(j.name)
            if m.mimic is None:
                resolved[m.name] = (master, 1.0, 0.0)
                break
            if master in on_chain:
                raise doc.error(line, f"{where}: mimic joints follow each other in a cycle")
            j = m
        for j in reversed(chain):  # q_j = mult * q_m + off, q_m = mult2 * q_root + off2
            assert j.mimic is not None
            master, mult, off, line = j.mimic
            root, mult2, off2 = resolved[master]
            total, shift = mult * mult2, mult * off2 + off
            if not (abs(total) <= MAX_NUMBER and abs(shift) <= MAX_NUMBER):
                raise doc.error(
                    line,
                    f"joint {j.name!r}: mimic: following {root!r} through a chain of mimic "
                    f"joints gives multiplier {total:g} and offset {shift:g}: expected at most "
                    f"{MAX_NUMBER:g} in size",
                )
            resolved[j.name] = (root, total, shift)
        return resolved[joint.name]

    types: list[JointType] = []
    parents: list[int] = []
    offsets = np.tile(np.eye(4), (len(order), 1, 1))
    lower: list[float] = []
    upper: list[float] = []
    urdf_names: dict[int, str] = {}  # joint index -> the URDF joint that moves it
    index = {link: i for i, link in enumerate(order)}
    for i, link in enumerate(order):
        pj = parent_joint.get(link)
        if pj is None:
            types.append(Fixed())
            parents.append(-1)
            continue
        parents.append(index[pj.parent])
        offsets[i] = pj.origin
        base: JointType
        try:
            if pj.type == "fixed":
                base = Fixed()
            elif pj.type == "prismatic":
                base = Prismatic(pj.axis)
            else:
                base = Revolute(pj.axis)
        except InputError as e:
            raise doc.error(pj.line, f"joint {pj.name!r}: {e}") from None
        if pj.mimic is not None:
            master, mult, off = resolve(pj)
            types.append(Mimic(base, master, mult, off))
            continue
        types.append(base)
        if base.dof:
            urdf_names[i] = pj.name
            lower.append(pj.lower)
            upper.append(pj.upper)
    # Parameters are named by the rule (<link>.rz, <link>.t); the URDF joint's own name is
    # an alias (where no parameter is so named), so Pinocchio's names work everywhere.
    rule = {i: f"{order[i]}.{types[i].param_suffixes[0]}" for i in urdf_names}
    taken = set(rule.values())
    by_urdf_name = {name: rule[i] for i, name in urdf_names.items()}
    for i, jt in enumerate(types):
        if isinstance(jt, Mimic):  # masters by parameter name, not by alias
            types[i] = Mimic(jt.joint, by_urdf_name[jt.master[0]], jt.multiplier, jt.offset)
    aliases = {
        name: rule[i] for i, name in urdf_names.items() if name not in taken and name != rule[i]
    }
    try:
        return Skeleton(
            order,
            parents,
            offsets,
            types,
            lower=lower,
            upper=upper,
            param_names=[rule[i] for i in sorted(rule)],
            param_aliases=aliases,
            up_axis="z",
            unit="m",
        )
    except InputError as e:
        raise doc.error(None, str(e)) from None


def load_urdf(
    path: str | os.PathLike[str],
    *,
    up_axis: str = "z",
    scale: float = 1.0,
    unit: str | None = None,
) -> Skeleton:
    """Read a URDF file into a :class:`Skeleton` (one joint per link, parameters named
    ``<link>.<channel>``, the URDF joint names as aliases). See :mod:`animkit.io.urdf`.

    The skeleton records ``up_axis="z"`` and ``unit="m"`` (ROS REP 103); ``up_axis``
    overrides the first for a model authored otherwise, ``scale`` multiplies every
    length (``unit`` then names the new unit, default None unless ``scale`` is 1).

    Raises:
        FileFormatError: ``file:line: ...`` for anything the file gets wrong or animkit does
            not support.
        OSError: when the file cannot be read.
    """
    from animkit.skeleton.frames import scaled, with_frame

    p = Path(path)
    sk = with_frame(parse_urdf(p.read_bytes(), str(p)), up_axis=up_axis)
    return sk if scale == 1.0 and unit is None else scaled(sk, scale, unit)
