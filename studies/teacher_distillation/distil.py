"""Can a policy that sees only what the UAVs observe beat the best fixed move sequence? (issue 44 item 2)

    .venv/bin/python -m studies.teacher_distillation.distil [--seeds 0 1 2] [--rounds 1] [--round-episodes 20]
        [--fit-epochs 60] [--finetune-episodes 500] [--threads 1]

A privileged teacher, the present-field oracle (`laeutils.planning.yardsticks.PresentFieldOracle`: each UAV in
turn takes the move whose footprint best reconstructs the slot just sensed, judged on its full truth), is
distilled into MADP's actor (the temporal-attention encoder and the DDPM head of `networks.Actor`, MADP's widths)
by behaviour cloning on the states the student visits (DAgger), then fine-tuned by MADP's own RL (BC + Q, as
Diffusion-QL). The student gets the prior the open loop has learnt: it acts on the *correction* to the open-loop
move, a = clip(a_OL + 2·u, −1, 1) with u its action in [−1, 1] (`CorrectionEnv`), so u = 0 flies the open loop
and every move stays reachable. Phases, each cached in data/teacher_distillation/ and reused by a rerun:

  1. the open-loop yardstick's moves, searched as the pipeline does (the first planning.open_loop_episodes
     training episodes), and the teacher's and the next-slot oracle's cumulative MSE on the test episodes;
  2. round 0: the teacher flown on every training episode (its states and its moves: the labels come free);
  3. per seed: fit the student to the labels by the denoising loss (Eq. diffusion_loss, the natural BC loss of a
     diffusion actor); then `rounds` DAgger rounds: fly the student on `round_episodes` training episodes (a
     different draw per seed and round), label its states with the teacher's moves, aggregate, refit from
     scratch; evaluate after each fit;
  4. per seed: fine-tune the distilled actor with MADP's trainer on the correction environment for
     `finetune_episodes` episodes, its actor loss −Q/mean|Q| + η·L_diffusion on the teacher's labels
     (`TeacherBC`, η = --bc-weight), and evaluate.

Every evaluation: the main setting (planning section, stage-1 reward), all test episodes, planning.repeats
repeats (MADP draws its move from noise). Writes studies/teacher_distillation/results/distil.json (and .md) and
the labels (results/labels.npz: the visited trajectories and the teacher's moves, small integers).
"""
from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from laeutils.core import params as P
from laeutils.core.paths import input_dir, project_root, rel
from laeutils.core.progress import bar
from laeutils.pipeline import runtime
from laeutils.planning.maddpg import MADDPG
from laeutils.planning.networks import pool
from laeutils.planning.planners import Planner, evaluate_planner
from laeutils.planning.rewards import make_env
from laeutils.planning.runs import config_for, run_params
from laeutils.planning.trainer import LearnedPlanner, Trainer, coords_of
from laeutils.planning.yardsticks import OpenLoop, PresentFieldOracle, search_open_loop
from laeutils.reporting.text import md_table, num
from laeutils.world import dataset as D

HERE = Path(__file__).resolve().parent
SCALE = 2.0  # a = clip(a_OL + SCALE · u, −1, 1): every move within ±max_move is reachable from any open-loop move


class CorrectionEnv:
    """An environment whose actions u [n, M, 2] in [−1, 1] correct the open-loop moves: the UAVs fly
    clip(a_OL(t) + SCALE · u, −1, 1). Everything else is the wrapped environment's."""

    def __init__(self, env, ol_moves: np.ndarray):
        self.env, self.ol = env, np.asarray(ol_moves, np.int64)  # [n_T − 1, M, 2] cells

    def __getattr__(self, name):
        return getattr(self.env, name)

    def base_action(self) -> np.ndarray:
        """The open-loop action of the coming step [n, M, 2] in [−1, 1]."""
        return np.broadcast_to(self.ol[self.env.t] / self.env.max_move, self.env.positions.shape)

    def step(self, u):
        return self.env.step(np.clip(self.base_action() + SCALE * np.asarray(u, np.float64), -1.0, 1.0))


def correction_of(env, moves: np.ndarray) -> np.ndarray:
    """The correction u [n, M, 2] that flies `moves` (cells) from the open-loop move of the coming step."""
    return (moves / env.max_move - env.base_action()) / SCALE


