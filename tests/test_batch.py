"""``ak.batch.run`` and ``animkit batch``: a process pool and a Dask LocalCluster give the same
outputs; bad files are reported with their place and do not stop the rest; reruns resume."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from distributed import LocalCluster

import animkit as ak
from animkit.errors import InputError


@pytest.fixture(scope="module")
def captures(tmp_path_factory, data_dir: Path) -> Path:
    """Five short BVH files cut from the shared captures, and one broken file."""
    folder = tmp_path_factory.mktemp("captures")
    sub = folder / "more"
    sub.mkdir()
    cmu = ak.io.load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    lafan = ak.io.load_bvh(data_dir / "bvh" / "freemocap_lafan1skel_bvhtools_test.bvh")
    for i in range(3):
        part = ak.Motion(cmu.skeleton, cmu.params[i * 40 : i * 40 + 12], cmu.frame_time)
        ak.io.save_bvh(folder / f"cmu_{i}.bvh", part)
    for i in range(2):
        part = ak.Motion(lafan.skeleton, lafan.params[i * 40 : i * 40 + 12], lafan.frame_time)
        ak.io.save_bvh(sub / f"lafan_{i}.bvh", part)
    text = (folder / "cmu_0.bvh").read_text().splitlines()
    text[-1] = text[-1].rsplit(" ", 3)[0]  # a truncated last frame
    (folder / "broken.bvh").write_text("\n".join(text) + "\n")
    return folder


def _convert(captures: Path, out: Path, **kw):
    return ak.batch.run("convert", str(captures / "**" / "*.bvh"), out, progress=None, **kw)


def test_pool_convert_reports_the_bad_file_and_resumes(captures: Path, tmp_path: Path):
    out = tmp_path / "out"
    report = _convert(captures, out, workers=2)
    assert report.count("done") == 5 and report.count("failed") == 1
    ((bad, error),) = report.failed
    assert bad.endswith("broken.bvh")
    assert "broken.bvh:" in error and "expected" in error  # the located error of the loader
    names = sorted(p.name for p in out.iterdir())
    assert names == ["cmu_0.glb", "cmu_1.glb", "cmu_2.glb", "lafan_0.glb", "lafan_1.glb"]
    # the outputs are the files themselves: read back, the motion is there
    back = ak.io.load_gltf(out / "lafan_1.glb").motion()
    assert back.num_frames == 12
    # a second run skips what is complete, and redoes a removed output
    (out / "cmu_1.glb").unlink()
    again = _convert(captures, out, workers=2)
    assert again.count("skipped") == 4 and again.count("done") == 1
    summary = json.loads(again.to_json())
    assert summary["files"] == 6 and summary["failed"] == 1
    assert "failed: " in again.table()


def test_dask_local_cluster_gives_the_same_outputs(captures: Path, tmp_path: Path):
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        report = _convert(captures, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert report.workers == 2 and report.where.startswith("dask tcp://")
    assert report.count("done") == 5 and report.count("failed") == 1
    pool = _convert(captures, tmp_path / "pool", workers=1)
    for name in ("cmu_2.glb", "lafan_0.glb"):
        a = ak.io.load_gltf(tmp_path / "dask" / name).motion()
        b = ak.io.load_gltf(tmp_path / "pool" / name).motion()
        np.testing.assert_array_equal(a.params, b.params)
    assert pool.count("done") == 5


def test_progress_and_callables(captures: Path, tmp_path: Path):
    stream = io.StringIO()
    report = ak.batch.run(
        _copy_size, [captures / "cmu_0.bvh", captures / "cmu_1.bvh"], tmp_path, workers=1,
        suffix=".txt", progress=stream,
    )  # fmt: skip
    assert report.count("done") == 2
    assert "2/2 files, 0 failed, ETA 0:00" in stream.getvalue()
    assert (tmp_path / "cmu_0.txt").read_text() == str((captures / "cmu_0.bvh").stat().st_size)
    assert not list(tmp_path.glob(".*partial*"))  # temporaries renamed or removed


def _copy_size(src: str, out: str) -> None:
    Path(out).write_text(str(Path(src).stat().st_size))


def test_bad_requests(tmp_path: Path):
    with pytest.raises(InputError, match="unknown command 'dance'"):
        ak.batch.run("dance", "*.bvh", tmp_path)
    with pytest.raises(InputError, match="no files match"):
        ak.batch.run("info", str(tmp_path / "*.bvh"), tmp_path)
    with pytest.raises(InputError, match="workers"):
        ak.batch.run("info", str(tmp_path / "*.bvh"), tmp_path, workers=0)
    with pytest.raises(InputError, match="chunk: expected a whole number >= 1"):
        ak.batch.run("info", str(tmp_path / "*.bvh"), tmp_path, chunk=0)


def test_chunks_of_files_give_the_same_outputs(captures: Path, tmp_path: Path):
    one = _convert(captures, tmp_path / "one", workers=2, chunk=1)
    many = _convert(captures, tmp_path / "many", workers=2, chunk=4)
    assert [o.status for o in one.outcomes] == [o.status for o in many.outcomes]
    assert many.count("done") == 5 and many.count("failed") == 1  # a bad file in a chunk
    assert 0 < many.startup < many.seconds
    assert json.loads(many.to_json())["startup_seconds"] == many.startup
    # each converted file's processor time, measured in its worker, adds up in the report
    assert all(o.cpu_seconds > 0 for o in many.outcomes if o.status == "done")
    assert json.loads(many.to_json())["cpu_seconds"] == many.cpu_seconds > 0
    for name in ("cmu_1.glb", "lafan_1.glb"):
        a = ak.io.load_gltf(tmp_path / "one" / name).motion()
        b = ak.io.load_gltf(tmp_path / "many" / name).motion()
        np.testing.assert_array_equal(a.params, b.params)


def test_cli_batch_info_and_retarget(captures: Path, tmp_path: Path):
    def animkit(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-m", "animkit.cli", *args], capture_output=True, text=True,
            timeout=600, check=False,
        )  # fmt: skip

    done = animkit(
        "batch", "info", str(captures / "*.bvh"), "-o", str(tmp_path / "i"), "--json", "-",
        "--chunk", "2",
    )  # fmt: skip
    assert done.returncode == 1  # one file failed
    summary = json.loads(done.stdout)
    assert summary["done"] == 3 and summary["failed"] == 1
    assert "Traceback" not in done.stderr and "4/4 files, 1 failed" in done.stderr
    assert "joints: 38" in (tmp_path / "i" / "cmu_0.txt").read_text()
    ok = animkit(
        "batch", "retarget", str(captures / "more" / "*.bvh"), "--onto",
        str(captures / "cmu_0.bvh"), "-o", str(tmp_path / "r"), "--workers", "1",
    )  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    out = ak.io.load_bvh(tmp_path / "r" / "lafan_0.bvh")
    assert out.skeleton.num_joints == 38 and out.num_frames == 12
    missing = animkit("batch", "retarget", str(captures / "*.bvh"), "-o", str(tmp_path / "x"))
    assert missing.returncode == 2 and "expected --onto TARGET" in missing.stderr
