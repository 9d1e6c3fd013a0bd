"""A sparse LDL^T factorization with static (diagonal) pivots, compiled.

The solver's KKT matrices keep one sparsity pattern from iteration to iteration, so the
fill-reducing ordering (minimum degree on K + K^T, from SuperLU's symbolic analysis), the
elimination tree and the rows of L (row k's pattern is the reach of column k's entries in
the elimination tree) are computed once; each iteration only scatters the new values into
the permuted upper triangle (for the interior point's KKT matrices, H + G^T S G and A
straight from their CSR values, by positions found once) and runs the numeric up-looking
factorization row by row.

Without pivoting D's signs are K's inertia (Sylvester's law), which is what the interior
point needs to detect a Hessian that is not positive definite on the constraints' null
space. A zero pivot is reported as a failed factorization.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

__all__ = ["SparseLDL"]

Array = NDArray[Any]


@numba.njit(cache=True)
def _etree(n, up, ui, parent, lnz, flag):
    """Elimination tree and column counts of L from the upper triangle (CSC) of K."""
    for k in range(n):
        parent[k] = -1
        flag[k] = k
        lnz[k] = 0
        for p in range(up[k], up[k + 1]):
            i = ui[p]
            if i < k:
                while flag[i] != k:
                    if parent[i] == -1:
                        parent[i] = k
                    lnz[i] += 1
                    flag[i] = k
                    i = parent[i]


@numba.njit(cache=True)
def _position(up, ui, row, col):
    """Where entry (row, col), row <= col, of the permuted upper pattern (CSC) is stored in
    ``ui``; -1 if it is not in the pattern."""
    lo, hi = up[col], up[col + 1] - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if ui[mid] < row:
            lo = mid + 1
        else:
            hi = mid
    if lo > hi or ui[lo] != row:
        return -1
    return lo


@numba.njit(cache=True)
def _scatter(kp, ki, kx, inv, up, ui, ux):
    """Add K's entries (CSC) into the permuted upper pattern; False where one is missing."""
    ux[:] = 0.0
    n = kp.size - 1
    for j in range(n):
        pj = inv[j]
        for q in range(kp[j], kp[j + 1]):
            pi = inv[ki[q]]
            if pi > pj:
                continue
            at = _position(up, ui, pi, pj)
            if at < 0:
                return False
            ux[at] += kx[q]
    return True


@numba.njit(cache=True)
def _part_positions(kp, ki, r0, c0, sym, inv, up, ui, out):
    """out[q]: where entry q of a block (CSR, at rows r0.., columns c0..) goes in the
    permuted upper pattern; -1 for the lower half of a symmetric (``sym``) block; False
    where an entry is missing."""
    for i in range(kp.size - 1):
        for q in range(kp[i], kp[i + 1]):
            j = ki[q]
            out[q] = -1
            if sym and j < i:
                continue
            a = inv[i + r0]
            b = inv[j + c0]
            at = _position(up, ui, min(a, b), max(a, b))
            if at < 0:
                return False
            out[q] = at
    return True


@numba.njit(cache=True)
def _scatter_part(kp, ki, kx, r0, c0, sym, inv, up, ui, ux):
    """Add a block (CSR, at rows r0.., columns c0..) into the permuted upper pattern;
    a symmetric block (``sym``) gives only its entries on and above its diagonal."""
    pos = np.empty(ki.size, np.int64)
    if not _part_positions(kp, ki, r0, c0, sym, inv, up, ui, pos):
        return False
    for q in range(ki.size):
        if pos[q] >= 0:
            ux[pos[q]] += kx[q]
    return True


@numba.njit(cache=True)
def _gram_positions(gp, gi, inv, up, ui):
    """For G (CSR, m x n): every pair q1 <= q2 of entries in one row, its row and where
    G^T diag(s) G's entry (col q1, col q2) goes in the permuted upper pattern."""
    m = gp.size - 1
    count = 0
    for r in range(m):
        k = gp[r + 1] - gp[r]
        count += k * (k + 1) // 2
    q1 = np.empty(count, np.int64)
    q2 = np.empty(count, np.int64)
    rows = np.empty(count, np.int64)
    pos = np.empty(count, np.int64)
    t = 0
    for r in range(m):
        for a in range(gp[r], gp[r + 1]):
            for b in range(a, gp[r + 1]):
                i, j = inv[gi[a]], inv[gi[b]]
                q1[t], q2[t], rows[t] = a, b, r
                pos[t] = _position(up, ui, min(i, j), max(i, j))
                t += 1
    return q1, q2, rows, pos


