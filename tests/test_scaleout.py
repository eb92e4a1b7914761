"""Scale-out (issue 11): more seeds as queued DVC experiments, run by `dvc queue start -j 2` and collected with
`dvc exp show` / `dvc exp apply` (and the experiment's own commit, git show), on the DVC-built copy of the project
in the smoke profile (fixture
`smoke_dvc`). Slow: the smoke pipeline under DVC, then two experiments, both in the background from the start
of the session (tests/conftest.py)."""
import json

import pytest

from laeutils.core.params import resolve_profile
from laeutils.pipeline import queue
from tests.smoke import sh


def test_seed_names_and_overrides():
    assert queue.seed_name("madp-u1-s0", 3) == "madp-u1-s3" and queue.seed_name("run", 1) == "run-s1"
    assert queue.override("x-s1", {"planner": "madp", "seed": 1, "static_spacing": None}) == \
        "+planner_runs.x-s1={planner:madp,seed:1,static_spacing:null}"
    params = resolve_profile("smoke")
    cmds = queue.commands(params, ["madp-u1-s0"], [0, 1])  # seed 0 is already a run: not queued again
    assert len(cmds) == 1 and cmds[0][:6] == ["dvc", "exp", "run", "--queue", "-n", "madp-u1-s1"] and len(cmds[0]) == 8
    assert queue.commands(params, ["madp-u1-s0"], [1], stage="ablations")[0][-1] == "ablations"
    with pytest.raises(ValueError, match="'nope' is not in planner_runs"):
        queue.commands(params, ["nope"], [1])
    assert set(queue.ablation_runs(params)) >= {"madp-sp4-s0", "madp-u1-s0", "madp-nostatic-s0"}


def test_queued_seeds_run_two_at_a_time_and_are_collected(smoke_dvc, smoke_dvc_experiments):
    """The experiments were queued and started by the fixture's build thread right after `dvc repro`
    (tests/smoke.py: run_seed_experiments), so they run beside the rest of the suite."""
    repo, status = smoke_dvc.repo, smoke_dvc_experiments
    assert status.count("Success") == 2, status
    shown = json.loads(sh("dvc exp show --json", repo))
    exps = {x["name"]: x["revs"][0]["data"] for rev in shown for x in (rev.get("experiments") or [])}
    assert {"madp-u1-s1", "madp-sp4-s1"} <= set(exps), list(exps)
    rev = next(x["revs"][0]["rev"] for rev in shown for x in (rev.get("experiments") or []) if x["name"] == "madp-sp4-s1")
    abl = json.loads(sh(f"git show {rev}:results/metrics/ablations.json", repo))  # the experiment's commit holds it
    assert abl["spacing"]["4"]["stage1"]["seeds"] == 2  # the queued seed joined its configuration
    sh("dvc exp apply madp-u1-s1", repo)
    params = (repo / "params.yaml").read_text()
    assert "madp-u1-s1" in params and "madp-sp4-s1" not in params
    assert (repo / "data" / "planners" / "madp-u1-s1" / "policy.pt").is_file()  # reused by a later dvc repro
    ablations = json.loads((repo / "results" / "metrics" / "ablations.json").read_text())
    assert ablations["uavs"]["1"]["stage1"]["seeds"] == 2 and ablations["spacing"]["4"]["stage1"]["seeds"] == 1
