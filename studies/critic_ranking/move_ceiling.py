"""How well can a network rank a UAV's moves from what it observes? The move-ranking ceiling of issue 24.

    .venv/bin/python -m studies.critic_ranking.move_ceiling [--reward stage1] [--train-episodes 100] [--test-episodes 20]
        [--epochs 40] [--fit-seeds 0 1 2] [--threads 1]

The critic probe (`critic_probe.py`) found that the trained critics rank one UAV's moves at a rank correlation of
0.04–0.17 with the truth one slot ahead, even with γ = 0.01. Two explanations predict different things:
  (a) the next slot's error is not predictable from the observations (where the unsensed transmitters are):
      then no scorer of the observations ranks the moves much better, whatever its training signal;
  (b) the critic cannot learn it from TD targets, or its input cannot show it (a move of ≤ 2 cells is half a
      cell of the state pooled by 4, and the critic's CNN reduces the map to 2 × 2).
This script takes away the learning signal's weakness: it labels states with counterfactuals, E_{t+1} of every
(2·max_move + 1)² move of one UAV drawn per slot (the others flying their moves), on states met by Random moves
in the main setting, and fits scorers to the labels by regression on the centred targets (the move's error
minus the mean over moves: only the ranking is asked for). Scored on states of held-out test episodes:
  - mlp_critic: networks.Critic with MADP's widths, inputs as in training (the pooled state, the joint action,
    the id, the coordinates): what the critic's architecture can rank when told the answer;
  - glimpse: studies/critic_ranking/glimpse.py, a window of the full-resolution state around the post-move cell;
  - farthest: GreedyInformative's score, the distance (cells) from the post-move cell to the nearest sensed cell;
  - one-step truth ranks itself at 1 (the yardstick the numbers are read against: 0 is no information).
Each learned scorer is fitted once per fit seed (initialisation and batch order); the table gives the mean and
std over fit seeds. The labels (the costly part: (2·max_move + 1)² reconstructions per state) are kept in
data/move_ceiling/ and reused by a later call with the same settings. Writes studies/critic_ranking/results/move_ceiling.json
(and .md).
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from scipy.ndimage import distance_transform_edt

from laeutils.core import io
from laeutils.core import params as P
from laeutils.core.paths import input_dir, project_root
from laeutils.pipeline import runtime
from laeutils.planning.networks import Critic, pool
from laeutils.planning.planners import Planner, RandomMoves, evaluate_planner
from laeutils.planning.rewards import make_env
from laeutils.planning.runs import config_for, run_params
from laeutils.planning.sensors import local_moves
from laeutils.planning.trainer import coords_of
from laeutils.reporting.text import md_table, num
from laeutils.world import dataset as D
from studies.critic_ranking.glimpse import GlimpseScorer
from studies.critic_ranking.probe import candidate_errors, move_agreement


class Labelling(Planner):
    """Random moves that, before each move but the last, label one UAV's candidate moves by E_{t+1} (dB²)."""

    name, slug, uses_rng = "Random (labelling)", "random_labelling", True

    def __init__(self, pool_factor: int):
        self.inner, self.pool_factor, self.rows = RandomMoves(), pool_factor, []

    def act(self, env, obs, rng):
        a = self.inner.act(env, obs, rng)
        cand = local_moves(env.max_move)
        moves = np.rint(np.clip(a, -1, 1) * env.max_move).astype(np.int64)
        i = int(rng.integers(env.n_uavs))  # after the moves are drawn: the trajectories are Random's own
        s = env.state()  # [n, K, 4, H, W]
        sensed = env.static_mask[None] | env.sensed_hist.any(axis=1)
        self.rows.append({
            "full": np.concatenate([s[:, :, 0], s[:, :, 1], s[:, -1:, 2]], axis=1).astype(np.float16),  # [n, 2K+1, H, W]
            "pooled": pool(s, self.pool_factor), "a": a.astype(np.float32), "coords": coords_of(env).astype(np.float32),
            "pos": env.positions[:, i].astype(np.float32), "i": np.full(len(a), i),
            "dist": np.stack([distance_transform_edt(~m) for m in sensed]).astype(np.float32),
            "err": candidate_errors(env, moves, i, cand), "slot": np.full(len(a), env.t)})
        return a

    def collected(self) -> dict[str, np.ndarray]:
        return {k: np.concatenate([r[k] for r in self.rows]) for k in self.rows[0]}


def label(rp: dict, maps: np.ndarray, reward: str, data, chunk: int, pool_factor: int, seed: int) -> dict:
    """Counterfactual labels on the states Random meets on `maps`, `chunk` episodes at a time."""
    parts = []
    for k in range(0, len(maps), chunk):
        planner = Labelling(pool_factor)
        env = make_env(rp, maps[k:k + chunk], reward, data)
        evaluate_planner(planner, env, np.arange(len(maps[k:k + chunk])), 1, seed + k, progress=False)
        parts.append(planner.collected())
        print(f"  labelled {min(k + chunk, len(maps))}/{len(maps)} episodes", flush=True)
    return {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}


