"""The animation of a glTF being written: samplers and channels from the exporter's tracks,
key times shared between samplers, values checked against float32 with the time they
belong to."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from animkit.io._gltf_doc import FLOAT, Builder, check_float32

if TYPE_CHECKING:
    from animkit.io._gltf_tracks import Track

__all__ = ["animation_json"]


def _at(times: NDArray[np.float64], row: int) -> str:
    return f"at {times[row]:.6g} s"


def animation_json(
    b: Builder,
    node_names: Sequence[str],
    tracks: Sequence[Track],
    name: str,
    extras: dict[str, Any] | None,
) -> dict[str, Any]:
    """The glTF animation ``name`` of ``tracks`` (their accessors are added to ``b``)."""
    inputs: dict[bytes, int] = {}
    samplers: list[dict[str, Any]] = []
    channels: list[dict[str, Any]] = []
    for tr in tracks:
        keep = _kept_keys(tr.times)
        times = tr.times[keep]
        node = node_names[tr.node]
        check_float32(times, f"animation: the key times of node {node!r} {tr.path}")
        key = times.astype(np.float32).tobytes()
        if key not in inputs:
            inputs[key] = b.accessor(times, FLOAT, min_max=True)
        values = tr.values[keep]
        at = functools.partial(_at, times)
        check_float32(values, f"animation: node {node!r} {tr.path}", at)
        for tangents in tr.tangents or ():
            check_float32(tangents[keep], f"animation: node {node!r} {tr.path} tangent", at)
        if tr.path == "rotation":
            values = values[:, [1, 2, 3, 0]]
        if tr.interpolation == "CUBICSPLINE":
            assert tr.tangents is not None
            a, c = tr.tangents[0][keep], tr.tangents[1][keep]
            if tr.path == "rotation":
                a, c = a[:, [1, 2, 3, 0]], c[:, [1, 2, 3, 0]]
            values = np.stack([a, values, c], axis=1).reshape(-1, values.shape[1])
        samplers.append(
            {
                "input": inputs[key],
                "output": b.accessor(values, FLOAT),
                "interpolation": tr.interpolation,
            }
        )
        channels.append(
            {"sampler": len(samplers) - 1, "target": {"node": tr.node, "path": tr.path}}
        )
    anim: dict[str, Any] = {"name": name, "samplers": samplers, "channels": channels}
    if extras:
        anim["extras"] = {"animkit": extras}
    return anim


def _kept_keys(times: NDArray[np.float64]) -> NDArray[np.intp]:
    """Keys kept so that the float32 times strictly increase (of equal ones, the last)."""
    t32 = times.astype(np.float32)
    last_of_run = np.append(t32[1:] != t32[:-1], True)
    return np.flatnonzero(last_of_run)
