"""The RNEA and the CRBA in numpy, for the small chains of secondary motion while the
compiled dynamics kernels are cold (see :func:`animkit.skeleton.compiling.use_compiled`).

The same world-coordinate formulation as the compiled kernels (:mod:`._kernels_core`: node
k per primitive, spatial motion (ω, v at the world origin), spatial force (moment about the
origin, force), bodies as m, h = m c and I_O), but vectorized over the nodes instead of
walked node by node: on a tree, world-frame velocities, accelerations and composite
inertias are sums over ancestors or descendants, so with the ancestor-or-self matrix
A (K, K) (A[k, a] = 1 when node a is k or above it)

    v = A (S ṗ),   a = a_0 + A (S p̈ + v × S ṗ),   F = Aᵀ f,   τ_k = S_k · F_k,

with f_k = I_k a_k + v_k ×* I_k v_k, and the CRBA's composite inertias IC = Aᵀ I give
M[l, k] = S_l · IC_k S_k for l at or above k. Only the node frames are a loop over the
nodes (one 3x3 product each), so a call costs some tens of microseconds for a chain of a
dozen primitives: far below the compilation for the few thousand steps of a demo.
"""

from __future__ import annotations

import numpy as np

from animkit.dynamics._model import Model
from animkit.errors import InputError
from animkit.skeleton.tables import ROT, ROTX, ROTY, ROTZ, TX, TY, TZ
from animkit.typing import FloatArray

__all__ = ["SmallDynamics"]


_ROTATIONS = (ROT, ROTX, ROTY, ROTZ)
_FRAME_AXES = {ROTX: 0, ROTY: 1, ROTZ: 2, TX: 0, TY: 1, TZ: 2}


def _cross_tensors() -> tuple[FloatArray, FloatArray]:
    """(3, 3, 3) and (6, 6, 6) constants with [a]× = a_j T[j] and v ×_motion = v_j C[j]
    (a spatial motion v = (ω, u): v × (xω, xu) = (ω × xω, ω × xu + u × xω))."""
    skew = np.zeros((3, 3, 3))  # skew[j, i, k] = ε_ijk
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        skew[j, i, k], skew[k, i, j] = 1.0, -1.0
    crm = np.zeros((6, 6, 6))
    crm[:3, :3, :3] = skew
    crm[:3, 3:, 3:] = skew
    crm[3:, 3:, :3] = skew
    return skew, crm


_SKEW, _CRM = _cross_tensors()
_SKEW_ROWS = _SKEW.reshape(3, 9)
_CRM = _CRM.reshape(6, 36)


def _skew(a: FloatArray) -> FloatArray:
    """[a]× (..., 3, 3) of vectors (..., 3)."""
    out: FloatArray = (a @ _SKEW_ROWS).reshape(*a.shape, 3)
    return out