class Labelled(Planner):
    """Flies `inner` and records, before each move, the teacher's move from the same state (DAgger's labels)."""

    name, slug = "labelled", "labelled"

    def __init__(self, inner: Planner, teacher: Planner):
        self.inner, self.teacher, self.labels = inner, teacher, []

    @property
    def uses_rng(self):
        return self.inner.uses_rng

    def reset(self, env, rng):
        self.inner.reset(env, rng)
        self.labels = []

    def act(self, env, obs, rng):
        base = env.env if isinstance(env, CorrectionEnv) else env
        self.labels.append(np.rint(self.teacher.act(base, obs, rng) * base.max_move).astype(np.int64))
        return self.inner.act(env, obs, rng)


def states_of(env: CorrectionEnv, episodes, trajectories: np.ndarray, pool_factor: int) -> dict:
    """Replay recorded trajectories [n, n_T, M, 2] (cells) -> the student's inputs at every slot but the last:
    pooled observations [n·(n_T − 1), M, K, 5, h, w], coordinates [.., M, 2], the open-loop action [.., M, 2]."""
    obs = env.reset(np.asarray(episodes))
    out = {"o": [], "c": [], "base": []}
    for t in range(1, env.n_slots):
        out["o"].append(pool(obs, pool_factor)), out["c"].append(coords_of(env)), out["base"].append(env.base_action())
        obs, _, _ = env.step(correction_of(env, trajectories[:, t] - env.positions))
    if not (env.trajectory == trajectories).all():
        raise RuntimeError("the replay left the recorded trajectories: the environment is not a function of the moves")
    return {k: np.stack(v, axis=1).reshape(-1, *v[0].shape[1:]).astype(np.float32) for k, v in out.items()}


class TeacherBC(MADDPG):
    """MADP whose denoising term clones the teacher's labelled moves (as corrections), not the replayed actions."""

    def set_teacher(self, data: dict, seed: int):
        self.teacher_data = {k: torch.from_numpy(v) for k, v in data.items()}
        self.teacher_gen = np.random.default_rng(seed)

    def bc_batch(self, batch):
        j = torch.from_numpy(self.teacher_gen.integers(len(self.teacher_data["u"]), size=len(batch["o"])))
        return self.teacher_data["o"][j], self.teacher_data["c"][j], self.teacher_data["u"][j]


