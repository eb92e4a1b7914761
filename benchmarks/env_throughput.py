"""Planning-environment speed: slot-steps per second with the configured UAVs and reward
reconstructor, unbatched (one episode per step call) vs batched (all test episodes per call).

    .venv/bin/python benchmarks/env_throughput.py [--reconstructor stage1|tuned|tps|kriging]

Needs data/dataset (and data/recmae or data/planning_rec for the RecMAE rewards). Prints the figures and
writes results/benchmarks/env.json (the configured reward) or env_<reconstructor>.json.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch
from harness import save

from laeutils import params as P
from laeutils import runtime
from laeutils.paths import project_root
from laeutils.planning.planners import RandomMoves
from laeutils.planning.rewards import REWARD_RECONSTRUCTORS, make_env
from laeutils.world import dataset as D


def run(env, episodes, rng):
    planner = RandomMoves()
    t0 = time.perf_counter()
    obs = env.reset(episodes)
    steps = len(episodes)
    while not env.done:
        obs, _, _ = env.step(planner.act(env, obs, rng))
        steps += len(episodes)
    return steps / (time.perf_counter() - t0)


def main(argv=None):
    params = P.load()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reconstructor", default=params["planning"]["reward_reconstructor"], choices=REWARD_RECONSTRUCTORS)
    args = ap.parse_args(argv)
    root = project_root()
    runtime.configure(params["run"]["threads"])
    pl = params["planning"]
    maps = np.asarray(D.load_split(root / "data" / "dataset", "test", verify=True).maps)
    env = make_env(params, maps, args.reconstructor, root / "data", batch_size=len(maps))
    rng = np.random.default_rng(0)
    n = len(maps)
    unbatched = np.mean([run(env, [e], rng) for e in range(min(n, 5))])
    batched = run(env, np.arange(n), rng)
    out = {"reconstructor": args.reconstructor, "n_uavs": pl["n_uavs"], "threads": params["run"]["threads"],
           "torch_threads": torch.get_num_threads(), "unbatched_slot_steps_per_s": float(unbatched),
           "batched_slot_steps_per_s": float(batched), "batch": n, "speed_up": float(batched / unbatched)}
    name = "env.json" if args.reconstructor == pl["reward_reconstructor"] else f"env_{args.reconstructor}.json"
    save(name, out)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
