"""Training throughput of the learned planners, from the pipeline's real training runs (notebook 07).

    .venv/bin/python benchmarks/planner_training.py

Reads results/planners/<run>/metrics.json of every entry of `planner_runs` (run `dvc repro` first) and
writes results/benchmarks/planner_training.json: per planner and training reward, the mean over seeds of the
environment slot-steps/s, gradient updates/s and seconds per episode measured while training
(2 CPU threads in the cpu profile), and the implied time for the paper's 2000 episodes.
"""
from __future__ import annotations

import json

import numpy as np
from harness import parser, save, setup

from laeutils.planning.runs import collect


def main(argv=None) -> None:
    params, root = setup(parser(__doc__).parse_args(argv))
    runs = collect(root / "results" / "planners", params["planner_runs"])
    groups: dict = {}
    for name, m in runs.items():
        r = m["run"]
        groups.setdefault(f"{r['planner']}/{r['reward']}/uavs_{r['n_uavs']}/spacing_{r['static_spacing']}"
                          f"/episodes_{m['training']['episodes']}", []).append(m)
    out = {"profile": params["profile"], "threads": params["run"]["threads"], "n_envs": params["planner_training"]["n_envs"]}
    for key, ms in groups.items():
        t = [m["training"] for m in ms]
        spe = float(np.mean([x["s_per_episode"] for x in t]))
        out[key] = {"runs": len(ms), "episodes": t[0]["episodes"],
                    "slot_steps_per_s": float(np.mean([x["slot_steps_per_s"] for x in t])),
                    "updates_per_s": float(np.mean([x["updates_per_s"] for x in t])),
                    "s_per_episode": spe, "train_min_mean": float(np.mean([x["train_s"] for x in t])) / 60,
                    "paper_2000_episodes_min (extrapolated)": spe * 2000 / 60}
    save("planner_training.json", out)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
