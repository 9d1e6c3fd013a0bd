"""Joint maps: which joint of one figure plays which part (role) in another.

A joint map is a dict ``role -> (source_joint, target_joint)``. The roles of
:data:`ROLES` are found by name and topology for the common naming conventions: CMU (both
the cgspeed and the older ``LeftHip/LeftKnee`` layouts), Daz (``lThigh``, ``lShldr``),
Mixamo (``mixamorig:LeftUpLeg``), LAFAN1, Bandai-Namco (``UpperLeg_L``), Perfume
(``LeftCollar/LeftShoulder/LeftElbow``), the human model of example-robot-data
(``left_upperleg``) and Talos (``leg_left_1_link``). Any other key is an extra position
pair. Names are split into words (``LeftUpLeg`` -> left, up, leg; ``UpperArm_L`` -> upper,
arm, l); the side words are taken out and the rest is looked up in per-role synonym lists,
first match wins, so that ``LeftShoulder`` is the clavicle where a ``LeftArm`` exists and the
upper arm where a ``LeftCollar`` does.
"""

from __future__ import annotations

import itertools
import os
import re
from collections.abc import Container, Iterable, Mapping
from pathlib import Path

from animkit.errors import FileFormatError, InputError
from animkit.skeleton import Skeleton

__all__ = [
    "CHAINS",
    "ORIENTED",
    "ROLES",
    "JointMap",
    "check_map",
    "find_roles",
    "joint_map",
    "load_map",
    "missing_chain",
]

JointMap = dict[str, tuple[str, str]]

_SIDED = {
    "hip": ("upleg", "upperleg", "thigh", "hip", "femur", "leg1link"),
    "knee": ("leg", "knee", "lowerleg", "shin", "calf", "tibia", "leg4link"),
    "ankle": ("foot", "ankle", "leg6link"),
    "toe": ("toebase", "toe", "toes", "toe0"),
    "shoulder": ("arm", "upperarm", "shldr", "humerus", "shoulder", "arm2link"),
    "clavicle": ("collar", "clavicle", "shoulder", "clavicle_joint", "arm1link"),
    "elbow": ("forearm", "elbow", "lowerarm", "radius", "arm4link"),
    "wrist": ("hand", "wrist", "arm7link"),
}
_CENTER = {
    "pelvis": ("hips", "hip", "pelvis", "baselink", "root"),
    "neck": ("neck", "neck1", "lowerneck"),
    "head": ("head", "head2link"),
}

#: Every role, in the order they are looked up (upper arm before clavicle).
ROLES: tuple[str, ...] = (
    "pelvis",
    "chest",
    "neck",
    "head",
    *(f"{side}_{part}" for side in ("left", "right") for part in _SIDED),
)

#: The chains a map must hold, and their roles from the top down.
CHAINS: dict[str, tuple[str, ...]] = {
    "spine": ("pelvis", "head"),
    "left leg": ("left_hip", "left_knee", "left_ankle"),
    "right leg": ("right_hip", "right_knee", "right_ankle"),
    "left arm": ("left_shoulder", "left_elbow", "left_wrist"),
    "right arm": ("right_shoulder", "right_elbow", "right_wrist"),
}

#: Roles that get an orientation target as well as a position target.
ORIENTED: tuple[str, ...] = (
    "pelvis",
    "head",
    "left_ankle",
    "right_ankle",
    "left_wrist",
    "right_wrist",
)

