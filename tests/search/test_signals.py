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

from anglesim.status import Status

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
    assert done.returncode == 0, done.stderr  # 2 x 3000 evaluations, seed 3: a success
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
    assert partial["status"] == 3 and partial["status_name"] == "interrupted" and not partial["success"]
    counts = [r["evaluations"] for r in partial["restarts"]]
    assert all(0 < n < BUDGET for n in counts), counts  # both stopped mid-run, not before or after
    assert (out / "parameters.toml").read_text().startswith("# PARTIAL: interrupted")
    assert (out / "fit.ckpt.0").exists() and (out / "fit.ckpt.1").exists()

    resumed = _run(out, "--resume")
    code, whole = uninterrupted
    assert resumed.returncode == code, resumed.stderr
    assert _without_wall_time(json.loads((out / "fit.json").read_text())) == _without_wall_time(whole)


def _children_cpu_s() -> float:
    """CPU time (user and system, s) of this process's living child processes."""
    import psutil

    total = 0.0
    for child in psutil.Process().children(recursive=True):
        try:
            t = child.cpu_times()
        except psutil.Error:  # gone meanwhile
            continue
        total += t.user + t.system
    return total


def test_sigterm_stops_every_search_on_a_dask_cluster_which_then_resume_exactly(bowler, synthetic_recording, fixed,
                                                                                   tmp_path):
    """The same on a real Dask cluster (scheduler and two worker processes on loopback),
    in this process: SIGTERM, sent once the fit's handler is in place and the searches
    are under way, stops both searches through a cluster event; resumed, they end where
    uninterrupted ones do (to 1e-9, as in test_parallel: other processes may round a
    reduction differently in the last bit)."""
    import threading

    distributed = pytest.importorskip("distributed", reason="Dask distributed is not installed")
    from anglesim.search.annealing import AnnealingSettings
    from anglesim.search.fit import Checkpointing, Parallelism, ProblemSettings, SearchSettings, determine

    recorded, _ = synthetic_recording
    budget = 3000
    search = SearchSettings(budget=budget, seed=5, annealing=AnnealingSettings(
        initial_temperature=0.3, temperature_reduction=0.7, sweeps_per_adjustment=10, adjustments_per_temperature=3))
    checkpoint = tmp_path / "fit.ckpt"

    def terminate_once_under_way() -> None:
        deadline = time.monotonic() + 120
        while signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, None) and time.monotonic() < deadline:
            time.sleep(0.05)
        if signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, None):  # never kill pytest itself
            # under way: the workers have spent 3 s of CPU since, however loaded the machine
            # is (a fixed 3 s wait found both searches not yet started beside a running study)
            start = _children_cpu_s()
            while (_children_cpu_s() - start < 3.0 and time.monotonic() < deadline
                   and signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, None)):
                time.sleep(0.05)
            if signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, None):  # the fit may have ended
                os.kill(os.getpid(), signal.SIGTERM)

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, silence_logs=40) as cluster:
        sender = threading.Thread(target=terminate_once_under_way, daemon=True)
        sender.start()
        kwargs = dict(search=search, problem=ProblemSettings(fixed=fixed),
                      parallel=Parallelism(restarts=2, scheduler=cluster.scheduler_address))
        part = determine(bowler, "TM", [recorded], checkpoint=Checkpointing(checkpoint), **kwargs)
        sender.join()
        assert part.status == Status.INTERRUPTED and not part.success
        counts = [r.nfev for r in part.restarts]
        assert all(0 < n < budget for n in counts), counts
        resumed = determine(bowler, "TM", [recorded], checkpoint=Checkpointing(checkpoint, resume=True), **kwargs)
        whole = determine(bowler, "TM", [recorded], **kwargs)
    assert resumed.nfev == whole.nfev == 2 * budget
    assert [n for n, _ in resumed.search.history] == [n for n, _ in whole.search.history]
    assert resumed.objective == pytest.approx(whole.objective, rel=1e-9)
    assert resumed.shared == pytest.approx(whole.shared, rel=1e-9)
