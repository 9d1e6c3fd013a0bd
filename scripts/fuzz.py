"""Fuzz animkit's parsers: BVH, URDF, glTF/.glb, scene YAML/JSON, expressions, CLI values.

    python scripts/fuzz.py --inputs 100000            # 100,000 inputs per parser
    python scripts/fuzz.py --targets bvh,urdf --inputs 2000 --workers 2 --seconds 600

Inputs are structure-aware mutations of the real files (../shared/data/bvh, examples/,
tests/io/scenes, the URDFs of example-robot-data, glTF written by animkit from them); see
tests/fuzz/targets.py. Input ``i`` of target ``T`` in run ``--seed S`` is reproduced by
``python -m tests.fuzz.targets T S i``.

Each target has persistent worker processes (``--workers`` each) that judge jobs of
``--chunk`` consecutive inputs without waiting for the runner between them
(tests/fuzz/targets.py: ``judge``): an input must load with finite results or be refused
with an AnimkitError naming the place, within ``--time-limit`` seconds of CPU time (a
profiling timer interrupts it) and ``--memory-limit`` MiB more than the worker's size just
before it (an address-space limit makes a larger allocation a MemoryError). A worker is
replaced only
after a timeout, a memory error or its death; one that stops answering for ``--wall-limit``
seconds is killed and the input counted as a hang. The rest of its job goes on in the new
worker, so every index is judged once. Failing inputs are written to ``--failures``; the
summary goes to stdout and, with ``--report``, to a JSON file (also when SIGTERM stops the
run early: the inputs judged so far). The exit status is 1 when anything failed.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import multiprocessing as mp
import os
import resource
import shutil
import signal
import sys
import tempfile
import time
from collections import Counter
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "src"))
if __name__ == "__main__":  # one thread per worker process; never set when imported (the
    # tests import this runner: numba refuses a thread count changed after its threads start)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from tests.fuzz import targets as tg  # noqa: E402

GOOD = ("ok", "refused")


def _vm_bytes() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def _on_timer(signum: int, frame: Any) -> None:
    raise tg.Timeout


class _Clock:
    """The CPU timer of one input, stopped while numba compiles a kernel: a compilation is
    paid once per install (its machine code is cached), not by the input that happens to
    be the first to need that kernel, so it is neither timed nor counted; nor is the
    address space LLVM reserves for it (the input's memory limit is lifted meanwhile)."""

    def __init__(self) -> None:
        self.limit: tuple[int, int] | None = None  # the input's address-space limit
        self.size = 0  # the process's size when a compilation began
        self.armed = False
        self.depth = 0
        self.left = 0.0  # seconds of the timer when a compilation stopped it
        self.began = 0.0
        self.compiling = 0.0  # CPU seconds spent compiling during this input

    def start(self, limit: float) -> None:
        self.armed, self.compiling = True, 0.0
        signal.setitimer(signal.ITIMER_PROF, limit)

    def stop(self) -> None:
        self.armed = False
        signal.setitimer(signal.ITIMER_PROF, 0)

    def on_start(self) -> None:
        self.depth += 1
        if self.depth == 1 and self.armed:
            self.left = signal.setitimer(signal.ITIMER_PROF, 0)[0]
            self.began = time.process_time()
            self.limit = resource.getrlimit(resource.RLIMIT_AS)
            self.size = _vm_bytes()
            resource.setrlimit(resource.RLIMIT_AS, (self.limit[1], self.limit[1]))

    def on_end(self) -> None:
        self.depth -= 1
        if self.depth == 0 and self.armed:
            self.compiling += time.process_time() - self.began
            if self.limit is not None:  # what the compilation reserved is not the input's
                soft, hard = self.limit
                if soft != resource.RLIM_INFINITY:
                    soft = min(soft + max(0, _vm_bytes() - self.size), hard)
                resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
                self.limit = None
            signal.setitimer(signal.ITIMER_PROF, max(self.left, 1e-3))


_CLOCK = _Clock()


def _listen_to_compilations() -> None:
    from numba.core import event

    class Listener(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            _CLOCK.on_start()

        def on_end(self, ev: event.Event) -> None:
            _CLOCK.on_end()

    event.register("numba:compile", Listener())


def _warm_up(names: list[str]) -> None:
    """Build the seeds and compile the kernels once, before the workers fork."""
    import warnings

    folder = Path(tempfile.mkdtemp(prefix="animkit-fuzz-"))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for name in (n for n in names if tg.TARGETS[n].warm_up):
                for i in range(3):
                    _clear(folder)
                    tg.judge(tg.case_for(name, -1, i), folder)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _worker(conn: Connection, name: str, time_limit: float, memory_mib: int) -> None:
    """Judge the inputs of target ``name``: each job is (seed, first, stop), the indices
    first..stop-1 in turn; every input is answered at once with (index, outcome, detail,
    cpu), and the job with ("done", stop). After a timeout or a memory failure the worker
    exits (the runner starts a fresh one for the rest of the job); None ends it."""
    folder = Path(tempfile.mkdtemp(prefix="animkit-fuzz-"))
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    signal.signal(signal.SIGPROF, _on_timer)
    _listen_to_compilations()
    conn.send("ready")
    try:
        while True:
            job = conn.recv()
            if job is None:
                return
            seed, first, stop = job
            for index in range(first, stop):
                # the input is made under no limit of the last one's (the harness's work)
                resource.setrlimit(resource.RLIMIT_AS, (hard, hard))
                outcome, detail, cpu = _judge_one(
                    name, seed, index, folder, time_limit, lambda: _limit_memory(memory_mib, hard)
                )
                conn.send((index, outcome, detail, cpu))
                if outcome in ("memory", "timeout"):
                    return  # a fresh worker for what follows
            conn.send(("done", stop))
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _limit_memory(memory_mib: int, hard: int) -> None:
    """Give the input ``memory_mib`` beyond the worker's size now (what earlier inputs
    left allocated is not counted against it)."""
    limit = _vm_bytes() + memory_mib * 2**20
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))


