"""The pool (`laeutils.pipeline.pool`, jobs of `laeutils.pipeline.jobs`) computes what the stages would, so that they only
read it: checked on the smoke pipeline's outputs (fixture `smoke`) and on the DVC smoke build (`smoke_dvc`),
which runs `python -m laeutils.pipeline.pool repro` as `make repro` does."""
import json
import re
import shutil

import numpy as np
import pytest

from laeutils.core.params import ParamError
from laeutils.pipeline import jobs, pool
from laeutils.planning import ablations, evaluation, protocol
from laeutils.planning.cache import cache_for
from laeutils.planning.evaluation import with_planning
from laeutils.world import dataset as D


def test_the_jobs_leave_notebooks_06_and_10_nothing_to_compute(smoke, smoke_params, tmp_path):
    """Notebook 06's calls and notebook 10's yardsticks, after the jobs ran in a worker, reuse every result."""
    smoke.run_through("05_planning_reconstructor")
    data = tmp_path / "data"
    for name in ("dataset", "recmae", "planning_rec"):
        shutil.copytree(smoke.workspace / "data" / name, data / name)
    todo = jobs.planning_jobs(smoke_params) + jobs.ablation_jobs(smoke_params)
    rows = pool.run_all(smoke_params, todo, data, tmp_path / "results", jobs=1)
    assert sorted(map(tuple, (r["job"] for r in rows)), key=str) == sorted((j.key() for j in todo), key=str)
    assert all(r["computed"] >= 1 for r in rows)

    test = D.load_split(data / "dataset", "test", smoke_params)
    train = D.load_split(data / "dataset", "train", smoke_params)
    cache = cache_for(data, "planning")
    kinds, yard = protocol.planning_rewards(smoke_params), protocol.yardstick_rewards(smoke_params)
    assert kinds == ["stage1", "tuned", "tps"] and yard == ["stage1", "tuned"]
    evaluation.evaluate_heuristics(smoke_params, np.asarray(test.maps), data, protocol.planning_starts(smoke_params),
                                   kinds, oracle_kinds=yard, progress=False, train_maps=np.asarray(train.maps),
                                   cache=cache)
    evaluation.placement_floors(smoke_params, np.asarray(test.maps), data, yard, progress=False, cache=cache)
    n_starts = len(protocol.planning_starts(smoke_params))
    # 4 heuristics per start and reward, the oracle per start and yardstick reward, the present-field oracle and the
    # open loop (main start) and the floor per yardstick reward
    assert cache.misses == 0 and cache.hits == n_starts * (4 * len(kinds) + len(yard)) + 3 * len(yard)

    maps = ablations.test_subset(np.asarray(test.maps), smoke_params["ablations"]["test_episodes"])
    cache = cache_for(data, "ablations", also=("planning_settings",))
    configs = {(s, m) for found in ablations.ablation_configs(smoke_params).values() for s, m, _ in found}
    for s, m in configs:
        for kind in yard:
            for slug in smoke_params["ablations"]["yardsticks"]:
                ablations.evaluate(with_planning(smoke_params, static_spacing=s, n_uavs=m), maps, data, kind, slug,
                                   cache, progress=False)
    assert cache.misses == 0 and cache.hits == len(configs) * len(yard) * len(smoke_params["ablations"]["yardsticks"])