@numba.njit(cache=True)
def _scatter_kkt(ux, hpos, hx, apos, ax, q1, q2, grow, gpos, gx, s):
    """ux = H + G^T diag(s) G (upper) and A below it, by precomputed positions."""
    ux[:] = 0.0
    for q in range(hpos.size):
        if hpos[q] >= 0:
            ux[hpos[q]] += hx[q]
    for q in range(apos.size):
        ux[apos[q]] += ax[q]
    for t in range(gpos.size):
        ux[gpos[t]] += s[grow[t]] * gx[q1[t]] * gx[q2[t]]


@numba.njit(cache=True)
def _add_diagonal(diag, inv, up, ux):
    for i in range(diag.size):
        k = inv[i]
        ux[up[k + 1] - 1] += diag[i]  # the diagonal closes every column


@numba.njit(cache=True)
def _symbolic(n, up, ui, lp, parent, li, rp, ri, pos, pattern, flag, lnz):
    """The rows of L in the order the up-looking factorization visits them: row k's
    columns i < k are ri[rp[k]:rp[k+1]] (the reach of K's column k in the elimination
    tree, in topological order), L[k, i] is stored at pos; fills L's row indices li."""
    q = 0
    for k in range(n):
        top = n
        flag[k] = k
        lnz[k] = 0
        for p in range(up[k], up[k + 1]):
            i = ui[p]
            length = 0
            while flag[i] != k:
                pattern[length] = i
                length += 1
                flag[i] = k
                i = parent[i]
            while length > 0:
                top -= 1
                length -= 1
                pattern[top] = pattern[length]
        rp[k] = q
        while top < n:
            i = pattern[top]
            at = lp[i] + lnz[i]
            li[at] = k
            ri[q] = i
            pos[q] = at
            lnz[i] += 1
            q += 1
            top += 1
    rp[n] = q


@numba.njit(cache=True)
def _numeric(n, up, ui, ux, lp, li, lx, d, y, rp, ri, pos):
    """Up-looking LDL^T on the rows laid out by :func:`_symbolic`; returns -1, or the
    first column with a zero pivot."""
    for k in range(n):
        for p in range(up[k], up[k + 1]):
            y[ui[p]] += ux[p]
        dk = y[k]
        y[k] = 0.0
        for q in range(rp[k], rp[k + 1]):
            i = ri[q]
            yi = y[i]
            y[i] = 0.0
            for p in range(lp[i], pos[q]):
                y[li[p]] -= lx[p] * yi
            lki = yi / d[i]
            dk -= lki * yi
            lx[pos[q]] = lki
        if abs(dk) <= 1e-13 or not np.isfinite(dk):
            y[:] = 0.0
            return k
        d[k] = dk
    return -1


@numba.njit(cache=True)
def _solve(n, lp, li, lx, d, b):
    for j in range(n):
        bj = b[j]
        for p in range(lp[j], lp[j + 1]):
            b[li[p]] -= lx[p] * bj
    for j in range(n):
        b[j] /= d[j]
    for j in range(n - 1, -1, -1):
        s = b[j]
        for p in range(lp[j], lp[j + 1]):
            s -= lx[p] * b[li[p]]
        b[j] = s