def _judge_one(
    name: str,
    seed: int,
    index: int,
    folder: Path,
    time_limit: float,
    limit_memory: Any = None,
) -> tuple[str, str, float]:
    """(outcome, detail, CPU seconds) of one input, under the CPU timer and, once the input
    is made (the harness's own work, not the input's), ``limit_memory()``."""
    start = time.process_time()
    try:
        _clear(folder)
        case = tg.case_for(name, seed, index)
        if limit_memory is not None:
            limit_memory()
        start = time.process_time()
        _CLOCK.start(time_limit)
        try:
            outcome, detail = tg.judge(case, folder)
        finally:
            _CLOCK.stop()
    except tg.Timeout:
        outcome, detail = "timeout", "over the time limit"
    except MemoryError as exc:
        outcome, detail = "memory", f"{type(exc).__name__} outside the loader: {exc}"
    except Exception as exc:
        outcome, detail = "harness", f"{type(exc).__name__}: {exc}"
    cpu = time.process_time() - start - _CLOCK.compiling
    if outcome in GOOD and cpu > time_limit:
        outcome, detail = "timeout", f"{cpu:.2f} s of CPU time"
    return outcome, detail, cpu


def _clear(folder: Path) -> None:
    for p in folder.iterdir():
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)


class _Worker:
    """A worker process of one target and the job it is running: (seed, first, stop) and
    the next index it has not answered."""

    def __init__(self, name: str, options: argparse.Namespace) -> None:
        ctx = mp.get_context("fork")
        self.name = name
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(
            target=_worker,
            args=(child, name, options.time_limit, options.memory_limit),
            daemon=True,
        )
        self.process.start()
        child.close()
        self.ready = False
        self.job: tuple[int, int, int] | None = None
        self.next = 0
        self.since = time.monotonic()

    def send(self, job: tuple[int, int, int]) -> None:
        self.job = job
        self.next = job[1]
        self.since = time.monotonic()
        self.conn.send(job)

    def rest(self) -> tuple[int, int, int] | None:
        """What is left of the job after the input in flight, or None."""
        if self.job is None or self.next + 1 >= self.job[2]:
            return None
        return (self.job[0], self.next + 1, self.job[2])

    def stop(self, kill: bool = False) -> None:
        if kill:
            self.process.kill()
        else:
            with contextlib.suppress(BrokenPipeError, OSError):
                self.conn.send(None)
        self.process.join(5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()


def run(options: argparse.Namespace) -> dict[str, Any]:
    """Run the fuzzing pass that ``options`` describe; return the report.

    Each target has ``options.workers`` persistent worker processes, each judging a job
    of consecutive indices (``options.chunk``) without waiting for the runner between
    inputs; a worker is replaced only after a failure that may have left it unsound (a
    timeout, a memory error, a hang, its death), and the rest of its job goes on in the
    new one."""
    names = options.targets
    chunk = max(1, int(getattr(options, "chunk", 100)))
    first = int(getattr(options, "first", 0))
    end = first + options.inputs
    queues: dict[str, list[tuple[int, int, int]]] = {
        name: [(options.seed, a, min(a + chunk, end)) for a in range(first, end, chunk)][::-1]
        for name in names
    }
    counts: dict[str, Counter[str]] = {name: Counter() for name in names}
    cpu: dict[str, float] = dict.fromkeys(names, 0.0)
    failures: list[dict[str, Any]] = []
    _warm_up(names)
    workers = [_Worker(name, options) for name in names for _ in range(options.workers)]
    start = time.monotonic()
    last_print = start

    def record(name: str, seed: int, index: int, outcome: str, detail: str, sec: float) -> None:
        counts[name][outcome] += 1
        cpu[name] += sec
        if outcome not in GOOD:
            failures.append(
                {"target": name, "seed": seed, "index": index, "outcome": outcome, "detail": detail}
            )
            if options.failures:
                _save(Path(options.failures), name, seed, index, outcome, detail)
            if not options.quiet:
                print(f"FAIL {name} #{index}: {outcome}: {detail[:200]}", flush=True)

    stop_now: list[int] = []  # SIGTERM: stop at once, report what was judged
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: stop_now.append(signum))

    def out_of_time() -> bool:
        return options.seconds is not None and time.monotonic() - start > options.seconds

    def replace(w: _Worker, outcome: str | None, detail: str) -> None:
        """Retire ``w``; the input in flight failed with ``outcome`` (None: it was answered)."""
        assert w.job is not None
        if outcome is not None:
            record(w.name, w.job[0], w.next, outcome, detail, 0.0)
        rest = w.rest()
        if rest is not None:
            queues[w.name].append(rest)
        workers.remove(w)
        w.stop(kill=outcome is not None)
        workers.append(_Worker(w.name, options))

    while workers:
        if stop_now:
            for w in workers:
                w.stop(kill=True)
            workers.clear()
            break
        for w in list(workers):
            if w.ready and w.job is None:
                if queues[w.name] and not out_of_time():
                    w.send(queues[w.name].pop())
                else:
                    w.stop()
                    workers.remove(w)
        if not workers:
            break
        ready = wait([w.conn for w in workers], timeout=1.0)
        for w in list(workers):
            if w.conn not in ready:
                # an answer that came while the runner was busy (saving a failing input
                # regenerates it here) is no hang: it is read on the next round
                stale = time.monotonic() - w.since > options.wall_limit
                if w.job is not None and stale and not w.conn.poll():
                    replace(w, "hang", f"no answer in {options.wall_limit:g} s")
                continue
            while w in workers and w.conn.poll():
                try:
                    message = w.conn.recv()
                except (EOFError, OSError):
                    message = None
                if message == "ready":
                    w.ready = True
                    break
                if message is None:  # the worker died (a signal, the kernel's OOM killer)
                    if w.job is not None:
                        replace(w, "died", f"exit code {w.process.exitcode}")
                    elif not w.ready:
                        raise SystemExit(f"a fuzz worker failed to start: {w.process.exitcode}")
                    else:
                        workers.remove(w)
                        w.stop(kill=True)
                        workers.append(_Worker(w.name, options))
                    break
                assert w.job is not None
                w.since = time.monotonic()
                if message[0] == "done":
                    w.job = None
                    break
                index, outcome, detail, seconds = message
                record(w.name, w.job[0], index, outcome, detail, seconds)
                w.next = index
                if outcome in ("memory", "timeout"):
                    replace(w, None, "")
                    break
                w.next = index + 1
        if not options.quiet and time.monotonic() - last_print > 60:
            last_print = time.monotonic()
            done = sum(sum(c.values()) for c in counts.values())
            print(f"... {done} inputs, {len(failures)} failures", flush=True)
    signal.signal(signal.SIGTERM, previous)
    report = {
        "seed": options.seed,
        "first": first,
        "stopped": bool(stop_now),
        "time_limit_s": options.time_limit,
        "memory_limit_mib": options.memory_limit,
        "seconds": round(time.monotonic() - start, 1),
        "targets": {
            name: {
                "inputs": sum(counts[name].values()),
                "outcomes": dict(counts[name]),
                "cpu_s": round(cpu[name], 1),
            }
            for name in names
        },
        "failures": failures,
    }
    return report