def cached_labels(path, make) -> dict:
    """The labels in `path` (.npz) if there, else make() saved there (atomically)."""
    if path.is_file():
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    lab = make()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".tmp.npz")
    np.savez(tmp, **lab)
    tmp.replace(path)
    return lab


def as_tensors(lab: dict) -> dict[str, torch.Tensor]:
    """Labels as tensors, floats (float16 maps included) as float32."""
    return {k: torch.from_numpy(x.astype(np.float32) if x.dtype.kind == "f" else x) for k, x in lab.items()}


def farthest_scores(lab: dict, cand: np.ndarray) -> np.ndarray:
    """[S, C] distance (cells) from each clipped post-move cell to the nearest sensed cell."""
    h, w = lab["dist"].shape[-2:]
    dest = np.clip(lab["pos"][:, None].astype(np.int64) + cand[None], 0, [h - 1, w - 1])
    return lab["dist"][np.arange(len(dest))[:, None], dest[..., 0], dest[..., 1]]


class MLPCriticScorer(torch.nn.Module):
    """networks.Critic on the pooled state: the CNN once per state, the MLP once per candidate."""

    def __init__(self, critic: Critic, m: int):
        super().__init__()
        self.critic, self.m = critic, m

    def forward(self, pooled, a, i, coords, cand_actions):  # -> [B, C]
        b, c = len(a), len(cand_actions)
        feat = self.critic.cnn(pooled.flatten(1, 2))
        joint = a[:, None].repeat(1, c, 1, 1)
        joint[torch.arange(b), :, i] = cand_actions[None].expand(b, -1, -1)
        ids = torch.nn.functional.one_hot(i, self.m).float()
        x = torch.cat([feat[:, None].expand(-1, c, -1), joint.flatten(2), ids[:, None].expand(-1, c, -1),
                       coords.flatten(1)[:, None].expand(-1, c, -1)], dim=2)
        return self.critic.mlp(x).squeeze(-1)


class GlimpseBatch(torch.nn.Module):
    def __init__(self, scorer: GlimpseScorer, m: int):
        super().__init__()
        self.scorer, self.m = scorer, m

    def forward(self, full, pos, i, cand_actions):  # -> [B, C]
        ids = torch.nn.functional.one_hot(i, self.m).float()
        return self.scorer(full, pos, cand_actions[None].expand(len(pos), -1, -1), ids)


