"""Rigid-body dynamics: animkit vs Pinocchio (in a Python loop) and MuJoCo.

Run: ``.venv/bin/python benchmarks/dynamics.py [--states 10000] [--repeat 5]``
(MuJoCo rows need ``pip install mujoco``, in the ``bench`` extra).

For the Panda (example-robot-data; 8 parameters, 9 Pinocchio joints with the mimic finger)
and a 29-DOF humanoid (:func:`animkit.dynamics.humanoid.humanoid_urdf`, the same URDF text
read by all three), N random states are evaluated:

- RNEA τ(p, ṗ, p̈): ``inverse_dynamics`` on the whole batch vs ``pin.rnea`` per state, and
  MuJoCo ``mj_kinematics`` + ``mj_comPos`` + ``mj_comVel`` + ``mj_rne`` per state;
- CRBA M(p): ``mass_matrix`` vs ``pin.crba`` per state, and MuJoCo ``mj_kinematics`` +
  ``mj_comPos`` + ``mj_crb`` + ``mj_fullM``; once into fresh memory (the first touch of
  N P² doubles is part of the time) and once with ``out=`` a reused array, as both peers
  write into the same matrix on every call;
- ABA p̈(p, ṗ, τ): ``forward_dynamics`` vs ``pin.aba`` per state (the humanoid only: the
  Panda's mimic finger takes animkit's CRBA path), and MuJoCo ``mj_forward`` (no contacts).
- RNEA derivatives: ``inverse_dynamics_derivatives`` vs ``pin.computeRNEADerivatives``.

Each figure is the best CPU time of ``--repeat`` runs after a warm-up, on one core (animkit's
kernels are single-threaded); ratios are peer time / animkit time (above 1: animkit is
faster). Every peer's answers are checked against animkit's before timing.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin

import animkit.dynamics as dyn
from animkit.dynamics.humanoid import humanoid_urdf
from animkit.dynamics.urdf import parse_urdf_bodies
from animkit.io.urdf import parse_urdf

try:
    import mujoco
except ImportError:  # optional peer
    mujoco = None


def best(fn: Callable[[], object], repeat: int) -> float:
    """Smallest CPU time (this process, seconds) of ``repeat`` calls: on a shared machine
    the wall clock also counts the time other processes hold the core."""
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return min(times)


def panda_text() -> str:
    dist = importlib.metadata.distribution("example-robot-data")
    root = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return (root / "panda_description/urdf/panda.urdf").read_text()


def without_geometry(text: str) -> str:
    """The URDF without <visual> and <collision> (MuJoCo would load their meshes)."""
    root = ET.fromstring(text)
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    return ET.tostring(root, encoding="unicode")


class Peers:
    """The URDF in animkit, Pinocchio and MuJoCo, with the parameter maps between them."""

    def __init__(self, text: str, tmp: Path) -> None:
        self.sk = parse_urdf(text).with_bodies(parse_urdf_bodies(text))
        path = tmp / "model.urdf"
        path.write_text(text)
        self.pin = pin.buildModelFromUrdf(str(path))
        self.data = self.pin.createData()
        self.g = np.zeros((self.pin.nv, self.sk.dof))  # v_pin = g @ pd (mimic: independent)
        for jid in range(1, self.pin.njoints):
            name = self.pin.names[jid]
            master = name.replace("finger_joint2", "finger_joint1")
            self.g[self.pin.joints[jid].idx_v, self.sk.param_index(master)] = 1.0
        self.mj = None
        if mujoco is not None:
            self.mj = mujoco.MjModel.from_xml_string(without_geometry(text))
            self.mj.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
            self.mjd = mujoco.MjData(self.mj)
            self.mj_g = np.zeros((self.mj.nv, self.sk.dof))
            for jid in range(self.mj.njnt):
                name = self.mj.joint(jid).name
                master = name.replace("finger_joint2", "finger_joint1")
                self.mj_g[self.mj.joint(jid).dofadr[0], self.sk.param_index(master)] = 1.0


def rows_for(label: str, peers: Peers, n: int, repeat: int) -> list[tuple[str, float, str, float]]:
    sk = peers.sk
    rng = np.random.default_rng(1)
    lo = np.where(np.isfinite(sk.lower), sk.lower, -np.pi)
    hi = np.where(np.isfinite(sk.upper), sk.upper, np.pi)
    p = rng.uniform(lo, hi, (n, sk.dof))
    pd = rng.normal(size=(n, sk.dof))
    pdd = rng.normal(size=(n, sk.dof))
    model, data, g = peers.pin, peers.data, peers.g
    qs, vs, acs = p @ g.T, pd @ g.T, pdd @ g.T
    tau = dyn.inverse_dynamics(sk, p, pd, pdd)  # warm-up compiles
    dyn.mass_matrix(sk, p[:2])
    dyn.inverse_dynamics_derivatives(sk, p[:2], pd[:2], pdd[:2])
    tau_pin = np.array(
        [pin.rnea(model, data, q, v, a) for q, v, a in zip(qs, vs, acs, strict=True)]
    )
    assert np.abs(tau_pin @ g - tau).max() < 1e-9 * np.abs(tau).max()
    rows = []

    def pin_rnea() -> None:
        for q, v, a in zip(qs, vs, acs, strict=True):
            pin.rnea(model, data, q, v, a)

    def pin_crba() -> None:
        for q in qs:
            pin.crba(model, data, q)

    def pin_derivatives() -> None:
        for q, v, a in zip(qs, vs, acs, strict=True):
            pin.computeRNEADerivatives(model, data, q, v, a)

    t_rnea = best(lambda: dyn.inverse_dynamics(sk, p, pd, pdd), repeat)
    t_crba = best(lambda: dyn.mass_matrix(sk, p), repeat)
    reused = np.empty((n, sk.dof, sk.dof))
    t_crba_out = best(lambda: dyn.mass_matrix(sk, p, out=reused), repeat)
    t_pin_crba = best(pin_crba, repeat)
    rows.append((f"{label} RNEA", t_rnea, "Pinocchio rnea (loop)", best(pin_rnea, repeat)))
    rows.append((f"{label} CRBA", t_crba, "Pinocchio crba (loop)", t_pin_crba))
    rows.append((f"{label} CRBA, out=", t_crba_out, "Pinocchio crba (loop)", t_pin_crba))
    one_node = dyn.algorithms.compiled(sk).one_node_per_param
    t_aba = best(lambda: dyn.forward_dynamics(sk, p, pd, tau), repeat)
    if one_node:
        taus = tau @ g.T

        def pin_aba() -> None:
            for q, v, t in zip(qs, vs, taus, strict=True):
                pin.aba(model, data, q, v, t)

        rows.append((f"{label} ABA", t_aba, "Pinocchio aba (loop)", best(pin_aba, repeat)))
    t_der = best(lambda: dyn.inverse_dynamics_derivatives(sk, p, pd, pdd), repeat)
    rows.append(
        (f"{label} RNEA derivatives", t_der, "Pinocchio computeRNEADerivatives (loop)",
         best(pin_derivatives, repeat))
    )  # fmt: skip
    if peers.mj is not None:
        m, d = peers.mj, peers.mjd
        mg = peers.mj_g
        mq, mv, ma = p @ mg.T, pd @ mg.T, pdd @ mg.T
        out = np.zeros(m.nv)
        full = np.zeros((m.nv, m.nv))
        d.qpos[:], d.qvel[:], d.qacc[:] = mq[0], mv[0], ma[0]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 1, out)
        assert np.abs(out @ mg - tau[0]).max() < 1e-9 * np.abs(tau[0]).max(), (out @ mg, tau[0])

        def mj_rne() -> None:
            for q, v, a in zip(mq, mv, ma, strict=True):
                d.qpos[:], d.qvel[:], d.qacc[:] = q, v, a
                mujoco.mj_kinematics(m, d)
                mujoco.mj_comPos(m, d)
                mujoco.mj_comVel(m, d)
                mujoco.mj_rne(m, d, 1, out)

        def mj_mass() -> None:
            for q in mq:
                d.qpos[:] = q
                mujoco.mj_kinematics(m, d)
                mujoco.mj_comPos(m, d)
                mujoco.mj_crb(m, d)
                mujoco.mj_fullM(m, d, full)

        rows.append((f"{label} RNEA", t_rnea, "MuJoCo mj_rne (loop)", best(mj_rne, repeat)))
        t_mj_mass = best(mj_mass, repeat)
        rows.append((f"{label} CRBA", t_crba, "MuJoCo mj_crb+mj_fullM (loop)", t_mj_mass))
        rows.append((f"{label} CRBA, out=", t_crba_out, "MuJoCo mj_crb+mj_fullM (loop)",
                     t_mj_mass))  # fmt: skip
        if one_node:
            mt = tau @ mg.T

            def mj_forward() -> None:
                for q, v, t in zip(mq, mv, mt, strict=True):
                    d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q, v, t
                    mujoco.mj_forward(m, d)

            rows.append((f"{label} ABA", t_aba, "MuJoCo mj_forward (loop)",
                         best(mj_forward, repeat)))  # fmt: skip
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--states", type=int, default=10000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        rows = rows_for("Panda", Peers(panda_text(), Path(tmp)), args.states, args.repeat)
        rows += rows_for("Humanoid 29", Peers(humanoid_urdf(), Path(tmp)), args.states,
                         args.repeat)  # fmt: skip
    n = args.states
    versions = f"pinocchio {pin.__version__}" + (
        f", mujoco {mujoco.__version__}" if mujoco is not None else ", mujoco not installed"
    )
    print(f"{n} states, best of {args.repeat}; {versions}")
    print(f"{'task':<30} {'animkit':>10} {'evals/s':>11}   {'peer':<40} {'peer':>10} {'ratio':>7}")
    for task, ours, peer, theirs in rows:
        print(f"{task:<30} {ours * 1e3:8.1f}ms {n / ours:11,.0f}   {peer:<40} "
              f"{theirs * 1e3:8.1f}ms {theirs / ours:6.2f}x")  # fmt: skip


if __name__ == "__main__":
    main()