#: Longest the runner waits for a failing input to be made again and written (seconds).
SAVE_SECONDS = 60.0


def _save(folder: Path, name: str, seed: int, index: int, outcome: str, detail: str) -> None:
    """Write the failing input and its outcome into ``folder``. The input is made again in
    a child process under the memory limit and :data:`SAVE_SECONDS` (an input whose making
    itself explodes must not take the runner down); the outcome is written first."""
    where = folder / f"{name}-{seed}-{index}"
    where.mkdir(parents=True, exist_ok=True)
    (where / "outcome.txt").write_text(f"{outcome}: {detail}\n", encoding="utf-8")
    child = mp.get_context("fork").Process(
        target=_save_files, args=(where, name, seed, index, outcome, detail), daemon=True
    )
    child.start()
    child.join(SAVE_SECONDS)
    if child.is_alive():
        child.kill()
        child.join()


def _save_files(where: Path, name: str, seed: int, index: int, outcome: str, detail: str) -> None:
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    limit = _vm_bytes() + 2048 * 2**20
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    case = tg.case_for(name, seed, index)
    for file, content in case.files.items():
        (where / file).write_bytes(content)
    (where / "outcome.txt").write_text(f"{outcome}: {detail}\n{case.note}\n", encoding="utf-8")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--inputs", type=int, default=1000, help="inputs per target (default 1000)")
    p.add_argument("--targets", default=",".join(tg.TARGETS), help="comma-separated targets")
    p.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    p.add_argument(
        "--first",
        type=int,
        default=0,
        help="first input index (default 0): a run stopped after N inputs of one worker "
        "per target goes on with --first N",
    )
    p.add_argument("--workers", type=int, default=1, help="worker processes per target (1)")
    p.add_argument("--chunk", type=int, default=100, help="inputs per job of a worker (100)")
    p.add_argument("--time-limit", type=float, default=2.0, help="CPU seconds per input (2)")
    p.add_argument("--memory-limit", type=int, default=1024, help="MiB per input (1024)")
    p.add_argument("--wall-limit", type=float, default=120.0, help="seconds before a hang")
    p.add_argument("--seconds", type=float, default=None, help="stop sending inputs after this")
    p.add_argument("--report", help="write the report as JSON here")
    p.add_argument("--failures", help="write each failing input to a folder here")
    p.add_argument("--quiet", action="store_true", help="print the summary only")
    return p


def main(argv: list[str] | None = None) -> int:
    options = _parser().parse_args(argv)
    options.targets = [t.strip() for t in options.targets.split(",") if t.strip()]
    unknown = [t for t in options.targets if t not in tg.TARGETS]
    if unknown:
        raise SystemExit(f"unknown targets {unknown}; known: {', '.join(tg.TARGETS)}")
    report = run(options)
    if options.report:
        Path(options.report).write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    print(f"{'target':<12} {'inputs':>8} {'ok':>8} {'refused':>8} {'failed':>7} {'cpu s':>8}")
    for name, r in report["targets"].items():
        o = r["outcomes"]
        failed = r["inputs"] - o.get("ok", 0) - o.get("refused", 0)
        print(
            f"{name:<12} {r['inputs']:>8} {o.get('ok', 0):>8} {o.get('refused', 0):>8} "
            f"{failed:>7} {r['cpu_s']:>8}"
        )
    kinds = Counter((f["target"], f["outcome"]) for f in report["failures"])
    for (name, outcome), n in sorted(kinds.items()):
        print(f"  {name}: {n} x {outcome}")
    return 1 if report["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
