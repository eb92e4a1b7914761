"""Reward noise of the planning rewards, and what it costs a planner choosing one UAV's move (issue 23).

    .venv/bin/python -m studies.reward_noise.measure [--rewards stage1 tuned tps] [--threads 1]

For each reward reconstructor, over cases (test episode, slot, random placement of the UAVs, one UAV), the
UAV's (2·max_move + 1)² moves are scored by Algorithm 1's expected error (the mean of `--held-out` shared
draws seeded apart) and by each option (studies/reward_noise/reward_noise.py). Options for the RecMAE rewards:

    per_row         main before this change: one call, the patch mask drawn row by row from a generator
                    re-seeded at every call (a move's draw depends on its row)
    shared_K        the mean of K shared draws (K = 1, 4, 16): RecMAEReconstructor(patch_draws=K)
    no_patch_mask   r_patch_inference 0: every token kept, deterministic

Needs data/dataset, data/recmae (stage1) and data/planning_rec (tuned). Writes studies/reward_noise/results/reward_noise.json
and prints the summary; the choice rule: the first of shared_1, shared_4, shared_16 whose cost is under a tenth
of the local signal, else none (then the planning reward runs without the patch mask, named beside it).
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from laeutils.core import io
from laeutils.core import params as P
from laeutils.core.device import OnDevice
from laeutils.core.paths import project_root
from laeutils.pipeline import runtime
from laeutils.planning.rewards import make_env
from laeutils.reconstruction.recmae import unpatchify
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor, model_input
from laeutils.world import dataset as D
from studies.reward_noise import reward_noise as RN

SHARED = (1, 4, 16)


class PerRowDraws(RecMAEReconstructor):
    """main's reconstructor before issue 23: a generator seeded at every call, the patch mask drawn per row."""

    def _reconstruct(self, observed, mask):
        gen, run, out = torch.Generator().manual_seed(self.seed), OnDevice(self.model), np.empty_like(observed)
        with torch.inference_mode():
            for s in range(0, len(observed), self.batch_size):
                obs = torch.from_numpy((observed[s:s + self.batch_size] - self.norm.mean_dbm) / self.norm.std_db)
                pred, _ = run(model_input(obs, torch.from_numpy(mask[s:s + self.batch_size].copy())), self.r_patch, gen)
                out[s:s + self.batch_size] = (unpatchify(pred, self.model.patch, obs.shape[1:]).numpy() * self.norm.std_db
                                              + self.norm.mean_dbm)
        return np.where(mask, observed, out) if self.keep_observed else out


def options_for(env, params: dict, held_out: int):
    """(held-out scorers, {option: scorer}) for the env's reward reconstructor."""
    rec = env.rec
    if not isinstance(rec, RecMAEReconstructor):  # a deterministic reconstructor: its own error is the reward
        own = RN.scorer(env, rec)
        return [own, own], {"deterministic": own}
    r, bs = params["recmae"]["r_patch_inference"], params["evaluation"]["batch_size"]

    def like(cls=RecMAEReconstructor, **kw):
        return RN.scorer(env, cls(rec.model, rec.norm, batch_size=bs, **{"r_patch": r, **kw}))

    held = [like(seed=1000 + h) for h in range(held_out)]
    opts = {"per_row": like(PerRowDraws), **{f"shared_{k}": like(patch_draws=k) for k in SHARED},
            "no_patch_mask": like(r_patch=0.0)}
    return held, opts


def study(params: dict, maps: np.ndarray, kind: str, episodes: int, slots, placements: int, held_out: int) -> dict:
    env = make_env(params, maps, kind, project_root() / "data")
    held, opts = options_for(env, params, held_out)
    rng = np.random.default_rng(23)
    h, w = env.shape
    cases, stay = [], {}
    t0 = time.perf_counter()
    for e in range(episodes):
        for t in slots:
            truth = maps[e, t]
            for p in range(placements):
                positions = np.stack([rng.integers(0, h, env.n_uavs), rng.integers(0, w, env.n_uavs)], -1)
                trial = RN.trial_positions(env, positions, uav=p % env.n_uavs)
                case = RN.study_case(trial, truth, held, opts)
                cases.append(case)
                centre = len(trial) // 2  # the (0, 0) move: stay
                stay.setdefault(f"{e}/{t}", []).append(case["expected_db2"][centre])
    summary = RN.summarise(cases, stay)
    summary.update(reward=kind, episodes=episodes, slots=list(slots), placements=placements, held_out=held_out,
                   moves=len(RN.moves(env.max_move)), seconds=round(time.perf_counter() - t0, 1))
    if isinstance(env.rec, RecMAEReconstructor):
        summary["chosen"] = RN.choose(summary, [f"shared_{k}" for k in SHARED])
    return summary


def main(argv=None):
    params = P.load()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rewards", nargs="+", default=["stage1", "tuned", "tps"])
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--slots", type=int, nargs="+", default=[3, 7])
    ap.add_argument("--placements", type=int, default=4)
    ap.add_argument("--held-out", type=int, default=32)
    ap.add_argument("--threads", type=int, default=params["run"]["threads"])
    args = ap.parse_args(argv)
    runtime.configure(args.threads)
    root = project_root()
    maps = np.asarray(D.load_split(root / "data" / "dataset", "test", verify=True).maps)
    out_path = root / "studies" / "reward_noise" / "results" / "reward_noise.json"
    out = io.load_json(out_path) if out_path.is_file() else {}
    out.update(profile=params["profile"], threads=args.threads,
               planning={k: params["planning"][k] for k in ("n_uavs", "static_spacing", "max_move", "uav_footprint")},
               r_patch_inference=params["recmae"]["r_patch_inference"])
    for kind in args.rewards:
        out.setdefault("rewards", {})[kind] = study(params, maps, kind, args.episodes, args.slots, args.placements,
                                                    args.held_out)
        io.save_json(out_path, out)
        print(json.dumps(out["rewards"][kind], indent=1))


if __name__ == "__main__":
    main()