class SmallDynamics:
    """τ = RNEA(p, ṗ, p̈) and M(p) of a dynamics :class:`~animkit.dynamics._model.Model`
    in numpy, for batches (N, P); equal to the compiled kernels to rounding."""

    def __init__(self, model: Model, dof: int) -> None:
        node_parent = [int(k) for k in model.node_parent]
        k_count = len(node_parent)
        self.dof = dof
        self.node_parent = node_parent
        self.parent_slot = np.array([k if k >= 0 else k_count for k in node_parent])
        self.params = np.asarray(model.params, dtype=np.int64)
        self.scales = np.asarray(model.scales, dtype=np.float64)
        self.biases = np.asarray(model.biases, dtype=np.float64)
        ancestry = np.zeros((k_count, k_count))
        for k in range(k_count):
            ancestry[k, k] = 1.0
            node = node_parent[k]
            while node >= 0:
                ancestry[k, node] = 1.0
                node = node_parent[node]
        self.ancestry = ancestry  # A[k, a] = 1: node a is node k or above it
        self.incidence = np.zeros((k_count, dof))  # G[k, p] = 1: node k moves parameter p
        self.incidence[np.arange(k_count), self.params] = 1.0
        axes = np.array(model.axes, dtype=np.float64)
        if model.has_ball:  # secondary.py sends such figures to the kernels
            raise InputError("SmallDynamics: a figure with exp-map ball joints needs the kernels")
        kinds = [int(kind) for kind in model.kinds]
        for k, kind in enumerate(kinds):
            if kind in _FRAME_AXES:
                axes[k] = np.eye(3)[_FRAME_AXES[kind]]
        rotates = np.array([kind in _ROTATIONS for kind in kinds], dtype=np.float64)
        self.rotates = rotates  # (K,) 1 for a rotation, 0 for a translation
        # a primitive's local transform, c I + s [a]× + (1 - c) a aᵀ + d a (translation d),
        # as constants times (c, s, 1 - c, d), after the fixed pre-transform of its node
        pre = np.tile(np.eye(4), (k_count, 1, 1))
        pre[:, :3, :3] = model.pre_rot
        pre[:, :3, 3] = model.pre_org
        self.pre = pre
        local = np.zeros((4, k_count, 4, 4))
        local[0, :, :3, :3] = rotates[:, None, None] * np.eye(3)
        local[1, :, :3, :3] = rotates[:, None, None] * np.tensordot(axes, _SKEW, axes=(1, 0))
        local[2, :, :3, :3] = rotates[:, None, None] * axes[:, :, None] * axes[:, None, :]
        local[3, :, :3, 3] = (1.0 - rotates)[:, None] * axes
        fixed = np.zeros((k_count, 4, 4))
        fixed[:, 3, 3] = 1.0
        fixed[:, :3, :3] = (1.0 - rotates)[:, None, None] * np.eye(3)
        self.step_terms = np.moveaxis(pre @ local, 0, 1).reshape(k_count, 4, 16)
        self.step_fixed = pre @ fixed
        self.pre_axis = np.einsum("kab,kb->ka", pre[:, :3, :3], axes)  # parent node's frame
        # each node's body as a spatial inertia (K, 6, 6) in the node's frame at its origin
        m = np.asarray(model.node_mass, dtype=np.float64)
        hx = np.tensordot(m[:, None] * model.node_com, _SKEW, axes=(1, 0))
        cx = np.tensordot(np.asarray(model.node_com, dtype=np.float64), _SKEW, axes=(1, 0))
        body = np.zeros((k_count, 6, 6))
        body[:, :3, :3] = model.node_inertia - m[:, None, None] * cx @ cx
        body[:, :3, 3:] = hx
        body[:, 3:, :3] = np.swapaxes(hx, -1, -2)
        body[:, 3:, 3:] = m[:, None, None] * np.eye(3)
        self.body = body

    def _frames(self, p: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Motion subspaces S (N, K, 6) and spatial inertias (N, K, 6, 6), world frame."""
        n, k_count = p.shape[0], len(self.node_parent)
        value = self.scales * p[:, self.params] + self.biases  # (N, K)
        angle = value * self.rotates
        c = np.cos(angle)
        terms = np.stack((c, np.sin(angle), 1.0 - c, value - angle), axis=-1)  # (N, K, 4)
        step = (terms[..., None, :] @ self.step_terms).reshape(n, k_count, 4, 4)
        step += self.step_fixed
        world = np.empty((n, k_count + 1, 4, 4))  # node_to_world; the last slot the world
        world[:, k_count] = np.eye(4)
        for k, par in enumerate(self.parent_slot):
            world[:, k] = world[:, par] @ step[:, k]
        above = world[:, self.parent_slot]  # each node's parent frame
        rot, org = world[:, :k_count, :3, :3], world[:, :k_count, :3, 3]
        axis = (above[..., :3, :3] @ self.pre_axis[..., None])[..., 0]
        before = (above @ self.pre[..., 3:])[..., :3, 0]
        motion = np.empty((n, k_count, 6))
        turn = self.rotates[:, None]
        motion[..., :3] = turn * axis
        lin = (_skew(before) @ axis[..., None])[..., 0]
        motion[..., 3:] = turn * lin + (1.0 - turn) * axis
        motion *= self.scales[:, None]
        # world inertia Xᵀ I X with X = [[Rᵀ, 0], [-Rᵀ [o]×, Rᵀ]] (world motion to node's)
        rt = np.swapaxes(rot, -1, -2)
        x = np.zeros((n, k_count, 6, 6))
        x[..., :3, :3] = rt
        x[..., 3:, 3:] = rt
        x[..., 3:, :3] = -rt @ _skew(org)
        six = np.swapaxes(x, -1, -2) @ self.body @ x
        return motion, six

    def rnea_and_mass(
        self, p: FloatArray, pd: FloatArray, pdd: FloatArray, gravity: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """τ (N, P) = RNEA(p, ṗ, p̈) with gravity (3,) or (N, 3), and M(p) (N, P, P), from
        one pass over the frames; p, pd, pdd (N, P)."""
        motion, six = self._frames(p)
        return self._rnea(motion, six, pd, pdd, gravity), self._mass(motion, six)

    def rnea(
        self, p: FloatArray, pd: FloatArray, pdd: FloatArray, gravity: FloatArray
    ) -> FloatArray:
        """τ (N, P) = RNEA(p, ṗ, p̈) with gravity (3,) or (N, 3); p, pd, pdd (N, P)."""
        motion, six = self._frames(p)
        return self._rnea(motion, six, pd, pdd, gravity)

    def _rnea(
        self,
        motion: FloatArray,
        six: FloatArray,
        pd: FloatArray,
        pdd: FloatArray,
        gravity: FloatArray,
    ) -> FloatArray:
        a_mat = self.ancestry
        sq = motion * pd[:, self.params, None]  # (N, K, 6)
        vel = a_mat @ sq
        cross = (vel @ _CRM).reshape(*vel.shape, 6)  # (N, K, 6, 6): v ×_motion
        base = np.zeros((pd.shape[0], 1, 6))
        base[..., 3:] = -np.broadcast_to(gravity, (pd.shape[0], 3))[:, None, :]
        drift = (cross @ sq[..., None])[..., 0]
        acc = base + a_mat @ (motion * pdd[:, self.params, None] + drift)
        momentum = six @ vel[..., None]
        force = six @ acc[..., None] - np.swapaxes(cross, -1, -2) @ momentum
        subtree = a_mat.T @ force[..., 0]
        out: FloatArray = np.sum(motion * subtree, axis=-1) @ self.incidence
        return out

    def _mass(self, motion: FloatArray, six: FloatArray) -> FloatArray:
        n, k_count = motion.shape[:2]
        composite = (self.ancestry.T @ six.reshape(n, k_count, 36)).reshape(n, k_count, 6, 6)
        column = (composite @ motion[..., None])[..., 0]
        upper = (motion @ np.swapaxes(column, -1, -2)) * self.ancestry.T  # l at or above k
        nodes = upper + np.swapaxes(upper, -1, -2)
        diag = np.arange(k_count)
        nodes[:, diag, diag] = upper[:, diag, diag]
        g = self.incidence
        out: FloatArray = g.T @ nodes @ g
        return out