def test_the_study_jobs_leave_notebooks_09_and_11_nothing_to_compute(smoke, smoke_params, tmp_path):
    """`make studies`' pool phases: notebook 09's loop then reads every result from the cache, and notebook 11's
    trainings find each run finished (its checkpoint untouched)."""
    from laeutils.pipeline.jobs import SETTINGS_REWARDS
    from laeutils.reconstruction import scaling as S

    smoke.run_through("05_planning_reconstructor")
    data = tmp_path / "data"
    for name in ("dataset", "recmae", "planning_rec"):
        shutil.copytree(smoke.workspace / "data" / name, data / name)
    todo = pool.phase_jobs(smoke_params, "settings") + pool.phase_jobs(smoke_params, "scaling")
    sc = smoke_params["recmae_scaling"]
    n_settings = len(ablations.settings(smoke_params))
    floors = len({(s["overrides"].get("init_positions"), s["overrides"].get("uav_footprint"))
                  for s in ablations.settings(smoke_params).values()})  # each axis varied alone: distinct or main
    assert len(todo) == n_settings * len(SETTINGS_REWARDS) * 3 + floors * len(SETTINGS_REWARDS) \
        + len(sc["embed_dims"]) * len(sc["epochs"]) + 1  # the long run
    rows = pool.run_all(smoke_params, todo, data, tmp_path / "results", jobs=2)
    assert sorted(map(tuple, (r["job"] for r in rows)), key=str) == sorted((j.key() for j in todo), key=str)

    test = D.load_split(data / "dataset", "test", smoke_params)
    maps = ablations.test_subset(np.asarray(test.maps), smoke_params["planning_settings"]["test_episodes"])
    cache = cache_for(data, "planning_settings")
    res = ablations.evaluate_settings(smoke_params, maps, data, list(SETTINGS_REWARDS), cache, progress=False)
    # the floor is shared by the settings of one footprint, so the jobs computed fewer results than they read
    assert cache.misses == 0 and cache.hits == n_settings * len(SETTINGS_REWARDS) * 4
    assert set(res) == set(ablations.settings(smoke_params))

    train = np.asarray(D.load_split(data / "dataset", "train", smoke_params).slots)
    for d in sc["embed_dims"]:
        for e in sc["epochs"]:
            ckpt = S.checkpoint_path(data / "recmae_scaling", d, e)
            before = ckpt.stat().st_mtime_ns
            _, _, history = S.train_run(smoke_params, train, data / "recmae_scaling", d, e, progress=False)
            assert len(history) == e and ckpt.stat().st_mtime_ns == before, (d, e)
    d, e = smoke_params["recmae"]["embed_dim"], sc["long_run_epochs"]  # the long run and its snapshots, as notebook 11 calls it
    paths = S.train_long_run(smoke_params, train, data / "recmae_scaling", d, e, sc["long_run_snapshots"], progress=False)
    assert [p.name for p in paths] == [f"d{d}_e{e}_at{a}.pt" for a in sc["long_run_snapshots"]] + [f"d{d}_e{e}.pt"]
    before = [p.stat().st_mtime_ns for p in paths]
    S.train_long_run(smoke_params, train, data / "recmae_scaling", d, e, sc["long_run_snapshots"], progress=False)
    assert [p.stat().st_mtime_ns for p in paths] == before, "the long run was trained again"


def test_a_failed_job_is_named_once_the_others_have_finished(smoke_params, tmp_path):
    with pytest.raises(RuntimeError, match=r"1 of 1 jobs failed, the first \('reconstructor', 'ae'\)"):
        pool.run_all(smoke_params, [("reconstructor", "ae")], tmp_path / "data", tmp_path / "results", jobs=1)  # no dataset
    with pytest.raises(ValueError, match=r"job=\('nope', 1\): expected a Job or a key whose first item is one of"):
        pool.run_all(smoke_params, [("nope", 1)], tmp_path / "data", tmp_path / "results", jobs=1)
    with pytest.raises(ParamError, match="phase='studies' is not allowed"):
        pool.phase_jobs(smoke_params, "studies")
    with pytest.raises(ParamError, match="threads=0 is not allowed"):
        pool.run_all(smoke_params, [], tmp_path / "data", tmp_path / "results", threads=0)


def test_the_longest_jobs_start_first(smoke_params):
    from laeutils.core.params import resolve_profile

    cpu = resolve_profile("cpu")
    todo = pool.phase_jobs(cpu, "planning")
    order = sorted(todo, key=lambda j: -jobs.cost(cpu, j))
    # the longest: the main start's yardsticks (both oracles), the floor or the 2000-episode training runs
    assert order[0].kind in ("planning", "floor", "planner") and order[-1].kind == "ablation"
    assert jobs.cost(cpu, ("planning", "quadrants", "stage1")) > jobs.cost(cpu, ("planning", "centre", "stage1"))
    assert jobs.cost(cpu, ("planner", "madp-stage1-s0")) > jobs.cost(cpu, ("planner", "madp-u1-s0"))  # 2000 vs 1000
    assert [j.key() for j in pool.phase_jobs(cpu, "reconstructors")] == [("reconstructor", s) for s in jobs.RECONSTRUCTORS]


def _printed(notebook) -> str:
    cells = json.loads(notebook.read_text())["cells"]
    return "".join(o.get("text", "") if isinstance(o.get("text"), str) else "".join(o.get("text", []))
                   for c in cells for o in c.get("outputs", []))


def test_make_repro_s_stages_read_what_the_pool_computed(smoke_dvc):
    """In the DVC smoke build, notebooks 06 and 07 compute nothing themselves, and notebook 10 only its policies."""
    nbs = smoke_dvc.results / "notebooks"
    assert re.search(r"cache: \d+ reused.*; 0 computed in", _printed(nbs / "06_planning.ipynb"))
    for nb in sorted((nbs / "07_planner_training").glob("*.ipynb")):
        assert re.search(r"cache: 2 reused.*; 0 computed in", _printed(nb)), nb.name
    timing = json.loads((smoke_dvc.results / "timings" / "pool" / "planning.json").read_text())
    assert timing["workers"] == 1 and all(j["threads"] == 1 for j in timing["jobs"])
    assert {j["job"][0] for j in timing["jobs"]} == {"planner", "planning", "floor", "ablation"}


