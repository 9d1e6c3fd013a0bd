"""The schedule of the differential solver's Levenberg-Marquardt iterations and restarts:
one set of constants for the numpy reference (:func:`animkit.ik.differential.iterate`,
:class:`animkit.ik._batch.Restarts`) and the compiled solver (:mod:`animkit.ik._kernel`).

Damping from the error norm (Fan and Yuan, "On the quadratic convergence of the
Levenberg-Marquardt method without nonsingularity assumption", Computing 74, 2005; Sugihara,
"Solvability-unconcerned inverse kinematics by the Levenberg-Marquardt method", IEEE T-RO
27(5), 2011): mu = lam |r| + min_damping (1 + tr(J M^-1 J^T) / m), |r| = sqrt(2 E), so that
mu -> 0 at a solution (quadratic convergence) and grows with the error far from one; a trial
that lowers E is accepted and lam shrinks by ``LAM_DOWN``, otherwise lam grows by
``LAM_UP`` (clamped to [``LAM_MIN``, ``LAM_MAX``]).

Restarts: an attempt that a restart follows stops when E fell by less than ``STALL_RATIO``
over ``STALL_WINDOW`` iterations (a local minimum, most often on a joint limit); a restart
starts from a seeded draw in the middle ``RESTART_SPREAD`` of each finite limit interval
(a start away from the limits converges more often).
"""

from __future__ import annotations

__all__ = [
    "ATTEMPT_ITERATIONS", "CLAMP_PASSES", "LAM_DOWN", "LAM_MAX", "LAM_MIN", "LAM_UP",
    "RESTART_SPREAD", "STALL_RATIO", "STALL_WINDOW",
]  # fmt: skip

CLAMP_PASSES = 3  # re-solves of a step after locking the variables that cross a bound
STALL_WINDOW = 3
STALL_RATIO = 0.1
LAM_MIN = 1e-9
LAM_MAX = 1e9
LAM_DOWN = 0.7  # lam *= LAM_DOWN after an accepted step (0.5: 5 % more Panda iterations)
LAM_UP = 4.0  # lam *= LAM_UP after a rejected one
ATTEMPT_ITERATIONS = 1000000  # iterations of an attempt that a restart follows
RESTART_SPREAD = 0.6  # restart draws: the middle 60 % of each finite limit interval
