"""``animkit convert SCENE OUT.glb --clip-per-layer``: one glTF clip per layer."""

from __future__ import annotations

from pathlib import Path

from animkit.errors import InputError

__all__ = ["convert_layers"]


def convert_layers(src: str, out: str, *, fps: float | None, scale: float) -> None:
    """Write ``OUT.<layer>.glb`` for every layer of the scene ``src`` (printing each)."""
    from animkit.io.scene import load_scene
    from animkit.io.scenefile.variants import save_layer_clips

    if Path(src).suffix.lower() not in (".yaml", ".yml", ".json"):
        raise InputError(f"--clip-per-layer: expected a scene file, found {src}")
    scene = load_scene(src)
    if not scene.layers:
        raise InputError(f"--clip-per-layer: {src} has no layers")
    for path in save_layer_clips(scene, out, fps=fps, scale=scale):
        print(f"wrote {path}")
