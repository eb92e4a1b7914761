"""A trained policy is reused only while its reward reconstructor's checkpoint is the one it was trained against
(laeutils.planning.runs.train_run); uses the smoke pipeline's outputs (fixture `smoke`)."""
import shutil

import numpy as np
import pytest
import torch

from laeutils.core.checkpoint import load_checkpoint, save_checkpoint
from laeutils.planning import runs as R
from laeutils.world import dataset as D

RUN = "madp-stage1-s0"


def test_a_policy_is_retrained_once_its_reward_checkpoint_changes(smoke, smoke_params, tmp_path):
    smoke.run_through("07_planner_training")
    src, data = smoke.workspace / "data", tmp_path / "data"
    for name in ("dataset", "recmae", "planning_rec", f"planners/{RUN}"):
        shutil.copytree(src / name, data / name)
    ident = R.reward_identity(smoke_params["planner_runs"][RUN], data)
    assert ident["reward"] == "stage1" and len(ident["checkpoint_sha256"]) == 64
    assert R.reward_identity({"reward": "tps"}, data) == {"reward": "tps", "checkpoint_sha256": None}
    again = R.train_run(smoke_params, RUN, data, progress=False)
    assert again["reused"] and again["train_s_this_run"] == 0.0
    state = load_checkpoint(data / "recmae" / "checkpoint.pt")  # "retrain" the stage-1 RecMAE: one weight moves
    key = next(k for k, v in state["model"].items() if v.is_floating_point())
    state["model"][key] = state["model"][key] + 1e-3
    save_checkpoint(data / "recmae" / "checkpoint.pt", {k: v for k, v in state.items() if k != "sha256"})
    assert R.reward_identity(smoke_params["planner_runs"][RUN], data) != ident
    fresh = R.train_run(smoke_params, RUN, data, progress=False)
    assert not fresh["reused"] and fresh["episodes"] == R.config_for(smoke_params, smoke_params["planner_runs"][RUN]).episodes
    assert torch.load(data / "planners" / RUN / "policy.pt", weights_only=True)["reward_identity"]["checkpoint_sha256"] \
        == R.reward_identity(smoke_params["planner_runs"][RUN], data)["checkpoint_sha256"]
    assert R.train_run(smoke_params, RUN, data, progress=False)["reused"]


def test_the_pool_trains_the_policies_the_stage_would_and_the_stage_reuses_them(smoke, smoke_params, tmp_path):
    """Two runs in two 1-thread worker processes give bit for bit the policies of a 1-thread in-process training;
    train_run (what notebook 07 calls) then reuses them, and the evaluation the pool cached is the one notebook 07
    computes."""
    from laeutils.pipeline import jobs, pool, runtime

    smoke.run_through("07_planner_training")
    names = [RUN, "cnn-stage1-s0"]
    src, pooled, alone = smoke.workspace / "data", tmp_path / "pooled" / "data", tmp_path / "alone" / "data"
    for data in (pooled, alone):
        for name in ("dataset", "recmae", "planning_rec"):
            shutil.copytree(src / name, data / name)
    rows = pool.run_all(smoke_params, jobs.planner_jobs(smoke_params, names), pooled, tmp_path / "results", jobs=2,
                        threads=1)
    assert sorted(r["job"][1] for r in rows) == sorted(names) and not any(r["reused"] for r in rows)
    assert all(r["computed"] == 2 for r in rows)  # its test evaluation under stage1 and tuned
    assert all(r["threads"] == 1 for r in rows)
    assert (tmp_path / "results" / "planners" / RUN / "diagnostics.csv").is_file()
    runtime.configure(1)
    for name in names:
        R.train_run(smoke_params, name, alone, progress=False)
        a, b = (torch.load(d / "planners" / name / "policy.pt", weights_only=True) for d in (pooled, alone))
        assert a["actor"].keys() == b["actor"].keys()
        assert all(torch.equal(a["actor"][k], b["actor"][k]) for k in a["actor"]), name
        assert R.train_run(smoke_params, name, pooled, progress=False)["reused"]
        maps = np.asarray(D.load_split(alone / "dataset", "test", smoke_params).maps)
        cache = R.evaluation_cache(pooled, name)
        got = R.evaluate_saved(smoke_params, name, maps, pooled, cache=cache, progress=False)
        assert cache.misses == 0 and cache.hits == 2
        want = R.evaluate_saved(smoke_params, name, maps, alone, cache=R.evaluation_cache(alone, name), progress=False)
        for kind in ("stage1", "tuned"):
            assert np.array_equal(got[kind]["per_slot_mse"], want[kind]["per_slot_mse"]), (name, kind)
    with pytest.raises(ValueError, match="not entries of planner_runs"):
        jobs.planner_jobs(smoke_params, ["nope"])
    with pytest.raises(ValueError, match="jobs=0 is not allowed"):
        pool.run_all(smoke_params, jobs.planner_jobs(smoke_params, names), pooled, tmp_path / "results", jobs=0)
