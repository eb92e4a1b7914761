"""A trained policy is reused only while its reward reconstructor's checkpoint is the one it was trained against
(laeutils.planning.runs.train_run); uses the smoke pipeline's outputs (fixture `smoke`)."""
import shutil

import torch

from laeutils.planning import runs as R
from laeutils.reconstruction.training import load_checkpoint, save_checkpoint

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
