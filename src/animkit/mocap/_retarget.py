"""Retargeting a captured clip onto another skeleton by whole-clip inverse kinematics.

    out = ak.mocap.retarget(motion, target, joint_map="auto", scale="auto",
                            contacts="auto", smoothness=1.0)

Steps: map the joints (:func:`animkit.mocap.joint_map`); read each figure's up and forward
axes, leg length and unit (:mod:`animkit.mocap._figure`); turn the source's world into the
target's (a rotation between the axes, and the leg-length ratio as scale); align the rest
poses per joint (the target is posed to the source's reference pose by positions only, so
that its own bone rolls stay, and each oriented joint keeps the rotation between the two);
then solve every frame at once (:mod:`animkit.mocap._solve`) for positions of every mapped
joint, orientations of pelvis, head, hands and feet, smoothness, detected foot contacts as
hard constraints and the target's joint limits.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Literal, TypedDict, Unpack, overload

import numpy as np
from numpy.typing import NDArray

from animkit.errors import InputError
from animkit.mocap._figure import (
    Figure,
    FloatingBase,
    euler_from_matrix,
    figure_of,
    motion_or_skeleton,
)
from animkit.mocap._kernel import moving_params, param_scale
from animkit.mocap._names import ORIENTED, ROLES, check_map, joint_map, load_map
from animkit.mocap._solve import Problem, Solution, solve, warm_start
from animkit.mocap.contacts import contact_runs, foot_contacts
from animkit.skeleton import Motion, Skeleton
from animkit.typing import FloatArray

__all__ = ["RetargetReport", "retarget"]


#: Position weight of each role (dimensionless: per leg length of error).
POSITION_WEIGHT = {
    "pelvis": 1.0, "chest": 0.0, "neck": 0.0, "head": 0.5,
    "hip": 0.3, "knee": 0.4, "ankle": 1.0, "toe": 0.5,
    "clavicle": 0.0, "shoulder": 0.3, "elbow": 0.4, "wrist": 0.7,
}  # fmt: skip
#: Orientation weight of the oriented roles (per radian of error).
ORIENTATION_WEIGHT = {"pelvis": 0.5, "head": 0.2, "ankle": 0.02, "wrist": 0.02}
#: Weight of the pull toward the target's own pose while it is matched to the source's.
MATCH_PRIOR = 0.05
#: Seconds between the frames of the warm start (:func:`animkit.mocap._solve.warm_start`).
WARM_STEP = 0.05
#: ... and frames at the least (the whole-clip solve mends that much interpolation).
WARM_FRAMES = 3
#: First-difference smoothness weight at ``smoothness=1`` (per radian per frame).
SMOOTH_WEIGHT = 0.03
#: Weight of the pull toward the matched pose on the angles that have no joint limits (per
#: radian): without it a joint whose Euler angles reach a singular pose can wind round
#: freely (each turn of 2 pi, or the flip to the other Euler branch, poses it the same), and
#: the clip's frames land on branches far apart.
FREE_PRIOR = 0.003


def _free_prior(sk: Skeleton, moving: NDArray[np.int64]) -> FloatArray:
    """(P,) :data:`FREE_PRIOR` on the solved angles of ``sk`` (its first 6 parameters the free
    root's) that have no limits within a turn, 0 elsewhere."""
    weight = np.zeros(sk.dof)
    scale = param_scale(sk, 1.0)
    free = (sk.upper - sk.lower >= 2.0 * np.pi) & (scale == 1.0)
    free[:6] = False
    sel = np.zeros(sk.dof, dtype=bool)
    sel[moving] = True
    weight[free & sel] = FREE_PRIOR
    return weight


def _fixed(sk: Skeleton, j: int) -> bool:
    sl = sk.param_slice(j)
    return sl.stop == sl.start


def _part(role: str) -> str:
    return role.split("_", 1)[1] if role.startswith(("left_", "right_")) else role


@dataclass(frozen=True)
class RetargetReport:
    """How the solve went (``retarget(..., report=True)``).

    Attributes:
        joint_map: the map used, role -> (source joint, target joint).
        scale: target lengths per source length.
        source_to_target: (3, 3) rotation from the source's world to the target's.
        contacts: (F, C) the planted frames, C = ``contact_joints``.
        contact_joints: the source joints they are of.
        iterations: Gauss-Newton steps; converged: the solver stopped on its tolerance.
        contact_error: the largest distance of a planted joint from its place, target unit.
        position_targets: (F, K, 3) the targets, target unit; position_joints: their K joints.
        target_contacts: (F, C') the planted frames of target_contact_joints, the target's
            joints that the source's contact joints map to.
        position_weights: (K,) and orientation_targets (F, M, 3, 3), orientation_joints,
            orientation_weights (M,): the rest of the objective, so that another solver can
            be given the same problem.
        start: (F, P') the first guess, the source's motion carried onto the target (its
            root along the pelvis's path, its body in the matched pose, or the source's own
            curves on a skeleton of its layout): the smoothness keeps to its velocity, and
            the angles without limits are pulled weakly toward it (:data:`FREE_PRIOR`).
    """

    joint_map: dict[str, tuple[str, str]]
    scale: float
    source_to_target: FloatArray
    contacts: NDArray[np.bool_]
    contact_joints: list[str]
    iterations: int
    converged: bool
    contact_error: float
    position_targets: FloatArray
    position_joints: list[str]
    target_contacts: NDArray[np.bool_]
    target_contact_joints: list[str]
    position_weights: FloatArray
    orientation_targets: FloatArray
    orientation_joints: list[str]
    orientation_weights: FloatArray
    start: FloatArray


def _resolve_map(
    jmap: JointMapSpec, source: Skeleton, target: Skeleton
) -> dict[str, tuple[str, str]]:
    if isinstance(jmap, str) and jmap == "auto":
        return joint_map(source, target)
    if isinstance(jmap, str | os.PathLike):
        return check_map(load_map(jmap), source, target)
    return check_map(jmap, source, target)


#: The role each role's position is chained from (see :func:`_position_targets`).
PARENT_ROLE = {
    "head": "pelvis", "chest": "pelvis", "neck": "pelvis",
    **{f"{side}_{part}": f"{side}_{up}" if up != "pelvis" else "pelvis"
       for side in ("left", "right")
       for part, up in (("hip", "pelvis"), ("knee", "hip"), ("ankle", "knee"), ("toe", "ankle"),
                        ("clavicle", "pelvis"), ("shoulder", "pelvis"), ("elbow", "shoulder"),
                        ("wrist", "elbow"))},
}  # fmt: skip


def _position_targets(
    xs: FloatArray,
    xt_ref: FloatArray,
    xs_ref: FloatArray,
    pairs: list[tuple[str, int, int, float]],
    rot: FloatArray,
    factor: float,
) -> FloatArray:
    """(F, K, 3) position targets in the target's world, from source positions xs (F, Js, 3).

    The pelvis follows the source's, scaled by ``factor`` about the origin. Each other role
    hangs from its parent role (:data:`PARENT_ROLE`) by the source's segment, turned into the
    target's world and stretched to the target's segment length (both measured at the
    reference poses, xt_ref (Jt, 3) and xs_ref (Js, 3)), so that every target is reachable
    by a figure of the target's proportions. Extra keys follow the source, scaled.
    """
    out = np.empty((xs.shape[0], len(pairs), 3))
    index = {key: k for k, (key, _, _, _) in enumerate(pairs)}
    for k, (key, s, _, _) in enumerate(pairs):
        parent = PARENT_ROLE.get(key)
        if key not in ROLES or parent is None or parent not in index:
            out[:, k] = factor * xs[:, s] @ rot.T
    for k, (key, s, t, _) in enumerate(pairs):  # parents come first in ROLES' order
        parent = PARENT_ROLE.get(key)
        if key in ROLES and parent is not None and parent in index:
            _, ps, pt, _ = pairs[index[parent]]
            length_s = np.linalg.norm(xs_ref[s] - xs_ref[ps])
            length_t = np.linalg.norm(xt_ref[t] - xt_ref[pt])
            ratio = length_t / length_s if length_s > 0 else factor
            out[:, k] = out[:, index[parent]] + ratio * (xs[:, s] - xs[:, ps]) @ rot.T
    return out


def _match(
    fig_s: Figure,
    fig_t: Figure,
    base: FloatingBase,
    pairs: list[tuple[str, int, int, float]],
    targets: FloatArray,
) -> FloatArray:
    """The target posed like the source's reference pose, by positions only: (1, P').

    ``targets`` (1, K, 3) are the position targets of that pose.
    """
    ref = fig_t.reference[None]
    x_ref = fig_t.skeleton.fk(ref)
    root = x_ref[:, 0]
    k_pelvis = [t for _, _, t, _ in pairs].index(fig_t.roles["pelvis"])
    root[:, :3, 3] += targets[0, k_pelvis] - x_ref[0, fig_t.roles["pelvis"], :3, 3]
    q0 = base.from_root_transforms(root, ref)
    prob = Problem(
        base.skeleton,
        fig_t.leg,
        [t for _, _, t, _ in pairs],
        np.array([w for _, _, _, w in pairs]),
        targets,
        prior=q0[0],
        prior_weight=np.concatenate([np.zeros(6), np.full(q0.shape[1] - 6, MATCH_PRIOR)]),
    )
    return solve(prob, q0, max_iterations=60).params


#: A joint map as :func:`retarget` takes it: "auto", a dict or the path of a YAML file.
JointMapSpec = str | os.PathLike[str] | Mapping[str, object]
#: What :func:`retarget` retargets onto: a skeleton, or a motion whose first frame starts.
Target = Skeleton | Motion


class RetargetOptions(TypedDict, total=False):
    """The keyword options of :func:`retarget` (see there)."""

    scale: float | str
    contacts: str | NDArray[np.bool_] | None
    smoothness: float


class _WithoutReport(RetargetOptions, total=False):
    report: Literal[False]


@overload
def retarget(
    source: Motion, target: Target, joint_map: JointMapSpec = ..., **options: Unpack[_WithoutReport]
) -> Motion: ...


@overload
def retarget(
    source: Motion,
    target: Target,
    joint_map: JointMapSpec = ...,
    *,
    report: Literal[True],
    **options: Unpack[RetargetOptions],
) -> tuple[Motion, RetargetReport]: ...


def retarget(
    source: Motion,
    target: Target,
    joint_map: JointMapSpec = "auto",
    *,
    scale: float | str = "auto",
    contacts: str | NDArray[np.bool_] | None = "auto",
    smoothness: float = 1.0,
    report: bool = False,
) -> Motion | tuple[Motion, RetargetReport]:
    """Retarget ``source`` onto ``target``'s skeleton: a :class:`Motion` of the target.

    Args:
        source: the captured clip (F frames).
        target: a Skeleton (its rest pose is where the solve starts) or a Motion (its first
            frame is). A fixed-base skeleton (a URDF humanoid) gains a free root: the result's
            skeleton is that floating-base copy, its first 6 parameters the root's.
        joint_map: ``"auto"`` (:func:`animkit.mocap.joint_map`), a dict ``role -> [source
            joint, target joint]``, or the path of a YAML file of that mapping.
        scale: target lengths per source length; ``"auto"``: the ratio of leg lengths.
        contacts: ``"auto"`` (:func:`animkit.mocap.foot_contacts` on the source), a (F, C)
            bool array for the source's ankles and toes, or None for no contacts.
        smoothness: weight of the temporal smoothness, 0 for none.
        report: also return a :class:`RetargetReport`.

    Returns:
        The motion, with the source's frame time; its parameters are finite and inside the
        target's joint limits. With ``report=True``, ``(motion, report)``.

    Raises:
        InputError: a map missing a chain (named), an unknown joint, a bad option.
    """
    if not isinstance(source, Motion):
        raise InputError(f"source: expected a Motion, found {type(source).__name__}")
    tgt_sk, tgt_poses = motion_or_skeleton(target)
    src_sk = source.skeleton
    if not (isinstance(smoothness, int | float) and np.isfinite(smoothness) and smoothness >= 0):
        raise InputError(f"smoothness: expected a number >= 0, found {smoothness!r}")
    jmap = _resolve_map(joint_map, src_sk, tgt_sk)
    roles_s = {r: src_sk.joint_index(s) for r, (s, _) in jmap.items() if r in ROLES}
    roles_t = {r: tgt_sk.joint_index(t) for r, (_, t) in jmap.items() if r in ROLES}
    params = np.asarray(source.params, dtype=np.float64)
    fig_s = figure_of(src_sk, roles_s, params)
    fig_t = figure_of(tgt_sk, roles_t, tgt_poses)
    identical = src_sk.names == tgt_sk.names and src_sk.param_names == tgt_sk.param_names
    # one layout of joints: one world (a rest pose that lies down says nothing otherwise)
    same_world = identical and np.allclose(src_sk.offsets, tgt_sk.offsets)
    if same_world:
        fig_t = replace(fig_t, up=fig_s.up, forward=fig_s.forward)
    rot = fig_t.frame @ fig_s.frame.T
    if isinstance(scale, str):
        if scale != "auto":
            raise InputError(f"scale: expected 'auto' or a number, found {scale!r}")
        factor = fig_t.leg / fig_s.leg
    else:
        factor = float(scale)
        if not (np.isfinite(factor) and factor > 0):
            raise InputError(f"scale: expected a number > 0, found {scale!r}")
    base = FloatingBase(tgt_sk, fig_t.up)
    sk = base.skeleton

    order = {r: i for i, r in enumerate(ROLES)}
    keys = sorted(jmap, key=lambda k: order.get(k, len(order)))
    pairs: list[tuple[str, int, int, float]] = []
    oriented: list[tuple[int, int, float]] = []
    for key in keys:
        s_name, t_name = jmap[key]
        s, t = src_sk.joint_index(s_name), tgt_sk.joint_index(t_name)
        part = _part(key) if key in ROLES else ""
        weight = POSITION_WEIGHT.get(part, 1.0)
        if weight > 0:
            pairs.append((key, s, t, weight))
        if key in ORIENTED:
            oriented.append((s, t, ORIENTATION_WEIGHT[part]))
        elif key not in ROLES and identical and not _fixed(tgt_sk, t):
            oriented.append((s, t, 0.3))

    xs = src_sk.fk(params)  # (F, J, 4, 4) in the source's world
    xs_ref = src_sk.fk(fig_s.reference)
    # segment lengths at the reference poses (one pose for one layout: every ratio is 1)
    xt_ref = tgt_sk.fk(fig_s.reference if identical else fig_t.reference)[:, :3, 3]
    pos_target = _position_targets(xs[..., :3, 3], xt_ref, xs_ref[:, :3, 3], pairs, rot, factor)
    if identical:
        ref = fig_s.reference[None]
        q_match = base.from_root_transforms(tgt_sk.fk(ref)[:, 0], ref)
    else:
        ref_targets = _position_targets(
            xs_ref[None, :, :3, 3], xt_ref, xs_ref[:, :3, 3], pairs, rot, factor
        )
        q_match = _match(fig_s, fig_t, base, pairs, ref_targets)
    x_match = sk.fk(q_match)[0]
    offsets = np.array([(rot @ xs_ref[s, :3, :3]).T @ x_match[t, :3, :3] for s, t, _ in oriented])
    ori_target = (
        np.einsum(
            "ij,fkjl,klm->fkim", rot, xs[:, [s for s, _, _ in oriented]][..., :3, :3], offsets
        )
        if oriented
        else np.zeros((len(params), 0, 3, 3))
    )

    # contacts of the source's feet, planted where the scaled source sets them down
    contact_joints: list[str] = []
    mask = np.zeros((len(params), 0), dtype=bool)
    if contacts is not None:
        from animkit.mocap.contacts import foot_joints

        contact_joints = foot_joints(src_sk)
        if isinstance(contacts, str):
            if contacts != "auto":
                raise InputError(f"contacts: expected 'auto', an array or None, found {contacts!r}")
            mask = foot_contacts(source, contact_joints)
        else:
            mask = np.asarray(contacts, dtype=bool)
            if mask.shape != (len(params), len(contact_joints)):
                raise InputError(
                    f"contacts: expected shape ({len(params)}, {len(contact_joints)}) for "
                    f"{', '.join(contact_joints)}, found {mask.shape}"
                )
    src_to_pair = {s: k for k, (_, s, _, _) in enumerate(pairs)}
    con_joint, con_cols = [], []
    for c, name in enumerate(contact_joints):
        k = src_to_pair.get(src_sk.joint_index(name))
        if k is not None:
            con_joint.append(pairs[k][2])
            con_cols.append((c, k))
    con_mask = np.zeros((len(params), len(con_joint)), dtype=bool)
    con_target = np.zeros((len(params), len(con_joint), 3))
    for i, (c, k) in enumerate(con_cols):
        for a, b in contact_runs(mask[:, c]):
            con_mask[a:b, i] = True
            con_target[a:b, i] = pos_target[a:b, k].mean(axis=0)  # nearest its targets

    # start: the matched pose, carried by the root along the pelvis's path
    q0 = _initial(source, tgt_sk, base, q_match, pos_target, ori_target, pairs, oriented, fig_t)
    start = q0
    pos_joint = [t for _, _, t, _ in pairs]
    ori_joint = [t for _, t, _ in oriented]
    # a skeleton of the source's layout starts on the source's own curves: no pull needed
    prior_weight = (
        np.zeros(sk.dof)
        if identical
        else _free_prior(sk, moving_params(sk, pos_joint + con_joint, ori_joint))
    )
    prob = Problem(
        sk,
        fig_t.leg,
        [t for _, _, t, _ in pairs],
        np.array([w for _, _, _, w in pairs]),
        pos_target,
        [t for _, t, _ in oriented],
        np.array([w for _, _, w in oriented]),
        ori_target,
        con_joint,
        con_mask,
        con_target,
        smooth=SMOOTH_WEIGHT * float(smoothness),
        smooth_reference=start,
        prior=q_match[0] if prior_weight.any() else None,
        prior_weight=prior_weight,
    )
    if not identical:
        q0 = warm_start(prob, q0, stride=max(WARM_FRAMES, round(WARM_STEP / source.frame_time)))
    sol: Solution = solve(prob, q0)
    out_sk, out_params = base.to_target(sol.params)
    motion = Motion(out_sk, out_params, source.frame_time, source.start_time)
    if not report:
        return motion
    return motion, RetargetReport(
        jmap,
        factor,
        rot,
        mask,
        contact_joints,
        sol.iterations,
        sol.converged,
        sol.contact_error,
        pos_target,
        [tgt_sk.names[t] for _, _, t, _ in pairs],
        con_mask,
        [tgt_sk.names[t] for t in con_joint],
        np.array([w for _, _, _, w in pairs]),
        ori_target,
        [tgt_sk.names[t] for _, t, _ in oriented],
        np.array([w for _, _, w in oriented]),
        start,
    )


def _initial(
    source: Motion,
    tgt_sk: Skeleton,
    base: FloatingBase,
    q_match: FloatArray,
    pos_target: FloatArray,
    ori_target: FloatArray,
    pairs: list[tuple[str, int, int, float]],
    oriented: list[tuple[int, int, float]],
    fig_t: Figure,
) -> FloatArray:
    """(F, P') the first guess: the source's own parameters on an identical skeleton, else
    the matched pose moved rigidly with the pelvis."""
    sk = base.skeleton
    f = source.num_frames
    if source.skeleton.param_names == tgt_sk.param_names:
        body = np.asarray(source.params, dtype=np.float64)
        return base.from_root_transforms(tgt_sk.fk(body)[:, 0], body)
    x_match = sk.fk(q_match)[0]
    pelvis = fig_t.roles["pelvis"]
    k_pos = [t for _, _, t, _ in pairs].index(pelvis)
    goal = np.tile(np.eye(4), (f, 1, 1))
    goal[:, :3, 3] = pos_target[:, k_pos]
    oriented_t = [t for _, t, _ in oriented]
    if pelvis in oriented_t:
        goal[:, :3, :3] = ori_target[:, oriented_t.index(pelvis)]
    else:
        goal[:, :3, :3] = x_match[pelvis, :3, :3]
    moved = goal @ np.linalg.inv(x_match[pelvis]) @ x_match[0]
    local = np.linalg.inv(tgt_sk.offsets[0]) @ moved
    q = np.repeat(q_match, f, axis=0)
    q[:, :3] = local[:, :3, 3]
    q[:, 3:6] = euler_from_matrix(local[:, :3, :3], base.order)
    return q
