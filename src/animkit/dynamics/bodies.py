"""Inertial parameters of a figure's links: :class:`Body` and :class:`Bodies`.

A body is rigidly attached to its joint's frame (after the joint's last primitive): mass
(the figure's mass unit, kilograms for URDF), centre of mass in the joint frame (length
unit) and the 3x3 inertia about the centre of mass in the joint frame's axes (mass x
length²). ``sk.with_bodies(bodies)`` gives the figure its bodies; joints without a body
are massless.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike

from animkit._checks import positive_number
from animkit.errors import InputError, UnknownNameError
from animkit.typing import FloatArray

__all__ = ["Bodies", "Body", "BodyArrays"]

T = TypeVar("T")

_SYMMETRY_TOL = 1e-9  # relative to the largest entry
_TRIANGLE_TOL = 1e-9  # relative to the largest principal moment


def _inertia_problem(inertia: FloatArray) -> str | None:
    """Why a 3x3 matrix is no rigid body's inertia about its centre of mass, or None."""
    scale = float(np.abs(inertia).max(initial=0.0))
    if np.abs(inertia - inertia.T).max() > _SYMMETRY_TOL * max(scale, 1e-300):
        return f"expected a symmetric inertia, found {inertia.tolist()}"
    if scale == 0.0:
        return None  # a point mass
    moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    if moments[0] <= 0.0:
        return f"expected a positive definite inertia, found principal moments {moments.tolist()}"
    if moments[0] + moments[1] < moments[2] * (1.0 - _TRIANGLE_TOL):
        return (
            "expected principal moments satisfying the triangle inequality "
            f"(I1 + I2 >= I3), found {moments.tolist()}"
        )
    return None


@dataclass(frozen=True, init=False, eq=False)
class Body:
    """A rigid body attached to a joint's frame.

    Args:
        mass: > 0, the mass unit (kg for URDF figures).
        com: (3,) centre of mass in the joint frame, length unit.
        inertia: (3, 3) inertia about the centre of mass in the joint frame's axes, or (3,)
            principal moments on the joint frame's axes (mass x length²). Symmetric
            positive definite, principal moments satisfying the triangle inequality; or
            exactly zero, a point mass (as URDF sensor links often are).

    Raises:
        InputError: naming the field and what was found.
    """

    mass: float
    com: FloatArray
    inertia: FloatArray

    def __init__(self, mass: float, com: ArrayLike, inertia: ArrayLike) -> None:
        m = positive_number(mass, "mass")
        c = np.array(com, dtype=np.float64)
        if c.shape != (3,) or not np.isfinite(c).all():
            raise InputError(f"com: expected 3 finite numbers, found {np.asarray(com).tolist()}")
        i = np.array(inertia, dtype=np.float64)
        if i.shape == (3,):
            i = np.diag(i)
        if i.shape != (3, 3) or not np.isfinite(i).all():
            raise InputError(
                f"inertia: expected a finite (3, 3) matrix or 3 moments, found "
                f"{np.asarray(inertia).tolist()}"
            )
        problem = _inertia_problem(i)
        if problem is not None:
            raise InputError(f"inertia: {problem}")
        i = 0.5 * (i + i.T)
        c.flags.writeable = False
        i.flags.writeable = False
        object.__setattr__(self, "mass", m)
        object.__setattr__(self, "com", c)
        object.__setattr__(self, "inertia", i)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Body)
            and self.mass == other.mass
            and bool(np.array_equal(self.com, other.com))
            and bool(np.array_equal(self.inertia, other.inertia))
        )

    def __hash__(self) -> int:
        return hash((self.mass, self.com.tobytes(), self.inertia.tobytes()))


@dataclass(frozen=True)
class BodyArrays:
    """Bodies laid out by joint index: mass (J,), com (J, 3), inertia (J, 3, 3); zero mass
    for a massless joint."""

    mass: FloatArray
    com: FloatArray
    inertia: FloatArray


class Bodies(Mapping[str, Body]):
    """Bodies by joint name: ``Bodies({"upper_arm": Body(2.0, (0, 0, -0.15), (...))})``.

    Values may be :class:`Body` objects or mappings with ``mass``, ``com`` and ``inertia``.
    Joints not named carry no mass. Immutable.

    Raises:
        InputError: ``bodies['name'].field: ...`` for a body that is no rigid body.
    """

    def __init__(self, bodies: Mapping[str, Body | Mapping[str, object]] | None = None) -> None:
        checked: dict[str, Body] = {}
        for name, body in (bodies or {}).items():
            if not isinstance(name, str) or not name:
                raise InputError(f"bodies: expected joint names as keys, found {name!r}")
            if isinstance(body, Body):
                checked[name] = body
                continue
            if not isinstance(body, Mapping):
                raise InputError(
                    f"bodies[{name!r}]: expected a Body or a mapping with mass, com, inertia, "
                    f"found {body!r}"
                )
            unknown = set(body) - {"mass", "com", "inertia"}
            if unknown:
                raise InputError(
                    f"bodies[{name!r}]: unknown field(s) {sorted(unknown)}; expected mass, "
                    "com, inertia"
                )
            try:
                checked[name] = Body(**body)  # type: ignore[arg-type]
            except InputError as e:
                raise InputError(f"bodies[{name!r}].{e}") from None
            except TypeError:
                raise InputError(f"bodies[{name!r}]: expected mass and inertia") from None
        self._bodies = checked
        self._memo: dict[int, tuple[object, object]] = {}

    def __getitem__(self, name: str) -> Body:
        return self._bodies[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._bodies)

    def __len__(self) -> int:
        return len(self._bodies)

    def __repr__(self) -> str:
        total = sum(b.mass for b in self._bodies.values())
        return f"Bodies({len(self)} bodies, total mass {total:g})"

    def memo(self, key: object, make: Callable[[], T]) -> T:
        """``make()``, computed once per ``key`` object (held here, compared by identity):
        the dynamics keep a figure's compiled model with its bodies this way."""
        hit = self._memo.get(id(key))
        if hit is not None and hit[0] is key:
            return hit[1]  # type: ignore[return-value]
        value = make()
        self._memo[id(key)] = (key, value)
        return value

    @property
    def total_mass(self) -> float:
        """The sum of the masses."""
        return float(sum(b.mass for b in self._bodies.values()))

    def arrays(self, joint_names: Sequence[str]) -> BodyArrays:
        """The bodies laid out for joints ``joint_names``.

        Raises:
            UnknownNameError: for a body whose joint is not among ``joint_names`` (lists them).
        """
        index = {name: j for j, name in enumerate(joint_names)}
        n = len(joint_names)
        mass = np.zeros(n)
        com = np.zeros((n, 3))
        inertia = np.zeros((n, 3, 3))
        for name, body in self._bodies.items():
            j = index.get(name)
            if j is None:
                shown = ", ".join(list(joint_names)[:60])
                raise UnknownNameError(f"bodies: unknown joint {name!r}; known: {shown}")
            mass[j], com[j], inertia[j] = body.mass, body.com, body.inertia
        for a in (mass, com, inertia):
            a.flags.writeable = False
        return BodyArrays(mass, com, inertia)
