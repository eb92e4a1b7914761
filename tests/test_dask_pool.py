"""The pool on a Dask cluster (`python -m laeutils.pipeline.pool PHASE --scheduler ADDRESS`): a LocalCluster of two
one-thread worker processes computes notebook 06's smoke yardsticks with the same results as the local pool
(verify's tolerances), survives a worker killed mid-job, and names an unfit worker before any job runs."""
import os
import shutil
import signal
import threading
import time

import pytest
from distributed import Client, LocalCluster

from laeutils.core.io import load_json
from laeutils.core.params import ParamError
from laeutils.pipeline import pool, verify
from laeutils.planning import protocol

INPUTS = ("dataset", "recmae", "planning_rec")  # what notebook 06's jobs read (notebooks 02, 03 and 05's outputs)


def _inputs(smoke, dst):
    for name in INPUTS:
        shutil.copytree(smoke.workspace / "data" / name, dst / "data" / name)
    return dst / "data"


def _results(data):
    """{cache file name: its result} of the planning cache the jobs write."""
    return {f.name: load_json(f)["result"] for f in sorted((data / "planning").glob("*.json"))}


@pytest.fixture(scope="module")
def todo(smoke_params):
    """Two of notebook 06's jobs from the first start: under the stage-1 reward the heuristics, the oracle, the
    present-field oracle and the open loop (about 10 s); under TPS the heuristics (under a second)."""
    first = next(iter(protocol.planning_starts(smoke_params)))
    return [("planning", first, "stage1"), ("planning", first, "tps")]


@pytest.fixture(scope="module")
def local(smoke, smoke_params, todo, tmp_path_factory):
    """The local pool's results of `todo` (one worker process)."""
    smoke.run_through("05_planning_reconstructor")
    data = _inputs(smoke, tmp_path_factory.mktemp("local_pool"))
    pool.run_all(smoke_params, todo, data, data.parent / "results", jobs=1)
    return _results(data)


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=50) as c:
        yield c


def _same(a: dict, b: dict) -> list[dict]:
    """verify's rows that do not match between two {file: result} sets."""
    return [r for r in verify.compare(a, b) if not r["ok"]]


def test_a_dask_cluster_computes_what_the_local_pool_does(smoke, smoke_params, todo, local, cluster, tmp_path):
    data = _inputs(smoke, tmp_path)
    rows = pool.run_all(smoke_params, todo, data, tmp_path / "results", scheduler=cluster.scheduler_address)
    assert rows.workers == 2
    assert sorted(tuple(r["job"]) for r in rows) == sorted(todo)
    assert all(r["computed"] >= 1 and r["threads"] == 1 for r in rows)
    got = _results(data)
    assert set(got) == set(local) and len(local) >= 5
    assert _same(local, got) == []


def _kill_a_worker_mid_job(address: str, killed: list) -> None:
    """Wait until a worker is running a job, then SIGKILL its process (its nanny starts a new one)."""
    with Client(address, timeout="30s") as c:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            busy = [w for w, keys in c.processing().items() if keys]
            if busy:
                pid = c.run(os.getpid, workers=busy[:1])[busy[0]]
                time.sleep(0.5)  # into the job, past its start
                os.kill(pid, signal.SIGKILL)
                killed.append(busy[0])
                return
            time.sleep(0.05)


def test_a_worker_killed_mid_job_is_survived(smoke, smoke_params, todo, local, cluster, tmp_path):
    """The scheduler reruns the killed worker's job elsewhere: every job finishes, no temporary file is left
    half-written, and the results are the local pool's."""
    data = _inputs(smoke, tmp_path)
    killed = []
    killer = threading.Thread(target=_kill_a_worker_mid_job, args=(cluster.scheduler_address, killed))
    killer.start()
    rows = pool.run_all(smoke_params, todo, data, tmp_path / "results", scheduler=cluster.scheduler_address)
    killer.join()
    assert killed, "no worker was killed: the jobs finished before one was seen running"
    assert sorted(tuple(r["job"]) for r in rows) == sorted(todo)
    assert list(data.rglob("*.tmp")) == []
    assert _same(local, _results(data)) == []


def test_unfit_workers_are_named_before_any_job(smoke_params, todo, tmp_path):
    """A worker of two threads would run two jobs at once in one process (they seed its global generators)."""
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0",
                      silence_logs=50) as c:
        with pytest.raises(RuntimeError, match="runs 2 threads: start workers with --nthreads 1"):
            pool.run_all(smoke_params, todo, tmp_path / "data", tmp_path / "results", scheduler=c.scheduler_address)
    assert not (tmp_path / "data" / "planning").exists()


@pytest.mark.parametrize("scheduler", ["localhost:8786", 8786, ""])
def test_a_scheduler_that_is_no_address_is_refused(smoke_params, todo, tmp_path, scheduler):
    with pytest.raises(ParamError, match="scheduler=.* is not allowed: expected a Dask scheduler address"):
        pool.run_all(smoke_params, todo, tmp_path, tmp_path, scheduler=scheduler)
