"""The same robot in animkit and in Pinocchio: an affine map from our parameters to
Pinocchio's configuration, velocity and acceleration, found by joint names."""

from __future__ import annotations

import importlib.metadata
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from animkit.skeleton import Skeleton

ROBOTS = {
    "panda": "panda_description/urdf/panda.urdf",  # a mimic finger
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "talos_arm": "talos_data/robots/talos_left_arm.urdf",
    "talos": "talos_data/robots/talos_full_v2.urdf",  # both legs and arms, mimic grippers
    "human": "human_description/robots/human.urdf",
}


def robot_path(name: str) -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    root = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return root / ROBOTS[name]


def _mimics(root: ET.Element) -> dict[str, tuple[str, float, float]]:
    direct = {}
    for el in root.findall("joint"):
        m = el.find("mimic")
        if m is not None and el.get("type") != "fixed":
            direct[el.get("name")] = (
                m.get("joint"),
                float(m.get("multiplier", 1.0)),
                float(m.get("offset", 0.0)),
            )
    out = {}
    for name, (master, mult, off) in direct.items():
        while master in direct:
            master2, mult2, off2 = direct[master]
            master, mult, off = master2, mult * mult2, mult * off2 + off
        out[name] = (master, mult, off)
    return out  # type: ignore[return-value]


class PinocchioTwin:
    """Pinocchio's model of a URDF, and v_pin = G ṗ, q_pin from p (mimic joints independent)."""

    def __init__(self, sk: Skeleton, path: Path) -> None:
        self.model = pin.buildModelFromUrdf(str(path))
        self.data = self.model.createData()
        mimics = _mimics(ET.parse(path).getroot())
        self.g = np.zeros((self.model.nv, sk.dof))
        self.b = np.zeros(self.model.nv)
        for jid in range(1, self.model.njoints):
            name, iv = self.model.names[jid], self.model.joints[jid].idx_v
            if name in mimics:
                master, mult, off = mimics[name]
                self.g[iv, sk.param_index(master)], self.b[iv] = mult, off
            else:
                self.g[iv, sk.param_index(name)] = 1.0

    def q(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        v = self.g @ p + self.b
        q = np.zeros(self.model.nq)
        for jid in range(1, self.model.njoints):
            joint = self.model.joints[jid]
            if joint.nq == 1:
                q[joint.idx_q] = v[joint.idx_v]
            else:  # continuous: unit complex number
                q[joint.idx_q : joint.idx_q + 2] = np.cos(v[joint.idx_v]), np.sin(v[joint.idx_v])
        return q

    def rnea(self, p, pd, pdd):
        g = self.g
        return g.T @ pin.rnea(self.model, self.data, self.q(p), g @ pd, g @ pdd)

    def crba(self, p):
        m = pin.crba(self.model, self.data, self.q(p))
        m = np.triu(m) + np.triu(m, 1).T
        return self.g.T @ m @ self.g

    def aba(self, p, pd, tau):
        """p̈ for our τ; only where G is a permutation (no mimic joints)."""
        g = self.g
        return g.T @ pin.aba(self.model, self.data, self.q(p), g @ pd, g @ tau)

    def rnea_derivatives(self, p, pd, pdd):
        g = self.g
        dq, dv, _ = pin.computeRNEADerivatives(self.model, self.data, self.q(p), g @ pd, g @ pdd)
        return g.T @ dq @ g, g.T @ dv @ g

    def center_of_mass(self, p):
        return pin.centerOfMass(self.model, self.data, self.q(p)).copy()


def random_states(sk: Skeleton, n: int, seed: int):
    """p inside the limits (unlimited: [-pi, pi]), ṗ and p̈ standard normal."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(sk.lower), sk.lower, -np.pi)
    hi = np.where(np.isfinite(sk.upper), sk.upper, np.pi)
    p = rng.uniform(lo, hi, size=(n, sk.dof))
    return p, rng.normal(size=(n, sk.dof)), rng.normal(size=(n, sk.dof))