def fit(score, inputs: dict, err: np.ndarray, test_inputs: dict, test_err: np.ndarray, epochs: int, seed: int,
        batch: int = 32, lr: float = 1e-3) -> dict:
    """Regress the centred −err / its std on the centred scores; -> move_agreement on train and test, per epoch."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    y = -(err - err.mean(1, keepdims=True))
    scale = float(y.std())
    y = torch.from_numpy((y / scale).astype(np.float32))
    opt = torch.optim.AdamW(score.parameters(), lr=lr, weight_decay=1e-4)
    curve = []

    def predict(inp):
        with torch.no_grad():
            n = len(next(iter(inp.values())))
            return np.concatenate([score(**{k: v[j:j + 256] for k, v in inp.items() if k != "cand_actions"},
                                         cand_actions=inp["cand_actions"]).numpy() for j in range(0, n, 256)])

    n = len(err)
    for epoch in range(epochs):
        score.train()
        for j in np.array_split(rng.permutation(n), max(1, n // batch)):
            idx = torch.from_numpy(j)
            q = score(**{k: v[idx] for k, v in inputs.items() if k != "cand_actions"}, cand_actions=inputs["cand_actions"])
            loss = ((q - q.mean(1, keepdim=True)) - y[idx]).pow(2).mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
        if epoch % 5 == 4 or epoch == epochs - 1:
            score.eval()
            curve.append({"epoch": epoch + 1, "loss": loss.item(),
                          "test_spearman": move_agreement(predict(test_inputs), test_err)["spearman"]})
            print(f"    epoch {epoch + 1}: loss {loss.item():.3f}, test rank corr. {curve[-1]['test_spearman']:.3f}", flush=True)
    score.eval()
    return {"train": move_agreement(predict(inputs), err), "test": move_agreement(predict(test_inputs), test_err),
            "curve": curve}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reward", default="stage1")
    ap.add_argument("--train-episodes", type=int, default=100, help="training episodes labelled (the cpu split has 100)")
    ap.add_argument("--test-episodes", type=int, default=20, help="test episodes labelled (the cpu split has 20)")
    ap.add_argument("--epochs", type=int, default=40)
    ap.add_argument("--fit-seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--chunk", type=int, default=24, help="episodes labelled together (memory: chunk · C slots)")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    runtime.configure(args.threads, seed=0)
    params, root = P.load(), project_root()
    data = root / "data"
    run = params["planner_runs"][f"madp-{args.reward}-s0"]
    rp, cfg = run_params(params, run), config_for(params, run)
    pl = rp["planning"]
    cand = local_moves(pl["max_move"])
    cand_actions = torch.from_numpy((cand / pl["max_move"]).astype(np.float32))
    t0 = time.perf_counter()
    split = {s: np.asarray(D.load_split(input_dir(data, "dataset"), s, params).maps) for s in ("train", "test")}
    cache = data / "move_ceiling"
    n_tr, n_te = min(args.train_episodes, len(split["train"])), min(args.test_episodes, len(split["test"]))
    print(f"labelling {n_tr} training and {n_te} test episodes ({len(cand)} moves each; cache {cache.relative_to(root)})")
    tr = cached_labels(cache / f"{args.reward}_train_{n_tr}.npz",
                       lambda: label(rp, split["train"][:n_tr], args.reward, data, args.chunk, cfg.pool, 1000))
    te = cached_labels(cache / f"{args.reward}_test_{n_te}.npz",
                       lambda: label(rp, split["test"][:n_te], args.reward, data, args.chunk, cfg.pool, 2000))
    label_s = time.perf_counter() - t0
    m = pl["n_uavs"]
    t, v = as_tensors(tr), as_tensors(te)
    out = {"reward": args.reward, "profile": params["profile"], "train_states": len(tr["err"]),
           "test_states": len(te["err"]), "candidates": len(cand), "labelling_s": round(label_s, 1),
           "err_spread_db2": float((te["err"].max(1) - te["err"].min(1)).mean()), "scorers": {}}
    out["scorers"]["farthest"] = {"train": move_agreement(farthest_scores(tr, cand), tr["err"]),
                                  "test": move_agreement(farthest_scores(te, cand), te["err"])}
    print(f"farthest from sensed: test rank corr. {out['scorers']['farthest']['test']['spearman']:.3f}")
    k, grid = pl["history"], tuple(split["train"].shape[-2:])
    scorers = {"mlp_critic": (lambda: MLPCriticScorer(Critic(4, k, m, 2, cfg.width, cfg.dim, cfg.hidden, 2 * m), m),
                              ("pooled", "a", "i", "coords")),
               "glimpse": (lambda: GlimpseBatch(GlimpseScorer(2 * k + 1, m, grid, pl["max_move"]), m), ("full", "pos", "i"))}
    for name, (make, keys) in scorers.items():
        fits = []
        for fs in args.fit_seeds:
            print(f"fitting {name}, fit seed {fs}")
            t1 = time.perf_counter()
            torch.manual_seed(fs)  # the initialisation
            res = fit(make(), {**{x: t[x] for x in keys}, "cand_actions": cand_actions}, tr["err"],
                      {**{x: v[x] for x in keys}, "cand_actions": cand_actions}, te["err"], args.epochs, seed=fs)
            fits.append({**res, "fit_seed": fs, "fit_s": round(time.perf_counter() - t1, 1)})
            print(f"  {name}: train rank corr. {res['train']['spearman']:.3f}, test {res['test']['spearman']:.3f}")
        out["scorers"][name] = {
            "fits": fits, **{f"{part}_{key}_{stat}": float(fn([f[part][key] for f in fits]))
                             for part in ("train", "test") for key in ("spearman", "top1_share", "regret_critic_db2")
                             for stat, fn in (("mean", np.mean), ("std", np.std))}}
    dest = root / "studies" / "critic_ranking" / "results" / "move_ceiling"
    io.save_json(dest.with_suffix(".json"), out)
    f = out["scorers"]["farthest"]
    for part in ("train", "test"):
        for key in ("spearman", "top1_share", "regret_critic_db2"):
            f[f"{part}_{key}_mean"], f[f"{part}_{key}_std"] = f[part][key], 0.0
    uniform = move_agreement(np.zeros_like(te["err"]), te["err"])["regret_uniform_db2"]

    def pm(key, fmt):
        return lambda r: f"{num(r[key + '_mean'], fmt)} ± {num(r[key + '_std'], fmt)}"

    rows = [{"scorer": n, **s} for n, s in out["scorers"].items()]
    cols = {"scorer": lambda r: r["scorer"], "train rank corr.": pm("train_spearman", ".3f"),
            "test rank corr.": pm("test_spearman", ".3f"), "test: best = a best move": pm("test_top1_share", ".2f"),
            "test regret of its best (dB²)": pm("test_regret_critic_db2", ".3f"),
            "uniform pick (dB²)": lambda r: num(uniform, ".3f")}
    io.atomic_write_text(dest.with_suffix(".md"), "\n".join([
        "# Move-ranking ceiling: how well can a scorer of the observations rank a UAV's moves?", "",
        f"Generated by `python -m studies.critic_ranking.move_ceiling` (profile `{params['profile']}`, reward `{args.reward}`): "
        f"{out['train_states']} training and {out['test_states']} test states met by Random moves in the main "
        f"setting, each with E_{{t+1}} (dB²) of all {len(cand)} moves of one UAV (the others flying their moves). "
        "The scorers are fitted to the centred labels (a regression on each move's error minus the mean over the "
        f"moves), once per fit seed {args.fit_seeds} (mean ± std over them; farthest has none). 'rank corr.' is "
        "the Spearman correlation of the score with −E_{t+1} over the moves, averaged over "
        f"states; the moves' errors spread by {out['err_spread_db2']:.3f} dB² per test state (best to worst).", "",
        *md_table(rows, cols), ""]))


if __name__ == "__main__":
    main()