def fit_student(agent: MADDPG, data: dict, epochs: int, seed: int, batch: int = 64, lr: float = 1e-3) -> list[float]:
    """Behaviour cloning: the denoising loss of the actor's DDPM head on (o, c) -> u, from the actor's current
    weights. -> the mean loss per epoch."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    actor, n = agent.actor, len(data["u"])
    opt = torch.optim.AdamW(actor.parameters(), lr=lr, weight_decay=0.0)
    t = {k: torch.from_numpy(v) for k, v in data.items()}
    curve = []
    for _ in bar(range(epochs), desc=f"behaviour cloning (seed {seed}): epochs", leave=False):
        losses = []
        for idx in np.array_split(rng.permutation(n), max(1, n // batch)):
            j = torch.from_numpy(idx)
            b = len(j)
            feats = actor.features(t["o"][j].flatten(0, 1), agent.ids.repeat(b, 1), agent.coords(t["c"][j], b))
            loss = actor.head.loss(feats, t["u"][j].flatten(0, 1))
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(actor.parameters(), 1.0)
            opt.step()
            losses.append(loss.item())
        curve.append(float(np.mean(losses)))
    agent.actor_t.load_state_dict(actor.state_dict())
    return curve


def score(planner: Planner, env, repeats: int, seed: int) -> dict:
    res = evaluate_planner(planner, env, np.arange(len(env.maps)), repeats, seed, progress=False)
    per_episode = res["cumulative_mse"].mean(axis=0)
    return {"cumulative_mse_db2": res["cumulative_mse_mean"], "std_over_repeats": res["cumulative_mse_std"],
            "per_episode_db2": per_episode.tolist(), "trajectories": res["trajectories"][0]}


def claimed(path: Path, make, save, load, wait: bool = True):
    """load(path) if it is there; else, unless another process has claimed it (path.lock), make() -> save(tmp, out)
    -> renamed to path; else wait for the other process's file (wait=False: return None at once). So two
    processes can share the phases."""
    lock = path.with_name(path.name + ".lock")
    while not path.is_file():
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            if not _alive(lock):  # its process died mid-task: take the task over
                lock.unlink(missing_ok=True)
                continue
            if not wait:
                return None
            time.sleep(5)
            continue
        os.write(fd, str(os.getpid()).encode())
        os.close(fd)
        try:
            tmp = path.with_name(path.stem + ".tmp" + path.suffix)
            save(tmp, make())
            tmp.replace(path)
        finally:
            lock.unlink(missing_ok=True)
    return load(path)


def _alive(lock: Path) -> bool:
    """Whether the process whose pid the lock holds still runs (a lock without a pid counts as alive)."""
    try:
        pid = int(lock.read_text() or "0")
    except (OSError, ValueError):
        return True
    if pid <= 0:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def cached_json(path: Path, make, wait: bool = True):
    return claimed(path, make, lambda tmp, out: tmp.write_text(json.dumps(out)), lambda p: json.loads(p.read_text()),
                   wait)


def cached_npz(path: Path, make, wait: bool = True) -> dict:
    def load(p):
        with np.load(p) as z:
            return {k: z[k] for k in z.files}
    return claimed(path, make, lambda tmp, out: np.savez(tmp, **out), load, wait)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--rounds", type=int, default=1, help="DAgger rounds after the fit to the teacher's own states")
    ap.add_argument("--round-episodes", type=int, default=20, help="training episodes the student flies per round")
    ap.add_argument("--fit-epochs", type=int, default=60)
    ap.add_argument("--finetune-episodes", type=int, default=500, help="RL episodes of the fine-tuning (0: none)")
    ap.add_argument("--bc-weight", type=float, default=1.0, help="η of the fine-tuning's denoising term")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--train-episodes", type=int, default=None, help="the first N training episodes (default: all)")
    ap.add_argument("--test-episodes", type=int, default=None, help="the first N test episodes (default: all)")
    ap.add_argument("--out", default="distil", help="results/<out>.json, .md; a name other than distil caches apart")
    ap.add_argument("--recompute-labels", action="store_true",
                    help="label from scratch even where results/<out>_labels.npz holds the labels of these settings")
    args = ap.parse_args(argv)
    for name, v, lo in (("--rounds", args.rounds, 0), ("--round-episodes", args.round_episodes, 1),
                        ("--fit-epochs", args.fit_epochs, 1), ("--finetune-episodes", args.finetune_episodes, 0)):
        if v < lo:
            ap.error(f"{name}={v} must be >= {lo}")
    runtime.configure(args.threads, seed=0)
    params, root = P.load(), project_root()
    data = root / "data"
    run = params["planner_runs"]["madp-stage1-s0"]
    rp, pl = run_params(params, run), params["planning"]
    split = {s: np.asarray(D.load_split(input_dir(data, "dataset"), s, params).maps)[:n]
             for s, n in (("train", args.train_episodes), ("test", args.test_episodes))}
    cache = data / "teacher_distillation" / args.out
    cache.mkdir(parents=True, exist_ok=True)
    env_tr, env_te = (make_env(rp, split[s], "stage1", data) for s in ("train", "test"))
    t0, out = time.perf_counter(), {"settings": {**vars(args), "profile": params["profile"],
                                                 "train_episodes": len(split["train"]),
                                                 "test_episodes": len(split["test"]), "repeats": pl["repeats"]}}

    def log(msg):
        print(f"[{(time.perf_counter() - t0) / 60:6.1f} min] {msg}", flush=True)

    if not args.recompute_labels:  # the committed labels of a run with these settings: no oracle runs again
        seeded = seed_cache(cache, HERE / "results" / f"{args.out}_labels.npz", HERE / "results" / f"{args.out}.json",
                            out["settings"])
        log(f"labels from the committed results/{args.out}_labels.npz: {seeded} files" if seeded is not None else
            "no committed labels of these settings: the oracles label from scratch")

    # 1. the open loop and the yardsticks
    search = np.arange(min(pl["open_loop_episodes"], len(split["train"])))
    ol = np.asarray(cached_json(cache / "open_loop_moves.json",
                                lambda: search_open_loop(env_tr, search, progress=True).tolist()), np.int64)
    # the test yardsticks (the next-slot oracle: results/metrics/planning.json) and 2. round 0, the teacher's own
    # trajectories on every training episode (10 per file): tasks a second process can share
    teacher = PresentFieldOracle()
    yard_planners = (OpenLoop(ol), PresentFieldOracle())

    def yardstick(planner):
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in score(planner, env_te, 1, pl["seed"]).items()}

    def teacher_on(eps):
        res = evaluate_planner(teacher, env_tr, eps, 1, pl["seed"], progress=True)
        traj = res["trajectories"][0]
        return {"episodes": eps, "trajectories": traj, "moves": np.diff(traj, axis=1),
                "teacher_cumulative_mse": res["cumulative_mse"][0]}

    chunks = np.array_split(np.arange(len(split["train"])), -(-len(split["train"]) // 10))
    tasks = [(cache / f"yardstick_{p.slug}.json", cached_json, lambda p=p: yardstick(p)) for p in yard_planners] + \
            [(cache / f"labels_round0_part{k}.npz", cached_npz, lambda k=k: teacher_on(chunks[k])) for k in range(len(chunks))]
    for path, how, make in tasks:  # the unclaimed tasks, then (waiting for) the other process's
        how(path, make, wait=False)
    for path, how, make in tasks:
        how(path, make)
    yard = {}
    for p in yard_planners:
        r = cached_json(cache / f"yardstick_{p.slug}.json", None)
        yard[p.slug] = {k: r[k] for k in ("cumulative_mse_db2", "per_episode_db2")}
        log(f"{p.name}: {r['cumulative_mse_db2']:.2f} dB²")
    out["yardsticks"] = yard
    parts0 = [cached_npz(cache / f"labels_round0_part{k}.npz", None) for k in range(len(chunks))]
    round0 = {key: np.concatenate([p[key] for p in parts0]) for key in parts0[0]}
    out["teacher_on_training"] = {"cumulative_mse_db2": float(round0["teacher_cumulative_mse"].mean()),
                                  "episodes": int(len(round0["episodes"]))}
    log(f"round 0: the teacher on {len(round0['episodes'])} training episodes, "
        f"{out['teacher_on_training']['cumulative_mse_db2']:.2f} dB² there")

    cenv_tr, cenv_te = CorrectionEnv(env_tr, ol), CorrectionEnv(env_te, ol)
    cfg0 = config_for(params, run)
    pool_factor = cfg0.pool
    shapes = pooled_shapes(cenv_tr, pool_factor)  # once: the student's input shapes

    def dataset(parts) -> dict:
        """(episodes, trajectories, teacher moves) parts -> the student's BC data (u: the teacher's corrections)."""
        got = {"o": [], "c": [], "u": []}
        for eps, traj, moves in parts:
            for k in range(0, len(eps), 20):
                s = states_of(cenv_tr, eps[k:k + 20], traj[k:k + 20], pool_factor)
                base = s["base"].reshape(-1, *s["base"].shape[1:])
                u = (moves[k:k + 20].reshape(-1, *moves.shape[2:]) / env_tr.max_move - base) / SCALE
                got["o"].append(s["o"]), got["c"].append(s["c"]), got["u"].append(u.astype(np.float32))
        return {k: np.concatenate(v) for k, v in got.items()}

    out["seeds"], labels_out = {}, {"round0_trajectories": round0["trajectories"].astype(np.int8),
                                    "round0_teacher_cumulative_mse": round0["teacher_cumulative_mse"].astype(np.float64),
                                    "open_loop_moves": ol.astype(np.int8)}

    def one_seed(seed):
        cfg = replace(cfg0, seed=seed)
        parts = [(round0["episodes"], round0["trajectories"], round0["moves"])]
        rows, rng = [], np.random.default_rng([seed, 44])
        for rnd in range(args.rounds + 1):
            agent = MADDPG(cfg, *shapes, env_tr.n_uavs)
            bc = dataset(parts)
            curve = fit_student(agent, bc, args.fit_epochs, seed)
            student = LearnedPlanner(agent, "distilled MADP", "distilled")
            r = score(student, cenv_te, pl["repeats"], pl["seed"])
            rows.append({"round": rnd, "states": int(len(bc["u"])), "fit_loss_last": curve[-1],
                         "cumulative_mse_db2": r["cumulative_mse_db2"], "std_over_repeats": r["std_over_repeats"]})
            log(f"seed {seed}, DAgger round {rnd}: {len(bc['u'])} states, BC loss {curve[-1]:.3f}, "
                f"test {r['cumulative_mse_db2']:.2f} dB²")
            if rnd == args.rounds:
                break
            eps = rng.choice(len(split["train"]), args.round_episodes, replace=False)
            path = cache / f"labels_seed{seed}_round{rnd + 1}.npz"
            if not path.is_file():
                lab = Labelled(student, teacher)
                res = evaluate_planner(lab, cenv_tr, eps, 1, seed, progress=True)
                np.savez(path.with_name(path.stem + ".tmp.npz"), episodes=eps, trajectories=res["trajectories"][0],
                         moves=np.stack(lab.labels, axis=1))
                path.with_name(path.stem + ".tmp.npz").replace(path)
            with np.load(path) as z:
                parts.append((z["episodes"], z["trajectories"], z["moves"]))
        entry = {"dagger": rows, "distilled_db2": rows[-1]["cumulative_mse_db2"]}
        if args.finetune_episodes:
            ck = cache / f"finetune_seed{seed}.pt"
            cfg_ft = replace(cfg, episodes=args.finetune_episodes, bc_weight=args.bc_weight)
            trainer = Trainer(cenv_tr, np.arange(len(split["train"])), cfg_ft, meta={"study": "teacher_distillation"})
            ft = TeacherBC(cfg_ft, trainer.obs_shape, trainer.state_shape, trainer.n_agents)
            ft.set_teacher(bc, seed)
            for k in ("actor", "actor_t"):
                getattr(ft, k).load_state_dict(agent.actor.state_dict())
            trainer.agent = ft
            trainer.train(checkpoint=ck, checkpoint_every=10, desc=f"fine-tune (seed {seed})")
            r = score(LearnedPlanner(trainer.agent, "fine-tuned", "finetuned"), cenv_te, pl["repeats"], pl["seed"])
            entry.update(finetuned_db2=r["cumulative_mse_db2"], finetune_std_over_repeats=r["std_over_repeats"],
                         finetune_train_s=trainer.train_s)
            log(f"seed {seed}, fine-tuned ({args.finetune_episodes} episodes): {r['cumulative_mse_db2']:.2f} dB²")
        return entry

    for seed in args.seeds:  # a second process takes the seeds this one has not
        cached_json(cache / f"seed{seed}.json", lambda seed=seed: one_seed(seed), wait=False)
    for seed in args.seeds:
        entry = cached_json(cache / f"seed{seed}.json", None)
        out["seeds"][str(seed)] = entry
        for rnd in range(1, args.rounds + 1):
            with np.load(cache / f"labels_seed{seed}_round{rnd}.npz") as z:
                labels_out[f"seed{seed}_round{rnd}_trajectories"] = z["trajectories"].astype(np.int8)
                labels_out[f"seed{seed}_round{rnd}_moves"] = z["moves"].astype(np.int8)
                labels_out[f"seed{seed}_round{rnd}_episodes"] = z["episodes"].astype(np.int16)
    out["this_run_min"] = (time.perf_counter() - t0) / 60  # this call only: the cached phases cost it nothing
    write(out, labels_out, args.out)


SEEDED_SETTINGS = ("train_episodes", "test_episodes", "rounds", "round_episodes", "profile")


def seed_cache(cache: Path, labels: Path, result: Path, settings: dict) -> int | None:
    """Write into `cache` the label files a committed run holds (`labels`, its `result` for the settings), where the
    cache lacks them: the open-loop moves, round 0's parts (10 episodes each) and each seed's DAgger rounds. The
    oracles, the costly part, then run again only for what they hold not; the yardsticks' test scores come from
    `result`. None where no committed run of the same
    SEEDED_SETTINGS is there; else the number of files written."""
    if not (labels.is_file() and result.is_file()):
        return None
    committed = json.loads(result.read_text())
    done = committed.get("settings", {})
    if any(done.get(k) != settings.get(k) for k in SEEDED_SETTINGS):
        return None
    with np.load(labels) as z:
        got = {k: z[k] for k in z.files}
    if "round0_teacher_cumulative_mse" not in got or "open_loop_moves" not in got:
        return None  # written before these were kept
    written = 0

    def put(path: Path, save):
        nonlocal written
        if not path.is_file():
            tmp = path.with_name(path.stem + ".tmp" + path.suffix)
            save(tmp)
            tmp.replace(path)
            written += 1

    put(cache / "open_loop_moves.json", lambda t: t.write_text(json.dumps(got["open_loop_moves"].astype(int).tolist())))
    for slug, y in committed.get("yardsticks", {}).items():  # their test scores (what the study reads of them)
        put(cache / f"yardstick_{slug}.json", lambda t, y=y: t.write_text(json.dumps(y)))
    traj = got["round0_trajectories"].astype(np.int64)
    for k, eps in enumerate(np.array_split(np.arange(len(traj)), -(-len(traj) // 10))):
        put(cache / f"labels_round0_part{k}.npz", lambda t, eps=eps: np.savez(
            t, episodes=eps, trajectories=traj[eps], moves=np.diff(traj[eps], axis=1),
            teacher_cumulative_mse=got["round0_teacher_cumulative_mse"][eps]))
    for key in got:
        if key.endswith("_episodes") and key.startswith("seed"):
            stem = key[: -len("_episodes")]
            put(cache / f"labels_{stem}.npz", lambda t, stem=stem: np.savez(
                t, episodes=got[f"{stem}_episodes"].astype(np.int64),
                trajectories=got[f"{stem}_trajectories"].astype(np.int64), moves=got[f"{stem}_moves"].astype(np.int64)))
    return written


def pooled_shapes(env, factor: int) -> tuple[tuple, tuple]:
    """(one agent's pooled observation [K, C, h, w], the pooled state [K, C_s, h, w]) of `env` (resets episode 0)."""
    env.reset([0])
    return pool(env.observations(), factor).shape[2:], pool(env.state(), factor).shape[1:]


def summary(out: dict) -> dict:
    """Means and stds over seeds, and the acceptance test: beats the open loop by more than 2 std (over seeds)."""
    seeds = out["seeds"].values()
    ol = out["yardsticks"]["open_loop"]["cumulative_mse_db2"]
    res = {}
    for key in ("distilled_db2", "finetuned_db2"):
        v = np.array([s[key] for s in seeds if key in s])
        if len(v):
            m, sd = float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0
            res[key] = {"mean": m, "std": sd, "seeds": len(v), "beats_open_loop_by_2_std": bool(ol - m > 2 * sd)}
    return res


def write(out: dict, labels: dict, name: str) -> None:
    res_dir = HERE / "results"
    res_dir.mkdir(exist_ok=True)
    out["summary"] = summary(out)
    tmp = res_dir / f"{name}.json.tmp"
    tmp.write_text(json.dumps(out, indent=1))
    tmp.replace(res_dir / f"{name}.json")
    np.savez_compressed(res_dir / f"{name}_labels.tmp.npz", **labels)
    (res_dir / f"{name}_labels.tmp.npz").replace(res_dir / f"{name}_labels.npz")
    y, s = out["yardsticks"], out["summary"]
    rows = [{"policy": "Open loop (best fixed moves)", "cumulative MSE (dB²)": num(y["open_loop"]["cumulative_mse_db2"])},
            {"policy": "Present-field oracle (teacher, ground truth)",
             "cumulative MSE (dB²)": num(y["present_oracle"]["cumulative_mse_db2"])},
]
    for key, label in (("distilled_db2", "Distilled MADP (DAgger)"), ("finetuned_db2", "Distilled, then fine-tuned (BC + Q)")):
        if key in s:
            rows.append({"policy": f"{label}, {s[key]['seeds']} seeds",
                         "cumulative MSE (dB²)": f"{num(s[key]['mean'])} ± {num(s[key]['std'])}"})
    (res_dir / f"{name}.md").write_text("# Teacher distillation (written by distil.py)\n\n" + "\n".join(md_table(rows)) + "\n")
    print(f"wrote {rel(res_dir / (name + '.json'))}, .md and {rel(res_dir / (name + '_labels.npz'))}")


if __name__ == "__main__":
    main()
