"""Workers die with their parent: a SIGKILL (or the OOM killer) of a fit's main process
leaves no worker behind.

A real ``anglesim fit`` runs in its own session; once its workers are under way its main
process is killed outright (SIGKILL: no handler runs, nothing is passed on). Every worker
must exit within 5 s (the parent-death signal, or the watch on the parent's pid, then at
most the 4 s grace a search has to stop at its next proposal), the caller's stdout must
close (no worker holds it), and each search worker must leave its checkpoint, readable
and mid-run.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from anglesim.search.checkpoint import read_checkpoint

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux's /proc")

BUDGET = 200000  # far more than the test lets it spend


def _children(pid: int) -> set[int]:
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            parents[int(stat.parent.name)] = int(stat.read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
    found, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in parents.items() if p in frontier} - found
        found |= frontier
    return found


def _running(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _cpu_s(pid: int) -> float:
    """User and system CPU time of ``pid``, s (fields 14 and 15 of its stat, in clock ticks)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.mark.parametrize("kind, extra", [
    ("search workers", ["--restarts", "2"]),
    ("evaluation workers", ["--workers", "2"]),
])
def test_after_sigkill_of_the_main_process_every_worker_exits_within_5_s(tmp_path, kind, extra):
    out = tmp_path / "fit"
    proc = subprocess.Popen([sys.executable, "-m", "anglesim", "fit", "synthetic:1", "--budget", str(BUDGET),
                             "--quiet", "--seed", "1", *extra, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        workers: set[int] = set()
        # under way: two workers, each with 2 s of CPU spent (their simulators are built and
        # the searches or evaluations run), however loaded the machine is
        while time.monotonic() < deadline and proc.poll() is None:
            workers = _children(proc.pid)
            if len(workers) >= 2 and sum(_cpu_s(p) >= 2.0 for p in workers) >= 2:
                break
            time.sleep(0.1)
        assert proc.poll() is None and len(workers) >= 2, f"the {kind} never got under way"
        proc.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        proc.wait(timeout=10)
        while any(_running(p) for p in workers) and time.monotonic() - killed < 10:
            time.sleep(0.05)
        took = time.monotonic() - killed
        left = [p for p in workers if _running(p)]
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # whatever is left of this test's own session
        except ProcessLookupError:
            pass
    assert not left, f"{len(left)} {kind} outlived the main process by {took:.1f} s"
    assert took < 5.0, f"the {kind} took {took:.1f} s to exit"
    proc.stdout.read()  # returns: no worker holds the caller's stdout open
    proc.stdout.close()
    if kind == "search workers":
        for k in (0, 1):
            state = read_checkpoint(out / f"fit.ckpt.{k}")
            assert 0 < state["nfev"] < BUDGET and not state["done"], state["nfev"]
