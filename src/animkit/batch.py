"""Running one per-file command over many files: a local process pool, or a Dask cluster.

    report = ak.batch.run("convert", "captures/**/*.bvh", "out/", workers=2)
    report = ak.batch.run("retarget", files, "out/", scheduler="tcp://10.0.0.5:8786",
                          options={"onto": "human.urdf"})
    report.failed        # [(input, "walk.bvh:214: expected 63 numbers ...")]

The same code runs on a laptop (a pool of ``workers`` processes) and on a cluster
(``dask.distributed``, when ``scheduler`` names one). Each output is written to a temporary
file beside it and renamed into place, so an output that exists is complete: a second run
skips it (resumable). A file that fails is reported with its located error and the others
go on. Progress (files done, failures, ETA) goes to stderr.

Commands (``options`` in brackets): ``convert`` (``to``: output suffix, default ``.glb``;
``fps``), ``retarget`` (``onto``: the target file, required; ``map``: a YAML joint map;
``to``: ``.bvh`` or ``.glb``), ``render`` (``to``: ``.gif`` or ``.mp4``; ``size``: (w, h)),
``info`` (a ``.txt`` per file), or any callable ``f(in_path, out_path, **options)`` that
pickles.
"""

from __future__ import annotations

import contextlib
import glob
import io
import json
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

from animkit.errors import AnimkitError, InputError

__all__ = [
    "COMMANDS",
    "BatchReport",
    "Outcome",
    "load_target",
    "prepare_worker",
    "run",
    "save_motion",
]

#: The commands by name, with their default output suffix.
COMMANDS: dict[str, str] = {"convert": ".glb", "retarget": ".bvh", "render": ".gif", "info": ".txt"}


@dataclass
class Outcome:
    """One file's result: status "done", "skipped" (its output was complete) or "failed";
    its wall time and the processor time of its worker's process on it (seconds)."""

    input: str
    output: str
    status: str
    seconds: float = 0.0
    error: str = ""
    cpu_seconds: float = 0.0


@dataclass
class BatchReport:
    """Every file's :class:`Outcome`; the wall time of the whole run (seconds), of which
    ``startup`` went to starting the pool or connecting to the cluster and preparing its
    workers (animkit imported, its compiled kernels loaded) before the first file."""

    outcomes: list[Outcome] = field(default_factory=list)
    seconds: float = 0.0
    workers: int = 1
    where: str = "local pool"
    startup: float = 0.0

    def count(self, status: str) -> int:
        return sum(o.status == status for o in self.outcomes)

    @property
    def cpu_seconds(self) -> float:
        """The processor time the workers spent on the files (seconds, all together)."""
        return sum(o.cpu_seconds for o in self.outcomes)

    @property
    def failed(self) -> list[tuple[str, str]]:
        """(input, error) of each failed file."""
        return [(o.input, o.error) for o in self.outcomes if o.status == "failed"]

    def table(self) -> str:
        """A plain-text summary: counts, time, then one line per failure."""
        lines = [
            f"{'files':>8} {'done':>6} {'skipped':>8} {'failed':>7} {'seconds':>9}  where",
            f"{len(self.outcomes):>8} {self.count('done'):>6} {self.count('skipped'):>8} "
            f"{self.count('failed'):>7} {self.seconds:>9.2f}  {self.where} ({self.workers} "
            f"worker{'s' if self.workers != 1 else ''})",
        ]
        lines += [f"failed: {err}" for _, err in self.failed]
        return "\n".join(lines)

    def to_json(self) -> str:
        return json.dumps(
            {
                "files": len(self.outcomes),
                "done": self.count("done"),
                "skipped": self.count("skipped"),
                "failed": self.count("failed"),
                "seconds": self.seconds,
                "startup_seconds": self.startup,
                "cpu_seconds": self.cpu_seconds,
                "workers": self.workers,
                "where": self.where,
                "outcomes": [asdict(o) for o in self.outcomes],
            },
            indent=2,
        )


# --- the commands (run in the workers) -------------------------------------------------------

