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
sampled at the primary's frames. The dynamics run in the compiled kernels once they are
loaded or cached; while they are cold (a first run), a chain of a demo's size runs them
in numpy (:mod:`animkit.dynamics.secondary_numpy`, equal to rounding) rather than wait
seconds for their compilation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from animkit.curves import cubic_spline
from animkit.dynamics import _kernels
from animkit.dynamics._model import compiled, gravity_vectors
from animkit.dynamics.algorithms import inverse_dynamics, mass_matrix
from animkit.dynamics.secondary_numpy import SmallDynamics
from animkit.errors import InputError
from animkit.skeleton import Motion, Skeleton
from animkit.skeleton.compiling import use_compiled
from animkit.typing import FloatArray

__all__ = ["secondary"]


# While the RNEA and CRBA kernels are cold, an integration of up to SMALL_STEPS units (a
# unit is one primitive at one step, some twenty microseconds in numpy) runs in numpy,
# until such integrations have spent STEP_BUDGET units (some seconds: the compilation's
# price); see animkit.skeleton.compiling.use_compiled.
SMALL_STEPS = 1 << 16
STEP_BUDGET = 1 << 18
_KERNELS = (_kernels.rnea_kernel, _kernels.crba_kernel)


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
    substeps = max(1, math.ceil(motion.frame_time / max_step - 1e-9))
    h = motion.frame_time / substeps
    times = motion.times
    spline = cubic_spline(times, motion.params)
    # the primary at every step's start: (F - 1, substeps) times, flattened
    step_times = (times[:-1, None] + np.arange(substeps) * h).reshape(-1)
    q_p = spline(step_times)
    qd_p = spline.derivative(step_times, 1)
    qdd_p = spline.derivative(step_times, 2)
    dynamics = _chain_dynamics(sk, g, step_times.shape[0])
    hold = dynamics.rnea(q_p, np.zeros_like(q_p), np.zeros_like(q_p))[:, s_index]
    s_p, sd_p = q_p[:, s_index], qd_p[:, s_index]
    qdd_p[:, s_index] = 0.0
    damp_spring = np.diag(h * d + h * h * k)
    out = motion.params.copy()
    s = motion.params[0, s_index].copy()
    sd = spline.derivative(times[0], 1)[s_index]
    step = 0
    for frame in range(1, frames):
        for _ in range(substeps):
            q, qd = q_p[step].copy(), qd_p[step].copy()
            q[s_index], qd[s_index] = s, sd
            bias, m = dynamics.bias_and_mass(q, qd, qdd_p[step])
            m_ss = m[np.ix_(s_index, s_index)]
            # semi-implicit Euler with the spring and damper taken at the new state:
            # (M + h d + h² k) ṡ' = M ṡ + h (g_s(q_p) - bias - k (s - s_p) + d ṡ_p)
            rhs = m_ss @ sd + h * (
                hold[step] - bias[s_index] - k * (s - s_p[step]) + d * sd_p[step]
            )
            sd = np.linalg.solve(m_ss + damp_spring, rhs)
            s = s + h * sd
            step += 1
        if not np.isfinite(s).all():
            raise InputError(
                f"secondary: the chain left the finite numbers at frame {frame} (lower max_step)"
            )
        out[frame, s_index] = s
    return Motion(sk, out, motion.frame_time, motion.start_time)


class _Compiled:
    """The chain's dynamics by the compiled kernels."""

    def __init__(self, sk: Skeleton, gravity: FloatArray) -> None:
        self.sk, self.gravity = sk, gravity

    def rnea(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        return inverse_dynamics(self.sk, q, qd, qdd, self.gravity)

    def bias_and_mass(
        self, q: FloatArray, qd: FloatArray, qdd: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        return self.rnea(q, qd, qdd), mass_matrix(self.sk, q)


class _Numpy:
    """The chain's dynamics in numpy (:class:`SmallDynamics`), while the kernels are cold."""

    def __init__(self, sk: Skeleton, gravity: FloatArray) -> None:
        self.small = SmallDynamics(compiled(sk).model, sk.dof)
        self.gravity = gravity

    def rnea(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        return self.small.rnea(q, qd, qdd, self.gravity)

    def bias_and_mass(
        self, q: FloatArray, qd: FloatArray, qdd: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        tau, m = self.small.rnea_and_mass(q[None], qd[None], qdd[None], self.gravity)
        return tau[0], m[0]


def _chain_dynamics(sk: Skeleton, gravity: FloatArray, steps: int) -> _Compiled | _Numpy:
    """The compiled kernels when they are loaded or cached (or the integration is long);
    numpy while they are cold (:func:`~animkit.skeleton.compiling.use_compiled`, a unit
    being one primitive at one step)."""
    if compiled(sk).model.has_ball:  # the numpy path knows hinges and slides only
        return _Compiled(sk, gravity)
    work = steps * sk.tables.num_primitives
    warm = [use_compiled(kernel, work, SMALL_STEPS, STEP_BUDGET) for kernel in _KERNELS]
    return _Compiled(sk, gravity) if all(warm) else _Numpy(sk, gravity)