_WORD = re.compile(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+")
_LEFT = {"left", "l"}
_RIGHT = {"right", "r"}
_DROP = {"middle", "mixamorig", "mixamorig1", "mixamorig2", "jnt", "bone"}


def _words(name: str) -> tuple[str | None, str]:
    """(side or None, the remaining words joined): ``"LeftUpLeg"`` -> ("left", "upleg")."""
    words = [w.lower() for part in re.split(r"[^A-Za-z0-9]+", name) for w in _WORD.findall(part)]
    side = None
    rest = []
    for w in words:
        if w in _LEFT and side is None:
            side = "left"
        elif w in _RIGHT and side is None:
            side = "right"
        elif w not in _DROP:
            rest.append(w)
    return side, "".join(rest)


def _is_ancestor(sk: Skeleton, a: int, b: int) -> bool:
    """True when joint a is b or one of b's ancestors."""
    return a in sk.ancestors(b)


def _common_ancestor(sk: Skeleton, a: int, b: int) -> int:
    chain_b = set(sk.ancestors(b))
    for j in reversed(sk.ancestors(a)):
        if j in chain_b:
            return j
    return -1


def find_roles(sk: Skeleton) -> dict[str, str]:
    """The roles found in one skeleton, ``role -> joint name``, by names and topology.

    Joints that break a chain's order (a knee that is not below its hip) are dropped, so
    that the chain is reported missing rather than solved wrongly.
    """
    parsed = [_words(n) for n in sk.names]
    taken: set[int] = set()
    found: dict[str, int] = {}

    def pick(role: str, side: str | None, keys: tuple[str, ...]) -> None:
        for key in keys:
            for j, (s, base) in enumerate(parsed):
                if j not in taken and s == side and base == key:
                    found[role] = j
                    taken.add(j)
                    return

    for role, keys in _CENTER.items():
        pick(role, None, keys)
    for side in ("left", "right"):
        for part, keys in _SIDED.items():
            pick(f"{side}_{part}", side, keys)
    if "pelvis" not in found and "left_hip" in found and "right_hip" in found:
        found["pelvis"] = _common_ancestor(sk, found["left_hip"], found["right_hip"])
    if "left_shoulder" in found and "right_shoulder" in found:
        chest = _common_ancestor(sk, found["left_shoulder"], found["right_shoulder"])
        if chest >= 0 and chest not in (found.get("left_shoulder"), found.get("right_shoulder")):
            found["chest"] = chest
    for side in ("left", "right"):
        for chain in (("hip", "knee", "ankle", "toe"), ("clavicle", "shoulder", "elbow", "wrist")):
            above = found.get("pelvis")
            for part in chain:
                role = f"{side}_{part}"
                if role not in found:
                    continue
                if above is not None and not _is_ancestor(sk, above, found[role]):
                    del found[role]
                    continue
                above = found[role]
    if (
        "head" in found
        and "pelvis" in found
        and not _is_ancestor(sk, found["pelvis"], found["head"])
    ):
        del found["head"]
    return {role: sk.names[found[role]] for role in ROLES if role in found}


def missing_chain(
    roles: Container[str], chains: Iterable[str] = tuple(CHAINS)
) -> tuple[str, list[str]] | None:
    """The first of ``chains`` (names in :data:`CHAINS`) that ``roles`` lack a role of, and
    the roles it lacks; None when every chain is there."""
    for chain in chains:
        missing = [r for r in CHAINS[chain] if r not in roles]
        if missing:
            return chain, missing
    return None


def _same_structure(a: Skeleton, b: Skeleton) -> bool:
    return a.names == b.names and a.parents.tolist() == b.parents.tolist()


def joint_map(source: Skeleton, target: Skeleton) -> JointMap:
    """The automatic map from ``source`` to ``target``: ``role -> (source joint, target joint)``
    for every role both skeletons have (see :data:`ROLES`). Two skeletons with the same joint
    names and parents map every joint to itself as well (extra keys ``"=<name>"``).

    The result is a plain dict, to edit and pass as ``joint_map=`` to
    :func:`animkit.mocap.retarget`.

    Raises:
        InputError: when a chain of :data:`CHAINS` is missing in either skeleton (the message
            names the chain and the skeleton).
    """
    roles_s, roles_t = find_roles(source), find_roles(target)
    for which, roles in (("source", roles_s), ("target", roles_t)):
        gap = missing_chain(roles)
        if gap:
            raise InputError(
                f"joint map: the {which} skeleton has no {gap[0]} chain (no joint found for "
                f"{', '.join(gap[1])}); give a map (role: [source joint, target joint])"
            )
    out: JointMap = {r: (roles_s[r], roles_t[r]) for r in ROLES if r in roles_s and r in roles_t}
    if _same_structure(source, target):
        used = {s for s, _ in out.values()}
        out.update({f"={n}": (n, n) for n in source.names if n not in used})
    return out


def check_map(jmap: Mapping[str, object], source: Skeleton, target: Skeleton) -> JointMap:
    """A map given by the caller, checked: known roles or extra keys, joints that exist, every
    chain of :data:`CHAINS` present, each chain in order (a knee below its hip).

    Raises:
        InputError: a malformed entry or a missing chain (named).
        UnknownNameError: a joint that is not in its skeleton (the known names are listed).
    """
    if not isinstance(jmap, Mapping):
        raise InputError(
            f"joint_map: expected 'auto' or a dict role -> [source, target], "
            f"found {type(jmap).__name__}"
        )
    out: JointMap = {}
    for key, value in jmap.items():
        if (
            not isinstance(key, str)
            or not isinstance(value, list | tuple)
            or len(value) != 2
            or not all(isinstance(v, str) for v in value)
        ):
            raise InputError(
                f"joint_map[{key!r}]: expected [source joint, target joint], found {value!r}"
            )
        source.joint_index(value[0])
        target.joint_index(value[1])
        out[key] = (value[0], value[1])
    gap = missing_chain(out)
    if gap:
        raise InputError(
            f"joint_map: the {gap[0]} chain is missing ({', '.join(gap[1])}); a map needs "
            f"{', '.join(CHAINS)}"
        )
    for chain, parts in CHAINS.items():
        for sk, side in ((source, 0), (target, 1)):
            for upper, lower in itertools.pairwise(parts):
                a, b = sk.joint_index(out[upper][side]), sk.joint_index(out[lower][side])
                if not _is_ancestor(sk, a, b):
                    which = "source" if side == 0 else "target"
                    raise InputError(
                        f"joint_map: in the {chain} chain, {which} joint {out[lower][side]!r} "
                        f"({lower}) is not below {out[upper][side]!r} ({upper})"
                    )
    return out


def load_map(path: str | os.PathLike[str]) -> dict[str, object]:
    """Read a YAML (or JSON) joint map: ``role: [source joint, target joint]`` per line.

    Raises:
        FileFormatError: ``file:line: ...`` for a file that is not such a mapping.
    """
    import yaml

    p = Path(path)
    text = p.read_text(encoding="utf-8")
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else 1
        raise FileFormatError(f"{p}:{line}: not YAML: {exc}") from None
    if isinstance(data, dict) and isinstance(data.get("joints"), dict):
        data = data["joints"]
    if not isinstance(data, dict):
        raise FileFormatError(
            f"{p}:1: expected a mapping role: [source joint, target joint], found "
            f"{type(data).__name__}"
        )
    lines = text.splitlines()
    for key, value in data.items():
        if not (
            isinstance(value, list) and len(value) == 2 and all(isinstance(v, str) for v in value)
        ):
            line = next((i + 1 for i, s in enumerate(lines) if s.lstrip().startswith(str(key))), 1)
            raise FileFormatError(
                f"{p}:{line}: {key}: expected [source joint, target joint], found {value!r}"
            )
    return {str(k): v for k, v in data.items()}
