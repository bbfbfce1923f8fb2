"""rocktrack.dask on a LocalCluster of 2 worker processes: the bytes and `.done` records of
`rocktrack track --manifest`, CLI and Dask runs resuming each other, a worker killed while its
task runs retried with the result unchanged, and the docs/scale-out.md example as written."""

import os
import re
import signal
import shutil
from pathlib import Path

import pytest
from dask.distributed import Client, LocalCluster

import rocktrack
import rocktrack.dask

ROOT = Path(__file__).resolve().parents[3]


def tree(d):
    """Every file below `d` with its bytes, by relative path."""
    d = Path(d)
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def temporaries(d):
    return [p for p in Path(d).rglob(".rocktrack-tmp-*")]


@pytest.fixture(scope="module")
def archive(cli, tmp_path_factory):
    """Three synthetic sequences of two presets and lengths, a folder of stills, the manifest,
    and the CLI's shape-pipeline run over it."""
    tmp = tmp_path_factory.mktemp("archive")
    root = tmp / "archive"
    for k, preset, n in [(1, "seeker", 5), (2, "lab", 4), (3, "seeker", 3)]:
        cli("synth", "--preset", preset, "--frames", n, "--seed", k, "-o", root / f"sol{k}" / "drive")
    (root / "stills").mkdir()
    shutil.copy(root / "sol1" / "drive" / "img1" / "000002.png", root / "stills" / "a.png")
    manifest = tmp / "manifest.jsonl"
    cli("manifest", root, "-o", manifest)
    whole = tmp / "cli-out"
    cli("track", "--pipeline", "shape", "--manifest", manifest, root, "-o", whole)
    return root, manifest, whole


@pytest.fixture(scope="module")
def client():
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        with Client(cluster) as c:
            yield c


def test_dask_writes_the_cli_bytes_and_records_and_they_resume_each_other(archive, client, cli, tmp_path):
    root, manifest, whole = archive
    out = tmp_path / "dask-out"
    df = rocktrack.dask.track_archive(manifest, client, out, pipeline="shape", root=root, gt=root)
    assert tree(out) == tree(whole)
    assert not temporaries(out)
    assert list(df["id"]) == ["sol1/drive", "sol2/drive", "sol3/drive", "stills"]
    assert list(df["frames"]) == [5, 4, 3, 1]
    for _, row in df.iterrows():
        text = (out / f"{row['id']}.txt").read_text()
        assert row["detections"] == len(text.splitlines())
        assert row["tracks"] == len({line.split(",")[1] for line in text.splitlines()})
        assert row["seconds"] > 0 and not row["skipped"]
    # Metrics where there is ground truth, equal to scoring the file directly.
    assert df["hota"].isna().tolist() == [False, False, False, True]
    direct = rocktrack.evaluate(root / "sol2" / "drive" / "gt" / "gt.txt", out / "sol2" / "drive.txt", ap=False)
    assert df.loc[1, "n_moda"] == direct["paper"]["n_moda"]
    assert df.loc[1, "hota"] == direct["hota"]["hota"]

    # Dask redoes only what is missing.
    (out / "sol3" / "drive.txt").unlink()
    (out / "sol3" / "drive.done").unlink()
    again = rocktrack.dask.track_archive(manifest, client, out, pipeline="shape", root=root)
    assert list(again["skipped"]) == [True, True, False, True]
    assert tree(out) == tree(whole)
    # Another config is another run: nothing is skipped.
    other = rocktrack.dask.track_archive(manifest, client, tmp_path / "other", pipeline="shape", root=root, **{"shape.tail": 0.1})
    assert not other["skipped"].any()
    assert tree(tmp_path / "other") != tree(whole)


def test_cli_skips_every_sequence_dask_finished(archive, client, tmp_path):
    import subprocess

    from conftest import _cli_path

    root, manifest, whole = archive
    out = tmp_path / "dask-out"
    rocktrack.dask.track_archive(manifest, client, out, pipeline="shape", root=root)
    r = subprocess.run(
        [str(_cli_path()), "track", "--pipeline", "shape", "--manifest", str(manifest), str(root), "-o", str(out)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "0 sequences run, 4 already done" in r.stderr, r.stderr


def test_a_worker_killed_mid_task_is_retried_and_the_result_is_unchanged(archive, client, tmp_path):
    root, manifest, whole = archive
    marker = tmp_path / "killed"

    def before(seq_id):
        # The first attempt at sol2/drive kills its own worker process (SIGKILL).
        if seq_id == "sol2/drive" and not marker.exists():
            marker.write_text(str(os.getpid()))
            os.kill(os.getpid(), signal.SIGKILL)

    out = tmp_path / "dask-out"
    df = rocktrack.dask.track_archive(manifest, client, out, pipeline="shape", root=root, before=before)
    assert marker.exists(), "the worker was not killed"
    assert tree(out) == tree(whole)
    assert not temporaries(out)
    assert list(df["id"]) == ["sol1/drive", "sol2/drive", "sol3/drive", "stills"]


def test_bad_input_fails_before_any_task(archive, client, tmp_path):
    root, manifest, _ = archive
    with pytest.raises(FileNotFoundError, match="no-such.jsonl"):
        rocktrack.dask.track_archive(tmp_path / "no-such.jsonl", client, tmp_path / "o", root=root)
    with pytest.raises(rocktrack.ConfigError, match="shape.tail"):
        rocktrack.dask.track_archive(manifest, client, tmp_path / "o", pipeline="shape", root=root, **{"shape.tail": 0.9})
    assert not (tmp_path / "o").exists()
    twice = tmp_path / "twice.jsonl"
    first = manifest.read_text().splitlines()[0]
    twice.write_text(manifest.read_text() + first + "\n")
    with pytest.raises(ValueError, match="twice.jsonl:5.*listed twice"):
        rocktrack.dask.track_archive(twice, client, tmp_path / "o", root=root)
    # A changed file list fails that sequence's task with the CLI's message.
    moved = tmp_path / "moved"
    shutil.copytree(root, moved)
    (moved / "stills" / "a.png").rename(moved / "stills" / "b.png")
    with pytest.raises(ValueError, match="manifest.jsonl:4.*file list changed"):
        rocktrack.dask.track_archive(manifest, client, tmp_path / "o2", pipeline="shape", root=moved)


def test_the_scale_out_doc_example_runs_as_written(archive, cli, tmp_path):
    root, manifest, _ = archive
    doc = (ROOT / "docs" / "scale-out.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", doc, re.S)
    assert len(blocks) == 1, "one Python example"
    code = blocks[0]
    out = tmp_path / "out"
    for old, new in [("manifest.jsonl", manifest), ("/data/out", out), ("/data/archive", root)]:
        assert old in code
        code = code.replace(old, str(new))
    scope = {}
    exec(compile(code, "docs/scale-out.md", "exec"), scope)
    summary = scope["summary"]
    assert len(summary) == 4 and summary["hota"].notna().sum() == 3
    expected = tmp_path / "cli"
    cli("track", "--pipeline", "saliency", "--manifest", manifest, root, "-o", expected)
    assert tree(out) == tree(expected)