_TARGETS: dict[str, Any] = {}  # per worker process: target figures by path, loaded once


def load_target(path: str) -> Any:
    """A retargeting target from a file (.urdf skeleton, .bvh or .glb motion), loaded once
    per process."""
    if path not in _TARGETS:
        from animkit import io as akio

        suffix = Path(path).suffix.lower()
        if suffix == ".urdf":
            _TARGETS[path] = akio.load_urdf(path)
        elif suffix == ".bvh":
            _TARGETS[path] = akio.load_bvh(path)
        elif suffix in (".glb", ".gltf"):
            _TARGETS[path] = akio.load_gltf(path).motion()
        else:
            raise InputError(f"{path}: expected a .bvh, .glb/.gltf or .urdf target")
    return _TARGETS[path]


def save_motion(path: str | os.PathLike[str], motion: Any) -> None:
    """Write a motion as .bvh or .glb/.gltf, by the path's suffix."""
    from animkit import io as akio

    suffix = Path(path).suffix.lower()
    if suffix == ".bvh":
        akio.save_bvh(path, motion)
    elif suffix in (".glb", ".gltf"):
        akio.save_gltf(path, motion)
    else:
        raise InputError(f"{path}: expected a .bvh, .glb or .gltf output")


def _retarget(src: str, out: str, onto: str = "", map: str | None = None) -> None:
    from animkit import io as akio
    from animkit.mocap import retarget

    if not onto:
        raise InputError("batch retarget: expected the target (--onto TARGET)")
    motion = retarget(akio.load_bvh(src), load_target(onto), map or "auto")
    assert not isinstance(motion, tuple)
    save_motion(out, motion)


def _convert(src: str, out: str, fps: float | None = None) -> None:
    from animkit.io import convert

    convert(src, out, fps=fps)


def _render(src: str, out: str, size: Sequence[int] = (320, 240), fps: float | None = None) -> None:
    from animkit import io as akio
    from animkit.render import render_motion

    render_motion(akio.load_bvh(src), out, size=(int(size[0]), int(size[1])), fps=fps)


def _info(src: str, out: str) -> None:
    from animkit.cli import main

    text, errors = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(text), contextlib.redirect_stderr(errors):
        code = main(["info", src])
    if code != 0:
        raise InputError(errors.getvalue().strip().removeprefix("animkit: error: "))
    Path(out).write_text(text.getvalue(), encoding="utf-8")


_RUNNERS: dict[str, Callable[..., None]] = {
    "convert": _convert,
    "retarget": _retarget,
    "render": _render,
    "info": _info,
}


def _task(
    command: str | Callable[..., None], src: str, out: str, options: dict[str, Any]
) -> Outcome:
    """Run one file: write to a temporary name beside ``out``, then rename it into place."""
    start, cpu = time.perf_counter(), time.process_time()
    target = Path(out)
    temporary = target.with_name(f".{target.stem}.{os.getpid()}.partial{target.suffix}")
    try:
        runner = _RUNNERS[command] if isinstance(command, str) else command
        runner(src, str(temporary), **options)
        os.replace(temporary, target)
        return Outcome(src, out, "done", time.perf_counter() - start,
                       cpu_seconds=time.process_time() - cpu)  # fmt: skip
    except Exception as exc:  # one bad file is reported, never fatal to the batch
        with contextlib.suppress(OSError):
            temporary.unlink()
        message = str(exc)
        if not isinstance(exc, AnimkitError | OSError):
            message = f"{type(exc).__name__}: {exc}"
        if src not in message:
            message = f"{src}: {message}"
        return Outcome(src, out, "failed", time.perf_counter() - start, message,
                       time.process_time() - cpu)  # fmt: skip


def _chunk(
    command: str | Callable[..., None], pairs: list[tuple[str, str]], options: dict[str, Any]
) -> list[Outcome]:
    """Several files in one task (one message to and from the worker for all of them)."""
    return [_task(command, src, out, options) for src, out in pairs]


