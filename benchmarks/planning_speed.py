"""Where the planning loop spends its time, and what the attention path buys (issue 25 item 2).

    .venv/bin/python benchmarks/planning_speed.py [--threads 1] [--iterations 3]

Measures, in one run and at the given thread count, with a cpu-profile RecMAE of random weights (the cost of
a forward does not depend on the weights, so no checkpoint is needed):

- environment slot-steps/s (8 episodes stepped together, Random moves) with the RecMAE reward, before
  (nn.TransformerEncoderLayer's fused inference fast path, main before this change) and after (the regular
  path, `laeutils.core.device.without_mha_fastpath`), at r_patch 0 (the deterministic reward) and 0.75, and in bf16;
- the largest difference between the before and after reconstructions (dBm);
- training slot-steps/s of MADP and MADDPG-CNN on that reward, and a cProfile summary of one training iteration.

Writes results/benchmarks/planning_speed.json and results/benchmarks/planning_profile.txt.
"""
from __future__ import annotations

import contextlib
import cProfile
import io as sysio
import json
import pstats
import time

import numpy as np
import torch
from harness import parser, save, setup

from laeutils.core import io
from laeutils.planning.env import CartographyVecEnv
from laeutils.planning.maddpg import MADDPGConfig
from laeutils.planning.planners import RandomMoves
from laeutils.planning.trainer import Trainer
from laeutils.reconstruction import recmae_fit
from laeutils.reconstruction.learned import Normaliser
from laeutils.reconstruction.recmae import RecMAE


@contextlib.contextmanager
def fastpath(before: bool):
    """before=True: main's reconstruction before this change (the fused fast path left on)."""
    saved = recmae_fit.without_mha_fastpath
    if before:
        recmae_fit.without_mha_fastpath = contextlib.nullcontext
    try:
        yield
    finally:
        recmae_fit.without_mha_fastpath = saved


def env_rate(env, iterations: int, rng) -> float:
    planner, steps = RandomMoves(), 0
    t0 = time.perf_counter()
    for _ in range(iterations):
        obs = env.reset(np.arange(8))
        planner.reset(env, rng)
        while not env.done:
            obs, _, _ = env.step(planner.act(env, obs, rng))
            steps += 8
    return steps / (time.perf_counter() - t0)


def main(argv=None):
    ap = parser(__doc__, threads=1)
    ap.add_argument("--iterations", type=int, default=3)
    args = ap.parse_args(argv)
    params, root = setup(args)
    rng = np.random.default_rng(0)
    t, n = params["dataset"]["frames_per_slot"], int(params["grid"]["area_m"] / params["grid"]["cell_m"])
    maps = (-80 + 10 * rng.standard_normal((16, params["dataset"]["slots_per_episode"], t, n, n))).astype(np.float32)
    model, norm = RecMAE.from_params(params), Normaliser(-80.0, 10.0)
    out = {"profile": params["profile"], "threads": args.threads, "torch_threads": torch.get_num_threads(),
           "n_envs": 8, "env_slot_steps_per_s": {}}

    def env_for(r_patch, precision="fp32"):
        rec = recmae_fit.RecMAEReconstructor(model, norm, r_patch=r_patch, batch_size=params["evaluation"]["batch_size"],
                                             precision=precision)
        return CartographyVecEnv.from_params(params, maps, rec, (-80.0, 10.0))

    for r in (0.0, 0.75):
        row = {}
        for label, before in (("before", True), ("after", False)):
            with fastpath(before):
                env = env_for(r)
                env_rate(env, 1, rng)  # warm-up
                row[label] = env_rate(env, args.iterations, rng)
        env = env_for(r, "bf16")
        env_rate(env, 1, rng)
        row["after_bf16"] = env_rate(env, args.iterations, rng)
        row["speed_up"] = row["after"] / row["before"]
        out["env_slot_steps_per_s"][f"r_patch_{r}"] = row
    obs = (-80 + 10 * rng.standard_normal((8, t, n, n))).astype(np.float32)
    mask = rng.random((8, n, n)) < 0.05
    rec = recmae_fit.RecMAEReconstructor(model, norm, r_patch=0.0, batch_size=8)
    with fastpath(True):
        a = rec.reconstruct(obs, mask)
    out["max_abs_diff_before_after_dbm"] = float(np.abs(a - rec.reconstruct(obs, mask)).max())

    env = env_for(params["planning"]["reward_r_patch"])
    out["training_slot_steps_per_s"] = {}
    stats = None
    for planner, (encoder, head) in {"madp": ("attention", "diffusion"), "cnn": ("cnn", "deterministic")}.items():
        cfg = MADDPGConfig.of(params["planner_training"], episodes=8 * (args.iterations + 2), n_envs=8,
                              learning_starts=64, encoder=encoder, actor_head=head, seed=0)
        tr = Trainer(env, np.arange(16), cfg)
        tr.run_iteration()
        t0, steps = time.perf_counter(), 0
        for _ in range(args.iterations):
            tr.run_iteration()
            steps += 8 * (env.n_slots - 1)
        out["training_slot_steps_per_s"][planner] = steps / (time.perf_counter() - t0)
        if planner == "madp":
            prof = cProfile.Profile()
            prof.runcall(tr.run_iteration)
            buf = sysio.StringIO()
            pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(20)
            stats = buf.getvalue()
    save("planning_speed.json", out)
    prof_path = root / "results" / "benchmarks" / "planning_profile.txt"
    lines = [ln.replace(str(root) + "/", "") for ln in stats.splitlines() if ln.strip()]
    io.atomic_write_text(prof_path, "# cProfile of one MADP training iteration (benchmarks/planning_speed.py), "
                         f"{args.threads} thread(s), RecMAE reward at r_patch {params['planning']['reward_r_patch']}\n"
                         + "\n".join(ln for ln in lines if "site-packages" not in ln or "{" in ln) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
