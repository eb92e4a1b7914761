"""Where the planning loop spends its time, what the attention path buys (issue 25 item 2), and how fast the
reward's reconstruction can be on this core (issue 45 item 3).

    .venv/bin/python benchmarks/planning_speed.py [--threads 1] [--iterations 3]     (after make repro: data/dataset)

Measures, in one run and at the given thread count, with a cpu-profile RecMAE of random weights (the cost of
a forward does not depend on the weights, so no checkpoint is needed):

- environment slot-steps/s (8 episodes stepped together, Random moves) with the RecMAE reward, before
  (nn.TransformerEncoderLayer's fused inference fast path, main before this change) and after (the regular
  path, `laeutils.core.device.without_mha_fastpath`), at r_patch 0 (the deterministic reward) and 0.75, and in bf16;
- the largest difference between the before and after reconstructions (dBm);
- training slot-steps/s of MADP and MADDPG-CNN on that reward, and a cProfile summary of one training iteration;
- the floor (`floor`): the FLOPs of one slot's reconstruction with every token kept (r_patch 0, counted by hand,
  and by torch's FlopCounterMode, which does not count the CPU's flash attention), the rate this core reaches on
  a large fp32 matmul and on the forward's attention, and so the fastest environment the arithmetic allows; then
  the levers that remain, each on the shipped stage-1 RecMAE and the test maps, with the largest change of the
  errors E_t (dB²) over the same moves: the math attention backend, torch.compile, bf16 autocast; and the
  environment's rate with cheaper reward models (`cheaper_rewards`, random weights: fewer tokens or blocks, or
  Algorithm 1's shared patch mask), what the targets would need.

Writes results/benchmarks/planning_speed.json and results/benchmarks/planning_profile.txt (the operators of one
reward reconstruction, and the functions of one MADP training iteration).
"""
from __future__ import annotations

import contextlib
import copy
import cProfile
import io as sysio
import json
import pstats
import time

import numpy as np
import torch
from harness import parser, save, setup, split
from torch.nn.attention import SDPBackend, sdpa_kernel
from torch.utils.flop_counter import FlopCounterMode

from laeutils.core import io
from laeutils.planning.env import CartographyVecEnv
from laeutils.planning.maddpg import MADDPGConfig
from laeutils.planning.planners import RandomMoves
from laeutils.planning.trainer import Trainer
from laeutils.reconstruction import recmae_fit
from laeutils.reconstruction.api import Reconstructor
from laeutils.reconstruction.learned import Normaliser
from laeutils.reconstruction.recmae import RecMAE
from laeutils.reconstruction.recmae_fit import model_input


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


def fly(env, rng) -> int:
    """Episodes 0-7 of `env` flown to their end under Random moves. -> the slot-steps taken."""
    planner = RandomMoves()
    obs = env.reset(np.arange(8))
    planner.reset(env, rng)
    while not env.done:
        obs, _, _ = env.step(planner.act(env, obs, rng))
    return 8 * (env.n_slots - 1)


def env_rate(env, iterations: int, rng) -> float:
    t0 = time.perf_counter()
    steps = sum(fly(env, rng) for _ in range(iterations))
    return steps / (time.perf_counter() - t0)


def forward_flops(model: RecMAE, r_patch: float = 0.0) -> dict:
    """FLOPs (multiply-adds count 2) of one slot's forward, per part: embed 2·N·(C·P)·D; per block linear
    2·t·D·(3D + D + 2·hidden) and attention 2·2·t²·D (QKᵀ and AV), with t the encoder's kept tokens
    (N − round(r_patch·N)) or the decoder's N; head 2·N·D·P."""
    n, d, p = model.n_tokens, model.embed.out_channels, int(np.prod(model.patch))
    hidden = model.encoder[0].linear1.out_features
    blocks = [n - int(round(r_patch * n))] * len(model.encoder) + [n] * len(model.decoder)
    return {"embed": 2 * n * model.embed.in_channels * p * d,
            "blocks_linear": sum(2 * t * d * (4 * d + 2 * hidden) for t in blocks),
            "blocks_attention": sum(4 * t * t * d for t in blocks), "head": 2 * n * d * p}