def test_the_makespan_is_worked_out_longest_first():
    # 3 -> A, 3 -> B, 2 -> A (5), 2 -> B (5), 2 -> A (7): longest-first gives 7 (the optimum, 3+3 | 2+2+2, is 6)
    assert pool.makespan([2, 3, 2, 3, 2], 2) == 7
    assert pool.makespan([5.0], 2) == 5.0 and pool.makespan([], 2) == 0.0 and pool.makespan([1, 1, 1], 1) == 3


def test_the_summary_counts_the_pool_s_jobs_on_its_workers(tmp_path):
    """A stage's from-scratch time holds its pooled work one job at a time; the main pipeline's replaces that sum
    by the pool phase's makespan, and its this-run time adds the phase's wall time (values in s, by hand)."""
    from laeutils.core.io import save_json
    from laeutils.reporting import summary

    for stem, wall, scratch in (("03_recmae_training", 60.0, 3060.0), ("04_baselines", 120.0, 2520.0)):
        save_json(tmp_path / "timings" / f"{stem}.json", {"profile": "cpu", "threads": 1, "wall_s": wall,
                                                          "from_scratch_s": scratch})
    save_json(tmp_path / "timings" / "pool" / "reconstructors.json",
              {"phase": "reconstructors", "workers": 2, "wall_s": 30.0, "jobs_from_scratch_s": 5400.0,
               "from_scratch_makespan_s": 3000.0})
    text = summary.stage_times(tmp_path)
    assert "| pool: `reconstructors` (2 workers) | 30 s | 50.0 min |" in text
    # this run 60 + 120 + 30 = 210 s; from scratch 3060 + 2520 − 5400 + 3000 = 3180 s
    assert "| main pipeline (`make repro`) | 3.5 min | 53.0 min |" in text

    # the studies the same way, from results/studies/timings/ and its pool/ (values in s, by hand)
    save_json(tmp_path / "studies" / "timings" / "11_recmae_scaling.json",
              {"profile": "cpu", "threads": 1, "wall_s": 300.0, "from_scratch_s": 4300.0})
    save_json(tmp_path / "studies" / "timings" / "pool" / "scaling.json",
              {"phase": "scaling", "workers": 2, "wall_s": 2100.0, "jobs_from_scratch_s": 4000.0,
               "from_scratch_makespan_s": 2100.0})
    text = summary.stage_times(tmp_path)
    assert "| pool: `scaling` (2 workers) | 35.0 min | 35.0 min |" in text
    # this run 300 + 2100 = 2400 s; from scratch 4300 − 4000 + 2100 = 2400 s
    assert "| the studies (`make studies`) | 40.0 min | 40.0 min |" in text
    assert "| main pipeline (`make repro`) | 3.5 min | 53.0 min |" in text  # the studies' pool is not the main's


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_worker_stops_when_the_pool_s_process_dies(tmp_path):
    """An interrupted `make repro` leaves no worker computing on: the worker's initializer asks for SIGTERM on its
    parent's death (a parent killed with SIGKILL, its sleeping child gone within seconds)."""
    import subprocess
    import sys
    import time

    script = tmp_path / "parent.py"
    script.write_text(
        "import multiprocessing as mp, os, time\n"
        "from laeutils.pipeline.pool import _die_with_parent\n"
        "def child(path):\n"
        "    _die_with_parent()\n"
        "    open(path, 'w').write(str(os.getpid()))\n"
        "    time.sleep(120)\n"
        "if __name__ == '__main__':\n"
        f"    mp.get_context('spawn').Process(target=child, args=({str(tmp_path / 'pid')!r},)).start()\n"
        "    time.sleep(120)\n")
    parent = subprocess.Popen([sys.executable, str(script)])
    for _ in range(200):
        if (tmp_path / "pid").is_file() and (tmp_path / "pid").read_text():
            break
        time.sleep(0.1)
    pid = int((tmp_path / "pid").read_text())
    parent.kill()
    parent.wait()
    stat = __import__("pathlib").Path(f"/proc/{pid}/stat")
    for _ in range(100):
        if not stat.exists() or stat.read_text().split(") ")[-1][0] in "ZX":  # gone, or dead and not yet reaped
            return
        time.sleep(0.1)
    raise AssertionError(f"the worker {pid} outlived its parent by 10 s")


def test_a_worker_prints_no_progress_bars(monkeypatch, capfd):
    """The pool's workers run their jobs without bars: after the initializer's _quiet_bars, even a bar that its
    caller did not disable (the reconstruction API's, for a batch of >= 50 slots) writes nothing."""
    from laeutils.core.progress import bar

    monkeypatch.setenv("LAE_PROGRESS", "text")  # monkeypatch restores the variable after the test
    pool._quiet_bars()
    assert list(bar(range(60), desc="slots")) == list(range(60))
    assert capfd.readouterr().err == ""  # fd-level: a text bar writes to the real stderr
