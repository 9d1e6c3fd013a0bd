"""The fuzz targets: one per parser, each making inputs from real files (see base.py for
how an input is judged, mutate.py for the mutations).

A target's :meth:`Target.make` turns a :class:`random.Random` into a :class:`Case`: the files
to write and the call that loads them. ``python -m tests.fuzz.targets TARGET SEED INDEX``
prints one input.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import io
import random
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from tests.fuzz import mutate as mu
from tests.fuzz.base import (
    Case,
    Failure,
    Target,
    Timeout,
    bvh_seeds,
    finite,
    fresh,
    judge,
    scene_files,
    scene_seed_data,
    scene_seeds,
    urdf_seeds,
)
from tests.fuzz.gltf_target import GLTFTarget

__all__ = ["TARGETS", "Case", "Failure", "Timeout", "case_for", "judge"]


def _bvh_edit(rng: random.Random, text: str) -> str:
    kind = rng.randrange(10)
    if kind == 0:
        return re.sub(
            r"(?im)^(\s*frames\s*:).*$", lambda m: m.group(1) + " " + mu.number(rng), text, count=1
        )
    if kind == 1:
        return re.sub(
            r"(?im)^(\s*frame time\s*:).*$",
            lambda m: m.group(1) + " " + mu.number(rng),
            text,
            count=1,
        )
    if kind == 2:  # a CHANNELS line changed
        lines = text.splitlines()
        idx = [i for i, line in enumerate(lines) if "CHANNELS" in line.upper()]
        if idx:
            i = rng.choice(idx)
            names = ["Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"]
            chosen = [rng.choice(names) for _ in range(rng.choice((0, 1, 3, 6, 7)))]
            count = rng.choice((str(len(chosen)), mu.number(rng)))
            lines[i] = f"CHANNELS {count} {' '.join(chosen)}"
        return "\n".join(lines) + "\n"
    if kind == 3:  # every joint named alike
        return re.sub(r"(?m)^(\s*(?:ROOT|JOINT))\s+\S+", r"\1 J", text)
    if kind == 4:
        return mu.replace_numbers(rng, text, rng.choice((1, 3, 20)))
    if kind == 5:  # a synthetic file: deep, wide or empty of channels
        n = rng.choice((10, 1000, 5000))
        channels = rng.choice(
            ("CHANNELS 0", "CHANNELS 1 Zrotation", "CHANNELS 3 Xposition Yposition Zposition")
        )
        width = int(channels.split()[1])
        frames = rng.choice(("1", "3", "50000000", "999999999999"))
        if rng.random() < 0.5:
            body = "".join(f"JOINT J\n{{\nOFFSET 0 1 0\n{channels}\n}}\n" for _ in range(n - 1))
            hierarchy = f"ROOT J\n{{\nOFFSET 0 0 0\n{channels}\n{body}}}\n"
        else:
            opens = "".join(f"JOINT J{i}\n{{\nOFFSET 0 1 0\n{channels}\n" for i in range(1, n))
            hierarchy = f"ROOT J0\n{{\nOFFSET 0 0 0\n{channels}\n{opens}" + "}\n" * n
        row = " ".join(["0"] * (n * width))
        data = "\n".join([row] * min(int(frames) if frames.isdigit() and len(frames) < 4 else 2, 3))
        frame_time = mu.number(rng) if rng.random() < 0.3 else "0.01"
        motion = f"MOTION\nFrames: {frames}\nFrame Time: {frame_time}\n{data}\n"
        return f"HIERARCHY\n{hierarchy}{motion}"
    if kind == 6:  # nesting without end
        return text.replace("MOTION", "JOINT x\n{\n" * rng.choice((2, 2000)) + "MOTION", 1)
    return mu.text_edit(rng, text)


class BVHTarget(Target):
    name = "bvh"

    def make(self, rng: random.Random) -> Case:
        text = rng.choice(bvh_seeds())
        for _ in range(rng.choice((1, 1, 2, 3, 4))):
            text = _bvh_edit(rng, text)
        mode = rng.choice(("replace", "add"))

        def run(folder: Path) -> None:
            from animkit.io import load_bvh

            m = load_bvh(folder / "input.bvh", position_channels=mode)
            finite("params", m.params, m.frame_time, m.fps)
            if not m.frame_time > 0:
                raise Failure("nonfinite", f"frame_time {m.frame_time}")
            finite("fk", m.skeleton.fk(m.params[:3]), m.skeleton.fk(m.skeleton.rest))

        raw = text.encode("utf-8", errors="surrogatepass")
        return Case({"input.bvh": raw}, run, ("input.bvh:", "input.bvh: "))


@functools.cache
def _seed_tree(index: int) -> ET.Element:
    return ET.fromstring(urdf_seeds()[index])


def _urdf_edit(rng: random.Random, data: bytes) -> bytes:
    kind = rng.randrange(8)
    if kind == 0:
        return mu.text_edit(rng, data.decode("utf-8", "replace")).encode("utf-8", "surrogatepass")
    if kind == 1:  # a chain or a mimic chain of many links
        n = rng.choice((10, 1000, 5000))
        mimic = rng.random() < 0.5
        mult = rng.choice(("1", "-1", "1e7", "1e200", "nan"))
        links = "".join(f'<link name="l{i}"/>' for i in range(n))
        joints = "".join(
            f'<joint name="j{i}" type="{rng.choice(("revolute", "prismatic"))}">'
            f'<parent link="l{i}"/><child link="l{i + 1}"/><origin xyz="0 0 0.1"/>'
            '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
            + (f'<mimic joint="j{i - 1}" multiplier="{mult}"/>' if mimic and i else "")
            + "</joint>"
            for i in range(n - 1)
        )
        return f'<robot name="r">{links}{joints}</robot>'.encode()
    seeds = urdf_seeds()
    if data in seeds:  # parsed once, copied
        root = copy.deepcopy(_seed_tree(seeds.index(data)))
    else:
        try:
            root = ET.fromstring(data)
        except ET.ParseError:
            return data
    elements = list(root.iter())
    el = rng.choice(elements)
    if kind in (2, 3) and el.attrib:
        attr = rng.choice(sorted(el.attrib))
        old = el.attrib[attr]
        if _NUMBERS.fullmatch(old.strip() or "x"):
            el.attrib[attr] = " ".join(
                mu.number(rng) if rng.random() < 0.5 else t for t in old.split()
            ) or mu.number(rng)
        else:
            names = [e.get("name", "") for e in elements if e.get("name")]
            el.attrib[attr] = rng.choice(
                [*names, "", "planar", "floating", "continuous", "fixed", "prismatic"]
            )
    elif kind == 4 and el is not root:
        parent = next(p for p in elements if el in list(p))
        parent.remove(el)
    elif kind == 5 and el is not root:
        parent = next(p for p in elements if el in list(p))
        for _ in range(rng.choice((1, 2, 50))):
            twin = copy.deepcopy(el)  # what a text round trip gave, for any element (an
            twin.tail = None  # attribute of control characters writes text it cannot read)
            parent.append(twin)
    elif kind == 6:
        joints = root.findall("joint")
        if joints:
            j = rng.choice(joints)
            target = rng.choice(joints).get("name", "x")
            ET.SubElement(
                j,
                "mimic",
                joint=target,
                multiplier=mu.number(rng),
                offset=rng.choice(("0", mu.number(rng))),
            )
    else:
        joints = root.findall("joint")
        if joints:
            j = rng.choice(joints)
            p, c = j.find("parent"), j.find("child")
            if p is not None and c is not None:
                p.attrib, c.attrib = c.attrib, p.attrib
    return ET.tostring(root)


_NUMBERS = re.compile(r"[\s0-9eE.+-]+")


class URDFTarget(Target):
    name = "urdf"

    def make(self, rng: random.Random) -> Case:
        data = rng.choice(urdf_seeds())
        for _ in range(rng.choice((1, 1, 2, 3))):
            data = _urdf_edit(rng, data)

        def run(folder: Path) -> None:
            from animkit.io import load_urdf

            sk = load_urdf(folder / "input.urdf")
            p = np.clip(np.zeros(sk.dof), np.maximum(sk.lower, -1e6), np.minimum(sk.upper, 1e6))
            finite("fk", sk.fk(sk.rest), sk.fk(p), sk.offsets)

        return Case({"input.urdf": data}, run, ("input.urdf:",))


class SceneTarget(Target):
    name = "scene"

    def make(self, rng: random.Random) -> Case:
        seeds = scene_seeds()
        pick = rng.randrange(len(seeds))  # as rng.choice(seeds) picks
        suffix, text = seeds[pick]
        fmt = rng.choice(("json", "yaml"))
        if rng.random() < 0.85:
            data = fresh(scene_seed_data(pick))
            for _ in range(rng.choice((1, 1, 2, 3))):
                data = mu.tree_edit(rng, data)
            text = mu.dump_document(rng, data, fmt)
        else:
            fmt = "json" if suffix == ".json" else "yaml"
        if rng.random() < 0.25:
            text = mu.text_edit(rng, text)
        name = f"scene.{fmt}"

        def run(folder: Path) -> None:
            from animkit.io import load_scene

            scene = load_scene(folder / name)
            first = scene.frame_range[0]
            frames = np.arange(first, min(first + 3, scene.frame_range[1] + 1))
            poses = scene.sample_frames(frames)
            for key in scene.objects:
                finite(f"objects/{key}", scene.object_to_world(key, poses))
            for key in scene.skeletons:
                finite(f"skeletons/{key}", scene.skeleton_params(key, poses))

        files = dict(scene_files())
        files[name] = text.encode("utf-8", errors="surrogatepass")
        return Case(files, run, (f"{name}:", f"{name}: "))


_EXPRESSIONS = (
    "radius + height * abs(sin(omega*t + theta0)) * exp(-k*t)",
    "abs(sin(omega*t + theta0)) * exp(-k*t)",
    "0.1*sin(6*t)",
    "smoothstep(0, 1, t) * a",
    "clip(t * a, -1, 1) + (t > 2) * b",
    "max(t, a, b) ** 2 - mod(t, 0.5)",
    "atan2(sin(t), cos(t)) / pi + log(1 + t*t) + sqrt(abs(t))",
    "tanh(a * t) + floor(t) % 3 - hypot(t, b)",
)
_NAMES = (
    "t",
    "a",
    "b",
    "k",
    "omega",
    "theta0",
    "radius",
    "height",
    "pi",
    "e",
    "tau",
    "sin",
    "exp",
    "__class__",
    "x",
    "ｔ",
)
_LEX = re.compile(r"\d+\.?\d*(?:e[+-]?\d+)?|\w+|\*\*|//|[<>=!]=|\S")


def _expression_edit(rng: random.Random, src: str) -> str:
    tokens = _LEX.findall(src)
    kind = rng.randrange(8)
    if not tokens:
        return src + "t"
    i = rng.randrange(len(tokens))
    if kind == 0:
        tokens[i] = mu.number(rng)
    elif kind == 1:
        tokens[i] = rng.choice(_NAMES)
    elif kind == 2:
        tokens.insert(
            i,
            rng.choice(
                (
                    "+",
                    "-",
                    "*",
                    "/",
                    "**",
                    "//",
                    "%",
                    "(",
                    ")",
                    ",",
                    "<",
                    "==",
                    "@",
                    "not",
                    "lambda",
                    "[",
                    ".",
                    "if",
                )
            ),
        )
    elif kind == 3:
        fn = rng.choice(
            (
                "sin",
                "exp",
                "log",
                "sqrt",
                "cosh",
                "acos",
                "min",
                "clip",
                "smoothstep",
                "tan",
                "__import__",
            )
        )
        return f"{fn}({src})"
    elif kind == 4:
        n = rng.choice((10, 63, 65, 200, 1000, 100000))
        op = rng.choice(("sin(", "(", "-", "exp(", "t**", "e**"))
        close = ")" * n if op.endswith("(") else ""
        return op * n + src + close
    elif kind == 5:
        return f"({src}) {rng.choice(('**', '*', '/', '-'))} ({src})"
    elif kind == 6:
        del tokens[i]
    else:
        tokens[i] = tokens[i] * rng.choice((2, 3, 50))
    return " ".join(tokens)


class ExpressionTarget(Target):
    name = "expression"

    def make(self, rng: random.Random) -> Case:
        src = rng.choice(_EXPRESSIONS)
        for _ in range(rng.choice((1, 1, 2, 3))):
            src = _expression_edit(rng, src)
        names = set(re.findall(r"[A-Za-z_]\w*", src)) & {
            "a",
            "b",
            "k",
            "omega",
            "theta0",
            "radius",
            "height",
            "x",
        }
        params: dict[str, Any] = {}
        for n in sorted(names):
            params[n] = (
                float(rng.choice(mu.NUMBERS[:24])) if rng.random() < 0.3 else rng.uniform(-3, 3)
            )
        if rng.random() < 0.05:
            params[rng.choice(("t", "sin", "1x", "__x__", "pi", "unused"))] = 1.0
        order = rng.choice((1, 2, 3, 5))
        where = "fuzz.expression"

        def run(folder: Path) -> None:
            from animkit.channels import expression

            e = expression(src, params, name=where)
            t = np.linspace(-5.0, 50.0, 64)
            finite("value", e.sample(t))
            finite("derivative", e.derivative(t, order))

        return Case({}, run, (where,), note=f"{src!r} {params!r} order {order}")


class CLITarget(Target):
    """Option values of the command line, through ``main`` up to the point where a file is
    read (the input does not exist, so nothing renders)."""

    name = "cli"

    def make(self, rng: random.Random) -> Case:
        def value() -> str:
            r = rng.random()
            if r < 0.4:
                return mu.number(rng)
            if r < 0.7:
                sep = rng.choice(("x", "X", "×", ":", "", "xx"))
                return f"{mu.number(rng)}{sep}{mu.number(rng)}"
            return rng.choice(
                (
                    "640x480",
                    "16x16",
                    "8192x8192",
                    "8193x16",
                    "0:120",
                    ":",
                    "5:",
                    ":7",
                    "3:2",
                    "-1:4",
                    "24",
                    "1000",
                    "1001",
                )
            )

        command = rng.choice(("render", "render", "convert", "demo"))
        argv = [command]
        if command == "render":
            argv += ["missing.bvh", "-o", "out.gif"]
            options = ("--size", "--fps", "--frames")
        elif command == "convert":
            argv += ["missing.bvh", "out.glb"]
            options = ("--fps",)
        else:
            argv += ["--list"]
            options = ("--size", "--fps")
        for option in rng.sample(options, rng.randint(1, len(options))):
            argv += [option, value()] if rng.random() < 0.9 else [f"{option}={value()}"]

        def run(folder: Path) -> None:
            from animkit.cli import main

            out, err = io.StringIO(), io.StringIO()
            with (
                contextlib.chdir(folder),
                contextlib.redirect_stdout(out),
                contextlib.redirect_stderr(err),
            ):
                code = main(argv)
            lines = err.getvalue().splitlines()
            if command == "demo" and code == 0 and not lines:
                return
            if code != 2 or len(lines) != 1 or not lines[0].startswith("animkit"):
                raise Failure("exit", f"{argv!r}: exit {code}, stderr {err.getvalue()[:300]!r}")
            if not any(o in lines[0] for o in (*options, "missing.bvh", "usage", "argument")):
                raise Failure("unlocated", f"{argv!r}: {lines[0][:300]}")

        return Case({}, run, (), note=repr(argv))


TARGETS: dict[str, Target] = {
    t.name: t
    for t in (
        BVHTarget(),
        URDFTarget(),
        GLTFTarget(),
        SceneTarget(),
        ExpressionTarget(),
        CLITarget(),
    )
}


def case_for(target: str, seed: int, index: int) -> Case:
    """The ``index``-th input of ``target`` for run ``seed`` (reproducible)."""
    return TARGETS[target].make(random.Random(f"{seed}:{target}:{index}"))


if __name__ == "__main__":  # print one input: python -m tests.fuzz.targets TARGET SEED INDEX
    c = case_for(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
    print(c.note or next(iter(c.files.values()), b"")[:2000].decode("utf-8", "replace"))
