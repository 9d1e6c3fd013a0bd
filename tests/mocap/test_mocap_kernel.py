"""The compiled whole-clip evaluator against the numpy evaluator (sk.fk, sk.jacobian, SciPy's
rotation vectors), on an inline figure of every primitive kind and on a real retargeting
problem; the compiled rotation logarithm against SciPy."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

import animkit as ak
from animkit.mocap._kernel import Compiled, log_rotation
from animkit.mocap._solve import NumpyEvaluator, Problem, solve
from animkit.skeleton import Ball, BallExp, Fixed, Free, Mimic, Prismatic, Revolute, Skeleton


def _figure() -> Skeleton:
    """A chain and a branch with a free root, a rotation vector, a skew hinge, a slider,
    a mimic hinge, a ball and a fixed tip."""
    names = ["root", "ball", "hinge", "slide", "copy", "wrist", "tip", "side"]
    parents = [-1, 0, 1, 2, 3, 4, 5, 0]
    off = np.tile(np.eye(4), (len(names), 1, 1))
    off[1:, :3, 3] = [[0, 0.3, 0], [0.1, 0.25, 0], [0, 0.2, 0.05], [0.1, 0, 0.2],
                      [0, 0.15, 0], [0.05, 0.1, 0], [-0.2, 0.1, 0]]  # fmt: skip
    joints = [
        Free("ZYX"),
        BallExp(),
        Revolute((0.3, 0.5, 0.8)),
        Prismatic((1.0, 1.0, 0.0)),
        Mimic(Revolute((0.0, 0.0, 1.0)), "hinge.angle", -0.7, 0.1),
        Ball("XYZ"),
        Fixed(),
        Revolute((0.0, -1.0, 0.0)),
    ]
    return Skeleton(names, parents, off, joints)


def _compare(prob: Problem, q: np.ndarray, shift: np.ndarray | None = None) -> Compiled:
    ev = NumpyEvaluator(prob)
    cp = Compiled(prob)
    if shift is not None:
        ev.shift[:] = shift
        cp.shift[:] = shift
    cost, res = ev.residuals(q)
    smooth, prob.smooth = prob.smooth, 0.0
    h, g, _ = ev.normal(q, res)
    prob.smooth = smooth
    c2, raw, h2, g2 = cp(q[:, cp.solved])
    sel = cp.solved
    np.testing.assert_allclose(c2, cost, rtol=1e-11, atol=1e-14)
    scale = np.abs(h).max()
    np.testing.assert_allclose(h2, h[:, sel][:, :, sel], rtol=1e-10, atol=1e-12 * scale)
    np.testing.assert_allclose(g2, g[:, sel], rtol=1e-10, atol=1e-12 * np.abs(g).max())
    rest = np.setdiff1d(np.arange(q.shape[1]), sel)
    assert not np.abs(g[:, rest]).any()  # the parameters left out move nothing
    if prob.con_joint:
        np.testing.assert_allclose(raw, res["con_raw"], atol=1e-13)
    _, _, h4, _ = cp(q[:, sel], into=np.full_like(h2, np.nan))  # a kept buffer, refilled
    np.testing.assert_array_equal(h4, h2)
    c3, raw3, _, _ = cp(q[:, sel], normal=False)
    np.testing.assert_array_equal(c3, c2)
    np.testing.assert_array_equal(raw3, raw)
    return cp


def test_log_rotation_matches_scipy(rng):
    vectors = [rng.normal(size=3) for _ in range(50)]
    vectors += [np.zeros(3), np.array([1e-9, 0, 0]), np.array([0, 0, np.pi - 1e-9])]
    vectors += [a / np.linalg.norm(a) * (np.pi - e) for a in rng.normal(size=(20, 3))
                for e in (0.0, 1e-7, 0.3)]  # fmt: skip
    out = np.empty(3)
    for v in vectors:
        m = Rotation.from_rotvec(v).as_matrix()
        log_rotation(m, out)
        expected = Rotation.from_matrix(m).as_rotvec()
        if np.linalg.norm(expected) > np.pi - 1e-6:  # a half turn: either sign is the log
            np.testing.assert_allclose(Rotation.from_rotvec(out).as_matrix(), m, atol=1e-9)
        else:
            np.testing.assert_allclose(out, expected, atol=1e-9)


def test_compiled_evaluator_matches_numpy_on_every_primitive(rng):
    sk = _figure()
    frames = 7
    joints = [1, 3, 4, 6, 7]
    q = rng.uniform(-1, 1, size=(frames, sk.dof))
    x = sk.fk(q + 0.2 * rng.normal(size=q.shape))
    prob = Problem(
        sk,
        0.9,
        joints,
        rng.uniform(0.2, 1.0, size=len(joints)),
        x[:, joints][..., :3, 3],
        [2, 6],
        np.array([0.4, 0.7]),
        x[:, [2, 6]][..., :3, :3],
        [6, 7],
        rng.random((frames, 2)) > 0.4,
        x[:, [6, 7]][..., :3, 3] + 0.01,
        smooth=0.1,
        prior=rng.normal(size=sk.dof),
        prior_weight=0.05,
    )
    cp = _compare(prob, q, 0.01 * rng.normal(size=(frames, 2, 3)))
    assert len(cp.solved) == sk.dof  # the prior pulls every parameter
    # without it, the leaf hinge with a position target only turns about its own origin:
    # it moves no term, and is not solved (the numpy gradient there is zero)
    prob.prior = None
    cp = _compare(prob, q, 0.01 * rng.normal(size=(frames, 2, 3)))
    assert [sk.param_names[i] for i in np.setdiff1d(np.arange(sk.dof), cp.solved)] == [
        sk.param_names[sk.param_slice(7).start]
    ]


def test_a_steps_test_writes_only_the_frames_whose_cost_falls(rng):
    """Compiled.step: frames at most their limit are written as a full evaluation writes
    them; the others (and those with a NaN limit) keep the arrays' old rows."""
    sk = _figure()
    frames = 9
    joints = [1, 3, 6, 7]
    q = rng.uniform(-1, 1, size=(frames, sk.dof))
    x = sk.fk(q + 0.2 * rng.normal(size=q.shape))
    prob = Problem(
        sk, 0.9, joints, rng.uniform(0.2, 1.0, size=len(joints)), x[:, joints][..., :3, 3],
        [2], np.array([0.4]), x[:, [2]][..., :3, :3], [6], rng.random((frames, 1)) > 0.3,
        x[:, [6]][..., :3, 3] + 0.01,
    )  # fmt: skip
    cp = Compiled(prob)
    sel = cp.solved
    old = cp(q[:, sel])
    q_new = q[:, sel] + 0.1 * rng.normal(size=(frames, len(sel)))
    new = cp(q_new)
    limit = np.where(rng.random(frames) < 0.5, new[0] + 1e-9, new[0] - 1e-6)
    limit[[0, 4]] = np.nan  # not evaluated
    state = tuple(np.array(a) for a in old)
    kept = cp.step(q_new, limit, state)
    expected = np.isfinite(limit) & (new[0] <= limit)
    assert expected.any() and (~expected).any()
    np.testing.assert_array_equal(kept, expected)
    for got, before, after in zip(state, old, new, strict=True):
        np.testing.assert_array_equal(got[kept], after[kept])  # type: ignore[index]
        np.testing.assert_array_equal(got[~kept], before[~kept])  # type: ignore[index]


