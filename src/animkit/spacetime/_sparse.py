"""Sparse matrices built row by row."""

from __future__ import annotations

from dataclasses import dataclass, field

import scipy.sparse as sp

__all__ = ["Triplets"]


@dataclass(eq=False)
class Triplets:
    """Rows of a sparse matrix, appended as (row, column, value): ``r``, ``c``, ``v`` one
    entry each; ``b`` and ``scale`` one per row (its right-hand side and scale)."""

    r: list[int] = field(default_factory=list)
    c: list[int] = field(default_factory=list)
    v: list[float] = field(default_factory=list)
    b: list[float] = field(default_factory=list)
    scale: list[float] = field(default_factory=list)

    def row(self, entries: list[tuple[int, float]], rhs: float = 0.0, scale: float = 1.0) -> None:
        i = len(self.b)
        for c, v in entries:
            self.r.append(i)
            self.c.append(c)
            self.v.append(v)
        self.b.append(rhs)
        self.scale.append(scale)

    def matrix(self, ncols: int) -> sp.csr_matrix:
        return sp.csr_matrix((self.v, (self.r, self.c)), shape=(len(self.b), ncols))

    @property
    def count(self) -> int:
        return len(self.b)
