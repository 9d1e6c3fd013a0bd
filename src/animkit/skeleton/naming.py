"""Parameter names and their aliases (the naming rule is in :mod:`animkit.skeleton.joints`).

Every API that takes a parameter name resolves it through the skeleton
(:meth:`~animkit.skeleton.Skeleton.param_index`): a parameter name, or an alias: a name the
source file gave it (a URDF joint's name), its rule name where explicit names replaced it,
or the name earlier releases gave by default (``knee.angle``, ``Hips.z``). An unknown name is
an :class:`~animkit.errors.UnknownNameError` naming the closest known one.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from typing import NoReturn

from animkit.errors import InputError, UnknownNameError
from animkit.skeleton.joints import JointType

__all__ = ["list_names", "resolve_aliases", "unknown_name"]


def list_names(names: Sequence[str], limit: int = 60) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f", ... ({len(names)} in all)" if len(names) > limit else "")


def unknown_name(
    kind: str, name: object, known: Sequence[str], also: Sequence[str] = ()
) -> NoReturn:
    close = (
        difflib.get_close_matches(name, [*known, *also], n=1, cutoff=0.6)
        if isinstance(name, str)
        else []
    )
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise UnknownNameError(f"unknown {kind} {name!r}{hint}; known: {list_names(known)}")


def resolve_aliases(
    names: tuple[str, ...],
    joints: tuple[JointType, ...],
    pnames: tuple[str, ...],
    given: Mapping[str, str] | None,
) -> dict[str, int]:
    """alias -> parameter index: ``given`` (alias -> parameter name, checked), then for
    every parameter the rule's default name and the former default name, where they differ
    from every parameter name and from each other's."""
    index = {pn: i for i, pn in enumerate(pnames)}
    out: dict[str, int] = {}
    if given is not None:
        if not isinstance(given, Mapping):
            raise InputError(f"param_aliases: expected a mapping alias -> name, found {given!r}")
        for alias, target in given.items():
            if not isinstance(alias, str) or not alias:
                raise InputError(f"param_aliases: expected non-empty strings, found {alias!r}")
            i = index.get(target) if isinstance(target, str) else None
            if i is None:
                raise InputError(
                    f"param_aliases[{alias!r}]: expected a parameter name, found {target!r}"
                )
            if index.get(alias, i) != i:
                raise InputError(
                    f"param_aliases[{alias!r}]: is the name of another parameter; an alias "
                    "must not shadow a parameter name"
                )
            if alias not in index:
                out[alias] = i
    auto: dict[str, int] = {}
    ambiguous: set[str] = set()
    k = 0
    for name, jt in zip(names, joints, strict=True):
        for suffixes_i, (new, old) in enumerate(
            zip(jt.param_suffixes, jt.former_suffixes, strict=True)
        ):
            for candidate in (f"{name}.{new}", f"{name}.{old}"):
                if candidate in index or candidate in out:
                    continue
                if auto.get(candidate, k + suffixes_i) != k + suffixes_i:
                    ambiguous.add(candidate)
                auto[candidate] = k + suffixes_i
        k += jt.dof
    out.update((a, i) for a, i in auto.items() if a not in ambiguous)
    return out
