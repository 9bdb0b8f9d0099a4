"""A disk that fills up mid-run loses nothing already written.

Two real write failures, no mocks: a study on a 400 kB tmpfs (mounted in a user
namespace, ``unshare -rm``; skipped where the kernel refuses one), which fills up after
the first variants' fits and simulations; and a fit whose ``fit.json`` the file system
refuses. Each must exit 1 naming the file, leave every file it wrote whole (each
parses) and no temporary file behind, and keep its checkpoint readable and resumable.
"""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from anglesim.search.checkpoint import read_checkpoint

TRIALS = "synthetic:1,synthetic:2,synthetic:3,synthetic:4"


def _whole(path: Path) -> None:
    """``path`` parses as what its name says it is."""
    data = path.read_bytes()
    if path.suffix == ".json":
        json.loads(data)
    elif path.suffix == ".toml":
        tomllib.loads(data.decode("utf-8"))
    elif path.suffix == ".csv":
        rows = list(csv.reader(data.decode("utf-8").splitlines()))
        assert rows and all(len(r) == len(rows[0]) for r in rows), path
    elif path.suffix == ".md":
        assert data.decode("utf-8").rstrip().endswith("|"), path
    elif path.suffix == ".png":
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[-8:-4] == b"IEND", path
    elif path.suffix == ".gif":
        assert data[:6] in (b"GIF89a", b"GIF87a") and data[-1:] == b";", path
    elif path.suffix == ".ckpt":
        read_checkpoint(path)
    elif path.suffix == ".html":
        assert data.rstrip().endswith(b"</html>"), path
    else:
        raise AssertionError(f"unexpected file {path}")


def _check_nothing_half_written(folder: Path) -> list[Path]:
    files = sorted(p for p in folder.rglob("*") if p.is_file())
    assert not [p for p in files if p.name.startswith(".")], "a temporary file was left behind"
    for path in files:
        _whole(path)
    return files


def _namespaces_work() -> bool:
    if shutil.which("unshare") is None:
        return False
    probe = subprocess.run(["unshare", "-rm", "sh", "-c", "mount -t tmpfs -o size=64k tmpfs /mnt 2>/dev/null || "
                            "mount -t tmpfs -o size=64k tmpfs /tmp"], capture_output=True)
    return probe.returncode == 0


@pytest.mark.skipif(not _namespaces_work(), reason="no user namespace for a size-limited tmpfs (unshare -rm)")
def test_a_study_on_a_disk_that_fills_up_keeps_what_it_wrote(tmp_path):
    mount, saved = tmp_path / "disk", tmp_path / "saved"
    mount.mkdir()
    saved.mkdir()
    command = [sys.executable, "-m", "anglesim", "study", "--trials", TRIALS, "--budget", "tiny", "--restarts", "1",
               "--quiet", "--out", str(mount / "study")]
    # the mount lives as long as the namespace: copy what was written out before leaving it
    script = (f"mount -t tmpfs -o size=400k tmpfs {mount} || exit 97; "
              f"{' '.join(command)}; code=$?; cp -a {mount}/. {saved}/; exit $code")
    run = subprocess.run(["unshare", "-rm", "sh", "-c", script], capture_output=True, text=True, timeout=900)
    assert run.returncode == 1, run.stderr
    assert "Traceback" not in run.stderr
    assert "No space left on device" in run.stderr and str(mount / "study") in run.stderr, run.stderr
    files = _check_nothing_half_written(saved / "study")
    names = {p.relative_to(saved / "study").as_posix() for p in files}
    assert "fits/PM/determination/fit.json" in names and "simulations/PM/synthetic1/timeseries.csv" in names
    assert "report.html" not in names  # it did fill up before the end
    assert {"checkpoints/PM-determination.ckpt", "checkpoints/PM-evaluation.ckpt"} <= names


def test_a_fit_whose_result_cannot_be_written_keeps_its_checkpoint_and_resumes(tmp_path):
    """The result's file refused by the file system (a folder stands where ``fit.json`` goes,
    so its rename fails): exit 1 naming it, neither result file written, the checkpoint
    whole, and a resume ends where an uninterrupted run does. (A file size limit no longer
    separates the two: the checkpoint, which records its configuration, is the larger file;
    the study above meets a real full disk.)"""
    out = tmp_path / "fit"
    (out / "fit.json").mkdir(parents=True)
    command = [sys.executable, "-m", "anglesim", "fit", "synthetic:1", "--budget", "200", "--seed", "2", "--quiet"]
    run = subprocess.run([*command, "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 1, run.stderr
    assert "Traceback" not in run.stderr
    assert f"{out / 'fit.json'}: cannot be written (Is a directory" in run.stderr
    assert "--resume" in run.stderr
    (out / "fit.json").rmdir()
    files = _check_nothing_half_written(out)
    assert [p.name for p in files] == ["fit.ckpt"]  # fit.json and parameters.toml: both or neither
    resumed = subprocess.run([*command, "--out", str(out), "--resume"], capture_output=True, text=True, timeout=600)
    whole = subprocess.run([*command, "--out", str(tmp_path / "whole")], capture_output=True, text=True, timeout=600)
    assert resumed.returncode == whole.returncode
    a = json.loads((out / "fit.json").read_text())
    b = json.loads((tmp_path / "whole" / "fit.json").read_text())
    assert a["evaluations"] == b["evaluations"] == 200
    assert a["objective"] == b["objective"] and a["shared"] == b["shared"]


@pytest.mark.skipif(not _namespaces_work(), reason="no user namespace for a read-only mount (unshare -rm)")
def test_an_output_folder_that_cannot_be_written_is_refused_before_any_work(tmp_path):
    """A read-only file system (root ignores permission bits, so a mount it is): exit 2
    naming the folder and ``--out``, before the first simulation."""
    mount = tmp_path / "readonly"
    mount.mkdir()
    command = [sys.executable, "-m", "anglesim", "fit", "synthetic:1", "--budget", "100000", "--quiet",
               "--out", str(mount / "fit")]
    script = f"mount -t tmpfs -o ro,size=64k tmpfs {mount} || exit 97; exec {' '.join(command)}"
    run = subprocess.run(["unshare", "-rm", "sh", "-c", script], capture_output=True, text=True, timeout=120)
    assert run.returncode == 2, run.stderr
    assert f"{mount / 'fit'} (--out): cannot be made (Read-only file system)" in run.stderr
    assert "Traceback" not in run.stderr
