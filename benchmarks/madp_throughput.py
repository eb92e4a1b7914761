"""Learned-planner training speed at cpu scale: environment slot-steps/s and gradient updates/s per actor kind.

    .venv/bin/python benchmarks/madp_throughput.py [--reward tuned] [--iterations 3]

Runs a few training iterations of MADDPG with each actor (MADP = attention encoder + diffusion head,
CNN-Attention, CNN) on the training split with the configured planning environment, and writes
results/benchmarks/madp.json with the measured rates and the implied time for the paper's 2000
episodes. Needs data/dataset and the reward's checkpoint (make repro first).
"""
from __future__ import annotations

import json
import time

import numpy as np
import torch
from harness import parser, save, setup, split

from laeutils.planning.maddpg import MADDPGConfig
from laeutils.planning.rewards import REWARD_RECONSTRUCTORS, make_env
from laeutils.planning.runs import PLANNERS
from laeutils.planning.trainer import train


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--reward", default=None, choices=REWARD_RECONSTRUCTORS,
                    help="the reward reconstructor (default: planning.reward_reconstructor)")
    ap.add_argument("--iterations", type=int, default=3, help="training iterations (n_envs episodes each) per actor")
    ap.add_argument("--n-envs", type=int, default=8)
    args = ap.parse_args(argv)
    params, root = setup(args)
    args.reward = args.reward or params["planning"]["reward_reconstructor"]
    maps = np.asarray(split(root, "train", params).maps)
    env = make_env(params, maps, args.reward, root / "data", batch_size=args.n_envs)
    out = {"reward": args.reward, "threads": args.threads, "torch_threads": torch.get_num_threads(),
           "n_envs": args.n_envs, "n_uavs": params["planning"]["n_uavs"], "slots_per_episode": env.n_slots}
    for name, (_, encoder, head) in PLANNERS.items():
        episodes = args.iterations * args.n_envs
        cfg = MADDPGConfig.of(params["planner_training"], encoder=encoder, actor_head=head, episodes=episodes,
                              n_envs=args.n_envs, learning_starts=args.n_envs * (env.n_slots - 1), seed=0)
        t0 = time.perf_counter()
        _, log = train(env, np.arange(len(maps)), cfg, progress=True, desc=name)
        secs = time.perf_counter() - t0
        steps = episodes * (env.n_slots - 1)
        updates = (1 + (args.iterations - 1) * (env.n_slots - 1)) * cfg.updates_per_step  # from the last step of iteration 1
        out[name] = {"episodes": episodes, "seconds": secs, "slot_steps_per_s": steps / secs,
                     "updates": updates, "seconds_per_episode": secs / episodes,
                     "paper_2000_episodes_h (extrapolated)": secs / episodes * 2000 / 3600}
        print(name, json.dumps(out[name]))
    save("madp.json", out)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