class SparseLDL:
    """LDL^T of symmetric matrices that share one sparsity pattern (grown on demand).

    ``factor(K)`` (K: (N, N) scipy sparse, symmetric) returns False on a zero pivot;
    ``negative`` then counts D's negative entries (K's negative eigenvalues) and
    ``solve(b)`` solves K x = b for b (N,).
    """

    def __init__(self, K: sp.spmatrix) -> None:
        Kc = sp.csc_matrix(K)
        n = self.n = Kc.shape[0]
        pattern = sp.csc_matrix((np.ones(Kc.nnz), Kc.indices, Kc.indptr), shape=Kc.shape)
        pattern = pattern + pattern.T + sp.eye(n, format="csc")
        lu = spla.splu(
            pattern.tocsc(),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        self.order = np.argsort(lu.perm_c).astype(np.int64)  # new position -> old index
        self.inv = np.asarray(lu.perm_c, dtype=np.int64)  # old index -> new position
        self._up: Array = np.zeros(n + 1, dtype=np.int64)
        self._ui: Array = np.zeros(0, dtype=np.int64)
        self._grow(Kc)
        self.negative = 0
        self._kkt_key: tuple[Array, ...] | None = None
        self._kkt_maps: tuple[Array, ...] = ()

    def _grow(self, K: sp.csc_matrix) -> None:
        """Union K's (permuted, upper) pattern into the stored one; redo the symbolic step."""
        n = self.n
        coo = K.tocoo()
        r, c = self.inv[coo.row], self.inv[coo.col]
        lo, hi = np.minimum(r, c), np.maximum(r, c)
        old = sp.csc_matrix((np.ones(self._ui.size), self._ui, self._up), shape=(n, n))
        new = sp.csc_matrix((np.ones(lo.size), (lo, hi)), shape=(n, n))
        U = (old + new + sp.eye(n, format="csc")).tocsc()
        U.sort_indices()
        self._up = U.indptr.astype(np.int64)
        self._ui = U.indices.astype(np.int64)
        self._ux = np.zeros(self._ui.size)
        self._parent = np.zeros(n, dtype=np.int64)
        lnz = np.zeros(n, dtype=np.int64)
        self._flag = np.zeros(n, dtype=np.int64)
        _etree(n, self._up, self._ui, self._parent, lnz, self._flag)
        self._lp = np.concatenate([[0], np.cumsum(lnz)]).astype(np.int64)
        self._li = np.zeros(int(self._lp[-1]), dtype=np.int64)
        self._lx = np.zeros(int(self._lp[-1]))
        self._d = np.zeros(n)
        self._y = np.zeros(n)
        nl = int(self._lp[-1])
        self._rp = np.zeros(n + 1, dtype=np.int64)
        self._ri = np.zeros(nl, dtype=np.int64)
        self._pos = np.zeros(nl, dtype=np.int64)
        _symbolic(
            n,
            self._up,
            self._ui,
            self._lp,
            self._parent,
            self._li,
            self._rp,
            self._ri,
            self._pos,
            np.zeros(n, dtype=np.int64),
            self._flag,
            lnz,
        )

    @classmethod
    def from_parts(cls, n: int, parts: list[tuple[sp.csr_matrix, int, int]]) -> SparseLDL:
        """The factorization for matrices laid out as ``parts`` (see :meth:`factor_parts`)."""
        return cls(_assemble(n, parts))

    def factor_parts(self, parts: list[tuple[sp.csr_matrix, int, int]], diag: Array) -> bool:
        """Factor the symmetric matrix made of ``parts`` (block, first row, first column):
        a block on the diagonal (row == column) is symmetric and read from its upper
        triangle, one below it stands also for its transpose; plus ``diag`` (N,)."""
        ux = self._ux
        for _attempt in range(2):
            ux[:] = 0.0
            ok = True
            for M, r0, c0 in parts:
                Mc = M if isinstance(M, sp.csr_matrix) else sp.csr_matrix(M)
                ok = _scatter_part(
                    Mc.indptr,
                    Mc.indices,
                    Mc.data,
                    r0,
                    c0,
                    r0 == c0,
                    self.inv,
                    self._up,
                    self._ui,
                    ux,
                )
                if not ok:
                    break
            if ok:
                break
            self._grow(_assemble(self.n, parts))
            ux = self._ux
        _add_diagonal(np.asarray(diag, dtype=np.float64), self.inv, self._up, ux)
        return self._numeric()

    @classmethod
    def for_kkt(cls, H: sp.csr_matrix, G: sp.csr_matrix, A: sp.csr_matrix) -> SparseLDL:
        """The factorization for the interior point's KKT matrices (see :meth:`factor_kkt`)."""
        n = H.shape[0]
        return cls.from_parts(n + A.shape[0], [(_kkt_pattern(H, G), 0, 0), (A, n, 0)])

    def factor_kkt(
        self, H: sp.csr_matrix, G: sp.csr_matrix, s: Array, A: sp.csr_matrix, diag: Array
    ) -> bool:
        """Factor [[H + G^T diag(s) G, A^T], [A, 0]] + diag(``diag``) for H (n, n) symmetric,
        G (m_in, n), s (m_in,), A (m_eq, n), all CSR: their values go straight into the
        pattern by positions worked out once per sparsity pattern (kept while the patterns'
        index arrays stay the same)."""
        key = (H.indptr, H.indices, G.indptr, G.indices, A.indptr, A.indices)
        old = self._kkt_key
        same = old is not None and all(
            a is b or np.array_equal(a, b) for a, b in zip(key, old, strict=True)
        )
        if not same:
            self._kkt_maps = self._kkt_positions(H, G, A)
            self._kkt_key = key
        hpos, apos, q1, q2, grow, gpos = self._kkt_maps
        _scatter_kkt(self._ux, hpos, H.data, apos, A.data, q1, q2, grow, gpos, G.data, s)
        _add_diagonal(np.asarray(diag, dtype=np.float64), self.inv, self._up, self._ux)
        return self._numeric()

    def _kkt_positions(
        self, H: sp.csr_matrix, G: sp.csr_matrix, A: sp.csr_matrix
    ) -> tuple[Array, ...]:
        n = H.shape[0]
        for _attempt in range(2):
            hpos = np.empty(H.nnz, np.int64)
            apos = np.empty(A.nnz, np.int64)
            where = (self.inv, self._up, self._ui)
            ok = _part_positions(H.indptr, H.indices, 0, 0, True, *where, hpos)
            ok = ok and _part_positions(A.indptr, A.indices, n, 0, False, *where, apos)
            q1, q2, grow, gpos = _gram_positions(G.indptr, G.indices, self.inv, self._up, self._ui)
            if ok and (gpos >= 0).all():
                return hpos, apos, q1, q2, grow, gpos
            self._grow(_assemble(self.n, [(_kkt_pattern(H, G), 0, 0), (A, n, 0)]))
        raise AssertionError("KKT pattern")

    @property
    def nnz(self) -> int:
        """Entries of L below the diagonal."""
        return int(self._lp[-1])

    def factor(self, K: sp.spmatrix) -> bool:
        Kc = sp.csc_matrix(K)
        kp = Kc.indptr.astype(np.int64)
        ki = Kc.indices.astype(np.int64)
        kx = Kc.data.astype(np.float64)
        if not _scatter(kp, ki, kx, self.inv, self._up, self._ui, self._ux):
            self._grow(Kc)
            _scatter(kp, ki, kx, self.inv, self._up, self._ui, self._ux)
        return self._numeric()

    def _numeric(self) -> bool:
        bad = _numeric(
            self.n,
            self._up,
            self._ui,
            self._ux,
            self._lp,
            self._li,
            self._lx,
            self._d,
            self._y,
            self._rp,
            self._ri,
            self._pos,
        )
        if bad >= 0:
            return False
        self.negative = int((self._d < 0).sum())
        return True

    @property
    def diagonal(self) -> Array:
        """D, in the factorization's order (N,)."""
        return self._d.copy()

    def lower(self) -> sp.csc_matrix:
        """L (unit lower triangular, in the factorization's order), for tests."""
        n = self.n
        return sp.csc_matrix((self._lx, self._li, self._lp), shape=(n, n)) + sp.eye(n)

    def solve(self, b: Array) -> Array:
        x = np.ascontiguousarray(b, dtype=np.float64)[self.order].copy()
        _solve(self.n, self._lp, self._li, self._lx, self._d, x)
        out = np.empty_like(x)
        out[self.order] = x
        return out


def _assemble(n: int, parts: list[tuple[sp.csr_matrix, int, int]]) -> sp.csc_matrix:
    """The symmetric pattern (values 1) of a matrix given by parts."""
    rows: list[Array] = [np.arange(n)]
    cols: list[Array] = [np.arange(n)]
    for M, r0, c0 in parts:
        coo = sp.coo_matrix(M)
        rows += [coo.row + r0, coo.col + c0]
        cols += [coo.col + c0, coo.row + r0]
    r, c = np.concatenate(rows), np.concatenate(cols)
    return sp.csc_matrix((np.ones(r.size), (r, c)), shape=(n, n))


def _kkt_pattern(H: sp.csr_matrix, G: sp.csr_matrix) -> sp.csr_matrix:
    """The pattern (values 1) of H + G^T G."""
    Gs = sp.csr_matrix((np.ones(G.nnz), G.indices, G.indptr), G.shape)
    Hs = sp.csr_matrix((np.ones(H.nnz), H.indices, H.indptr), H.shape)
    return sp.csr_matrix(Hs + Gs.T @ Gs)
