"""SIGTERM and Ctrl-C end every search of a multi-search fit, and it resumes exactly.

The fit runs as a real command in its own process group with two searches on a process
pool (``--restarts 2``, the study's default). A signal mid-run must stop both searches
between two proposals, write both checkpoints (by default in the output folder), exit
130 with no process left behind, and name the result partial; ``--resume`` must then end
exactly where an uninterrupted run ends: the same ``fit.json`` but for the wall time.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

BUDGET = 3000
COMMAND = ["fit", "synthetic:1", "--restarts", "2", "--budget", str(BUDGET), "--seed", "3", "--quiet"]


def _run(out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "anglesim", *COMMAND, "--out", str(out), *extra],
                          capture_output=True, text=True, timeout=600)


def _descendants(pid: int) -> set[int]:
    """The processes below ``pid`` (from /proc: each process's parent is field 4 of its stat)."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _without_wall_time(fit: dict) -> dict:
    return {k: v for k, v in fit.items() if k != "elapsed_s"}


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> tuple[int, dict]:
    out = tmp_path_factory.mktemp("whole")
    done = _run(out)
    assert done.returncode in (0, 1), done.stderr
    return done.returncode, json.loads((out / "fit.json").read_text())


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux's /proc to follow the processes")
@pytest.mark.parametrize("how", ["SIGTERM to the main process", "SIGINT to the process group"])
def test_a_signal_stops_every_search_which_then_resumes_exactly(how, tmp_path, uninterrupted):
    out = tmp_path / "fit"
    proc = subprocess.Popen([sys.executable, "-m", "anglesim", *COMMAND, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(_descendants(proc.pid)) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        workers = _descendants(proc.pid)
        assert len(workers) >= 2, "the two search workers never started"
        time.sleep(2.0)  # both searches under way (the assertions below check they were stopped mid-run)
        if how.startswith("SIGTERM"):
            proc.send_signal(signal.SIGTERM)
        else:
            os.killpg(proc.pid, signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "--resume" in stderr
    deadline = time.monotonic() + 10
    while any(_running(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [p for p in workers if _running(p)], "a worker outlived the fit"

    partial = json.loads((out / "fit.json").read_text())
    assert partial["status"] == "interrupted" and not partial["success"]
    counts = [r["evaluations"] for r in partial["restarts"]]
    assert all(0 < n < BUDGET for n in counts), counts  # both stopped mid-run, not before or after
    assert (out / "parameters.toml").read_text().startswith("# PARTIAL: interrupted")
    assert (out / "fit.ckpt.0").exists() and (out / "fit.ckpt.1").exists()

    resumed = _run(out, "--resume")
    code, whole = uninterrupted
    assert resumed.returncode == code, resumed.stderr
    assert _without_wall_time(json.loads((out / "fit.json").read_text())) == _without_wall_time(whole)
