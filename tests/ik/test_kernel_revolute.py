"""The compiled path for a pose on a serial revolute chain against the general kernel: the
same attempts, iterations and answers on random Panda targets, and the shapes it refuses."""

from __future__ import annotations

import functools

import numpy as np
import pytest

import animkit as ak
from animkit.ik import _kernel
from animkit.ik._kernel_residuals import KernelChain
from animkit.ik._kernel_revolute import revolute_chain
from animkit.skeleton import Skeleton
from tests.ik.helpers import random_inside

TIP = "panda_hand_tcp"


def _solve_both(
    sk: Skeleton, constraint: ak.ik.Pose, monkeypatch: pytest.MonkeyPatch
) -> tuple[ak.ik.IKResult, ak.ik.IKResult]:
    p0 = sk.clamp_to_limits(np.zeros(sk.dof))
    fast = ak.ik.solve(sk, constraint, p0, backend="numba")
    general = functools.partial(_kernel.solve_batch, fast=False)
    with monkeypatch.context() as m:
        m.setattr(_kernel, "solve_batch", general)
        slow = ak.ik.solve(sk, constraint, p0, backend="numba")
    return fast, slow


def kernel_chain(solver: ak.ik.Solver) -> KernelChain:
    c = solver.chains
    return KernelChain(c.slot_parent, c.slot_offset, c.prim_start, c.prim_i, c.prim_f)


def test_the_panda_pose_takes_the_revolute_path(panda: Skeleton) -> None:
    t = panda.joint_to_world(np.zeros(panda.dof), TIP)
    pose = ak.ik.Solver(panda, ak.ik.Pose(TIP, t))
    assert revolute_chain(kernel_chain(pose), pose.compiled_layout)[0]
    position = ak.ik.Solver(panda, ak.ik.Position(TIP, t[:3, 3]))
    assert not revolute_chain(kernel_chain(position), position.compiled_layout)[0]


@pytest.mark.parametrize("n", [300, 20])  # the parallel entry, and the serial one
def test_revolute_path_equals_the_general_kernel(
    panda: Skeleton, n: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    rng = np.random.default_rng(11 + n)
    targets = panda.joint_to_world(random_inside(panda, rng, n), TIP)
    fast, slow = _solve_both(panda, ak.ik.Pose(TIP, targets), monkeypatch)
    assert fast.converged.mean() > 0.99
    np.testing.assert_array_equal(fast.converged, slow.converged)
    same = fast.iterations == slow.iterations
    assert same.mean() >= 0.99
    np.testing.assert_array_equal(fast.attempts[same], slow.attempts[same])
    np.testing.assert_allclose(fast.params[same], slow.params[same], rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        fast.position_error[same], slow.position_error[same], rtol=0, atol=1e-12
    )
    assert np.isfinite(fast.params).all()
    assert np.all(fast.params >= panda.lower) and np.all(fast.params <= panda.upper)