CHEAPER = {  # what would reach issue 45's 200: variant -> (recmae keys changed, inference patch-mask ratio)
    "the pipeline's (tubelets 2 x 8 x 8, 512 tokens, 4 + 2 blocks)": ({}, 0.0),
    "tubelets 4 x 8 x 8 (256 tokens)": ({"patch_size": [4, 8, 8]}, 0.0),
    "tubelets 2 x 16 x 16 (128 tokens)": ({"patch_size": [2, 16, 16]}, 0.0),
    "2 + 1 blocks": ({"encoder_layers": 2, "decoder_layers": 1}, 0.0),
    "Algorithm 1's patch mask, one shared draw (r_patch 0.75)": ({}, 0.75),
}


def cheaper_rewards(params: dict, maps: np.ndarray) -> list[dict]:
    """The environment's and MADP training's rates with cheaper reward models of random weights (a forward costs the
    same whatever its weights: none is trained, and none of their errors is a result), and each one's FLOPs per slot."""
    rows = []
    for name, (change, r_patch) in CHEAPER.items():
        p = copy.deepcopy(params)
        p["recmae"].update(change)
        model = RecMAE.from_params(p)
        rec = recmae_fit.RecMAEReconstructor(model, Normaliser(-80.0, 10.0), r_patch=r_patch,
                                             batch_size=params["evaluation"]["batch_size"])
        env_errors(params, maps, rec, (-80.0, 10.0))  # warm-up
        rows.append({"variant": name, "tokens": model.n_tokens, "r_patch": r_patch,
                     "mflop_per_slot": sum(forward_flops(model, r_patch).values()) / 1e6,
                     "env_slot_steps_per_s": env_errors(params, maps, rec, (-80.0, 10.0))[1],
                     "madp_training_slot_steps_per_s": training_rate(
                         params, CartographyVecEnv.from_params(params, maps, rec, (-80.0, 10.0)), "madp", 2)[0]})
    return rows


def per_call_s(fn, repeats: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - t0) / repeats


def env_errors(params, maps, rec, norm, steps_rng_seed: int = 0) -> tuple[np.ndarray, float]:
    """E_t [8, n_T] (dB²) of 8 test episodes under the same Random moves, and the slot-steps/s it ran at."""
    env = CartographyVecEnv.from_params(params, maps, rec, norm)
    t0 = time.perf_counter()
    steps = fly(env, np.random.default_rng(steps_rng_seed))
    return env.errors.copy(), steps / (time.perf_counter() - t0)


def floor(params: dict, root, repeats: int) -> tuple[dict, str]:
    """The arithmetic floor of the deterministic stage-1 reward on this core, and the levers measured against it."""
    rec = recmae_fit.RecMAEReconstructor.from_checkpoint(root / "checkpoints" / "recmae" / "checkpoint.pt", r_patch=0.0,
                                                        batch_size=params["evaluation"]["batch_size"])
    model, norm = rec.model, (rec.norm.mean_dbm, rec.norm.std_db)
    maps = np.asarray(split(root, "test", params).maps[:8], np.float32)
    x = model_input(torch.from_numpy((maps[0, :8] - norm[0]) / norm[1]), torch.rand(8, *maps.shape[-2:]) < 0.05)
    flops = forward_flops(model)
    total = sum(flops.values())
    out = {"model": {"tokens": model.n_tokens, "dim": model.embed.out_channels,
                     "blocks": len(model.encoder) + len(model.decoder), "batch": 8},
           "flops_per_slot": {**flops, "total": total}}
    with torch.inference_mode(), recmae_fit.without_mha_fastpath():
        with FlopCounterMode(display=False) as fc:
            model(x, 0.0)
        out["flop_counter_per_slot"] = fc.get_total_flops() / 8
        forward_s = per_call_s(lambda: model(x, 0.0), repeats) / 8
        a = torch.randn(2048, 2048)
        b = torch.randn(8, model.encoder[0].self_attn.num_heads, model.n_tokens,
                        model.embed.out_channels // model.encoder[0].self_attn.num_heads)
        matmul = 2 * 2048 ** 3 / per_call_s(lambda: a @ a, 3)
        attention = 4 * b.shape[0] * b.shape[1] * b.shape[2] ** 2 * b.shape[3] / per_call_s(
            lambda: torch.nn.functional.scaled_dot_product_attention(b, b, b), repeats)
        bf16 = 2 * 2048 ** 3 / per_call_s(lambda: a.bfloat16() @ a.bfloat16(), 3)
        with torch.profiler.profile() as prof:
            model(x, 0.0)
    out["forward_ms_per_slot"] = forward_s * 1e3
    out["achieved_gflops"] = total / forward_s / 1e9
    out["core_gflops"] = {"fp32_matmul_2048": matmul / 1e9, "fp32_attention_of_the_forward": attention / 1e9,
                          "bf16_matmul_2048": bf16 / 1e9}
    at_peak = flops["blocks_attention"] / attention + (total - flops["blocks_attention"]) / matmul
    out["fastest_forward_ms_per_slot"] = at_peak * 1e3  # every FLOP at the rate this core reaches on its kind
    out["fastest_env_slot_steps_per_s"] = 1 / at_peak  # the environment's other work counted as free
    env_errors(params, maps, rec, norm)  # warm-up
    ref, rate = env_errors(params, maps, rec, norm)
    out["levers"] = {"none (fp32, the pipeline's)": {"env_slot_steps_per_s": rate, "max_abs_diff_error_db2": 0.0}}

    out["env_without_reconstruction_ms_per_slot_step"] = 1e3 / env_errors(params, maps, ZeroReconstructor(), norm)[1]

    def lever(name, make_rec, context=contextlib.nullcontext):
        with context():
            t0 = time.perf_counter()
            env_errors(params, maps, make_rec(), norm)  # warm-up (and compilation)
            first = time.perf_counter() - t0
            errors, rate = env_errors(params, maps, make_rec(), norm)
        out["levers"][name] = {"env_slot_steps_per_s": rate, "max_abs_diff_error_db2": float(np.abs(errors - ref).max()),
                               "first_episodes_s": first}

    lever("math attention backend", lambda: rec, lambda: sdpa_kernel(SDPBackend.MATH))
    compiled = copy_of(rec, model=torch.compile(model))
    lever("torch.compile (inductor)", lambda: compiled)
    lever("bf16 autocast", lambda: copy_of(rec, precision="bf16"))
    out["cheaper_rewards"] = cheaper_rewards(params, maps)
    table = prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=12)
    return out, table


