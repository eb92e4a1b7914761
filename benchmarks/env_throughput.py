"""Planning-environment speed: slot-steps per second with the configured UAVs and reward
reconstructor, unbatched (one episode per step call) vs batched (all test episodes per call).

    .venv/bin/python benchmarks/env_throughput.py [--reconstructor stage1|tuned|tps|kriging]

Needs data/dataset (and data/recmae or data/planning_rec for the RecMAE rewards). Prints the figures and
writes results/benchmarks/env.json (the configured reward) or env_<reconstructor>.json.
"""
from __future__ import annotations

import json
import time

import numpy as np
import torch
from harness import parser, save, setup, split

from laeutils.planning.planners import RandomMoves
from laeutils.planning.rewards import REWARD_RECONSTRUCTORS, make_env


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
    ap = parser(__doc__)
    ap.add_argument("--reconstructor", default=None, choices=REWARD_RECONSTRUCTORS,
                    help="the reward reconstructor (default: planning.reward_reconstructor)")
    args = ap.parse_args(argv)
    params, root = setup(args, seed=None)
    args.reconstructor = args.reconstructor or params["planning"]["reward_reconstructor"]
    pl = params["planning"]
    maps = np.asarray(split(root, "test").maps)
    env = make_env(params, maps, args.reconstructor, root / "data", batch_size=len(maps))
    rng = np.random.default_rng(0)
    n = len(maps)
    unbatched = np.mean([run(env, [e], rng) for e in range(min(n, 5))])
    batched = run(env, np.arange(n), rng)
    out = {"reconstructor": args.reconstructor, "n_uavs": pl["n_uavs"], "threads": args.threads,
           "torch_threads": torch.get_num_threads(), "unbatched_slot_steps_per_s": float(unbatched),
           "batched_slot_steps_per_s": float(batched), "batch": n, "speed_up": float(batched / unbatched)}
    name = "env.json" if args.reconstructor == pl["reward_reconstructor"] else f"env_{args.reconstructor}.json"
    save(name, out)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