def prepare_worker() -> int:
    """Make a worker ready before its first file: animkit's file formats imported and their
    compiled kernels loaded (numba reads each from its cache on its first call in a
    process), by converting a two-joint clip from BVH to glTF and back in a temporary
    folder. Returns the process id."""
    import importlib
    import tempfile

    import numpy as np

    from animkit.io import convert, save_bvh
    from animkit.skeleton import BVHChannels, Motion, Skeleton

    importlib.import_module("animkit.mocap")
    offsets = np.tile(np.eye(4), (2, 1, 1))
    offsets[1, 1, 3] = 1.0
    turns = ["Zrotation", "Yrotation", "Xrotation"]
    joints = [BVHChannels(["Xposition", "Yposition", "Zposition", *turns]), BVHChannels(turns)]
    sk = Skeleton(["root", "tip"], [-1, 0], offsets, joints)
    with tempfile.TemporaryDirectory() as tmp:
        save_bvh(Path(tmp) / "a.bvh", Motion(sk, np.zeros((3, sk.dof)), 1 / 30))
        convert(Path(tmp) / "a.bvh", Path(tmp) / "a.glb")
        convert(Path(tmp) / "a.glb", Path(tmp) / "b.bvh")
    return os.getpid()


def _chunks(
    todo: list[tuple[str, str]], workers: int, size: int | None
) -> list[list[tuple[str, str]]]:
    """The files in tasks of ``size`` (default: about eight tasks a worker, at most 16 files
    a task), so that each task's round trip is paid for several files."""
    if size is None:
        size = max(1, min(16, len(todo) // (8 * max(workers, 1))))
    return [todo[i : i + size] for i in range(0, len(todo), size)]


# --- driving ---------------------------------------------------------------------------------


def _files(files: str | os.PathLike[str] | Iterable[str | os.PathLike[str]]) -> list[str]:
    if isinstance(files, str | os.PathLike):
        text = os.fspath(files)
        found = sorted(glob.glob(text, recursive=True))
        if not found and not glob.has_magic(text) and Path(text).is_file():
            found = [text]
        if not found:
            raise InputError(f"{text}: no files match")
        return found
    return [os.fspath(f) for f in files]


def _outputs(inputs: list[str], out_dir: Path, suffix: str) -> list[str]:
    """One output per input, named by its stem; clashing stems get their parent folders."""
    seen: dict[str, int] = {}
    stems = [Path(f).stem for f in inputs]
    for s in stems:
        seen[s] = seen.get(s, 0) + 1
    out = []
    for f, s in zip(inputs, stems, strict=True):
        name = s if seen[s] == 1 else "_".join(Path(f).with_suffix("").parts[-3:])
        out.append(str(out_dir / f"{name}{suffix}"))
    return out


class _Progress:
    """A one-line progress bar on a text stream: files done, failures, ETA."""

    def __init__(self, total: int, stream: TextIO | None) -> None:
        self.total, self.stream = total, stream
        self.done = self.failed = 0
        self.start = time.perf_counter()

    def update(self, outcome: Outcome) -> None:
        self.done += 1
        self.failed += outcome.status == "failed"
        if self.stream is None:
            return
        elapsed = time.perf_counter() - self.start
        eta = elapsed / self.done * (self.total - self.done)
        width = 24
        filled = round(width * self.done / max(self.total, 1))
        bar = "#" * filled + "." * (width - filled)
        self.stream.write(
            f"\r[{bar}] {self.done}/{self.total} files, {self.failed} failed, "
            f"ETA {int(eta) // 60}:{int(eta) % 60:02d} "
        )
        if self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def run(
    command: str | Callable[..., None],
    files: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    out_dir: str | os.PathLike[str],
    scheduler: str | None = None,
    workers: int | None = None,
    *,
    options: dict[str, Any] | None = None,
    suffix: str | None = None,
    resume: bool = True,
    progress: TextIO | None = sys.stderr,
    chunk: int | None = None,
) -> BatchReport:
    """Run ``command`` on every file and write one output per file into ``out_dir``.

    Args:
        command: a name of :data:`COMMANDS` or a picklable ``f(in_path, out_path, **options)``.
        files: a glob (``"captures/**/*.bvh"``, recursive) or a list of paths.
        out_dir: the output folder (made if missing); outputs are named by the input's stem.
        scheduler: the address of a Dask scheduler (``"tcp://host:8786"``); None: a local
            process pool.
        workers: pool size (default: the CPU count); ignored with a scheduler.
        options: the command's keyword options (``to`` chooses the output suffix).
        suffix: the output suffix for a callable command (default ``.out``).
        resume: skip files whose output already exists (outputs are complete or absent).
        progress: where the progress bar goes; None for none.
        chunk: files per task (default: about eight tasks a worker, at most 16 files each).

    Returns:
        A :class:`BatchReport`; failures are in it, not raised.

    Raises:
        InputError: an unknown command, a glob that matches nothing, a bad option.
    """
    opts = dict(options or {})
    if isinstance(command, str):
        if command not in COMMANDS:
            raise InputError(f"batch: unknown command {command!r}; known: {', '.join(COMMANDS)}")
        ext = str(opts.pop("to", COMMANDS[command]))
    elif callable(command):
        ext = suffix or str(opts.pop("to", ".out"))
    else:
        raise InputError(f"batch: expected a command name or a callable, found {command!r}")
    if not ext.startswith("."):
        ext = "." + ext
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise InputError(f"workers: expected a whole number >= 1, found {workers!r}")
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        raise InputError(f"chunk: expected a whole number >= 1, found {chunk!r}")
    inputs = _files(files)
    out = Path(os.fspath(out_dir))
    out.mkdir(parents=True, exist_ok=True)
    outputs = _outputs(inputs, out, ext)
    report = BatchReport()
    bar = _Progress(len(inputs), progress)
    todo = []
    for src, dst in zip(inputs, outputs, strict=True):
        if resume and Path(dst).is_file():
            outcome = Outcome(src, dst, "skipped")
            report.outcomes.append(outcome)
            bar.update(outcome)
        else:
            todo.append((src, dst))
    start = time.perf_counter()
    if scheduler is not None:
        report.where = f"dask {scheduler}"
        report.workers = _run_dask(command, todo, opts, scheduler, report, bar, chunk)
    else:
        report.workers = workers or os.cpu_count() or 1
        if todo:
            n = min(report.workers, len(todo))
            with ProcessPoolExecutor(max_workers=n, initializer=prepare_worker) as pool:
                list(pool.map(_noop, range(n)))  # every worker started and prepared
                report.startup = time.perf_counter() - start
                futures = [pool.submit(_chunk, command, c, opts) for c in _chunks(todo, n, chunk)]
                for fut in as_completed(futures):
                    for outcome in fut.result():
                        report.outcomes.append(outcome)
                        bar.update(outcome)
    report.seconds = time.perf_counter() - start
    order = {src: i for i, src in enumerate(inputs)}
    report.outcomes.sort(key=lambda o: order[o.input])
    return report


def _noop(_: int) -> None:
    time.sleep(0.01)  # long enough that each worker takes one


def _run_dask(
    command: str | Callable[..., None],
    todo: list[tuple[str, str]],
    opts: dict[str, Any],
    scheduler: str,
    report: BatchReport,
    bar: _Progress,
    chunk: int | None,
) -> int:
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise InputError(
            "batch --scheduler: needs dask.distributed (pip install 'dask[distributed]')"
        ) from None
    start = time.perf_counter()
    try:
        client = Client(scheduler, timeout="10s")
    except OSError as exc:
        raise InputError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    with client:
        workers = len(client.scheduler_info().get("workers", {})) or 1
        if todo:
            client.run(prepare_worker)  # once per worker, not once per task
        report.startup = time.perf_counter() - start
        futures = [
            client.submit(_chunk, command, c, opts, pure=False)
            for c in _chunks(todo, workers, chunk)
        ]
        for fut in dask_completed(futures):
            for outcome in fut.result():
                report.outcomes.append(outcome)
                bar.update(outcome)
    return workers