class ZeroReconstructor(Reconstructor):
    """0 dBm everywhere: what the environment costs without its reward's reconstruction."""

    name = "zeros"

    def _reconstruct(self, observed, mask):
        return np.zeros_like(observed)


def copy_of(rec, **changes):
    new = copy.copy(rec)
    for k, v in changes.items():
        setattr(new, k, v)
    return new


PLANNERS = {"madp": ("attention", "diffusion"), "cnn": ("cnn", "deterministic")}  # planner: (encoder, actor head)


def training_rate(params: dict, env, planner: str, iterations: int) -> tuple[float, Trainer]:
    """Training slot-steps/s of `planner` on `env` (8 episodes per iteration, after one warm-up iteration that
    fills the replay buffer past learning_starts), and the trainer."""
    encoder, head = PLANNERS[planner]
    cfg = MADDPGConfig.of(params["planner_training"], episodes=8 * (iterations + 2), n_envs=8, learning_starts=64,
                          encoder=encoder, actor_head=head, seed=0)
    tr = Trainer(env, np.arange(8), cfg)
    tr.run_iteration()
    t0 = time.perf_counter()
    for _ in range(iterations):
        tr.run_iteration()
    return iterations * 8 * (env.n_slots - 1) / (time.perf_counter() - t0), tr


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
    for planner in PLANNERS:
        out["training_slot_steps_per_s"][planner], tr = training_rate(params, env, planner, args.iterations)
        if planner == "madp":
            prof = cProfile.Profile()
            prof.runcall(tr.run_iteration)
            buf = sysio.StringIO()
            pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(20)
            stats = buf.getvalue()
    out["floor"], ops = floor(params, root, args.iterations)
    save("planning_speed.json", out)
    prof_path = root / "results" / "benchmarks" / "planning_profile.txt"
    lines = [ln.replace(str(root) + "/", "") for ln in stats.splitlines() if ln.strip()]
    io.atomic_write_text(prof_path, "# The operators of one reward reconstruction (torch.profiler; 8 slots, the "
                         "shipped stage-1 RecMAE, r_patch 0), benchmarks/planning_speed.py\n" + ops.strip() + "\n\n"
                         "# cProfile of one MADP training iteration (benchmarks/planning_speed.py), "
                         f"{args.threads} thread(s), RecMAE reward at r_patch {params['planning']['reward_r_patch']}\n"
                         + "\n".join(ln for ln in lines if "site-packages" not in ln or "{" in ln) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
