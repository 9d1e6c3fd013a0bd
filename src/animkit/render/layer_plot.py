"""The layer stack of a scene as plot rows: for every property a layer drives, the
blended result on top, then the scene's own channel, then each layer bottom to top (its
own values, before its weight), so that an animator sees what each layer adds."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.axes import Axes

from animkit.typing import FloatArray

__all__ = ["LayerRow", "draw_layer_row", "layer_rows"]

_LETTERS = {3: "xyz", 4: "wxyz"}


@dataclass(frozen=True)
class LayerRow:
    """One row: a title, the times (N,) s, the values (N, D) and a label per column."""

    title: str
    times: FloatArray
    values: FloatArray
    labels: tuple[str, ...]
    muted: bool = False
    columns: tuple[int, ...] = ()


def _columns(values: Any, mask: Any) -> dict[str, Any]:
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 1:
        return {"values": v[:, None], "labels": ("value",), "columns": (0,)}
    m = np.asarray(mask, dtype=bool).reshape(-1)
    letters = _LETTERS.get(v.shape[1], "".join(str(i) for i in range(v.shape[1])))
    keep = [i for i in range(v.shape[1]) if m[i]] or list(range(v.shape[1]))
    return {
        "values": v[:, keep],
        "labels": tuple(letters[i] for i in keep),
        "columns": tuple(keep),
    }


def layer_rows(scene: Any) -> list[LayerRow]:
    """Rows for every property the scene's layers drive (empty without layers)."""
    evaluation = getattr(scene, "evaluation", None)
    layers = tuple(getattr(scene, "layers", ()))
    if evaluation is None or not layers:
        return []
    t = np.asarray(scene.times, dtype=np.float64)
    blended = evaluation.blended(t)
    base = evaluation.base.sample(t)
    rows: list[LayerRow] = []
    props = dict.fromkeys(p for layer in layers for p in layer.clip.targets)
    for prop in props:
        mask = np.zeros(blended.targets[prop].shape[:1], dtype=bool)
        sampled = []
        for layer in layers:
            if prop in layer.clip.targets:
                poses = layer.clip.sample(t)
                mask = mask | poses.bound[prop]
                sampled.append((layer, poses[prop], poses.bound[prop]))
        rows.append(LayerRow(f"{prop}: blended result", t, **_columns(blended[prop], mask)))
        rows.append(LayerRow(f"{prop}: the scene's own channels", t, **_columns(base[prop], mask)))
        for layer, v, own in sampled:
            weight = getattr(layer.weight, "value", None)
            w = f"weight {float(weight):g}" if weight is not None else "animated weight"
            state = "" if layer.playing else ", muted" if layer.mute else ", silent (solo)"
            rows.append(
                LayerRow(
                    f"{prop}: layer {layer.name} ({layer.mode}, {w}{state})",
                    t,
                    muted=not layer.playing,
                    **_columns(v, own),
                )
            )
    return rows


def draw_layer_row(ax: Axes, row: LayerRow) -> None:
    """One row in the plots' style (a muted layer dashed)."""
    from animkit.render.plots import add_legend, style_axes

    style_axes(ax, row.title, "time (s)", "")
    for k, label in enumerate(row.labels):
        color = f"C{row.columns[k] if k < len(row.columns) else k}"
        style = "--" if row.muted else "-"
        ax.plot(row.times, row.values[:, k], lw=1.4, ls=style, color=color, label=label)
    add_legend(ax, "upper right")
