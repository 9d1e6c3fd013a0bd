"""Sparse matrices built row by row."""

from __future__ import annotations

import scipy.sparse as sp

__all__ = ["Triplets"]


class Triplets:
    """Rows of a sparse matrix, appended as (row, column, value)."""

    def __init__(self) -> None:
        self.r: list[int] = []
        self.c: list[int] = []
        self.v: list[float] = []
        self.b: list[float] = []
        self.scale: list[float] = []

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
