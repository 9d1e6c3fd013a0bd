"""Planar articulated figures: kinematics, inverse dynamics and their exact derivatives.

A :class:`PlanarModel` is a skeleton whose motion stays in the world x-z plane (z up): a
root that translates along its x and z axes and turns about y, and hinges about y below it.
Every world point of the figure is then

    x(p) = const + L p + sum_t R(phi_k(t)) a_t,     phi_k = phi0_k + S_k . p

with R(phi) the rotation about +y acting on (x, z) coordinates, so positions, velocities,
accelerations and the Newton-Euler generalized forces

    tau = sum_i m_i J_i^T (c_i'' + g e_z) + sum_i I_i S_i^T phi_i''

come out batched over any leading shape, with their derivatives in closed form. The
functions are complex-analytic (sums, products, cos, sin), so a complex step through any of
them differentiates it once more to rounding; the solver uses that for its Hessian blocks.

Shapes: p, pd, pdd (..., P); points (..., Q, 2) as (x, z) in the skeleton's length unit;
Jacobians (..., Q, 2, P); tau (..., P) in the units of force x length (hinges) and force
(root translations). Gravity points along -z.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.skeleton.joints import Fixed, Mimic

__all__ = ["PlanarBody", "PlanarModel", "PointSet"]

Array = NDArray[Any]
_E = np.array([[0.0, 1.0], [-1.0, 0.0]])  # dR/dphi = R @ _E, _E @ _E = -I


class PlanarBody(NamedTuple):
    """Mass properties of the body moved by one joint.

    Attributes:
        mass: kilograms (or the figure's mass unit), > 0.
        com: centre of mass in the joint's frame, (3,), length unit; y must be 0.
        inertia: moment of inertia about the y axis through the centre of mass
            (mass x length^2), >= 0.
    """

    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: float = 0.0


def _lin(lin: Array, p: Array) -> Array:
    """sum_p lin[q, d, p] p[..., p] -> (..., Q, 2)."""
    q = lin.shape[0]
    return (p @ lin.reshape(2 * q, lin.shape[-1]).T).reshape(*p.shape[:-1], q, 2)


def _spread(inc: Array, w: Array, sel: Array) -> Array:
    """sum_t inc[q, t] w[..., t, d] sel[t, p] -> (..., Q, 2, P)."""
    x = w[..., :, :, None] * sel[:, None, :]
    lead = x.shape[:-3]
    out = inc @ x.reshape(*lead, sel.shape[0], 2 * sel.shape[1])
    return out.reshape(*lead, inc.shape[0], 2, sel.shape[1])


def _gram(a: Array, b: Array) -> Array:
    """sum_{b, d} a[..., b, d, p] b[..., b, d, r] -> (..., P, P)."""
    lead = a.shape[:-3]
    a2 = a.reshape(*lead, a.shape[-3] * a.shape[-2], a.shape[-1])
    b2 = b.reshape(*b.shape[:-3], b.shape[-3] * b.shape[-2], b.shape[-1])
    return np.swapaxes(a2, -1, -2) @ b2


def _tmat(x: Array, f: Array) -> Array:
    """sum_{q, d} x[..., q, d, p] f[..., q, d] -> (..., P)."""
    lead = x.shape[:-3]
    k = x.shape[-3] * x.shape[-2]
    x2 = x.reshape(*lead, k, x.shape[-1])
    return (f.reshape(*f.shape[:-2], 1, k) @ x2)[..., 0, :]


def _outer_sel(c: Array, sel: Array) -> Array:
    """sum_t c[..., t] sel[t, p] sel[t, r] -> (..., P, P)."""
    return np.swapaxes(c[..., :, None] * sel, -1, -2) @ sel


def _rot(phi: Array) -> tuple[Array, Array]:
    return np.cos(phi), np.sin(phi)


def _apply(c: Array, s: Array, a: Array) -> Array:
    """R(phi) a for angles (..., T) and vectors a (T, 2): (..., T, 2)."""
    return np.stack([c * a[:, 0] + s * a[:, 1], -s * a[:, 0] + c * a[:, 1]], axis=-1)


class PointSet:
    """Q points of the figure, each ``const + L p + sum of rotated vectors`` (see module).

    Built by :meth:`PlanarModel.point_set`; evaluate with :meth:`positions`,
    :meth:`jacobians` and the model's dynamics methods.
    """

    def __init__(self, model: PlanarModel, joints: Sequence[int], offsets: Array) -> None:
        const, lin, tq, tk, ta = [], [], [], [], []
        for q, (j, e) in enumerate(zip(joints, offsets, strict=True)):
            terms = [*model.origin_terms[j], (j, np.asarray(e, dtype=np.float64))]
            const.append(model.origin_const[j])
            lin.append(model.origin_lin[j])
            for k, a in terms:
                tq.append(q)
                tk.append(k)
                ta.append(a)
        self.count = len(joints)
        self.const = np.array(const).reshape(-1, 2)
        self.lin = np.array(lin).reshape(-1, 2, model.dof)
        self.term_angle = np.array(tk, dtype=np.int64)
        self.term_vec = np.array(ta).reshape(-1, 2)
        self.incidence = np.zeros((self.count, len(tk)))
        self.incidence[tq, np.arange(len(tk))] = 1.0
        self.term_sel = model.angle_sel[self.term_angle]  # (T, P)
        self.term_phi0 = model.angle0[self.term_angle]  # (T,)
        self.term_vec_e = self.term_vec @ _E.T  # E a, (T, 2)

    def _terms(self, p: Array) -> tuple[Array, Array]:
        phi = self.term_phi0 + p @ self.term_sel.T  # (..., T)
        c, s = _rot(phi)
        return _apply(c, s, self.term_vec), _apply(c, s, self.term_vec_e)  # u, w

    def positions(self, p: Array) -> Array:
        """World (x, z) of every point, (..., Q, 2)."""
        u, _ = self._terms(p)
        return self.const + _lin(self.lin, p) + self.incidence @ u

    def jacobians(self, p: Array) -> tuple[Array, Array]:
        """Positions (..., Q, 2) and their Jacobians d position / dp, (..., Q, 2, P)."""
        u, w = self._terms(p)
        pos = self.const + _lin(self.lin, p) + self.incidence @ u
        jac = self.lin + _spread(self.incidence, w, self.term_sel)
        return pos, jac

    def velocities(self, p: Array, pd: Array) -> Array:
        """World velocities (..., Q, 2) of the points."""
        _, w = self._terms(p)
        rate = pd @ self.term_sel.T
        return _lin(self.lin, pd) + self.incidence @ (w * rate[..., None])

    def velocity_jacobians(self, p: Array, pd: Array) -> tuple[Array, Array, Array]:
        """Velocities (..., Q, 2) and their derivatives by p and by pd, (..., Q, 2, P)."""
        u, w = self._terms(p)
        rate = pd @ self.term_sel.T
        vel = _lin(self.lin, pd) + self.incidence @ (w * rate[..., None])
        d_p = _spread(self.incidence, -u * rate[..., None], self.term_sel)
        jac = self.lin + _spread(self.incidence, w, self.term_sel)
        return vel, d_p, jac

    def accelerations(self, p: Array, pd: Array, pdd: Array) -> Array:
        """World accelerations (..., Q, 2) of the points."""
        u, w = self._terms(p)
        rate = pd @ self.term_sel.T
        acc = pdd @ self.term_sel.T
        terms = w * acc[..., None] - u * (rate * rate)[..., None]
        return _lin(self.lin, pdd) + self.incidence @ terms

    def force_terms(self, p: Array, f: Array) -> tuple[Array, Array, Array]:
        """Generalized force of point forces f (..., Q, 2): sum_q J_q^T f_q, (..., P), and its
        derivatives with respect to p, (..., P, P), and to f, (..., P, Q, 2)."""
        u, w = self._terms(p)
        jac = self.lin + _spread(self.incidence, w, self.term_sel)
        gen = _tmat(jac, f)
        ft = self.incidence.T @ f  # the force each term carries
        uf = (u * ft).sum(-1)
        d_p = -_outer_sel(uf, self.term_sel)
        return gen, d_p, np.moveaxis(jac, -1, -3)


class PlanarModel:
    """The planar dynamics of a skeleton with bodies (see the module docstring).

    Args:
        skeleton: joints in the x-z plane: the root may translate along its x and z axes
            (before any rotation) and turn about +-y; every other joint is a hinge about
            +-y (Revolute, BVHChannels of y rotations) or Fixed; offsets lie in the plane.
        bodies: joint name -> :class:`PlanarBody`; joints without one are massless.
        gravity: m/s^2 along -z; default 9.81.

    Raises:
        InputError: on a joint that leaves the plane or a bad body.
    """

    def __init__(
        self,
        skeleton: Skeleton,
        bodies: Mapping[str, PlanarBody],
        gravity: float | None = None,
    ) -> None:
        sk = skeleton
        n, dof = sk.num_joints, sk.dof
        self.skeleton = sk
        self.dof = dof
        self.gravity = 9.81 if gravity is None else float(gravity)
        self.angle0 = np.zeros(n)
        self.angle_sel = np.zeros((n, dof))
        self.origin_const: list[Array] = []
        self.origin_lin: list[Array] = []
        self.origin_terms: list[list[tuple[int, Array]]] = []
        self.root_translation = np.zeros(dof, dtype=bool)
        for j in range(n):
            off = sk.offsets[j]
            name = sk.names[j]
            if abs(off[1, 3]) > 1e-12 or abs(abs(off[1, 1]) - 1.0) > 1e-9 or off[1, 1] < 0:
                raise InputError(
                    f"joint {name!r}: expected an offset in the x-z plane (rotation about y "
                    f"only, no y translation) for planar dynamics, found {off[:3].tolist()}"
                )
            beta = math.atan2(off[0, 2], off[0, 0])
            d = np.array([off[0, 3], off[2, 3]])
            jt = sk.joints[j]
            if isinstance(jt, Mimic):
                raise InputError(f"joint {name!r}: Mimic joints are not supported in dynamics")
            parent = int(sk.parents[j])
            if parent < 0:
                const, lin, terms = d.copy(), np.zeros((2, dof)), []
                phi0, sel = beta, np.zeros(dof)
            else:
                const = self.origin_const[parent].copy()
                lin = self.origin_lin[parent].copy()
                terms = [*self.origin_terms[parent], (parent, d)]
                phi0, sel = self.angle0[parent] + beta, self.angle_sel[parent].copy()
            start = sk.param_slice(j).start
            rotated = False
            for prim in () if isinstance(jt, Fixed) else jt.primitives:
                ax = np.asarray(prim.axis)
                index = start + prim.param
                if prim.kind == "rotate" and abs(abs(ax[1]) - 1.0) < 1e-12:
                    sel[index] += math.copysign(1.0, ax[1])
                    rotated = True
                elif (
                    prim.kind == "translate"
                    and parent < 0
                    and not rotated
                    and abs(ax[1]) < 1e-12
                    and (abs(abs(ax[0]) - 1.0) < 1e-12 or abs(abs(ax[2]) - 1.0) < 1e-12)
                ):
                    c, s = math.cos(beta), math.sin(beta)
                    lin[:, index] = [c * ax[0] + s * ax[2], -s * ax[0] + c * ax[2]]
                    self.root_translation[index] = True
                else:
                    raise InputError(
                        f"joint {name!r}: expected hinges about y (and root translations "
                        f"along x, z) for planar dynamics, found a {prim.kind} about/along "
                        f"{prim.axis}"
                    )
            self.angle0[j] = phi0
            self.angle_sel[j] = sel
            self.origin_const.append(const)
            self.origin_lin.append(lin)
            self.origin_terms.append(terms)
        self.root_rotation = np.zeros(dof, dtype=bool)
        roots = [j for j in range(n) if sk.parents[j] < 0]
        if len(roots) != 1:
            raise InputError(f"planar dynamics: expected one root joint, found {len(roots)}")
        self.root_params = np.zeros(dof, dtype=bool)
        self.root_params[sk.param_slice(roots[0])] = True
        self.actuated = ~self.root_params

        js, coms, masses, inertias = [], [], [], []
        for key, body in bodies.items():
            j = sk.joint_index(key)
            b = PlanarBody(*body)
            com = np.asarray(b.com, dtype=np.float64)
            if not (b.mass > 0 and math.isfinite(b.mass)) or not (b.inertia >= 0):
                raise InputError(f"bodies[{key!r}]: expected mass > 0 and inertia >= 0, found {b}")
            if com.shape != (3,) or abs(com[1]) > 1e-12:
                raise InputError(f"bodies[{key!r}].com: expected (x, 0, z), found {b.com}")
            js.append(j)
            coms.append(com[[0, 2]])
            masses.append(float(b.mass))
            inertias.append(float(b.inertia))
        if not js:
            raise InputError("planar dynamics: expected at least one body with mass")
        self.body_joints = np.array(js, dtype=np.int64)
        self.masses = np.array(masses)
        self.inertias = np.array(inertias)
        self.total_mass = float(self.masses.sum())
        self._com_offsets = np.array(coms)
        self.coms = self.point_set(js, self._com_offsets)
        self.body_sel = self.angle_sel[self.body_joints]  # (B, P)
        self.com_root = False
        self._skeleton_model: PlanarModel = self

    def with_com_root(self) -> PlanarModel:
        """The same figure with the root's translation parameters standing for the centre of
        mass instead of the root joint's origin: the mass centre is then linear in p, so the
        collocation makes it an exact parabola in flight. Convert with
        :meth:`skeleton_params` and :meth:`problem_params`."""
        import copy

        out = copy.copy(self)
        pts = self.coms
        w = self.masses / self.total_mass
        shift_const = (w[:, None] * pts.const).sum(0)
        shift = [
            (int(pts.term_angle[t]), -w[q] * pts.term_vec[t])
            for q in range(pts.count)
            for t in np.flatnonzero(pts.incidence[q])
        ]
        out.origin_const = [c - shift_const for c in self.origin_const]
        out.origin_terms = [[*terms, *shift] for terms in self.origin_terms]
        out.coms = out.point_set(self.body_joints.tolist(), self._com_offsets)
        out.com_root = True
        out._skeleton_model = self
        return out

    def _trans(self) -> tuple[NDArray[np.int64], Array]:
        idx = np.flatnonzero(self.root_translation)
        return idx, self.origin_lin[0][:, idx]

    def skeleton_params(self, p: Array) -> Array:
        """The skeleton's parameters (..., P) for this model's parameters p."""
        if not self.com_root:
            return np.array(p, dtype=np.float64)
        idx, lin = self._trans()
        root = int(np.flatnonzero(self.skeleton.parents < 0)[0])
        origin = self.point_set([root], [(0.0, 0.0)]).positions(p)[..., 0, :]
        out = np.array(p, dtype=np.float64)
        const = self._skeleton_model.origin_const[root]
        out[..., idx] = np.linalg.solve(lin, (origin - const)[..., None])[..., 0]
        return out

    def problem_params(self, p_skeleton: Array) -> Array:
        """This model's parameters (..., P) for skeleton parameters."""
        if not self.com_root:
            return np.array(p_skeleton, dtype=np.float64)
        idx, lin = self._trans()
        com = self._skeleton_model.center_of_mass(p_skeleton)
        out = np.array(p_skeleton, dtype=np.float64)
        out[..., idx] = np.linalg.solve(lin, com[..., None])[..., 0]
        return out

    def point_set(self, joints: Sequence[int | str], offsets: ArrayLike) -> PointSet:
        """Points given as (joint, offset (x, z) or (x, y, z) in the joint's frame)."""
        idx = [self.skeleton.joint_index(j) for j in joints]
        off = np.asarray(offsets, dtype=np.float64)
        off = off.reshape(len(idx), off.shape[-1] if off.ndim > 1 else 2)
        if off.shape[1] == 3:
            off = off[:, [0, 2]]
        return PointSet(self, idx, off)

    # --- dynamics ----------------------------------------------------------------------------

    def inverse_dynamics(self, p: Array, pd: Array, pdd: Array) -> Array:
        """Generalized forces tau (..., P) that give accelerations pdd, without contact."""
        return self.inverse_dynamics_derivatives(p, pd, pdd)[0]

    def inverse_dynamics_derivatives(
        self, p: Array, pd: Array, pdd: Array
    ) -> tuple[Array, Array, Array, Array]:
        """tau (..., P) and d tau / dp, d tau / dpd, d tau / dpdd = M(p), each (..., P, P)."""
        pts = self.coms
        u, w = pts._terms(p)
        sel = pts.term_sel
        rate = pd @ sel.T
        acc = pdd @ sel.T
        jac = pts.lin + _spread(pts.incidence, w, sel)  # (..., B, 2, P)
        cdd = _lin(pts.lin, pdd) + pts.incidence @ (
            w * acc[..., None] - u * (rate * rate)[..., None]
        )
        m = self.masses
        y = m[:, None] * (cdd + np.array([0.0, self.gravity]))  # (..., B, 2)
        body_acc = pdd @ self.body_sel.T  # (..., B)
        tau = _tmat(jac, y) + (self.inertias * body_acc) @ self.body_sel
        mj = m[:, None, None] * jac
        mass = _gram(mj, jac) + np.einsum(
            "b,bp,br->pr", self.inertias, self.body_sel, self.body_sel
        )
        dcdd_dv = _spread(pts.incidence, -2.0 * u * rate[..., None], sel)
        d_v = _gram(mj, dcdd_dv)
        dcdd_dp = _spread(pts.incidence, -u * acc[..., None] - w * (rate * rate)[..., None], sel)
        yt = pts.incidence.T @ y
        uy = (u * yt).sum(-1)
        d_p = _gram(mj, dcdd_dp) - _outer_sel(uy, sel)
        return tau, d_p, d_v, np.broadcast_to(mass, d_p.shape)

    def mass_matrix(self, p: Array) -> Array:
        """The joint-space inertia M(p), (..., P, P)."""
        z = np.zeros_like(p)
        return self.inverse_dynamics_derivatives(p, z, z)[3]

    # --- whole-figure quantities ----------------------------------------------------------

    def center_of_mass(self, p: Array) -> Array:
        """Centre of mass (x, z), (..., 2)."""
        return np.einsum("b,...bd->...d", self.masses, self.coms.positions(p)) / self.total_mass

    def com_velocity(self, p: Array, pd: Array) -> Array:
        """Velocity of the centre of mass, (..., 2)."""
        return np.einsum("b,...bd->...d", self.masses, self.coms.velocities(p, pd)) / (
            self.total_mass
        )

    def angular_momentum(self, p: Array, pd: Array) -> Array:
        """Angular momentum about the y axis through the centre of mass, (...,)."""
        c = self.coms.positions(p)
        v = self.coms.velocities(p, pd)
        r = c - self.center_of_mass(p)[..., None, :]
        vr = v - self.com_velocity(p, pd)[..., None, :]
        orbital = self.masses * (r[..., 1] * vr[..., 0] - r[..., 0] * vr[..., 1])
        return orbital.sum(-1) + (self.inertias * (pd @ self.body_sel.T)).sum(-1)

    def kinetic_energy(self, p: Array, pd: Array) -> Array:
        """Kinetic energy (...,) in mass x length^2 / s^2."""
        v = self.coms.velocities(p, pd)
        spin = pd @ self.body_sel.T
        return 0.5 * (self.masses * (v * v).sum(-1) + self.inertias * spin * spin).sum(-1)

    def potential_energy(self, p: Array) -> Array:
        """Gravitational potential energy (...,) relative to z = 0."""
        return self.gravity * self.total_mass * self.center_of_mass(p)[..., 1]
