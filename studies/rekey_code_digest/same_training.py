"""Does the code of today train a planner exactly as the code at another commit did? (the check of a re-keying
that moved training code, studies/rekey_code_digest/README.md)

    .venv/bin/python -m studies.rekey_code_digest.same_training --old-ref REF [--runs madp-stage1-s0 cnn-stage1-s0]

For each run, trains a short version of it (the run's config with `--episodes` episodes and the warm-up
thresholds lowered so that the critics and the actor update) on the first training episodes under its reward,
once with laeutils as committed at REF and once with the working tree's, each in its own process on one thread,
and compares the logs (every logged value but the speeds) and the sha256 of every network tensor and of the
replay buffer, exactly. Needs data/dataset and the reward's checkpoint. Writes
results/benchmarks/same_training_<REF>.json (the CPU included).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from laeutils.core.device import cpu_record
from laeutils.core.io import save_json
from laeutils.core.paths import project_root
from studies.rekey_code_digest.rekey import checkout

SPEEDS = ("charts/slot_steps_per_s", "charts/updates_per_s")

WORKER = r'''
import dataclasses, json, sys
from pathlib import Path
sys.path.insert(0, sys.argv[1])
import numpy as np, torch, yaml
import laeutils
assert Path(laeutils.__file__).resolve().is_relative_to(Path(sys.argv[1]).resolve()), laeutils.__file__
from laeutils.pipeline import runtime
from laeutils.planning.rewards import make_env
from laeutils.planning.runs import config_for, run_params
try:
    from laeutils.core.checkpoint import state_digest  # the checkpoints' own digest, in both trees
except ImportError:  # a tree before laeutils/core/checkpoint.py
    from laeutils.reconstruction.training import state_digest
from laeutils.world import dataset as D
try:
    from laeutils.planning.trainer import Trainer
except ImportError:  # before the split of maddpg.py
    from laeutils.planning.maddpg import Trainer
runtime.configure(1, seed=0)
params = yaml.safe_load(Path("params.yaml").read_text())
run, episodes = params["planner_runs"][sys.argv[2]], int(sys.argv[3])
cfg = dataclasses.replace(config_for(params, run), episodes=episodes, learning_starts=32, actor_starts=64)
maps = np.asarray(D.load_split(Path("data/dataset"), "train", params).maps)[:32]
env = make_env(run_params(params, run), maps, run["reward"], Path("data"))
t = Trainer(env, np.arange(len(maps)), cfg).train(progress=False)
sd = t.state_dict()
print(json.dumps({"log": t.log, "nets": {k: state_digest(v) for k, v in sd["nets"].items()},
                  "buffer": state_digest(sd["buffer"]), "updates": sd["updates"]}))
'''


def train_in(tree: Path, run: str, episodes: int, root: Path) -> dict:
    """The short run trained by the laeutils of `tree`, in a fresh process (cwd: the project root, for its data)."""
    out = subprocess.run([sys.executable, "-c", WORKER, str(tree), run, str(episodes)], cwd=root, check=True,
                         capture_output=True, text=True, env={"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                                                              "PATH": "/usr/bin:/bin"})
    got = json.loads(out.stdout.strip().splitlines()[-1])
    got["log"] = [{k: v for k, v in row.items() if k not in SPEEDS} for row in got["log"]]
    return got


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--old-ref", required=True)
    ap.add_argument("--runs", nargs="+", default=["madp-stage1-s0", "cnn_attention-stage1-s0", "cnn-stage1-s0"])
    ap.add_argument("--episodes", type=int, default=32, help="training episodes of each short run (8 per iteration)")
    a = ap.parse_args(argv)
    root = project_root()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        old_tree = checkout(a.old_ref, root, Path(tmp))
        for run in a.runs:
            old, new = train_in(old_tree, run, a.episodes, root), train_in(root, run, a.episodes, root)
            same = {k: old[k] == new[k] for k in ("log", "nets", "buffer", "updates")}
            rows.append({"run": run, "episodes": a.episodes, "iterations": len(new["log"]), "updates": new["updates"],
                         "identical": same, "final_return": new["log"][-1]["charts/episodic_return"]})
            print(f"{run}: {len(new['log'])} iterations, {new['updates']} updates; identical: {same}")
    save_json(root / "results" / "benchmarks" / f"same_training_{a.old_ref}.json",
              {"what": "short planner trainings by laeutils at old_ref and by the working tree, compared exactly",
               "old_ref": a.old_ref, "cpu": cpu_record(), "runs": rows})
    raise SystemExit(0 if all(all(r["identical"].values()) for r in rows) else 1)


if __name__ == "__main__":
    main()