def test_compiled_evaluator_matches_numpy_on_a_retarget(rng, cmu_planted, human):
    cmu = cmu_planted
    captured: list[tuple[Problem, np.ndarray]] = []
    import animkit.mocap._retarget as rt

    def spy(prob: Problem, q0: np.ndarray, **kw: object) -> object:
        captured.append((prob, q0.copy()))
        return solve(prob, q0, **kw)  # type: ignore[arg-type]

    original = rt.solve
    rt.solve = spy  # type: ignore[assignment]
    try:
        clip = ak.Motion(cmu.skeleton, cmu.params[:40], cmu.frame_time)
        ak.mocap.retarget(clip, human)
    finally:
        rt.solve = original
    prob, q0 = captured[-1]
    assert prob.con_joint and prob.con_mask is not None and prob.con_mask.any()
    q = np.clip(q0 + 0.05 * rng.normal(size=q0.shape), prob.skeleton.lower, prob.skeleton.upper)
    shift = 0.01 * rng.normal(size=(prob.num_frames, len(prob.con_joint), 3))
    _compare(prob, q, shift)


def test_compiled_warm_start_matches_python(lafan, human):
    captured: list[tuple[Problem, np.ndarray]] = []
    import animkit.mocap._retarget as rt
    from animkit.mocap._solve import warm_start

    def spy(prob: Problem, q0: np.ndarray, **kw: object) -> np.ndarray:
        captured.append((prob, q0.copy()))
        return warm_start(prob, q0, **kw)  # type: ignore[arg-type]

    original = rt.warm_start
    rt.warm_start = spy  # type: ignore[assignment]
    try:
        ak.mocap.retarget(lafan, human)
    finally:
        rt.warm_start = original
    prob, q0 = captured[-1]
    fast = warm_start(prob, q0, stride=6)
    slow = warm_start(prob, q0, stride=6, compiled=False)
    np.testing.assert_allclose(fast, slow, atol=1e-9)
    assert np.abs(fast - q0).max() > 0.1  # the keys moved
