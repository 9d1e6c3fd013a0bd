"""``animkit convert SCENE OUT.glb --clip-per-layer``: the blended scene, then one glTF
animation per layer, in one file."""

from __future__ import annotations

from pathlib import Path

from animkit.errors import InputError

__all__ = ["convert_layers"]


def convert_layers(
    src: str, out: str, *, fps: float | None, up_axis: str | None, scale: float
) -> None:
    """Write ``out`` with the scene ``src`` blended as its first animation and one
    animation per layer after it (printing their names)."""
    from animkit.io.scene import load_scene
    from animkit.io.scenefile.variants import save_layer_clips

    if Path(src).suffix.lower() not in (".yaml", ".yml", ".json"):
        raise InputError(f"--clip-per-layer: expected a scene file, found {src}")
    scene = load_scene(src)
    if not scene.layers:
        raise InputError(f"--clip-per-layer: {src} has no layers")
    names = save_layer_clips(scene, out, fps=fps, up_axis=up_axis, scale=scale)
    print(f"animations: {', '.join(names)}")
