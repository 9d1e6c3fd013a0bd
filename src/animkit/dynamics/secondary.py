"""Secondary motion: spring chains (tails, antennae, hair, cables) driven by a primary motion.

The chosen joints' parameters s become dynamic; every other parameter b follows the primary
motion (interpolated by a cubic spline through its frames, with its rates and
accelerations). Each spring pulls s towards the primary's own values s_p and holds the
figure's weight at the primary pose, so a figure that does not move keeps its pose:

    M_ss s̈ = g_s(q_p) - k (s - s_p) - d (ṡ - ṡ_p) - [RNEA(q, q̇, (b̈, 0))]_s

(q = (b, s), q_p the primary pose, g_s the gravity torque on s). The chain lags when the
figure accelerates, overshoots when it stops and settles with the damping d. Steps are of a
fixed length in time (at most ``max_step``), whatever the frame rate, semi-implicit with
the spring and damper taken at the step's end (stable however stiff), and the result is
sampled at the primary's frames.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.curves import cubic_spline
from animkit.dynamics._model import compiled, gravity_vectors
from animkit.dynamics.algorithms import inverse_dynamics, mass_matrix
from animkit.errors import InputError
from animkit.skeleton import Motion

__all__ = ["secondary"]

FloatArray = NDArray[np.float64]


def _per_param(value: ArrayLike, n: int, what: str) -> FloatArray:
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,) or not np.isfinite(a).all() or (a < 0).any():
        raise InputError(f"{what}: expected a number >= 0 or {n} of them (one per parameter)")
    return a


def secondary(
    motion: Motion,
    joints: Sequence[str],
    stiffness: ArrayLike = 50.0,
    damping: ArrayLike = 1.0,
    gravity: ArrayLike | None = None,
    max_step: float = 1 / 480,
) -> Motion:
    """The primary ``motion`` with the parameters of ``joints`` simulated as springs.

    Args:
        motion: the primary motion; its skeleton needs bodies on the chain's joints.
        joints: the joints whose parameters move by physics (a tail's joints, say).
        stiffness: k, torque per radian (force per length unit for a prismatic joint), one
            number or one per chain parameter.
        damping: d, torque per radian per second, one number or one per chain parameter.
        gravity: (3,); None for 9.81 against the figure's up axis.
        max_step: the longest integration step, seconds.

    Returns:
        a :class:`~animkit.skeleton.Motion` at the same frames.

    Raises:
        InputError: for an unknown joint, a joint without parameters, a chain that moves no
            mass, or a bad stiffness, damping or step.
    """
    sk = motion.skeleton
    if isinstance(joints, str) or not joints:
        raise InputError("joints: expected a non-empty list of joint names")
    chain = sorted({i for name in joints for i in range(*sk.param_slice(name).indices(sk.dof))})
    for name in joints:
        s = sk.param_slice(name)
        if s.stop == s.start:
            raise InputError(f"joints: joint {name!r} has no parameters to move")
    comp = compiled(sk)
    massless = [sk.param_names[i] for i in chain if i in comp.massless_params]
    if massless:
        raise InputError(f"secondary: parameter(s) {massless} move no mass; give them bodies")
    s_index = np.array(chain)
    k = _per_param(stiffness, len(chain), "stiffness")
    d = _per_param(damping, len(chain), "damping")
    if not (math.isfinite(max_step) and max_step > 0):
        raise InputError(f"max_step: expected a positive number of seconds, found {max_step!r}")
    g = gravity_vectors(sk, gravity)
    frames = motion.num_frames
    if frames < 2:
        return motion
    times = motion.times
    spline = cubic_spline(times, motion.params)
    substeps = max(1, math.ceil(motion.frame_time / max_step - 1e-9))
    h = motion.frame_time / substeps
    out = motion.params.copy()
    s = motion.params[0, s_index].copy()
    sd = spline.derivative(times[0], 1)[s_index]
    zero = np.zeros(sk.dof)
    for frame in range(1, frames):
        for sub in range(substeps):
            t = times[frame - 1] + sub * h
            q_p = spline(t)
            qd_p = spline.derivative(t, 1)
            qdd_p = spline.derivative(t, 2)
            q, qd, qdd = q_p.copy(), qd_p.copy(), qdd_p.copy()
            q[s_index], qd[s_index], qdd[s_index] = s, sd, 0.0
            hold = inverse_dynamics(sk, q_p, zero, zero, g)[s_index]
            bias = inverse_dynamics(sk, q, qd, qdd, g)[s_index]
            m_ss = mass_matrix(sk, q)[np.ix_(s_index, s_index)]
            # semi-implicit Euler with the spring and damper taken at the new state:
            # (M + h d + h² k) ṡ' = M ṡ + h (g_s(q_p) - bias - k (s - s_p) + d ṡ_p)
            lhs = m_ss + np.diag(h * d + h * h * k)
            rhs = m_ss @ sd + h * (hold - bias - k * (s - q_p[s_index]) + d * qd_p[s_index])
            sd = np.linalg.solve(lhs, rhs)
            s = s + h * sd
        if not np.isfinite(s).all():
            raise InputError(
                f"secondary: the chain left the finite numbers at frame {frame} (lower max_step)"
            )
        out[frame, s_index] = s
    return Motion(sk, out, motion.frame_time, motion.start_time)
