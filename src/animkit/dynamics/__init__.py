"""Physically based animation: bodies, rigid-body dynamics on the skeleton's tables.

    import animkit as ak
    sk = ak.io.load_urdf("panda.urdf")
    sk = sk.with_bodies(ak.dynamics.urdf_bodies("panda.urdf"))
    tau = ak.dynamics.inverse_dynamics(sk, p, pd, pdd)      # RNEA (..., P)
    M = ak.dynamics.mass_matrix(sk, p)                      # CRBA (..., P, P)
    pdd = ak.dynamics.forward_dynamics(sk, p, pd, tau)      # ABA  (..., P)
    dtau_dp, dtau_dpd = ak.dynamics.inverse_dynamics_derivatives(sk, p, pd, pdd)

Every primitive of a joint (a rotation about, or translation along, one axis) is a virtual
one-degree-of-freedom joint with massless frames between; a joint's body hangs after its
last primitive. ``gravity=None`` means 9.81 m/s² against the figure's up axis.
"""

from __future__ import annotations

from animkit.dynamics.algorithms import (
    bias_forces,
    forward_dynamics,
    gravity_vector,
    inverse_dynamics,
    inverse_dynamics_derivatives,
    mass_matrix,
)
from animkit.dynamics.anthropometry import anthropometric, bodies_from_bones
from animkit.dynamics.bodies import Bodies, Body
from animkit.dynamics.collide import Spheres
from animkit.dynamics.quantities import (
    center_of_mass,
    centroidal_momentum,
    centroidal_momentum_matrix,
    com_jacobian,
    energy,
    total_mass,
)
from animkit.dynamics.report import MotionDynamics, motion_dynamics, save_dynamics_plot
from animkit.dynamics.secondary import secondary
from animkit.dynamics.simulate import Ground, SimulatedMotion, simulate
from animkit.dynamics.simulate_system import joint_armature
from animkit.dynamics.urdf import load_urdf_with_bodies, urdf_bodies

__all__ = [
    "Bodies",
    "Body",
    "Ground",
    "MotionDynamics",
    "SimulatedMotion",
    "Spheres",
    "anthropometric",
    "bias_forces",
    "bodies_from_bones",
    "center_of_mass",
    "centroidal_momentum",
    "centroidal_momentum_matrix",
    "com_jacobian",
    "energy",
    "forward_dynamics",
    "gravity_vector",
    "inverse_dynamics",
    "inverse_dynamics_derivatives",
    "joint_armature",
    "load_urdf_with_bodies",
    "mass_matrix",
    "motion_dynamics",
    "save_dynamics_plot",
    "secondary",
    "simulate",
    "total_mass",
    "urdf_bodies",
]
