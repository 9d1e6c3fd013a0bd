"""Sparse matrices of fixed pattern, assembled from raw values by precomputed maps.

The transcription's Jacobians and Hessian keep their sparsity pattern for the whole
solve; only values change. Each is laid out once (a sorted CSR pattern) and every
iteration writes its values through index maps (``np.bincount``) and one constant
sparse matrix per product with the row-function Jacobian, instead of rebuilding scipy
matrices operation by operation.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from animkit.typing import IntArray

__all__ = ["Pattern", "product_map"]

Array = NDArray[Any]


class Pattern:
    """A CSR pattern (shape, indptr, indices sorted per row) built from (row, col) pairs."""

    def __init__(self, shape: tuple[int, int], rows: Array, cols: Array) -> None:
        self.shape = shape
        keys = np.sort(np.asarray(rows, np.int64) * shape[1] + np.asarray(cols, np.int64))
        if keys.size:
            keys = keys[np.r_[True, keys[1:] != keys[:-1]]]
        self.keys = keys
        r = keys // shape[1]
        self.indices = (keys % shape[1]).astype(np.int32)
        self.indptr = np.zeros(shape[0] + 1, dtype=np.int32)
        np.cumsum(np.bincount(r, minlength=shape[0]), out=self.indptr[1:])
        self.nnz = int(keys.size)
        self.row = r

    def where(self, rows: Array, cols: Array) -> IntArray:
        """Positions in the data array of entries (rows, cols), which must be present."""
        k = np.asarray(rows, np.int64) * self.shape[1] + np.asarray(cols, np.int64)
        pos = np.searchsorted(self.keys, k)
        if pos.size and (pos.max() >= self.nnz or (self.keys[pos] != k).any()):
            raise ValueError("entry outside the pattern")
        return pos.astype(np.int64)

    def matrix(self, data: Array) -> sp.csr_matrix:
        return sp.csr_matrix((data, self.indices, self.indptr), shape=self.shape, copy=False)


def product_map(M: sp.csr_matrix, J: Pattern) -> tuple[Pattern, sp.csr_matrix]:
    """For a constant M (m, k) and J (k, n) of pattern ``J``: the pattern of M @ J and the
    constant matrix S with (M @ J).data == S @ J.data."""
    Mc = sp.csr_matrix(M)
    Mc.sum_duplicates()
    coo = Mc.tocoo()
    counts = np.diff(J.indptr)[coo.col]
    e_rows = np.repeat(coo.row, counts)
    weights = np.repeat(coo.data, counts)
    starts = np.repeat(J.indptr[coo.col].astype(np.int64), counts)
    offs = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    src = starts + offs
    cols = J.indices[src]
    out = Pattern((Mc.shape[0], J.shape[1]), e_rows, cols)
    dst = out.where(e_rows, cols)
    S = sp.csr_matrix((weights, (dst, src)), shape=(out.nnz, J.nnz))
    return out, S


def _pattern_of(M: sp.spmatrix) -> tuple[Pattern, IntArray, Array]:
    """M's pattern, the positions of M's (summed) entries in it, and their values."""
    coo = sp.csr_matrix(M)  # type: ignore[call-overload]
    coo.sum_duplicates()
    c = coo.tocoo()
    pat = Pattern(c.shape, c.row, c.col)
    return pat, pat.where(c.row, c.col), c.data.copy()


class Assembler:
    """The precomputed layout of one transcription's Jacobians and Hessian (see module)."""

    def __init__(self, tr: Any) -> None:
        n, R, nY = tr.n, tr.R, tr.nY
        self.jy = Pattern((R * nY, n), *_jy_pairs(tr))
        if not np.array_equal(self.jy.indices, tr._jy_indices) or not np.array_equal(
            self.jy.indptr, tr._jy_indptr
        ):
            raise AssertionError("row Jacobian layout")
        # collocation Jacobian: A0 + hc A1 + hc^2 A2, and the phase-duration column
        A0, A1, A2 = (sp.csr_matrix(a) for a in tr.col_A)
        ncol = A0.shape[0]
        tcols = tr.nzv + tr.col_phase
        rows_all: list[Array] = [np.arange(ncol)]
        cols_all: list[Array] = [tcols]
        self._col_parts = []
        for a in (A0, A1, A2):
            a = a.copy()
            a.sum_duplicates()
            c = a.tocoo()
            rows_all.append(c.row)
            cols_all.append(c.col)
            self._col_parts.append((c.row, c.col, c.data))
        self.col = Pattern((ncol, n), np.concatenate(rows_all), np.concatenate(cols_all))
        self._col_pos = [self.col.where(r, c) for r, c, _ in self._col_parts]
        self._col_tpos = self.col.where(np.arange(ncol), tcols)
        self.lin, self._lin_pos, self._lin_val = _pattern_of(tr.lin_A)
        self.ey, self._ey_S = product_map(tr.ey_A, self.jy)
        self.gl, self._gl_pos, self._gl_val = _pattern_of(tr.gl_A)
        self.gy, self._gy_S = product_map(tr.gy_A, self.jy)
        m_obs = tr.obs_row.size
        base = tr.obs_row * nY + tr.P + 2 * tr.obs_q
        code = np.arange(2 * m_obs, dtype=np.float64) + 1.0
        M_obs = sp.csr_matrix(
            (code, (np.repeat(np.arange(m_obs), 2), np.stack([base, base + 1], -1).reshape(-1))),
            shape=(m_obs, R * nY),
        )
        self.obs, S = product_map(M_obs, self.jy)
        self._obs_S = S
        self._obs_w = np.rint(S.data).astype(np.int64) - 1
        fl = tr.flight
        self.laws = Pattern((fl.m, n), fl.jac_rows, fl.jac_cols)
        self._laws_pos = self.laws.where(fl.jac_rows, fl.jac_cols)
        A_pats = [self.col, self.lin, self.ey, self.laws]
        G_pats = [self.gl, self.gy, self.obs]
        self.A = _stack(A_pats, n)
        self.G = _stack(G_pats, n)
        D = tr.D
        self._A_scale = D[self.A.indices] / tr.c_scale[self.A.row]
        self._G_scale = D[self.G.indices] / tr.g_scale[self.G.row]
        # Hessian: row blocks, the phase-duration rows and columns, the force regularizer
        hr, hc, _ = tr._hess_pattern
        fr = tr.force_reg.tocoo()
        T = tr.nzv + np.arange(tr.nT)
        every = np.arange(n)
        rows = [hr, np.repeat(T, n), np.tile(every, tr.nT), fr.row, every]
        cols = [hc, np.tile(every, tr.nT), np.repeat(T, n), fr.col, every]
        self.H = Pattern((n, n), np.concatenate(rows), np.concatenate(cols))
        self._h_block = self.H.where(hr, hc)
        self._h_trow = self.H.where(np.repeat(T, n), np.tile(every, tr.nT)).reshape(tr.nT, n)
        self._h_tcol = self.H.where(np.tile(every, tr.nT), np.repeat(T, n)).reshape(tr.nT, n)
        self._h_fr = self.H.where(fr.row, fr.col)
        # the flight laws: (p, v) blocks of their rows
        pv = fl.pv
        npv = pv.shape[1]
        self._h_laws = self.H.where(np.repeat(pv, npv, axis=1), np.tile(pv, (1, npv)))
        self._h_laws_tt = self.H.where(fl.tcol, fl.tcol)
        v0 = fl.cols[fl.flight][:, 2:4] if fl.rows.size else np.zeros((0, 2), np.int64)
        tc = np.repeat(fl.tcol[:, None], 2, axis=1)
        self._h_laws_tv = (self.H.where(tc, v0), self.H.where(v0, tc))
        self._h_fr_val = fr.data.copy()
        self._h_scale = D[self.H.row] * D[self.H.indices] / tr.f_scale
        self.A1T = A1.T.tocsr()
        self.eyT = tr.ey_A.T
        self.gyT = tr.gy_A.T
        self.col_sel = (tr.col_phase[None, :] == np.arange(tr.nT)[:, None]).astype(np.float64)
        self.row_sel = (tr.row_phase[None, :] == np.arange(tr.nT)[:, None]).astype(np.float64)
        self.A2T = A2.T.tocsr()
        # the constant products of Transcription.functions, stacked: one mat-vec each
        self._x_stack = sp.vstack([*tr.col_A, tr.lin_A, tr.gl_A], format="csr")
        self._y_stack = sp.vstack([tr.ey_A, tr.gy_A], format="csr")
        self.force_reg = sp.csr_matrix(tr.force_reg)
        self._tr = tr

    def values(self, xu: Array, T: Array, Y: Array) -> tuple[Array, Array]:
        """The scaled equalities (m_eq,) and the linear and row inequalities (the first
        rows of g, scaled) at unscaled variables xu (n,), durations T and rows Y."""
        tr = self._tr
        ncol, nlin, ney = tr.col_A[0].shape[0], tr.lin_A.shape[0], tr.ey_A.shape[0]
        hc = T[tr.col_phase] / np.array(tr.nint)[tr.col_phase]
        ax = self._x_stack @ xu
        col = ax[:ncol] + hc * ax[ncol : 2 * ncol] + hc**2 * ax[2 * ncol : 3 * ncol]
        lin = ax[3 * ncol : 3 * ncol + nlin] - tr.lin_b
        ay = self._y_stack @ Y.reshape(-1)
        c = np.concatenate([col, lin, ay[:ney] - tr.ey_b]) / tr.c_scale[: ncol + nlin + ney]
        g = np.concatenate([ax[3 * ncol + nlin :] - tr.gl_b, ay[ney:] - tr.gy_b])
        return c, g / tr.g_scale[: g.size]

    def jacobians(
        self, hc: Array, dT: Array, jy_data: Array, d: Array, laws: Array
    ) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """The scaled equality and inequality Jacobians (see Transcription.derivatives);
        ``laws`` the flight laws' Jacobian values (see FlightLaws.jacobian)."""
        col = np.zeros(self.col.nnz)
        (_, _, v0), (r1, _, v1), (r2, _, v2) = self._col_parts
        col[self._col_pos[0]] += v0
        col[self._col_pos[1]] += hc[r1] * v1
        col[self._col_pos[2]] += hc[r2] ** 2 * v2
        col[self._col_tpos] += dT
        lin = np.zeros(self.lin.nnz)
        lin[self._lin_pos] = self._lin_val
        lw = np.bincount(self._laws_pos, laws, self.laws.nnz) if laws.size else np.zeros(0)
        a_data = np.concatenate([col, lin, self._ey_S @ jy_data, lw]) * self._A_scale
        gl = np.zeros(self.gl.nnz)
        gl[self._gl_pos] = self._gl_val
        parts = [gl, self._gy_S @ jy_data]
        if self.obs.nnz:
            S = self._obs_S
            w = sp.csr_matrix((2.0 * d.reshape(-1)[self._obs_w], S.indices, S.indptr), S.shape)
            parts.append(w @ jy_data)
        else:
            parts.append(np.zeros(0))
        g_data = np.concatenate(parts) * self._G_scale
        return self.A.matrix(a_data), self.G.matrix(g_data)

    def hessian(
        self,
        block_values: Array,
        cross: Array,
        tt: Array,
        laws: tuple[Array, Array, Array] | None = None,
    ) -> sp.csr_matrix:
        """The scaled Hessian from the row blocks' values (in ``_hess_pattern`` order), the
        phase-duration cross terms (nT, n), the durations' own second derivatives and the
        flight laws' (see FlightLaws.hessian)."""
        data = np.zeros(self.H.nnz)
        data[self._h_block] = block_values
        nzv = self._tr.nzv
        for ph in range(cross.shape[0]):
            data[self._h_trow[ph]] += cross[ph]
            data[self._h_tcol[ph]] += cross[ph]
            data[self._h_trow[ph, nzv + ph]] += tt[ph]
        if laws is not None:
            blocks, ltt, ltv = laws
            np.add.at(data, self._h_laws.reshape(-1), blocks.reshape(-1))
            np.add.at(data, self._h_laws_tt, ltt)
            np.add.at(data, self._h_laws_tv[0].reshape(-1), ltv.reshape(-1))
            np.add.at(data, self._h_laws_tv[1].reshape(-1), ltv.reshape(-1))
        data *= self._h_scale
        data[self._h_fr] += self._h_fr_val
        return self.H.matrix(data)


def _jy_pairs(tr: Any) -> tuple[Array, Array]:
    counts = np.diff(tr._jy_indptr)
    rows = np.repeat(np.arange(counts.size), counts)
    return rows, tr._jy_indices


def _stack(pats: list[Pattern], n: int) -> Pattern:
    rows, cols, off = [], [], 0
    for p in pats:
        rows.append(p.row + off)
        cols.append(p.indices.astype(np.int64))
        off += p.shape[0]
    out = Pattern((off, n), np.concatenate(rows), np.concatenate(cols))
    return out
