"""Scale-out (issue 11): more seeds as queued DVC experiments, run by `dvc queue start -j 2` and collected with
`dvc exp show` / `dvc exp apply`, on a copy of the project in the smoke profile. Slow (the smoke pipeline under
DVC, then two experiments): a few minutes on 2 cores."""
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from laeutils import queue
from laeutils.params import resolve_profile
from tests.smoke import ROOT

BIN = Path(sys.executable).parent


def test_seed_names_and_overrides():
    assert queue.seed_name("madp-u1-s0", 3) == "madp-u1-s3" and queue.seed_name("run", 1) == "run-s1"
    assert queue.override("x-s1", {"planner": "madp", "seed": 1, "static_spacing": None}) == \
        "+planner_runs.x-s1={planner:madp,seed:1,static_spacing:null}"
    params = resolve_profile("smoke")
    cmds = queue.commands(params, ["madp-u1-s0"], [0, 1])  # seed 0 is already a run: not queued again
    assert len(cmds) == 1 and cmds[0][:6] == ["dvc", "exp", "run", "--queue", "-n", "madp-u1-s1"]
    with pytest.raises(ValueError, match="'nope' is not in planner_runs"):
        queue.commands(params, ["nope"], [1])
    assert set(queue.ablation_runs(params)) >= {"madp-sp4-s0", "madp-u1-s0", "madp-nostatic-s0"}


def _sh(cmd, cwd, timeout=1800):
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}", "DVC_NO_ANALYTICS": "1",
           "DVC_NO_UPDATER": "1", "OMP_NUM_THREADS": "2", "MKL_NUM_THREADS": "2"}
    res = subprocess.run(cmd, cwd=cwd, env=env, shell=isinstance(cmd, str), capture_output=True, text=True,
                         timeout=timeout)
    assert res.returncode == 0, f"{cmd} failed:\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
    return res.stdout


def _project_copy(dest: Path) -> Path:
    """The working tree's files (tracked and untracked, not ignored) in a fresh git repository."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT, capture_output=True,
                           text=True, check=True).stdout.split("\0")
    for f in filter(None, files):
        if (ROOT / f).is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, dest / f)
    return dest


def test_queued_seeds_run_two_at_a_time_and_are_collected(tmp_path):
    repo = _project_copy(tmp_path / "repo")
    _sh("git init -q && git config user.name test && git config user.email test@example.invalid && "
        f"{sys.executable} -m laeutils.params use smoke --out params.yaml && git add -A && git commit -qm copy", repo)
    _sh("dvc repro --quiet", repo, timeout=2400)
    _sh("git add -A && git commit -qm 'smoke pipeline'", repo)
    _sh(f"{sys.executable} -m laeutils.queue --seeds 1 --runs madp-u1-s0 madp-sp4-s0", repo)
    _sh("dvc queue start -j 2", repo)
    deadline = time.time() + 1800
    while time.time() < deadline:
        status = _sh("dvc queue status", repo)
        if "Queued" not in status and "Running" not in status:
            break
        time.sleep(5)
    assert status.count("Success") == 2, status
    shown = json.loads(_sh("dvc exp show --json", repo))
    exps = {x["name"]: x["revs"][0]["data"] for rev in shown for x in (rev.get("experiments") or [])}
    assert {"madp-u1-s1", "madp-sp4-s1"} <= set(exps), list(exps)
    abl = exps["madp-sp4-s1"]["metrics"]["results/metrics/ablations.json"]["data"]
    assert abl["spacing"]["4"]["stage1"]["seeds"] == 2  # the queued seed joined its configuration
    _sh("dvc exp apply madp-u1-s1", repo)
    params = (repo / "params.yaml").read_text()
    assert "madp-u1-s1" in params and "madp-sp4-s1" not in params
    assert (repo / "data" / "planners" / "madp-u1-s1" / "policy.pt").is_file()  # reused by a later dvc repro
    ablations = json.loads((repo / "results" / "metrics" / "ablations.json").read_text())
    assert ablations["uavs"]["1"]["stage1"]["seeds"] == 2 and ablations["spacing"]["4"]["stage1"]["seeds"] == 1
