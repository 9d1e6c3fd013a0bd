"""The glTF / .glb fuzz target: files written by animkit, mutated in their JSON and their
binary buffer (floats at the edges of float32), re-packed or broken."""

from __future__ import annotations

import base64
import random
import struct
from pathlib import Path
from typing import Any

import numpy as np

from tests.fuzz import mutate as mu
from tests.fuzz.base import Case, Target, finite, fresh, gltf_seed_parts, gltf_seeds


def _glb(doc: Any, binary: bytes) -> bytes:
    text = mu.flow(doc).encode("utf-8", "surrogatepass")
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text
    if binary:
        chunks += struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def _binary_edit(rng: random.Random, binary: bytes) -> bytes:
    if not binary:
        return binary
    b = bytearray(binary)
    for _ in range(rng.choice((1, 4, 32))):
        i = rng.randrange(0, max(len(b) - 4, 1)) & ~3
        v = rng.choice(
            (float("nan"), float("inf"), -float("inf"), 1e30, 3.4e38, -1.0, 0.0, 1e7, 5e-45)
        )
        b[i : i + 4] = struct.pack("<f", v)
    return bytes(b)


class GLTFTarget(Target):
    name = "gltf"

    def make(self, rng: random.Random) -> Case:
        seeds = gltf_seeds()
        pick = rng.randrange(len(seeds))  # as rng.choice(seeds) picks
        suffix = seeds[pick][0]
        parsed, binary = gltf_seed_parts(pick)
        doc = fresh(parsed)
        for _ in range(rng.choice((1, 1, 2, 3))):
            r = rng.random()
            if r < 0.6:
                doc = mu.tree_edit(rng, doc)
            elif r < 0.85:
                binary = _binary_edit(rng, binary)
            elif isinstance(doc, dict) and isinstance(doc.get("nodes"), list):  # a deep node chain
                n = rng.choice((100, 2000, 5000))
                first = len(doc["nodes"])
                doc["nodes"].extend(
                    {"name": "J", "children": [first + i + 1]} for i in range(n - 1)
                )
                doc["nodes"].append({"name": "J"})
                root = doc["nodes"][0] if first else None
                if isinstance(root, dict) and isinstance(root.setdefault("children", []), list):
                    root["children"].append(first)
        if suffix == ".glb":
            raw = _glb(doc, binary)
            if rng.random() < 0.2:
                raw = mu.text_edit(rng, raw.decode("latin-1")).encode("latin-1", "replace")
        else:
            if (
                isinstance(doc, dict)
                and isinstance(doc.get("buffers"), list)
                and doc["buffers"]
                and isinstance(doc["buffers"][0], dict)
                and rng.random() < 0.8
            ):
                doc["buffers"][0]["uri"] = (
                    "data:application/octet-stream;base64," + base64.b64encode(binary).decode()
                )
            raw = mu.flow(doc).encode("utf-8", "surrogatepass")
        name = f"input{suffix}"

        def run(folder: Path) -> None:
            from animkit.io import load_gltf

            anim = load_gltf(folder / name)
            sk = anim.skeleton
            finite("fk", sk.fk(sk.rest), sk.offsets)
            t = np.linspace(anim.start_time, anim.end_time, 5)
            poses = anim.clip.sample(t)
            finite("clip", *poses.values())
            motion = anim.motion()
            finite("motion", motion.params, motion.frame_time)

        return Case({name: raw}, run, (f"{name}:", f"{name} "))
