"""Training speed levers for RecMAE and the AE on this CPU, and whether the faster ones keep the accuracy.

    .venv/bin/python benchmarks/reconstruction_training.py [--steps 20] [--accuracy]

Speed (always): seconds per training step on real training slots (forward, backward, AdamW) for the
configured model (params.yaml), the fastest of `--rounds` interleaved rounds, under each lever: fp32 at run.threads
(the reference), fp32 at 1 thread,
bf16 autocast (torch.autocast("cpu", dtype=torch.bfloat16)), 4x the batch (learning rate x2, square-root
scaling), both, and torch.compile; seconds per epoch = steps per epoch x step time.

Accuracy (--accuracy): every lever at least MIN_SPEED_UP (1.1x) faster per epoch than the reference that
changes the arithmetic (bf16, batch) trains the configured model for the configured epochs, seed as configured, into a temporary
folder; the test MSE at every ρ (the evaluation masks of Table II) is compared with the reference, the
pipeline's own checkpoint (data/recmae, data/ae). The verdict uses the training-seed spread of notebook 12
(results/studies/metrics/training_seeds.json) where it exists: a lever keeps the accuracy when its MSE is at most
2 training-seed stds above the reference at every ρ (one seed per lever: a screen, not a proof). Threads and compile
change only the order of float
operations, so they are timed, not retrained.

Writes results/benchmarks/reconstruction_training.json. Not part of the tests.
"""
from __future__ import annotations

import contextlib
import copy
import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from harness import machine, parser, save, setup, split

from laeutils.core.paths import project_root, rel
from laeutils.core.progress import bar
from laeutils.pipeline import runtime
from laeutils.reconstruction import evaluation as E
from laeutils.reconstruction.ae import AEReconstructor, CompletionAE, ae_input, train_ae
from laeutils.reconstruction.learned import Normaliser, random_pixel_masks
from laeutils.reconstruction.recmae import RecMAE
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor, recmae_loss, train_recmae

MODELS = {"recmae": "RecMAE", "ae": "AE"}
MIN_SPEED_UP = 1.10  # below this a lever is within the rounds' drift on this machine: not worth retraining for


def levers(params: dict, section: str) -> list[dict]:
    """The levers timed for one model: name, threads, bf16, batch size, learning rate, compile."""
    s, threads = params[section], runtime.threads_for(params)
    big = 4 * s["batch_size"]
    ref = {"threads": threads, "bf16": False, "batch_size": s["batch_size"], "lr": s["lr"], "compile": False}
    rows = [("fp32 (reference)", {}), ("fp32, 1 thread", {"threads": 1}), ("bf16 autocast", {"bf16": True}),
            (f"batch {big}, lr x2", {"batch_size": big, "lr": 2 * s["lr"]}),
            (f"bf16 + batch {big}, lr x2", {"bf16": True, "batch_size": big, "lr": 2 * s["lr"]}),
            ("torch.compile", {"compile": True})]
    return [{"lever": name, **ref, **over} for name, over in rows]


def autocast(on: bool):
    return torch.autocast("cpu", dtype=torch.bfloat16) if on else contextlib.nullcontext()


@contextlib.contextmanager
def autocast_each_forward(cls, on: bool):
    """Run every forward of `cls` in its own bf16 autocast region while inside this context.

    One autocast region around a whole training loop is wrong: autocast caches the bf16 copies of the
    weights until its outermost region exits, so every step would see the initial weights (we measured a
    loss frozen at its first value). A region per forward call re-casts the updated weights each step."""
    if not on:
        yield
        return
    plain = cls.forward

    def forward(self, *args, **kw):
        with torch.autocast("cpu", dtype=torch.bfloat16):
            return plain(self, *args, **kw)

    cls.forward = forward
    try:
        yield
    finally:
        cls.forward = plain


def step_seconds(params: dict, section: str, lever: dict, slots: torch.Tensor, steps: int) -> float:
    """Median seconds of one training step (after 10 warm-up steps) under `lever`."""
    torch.set_num_threads(lever["threads"])
    torch.manual_seed(0)
    model = RecMAE.from_params(params) if section == "recmae" else CompletionAE.from_params(params)
    fwd = torch.compile(model) if lever["compile"] else model
    opt = torch.optim.AdamW(model.parameters(), lr=lever["lr"])
    gen, bs, ratio = torch.Generator().manual_seed(0), lever["batch_size"], params["recmae"]["train_sensing_ratio"]
    times = []
    for i in range(steps + 10):
        idx = torch.arange(i * bs, (i + 1) * bs) % len(slots)
        t0 = time.perf_counter()
        with autocast(lever["bf16"]):
            if section == "recmae":
                loss, _ = recmae_loss(fwd, slots, idx, gen, ratio, params["recmae"]["r_patch"], 1.0)
            else:
                target = slots[idx]
                mask = random_pixel_masks(bs, target.shape[-2:], ratio, gen)
                loss = ((fwd(ae_input(target, mask)) - target) ** 2).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        times.append(time.perf_counter() - t0)
    return float(np.median(times[10:]))


def mse_by_rho(params: dict, rec, test_slots: np.ndarray) -> dict[float, float]:
    """{ρ: test MSE dB²} of a reconstructor on Table II's evaluation masks (mean over mask seeds)."""
    ev = params["evaluation"]
    return {r["rho"]: r["mse_db2"] for r in E.summarise(E.evaluate(rec, test_slots, ev["sensing_ratios"], ev["mask_seeds"]))}


def evaluate(params: dict, section: str, model, norm, test_slots: np.ndarray) -> dict[float, float]:
    bs = params["evaluation"]["batch_size"]
    rec = (RecMAEReconstructor(model, norm, r_patch=params["recmae"]["r_patch_inference"], batch_size=bs)
           if section == "recmae" else AEReconstructor(model, norm, bs))
    return mse_by_rho(params, rec, test_slots)


def reference_accuracy(params: dict, section: str, test_slots: np.ndarray) -> dict[float, float]:
    """Test MSE of the pipeline's own checkpoint (the fp32 reference)."""
    path = project_root() / "data" / section / "checkpoint.pt"
    cls = RecMAEReconstructor if section == "recmae" else AEReconstructor
    kw = {"r_patch": params["recmae"]["r_patch_inference"]} if section == "recmae" else {}
    return mse_by_rho(params, cls.from_checkpoint(path, batch_size=params["evaluation"]["batch_size"], **kw), test_slots)


def train_with_lever(params: dict, section: str, lever: dict, train_slots: np.ndarray, folder: Path):
    p = copy.deepcopy(params)
    p[section].update(batch_size=lever["batch_size"], lr=lever["lr"])
    torch.set_num_threads(lever["threads"])
    t0 = time.perf_counter()
    cls, fn = (RecMAE, train_recmae) if section == "recmae" else (CompletionAE, train_ae)
    with autocast_each_forward(cls, lever["bf16"]):
        model, norm, history = fn(p, train_slots, folder / f"{section}.pt")
    return model, norm, time.perf_counter() - t0


def training_seed_std() -> dict:
    """{model: {"rho_10": {"training_seed_std": dB², ...}}} from notebook 12's metrics ({} before it has run)."""
    path = project_root() / "results" / "studies" / "metrics" / "training_seeds.json"
    if not path.exists():
        return {}
    return json.loads(path.read_text()).get("spread", {})


def verdicts(out: dict) -> None:
    """Mark each lever's accuracy against the reference with the training-seed spread (when it exists)."""
    spread = training_seed_std()
    refs = {r["model"]: r["mse_db2"] for r in out["accuracy"] if r["lever"] == "fp32 (reference)"}
    for row in out["accuracy"]:
        if row["lever"] == "fp32 (reference)":
            continue
        ref, std = refs[row["model"]], spread.get(row["model"], {})
        row["delta_db2"] = {r: row["mse_db2"][r] - ref[r] for r in ref}
        row["training_seed_std_db2"] = {r: std.get(f"rho_{round(100 * float(r))}", {}).get("training_seed_std") for r in ref}
        row["not_worse_by_2_std"] = {r: None if row["training_seed_std_db2"][r] is None
                                     else row["delta_db2"][r] <= 2 * row["training_seed_std_db2"][r] for r in ref}
        row.pop("within_2_std", None)  # the two-sided rule of an earlier version: a lever better by 2 stds is no loss
        ok = list(row["not_worse_by_2_std"].values())
        row["keeps_accuracy"] = None if None in ok else all(ok)


def main(argv=None):
    ap = parser(__doc__)
    ap.add_argument("--steps", type=int, default=30, help="timed training steps per lever and round")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds over the levers (the fastest counts)")
    ap.add_argument("--accuracy", action="store_true", help="also train the faster levers and compare test MSE")
    ap.add_argument("--accuracy-only", action="store_true",
                    help="train and compare only, keeping the speed rows of the existing JSON")
    ap.add_argument("--verdict-only", action="store_true",
                    help="only re-judge the stored accuracy rows against the current training-seed spread")
    ap.add_argument("--models", nargs="+", default=list(MODELS), choices=list(MODELS))
    a = ap.parse_args(argv)
    params, root = setup(a)  # threads: --threads, else run.threads / LAE_THREADS; seeds 0
    path = root / "results" / "benchmarks" / "reconstruction_training.json"
    keep = a.accuracy_only or a.verdict_only
    if keep and not path.exists():
        raise SystemExit(f"{rel(path)} does not exist: run without --accuracy-only / --verdict-only first")
    out = json.loads(path.read_text()) if keep else {
        "machine": {**machine(), "threads": a.threads}, "profile": params["profile"], "steps": a.steps,
        "speed": [], "accuracy": []}
    if not a.verdict_only:
        train, test = (split(root, s, params) for s in ("train", "test"))
        train_slots, test_slots = np.asarray(train.slots), np.asarray(test.slots)
    if not keep:
        norm = Normaliser.fit(train_slots)
        slots_norm = torch.from_numpy((train_slots.astype(np.float32) - norm.mean_dbm) / norm.std_db)
        out["rounds"] = a.rounds
        for section in a.models:
            # interleaved rounds, the fastest round per lever: this machine's step times drift by up to 40 % over
            # minutes (shared host), and a drift must not read as a lever's effect
            times, errors = {}, {}
            for _ in bar(range(a.rounds), desc=f"{MODELS[section]} rounds"):
                for lever in levers(params, section):
                    if lever["lever"] in errors:
                        continue
                    try:
                        times.setdefault(lever["lever"], []).append(step_seconds(params, section, lever, slots_norm, a.steps))
                    except Exception as e:  # torch.compile needs a C++ compiler; report, do not stop
                        errors[lever["lever"]] = f"{type(e).__name__}: {str(e)[:200]}"
            ref_epoch = None
            for lever in levers(params, section):
                if lever["lever"] in errors:
                    out["speed"].append({"model": MODELS[section], **lever, "error": errors[lever["lever"]]})
                    continue
                s, spread = min(times[lever["lever"]]), max(times[lever["lever"]]) / min(times[lever["lever"]])
                epoch_s = s * math.ceil(len(train_slots) / lever["batch_size"])
                ref_epoch = ref_epoch or epoch_s
                row = {"model": MODELS[section], **lever, "step_s": s, "epoch_s": epoch_s, "speed_up": ref_epoch / epoch_s,
                       "slowest_round_over_fastest": spread}
                out["speed"].append(row)
                print(f"{MODELS[section]:7s} {lever['lever']:28s} {1e3 * s:7.1f} ms/step {epoch_s:6.1f} s/epoch "
                      f"x{row['speed_up']:.2f} (rounds spread x{spread:.2f})", flush=True)
        torch.set_num_threads(runtime.threads_for(params))
    if a.accuracy or a.accuracy_only:
        out["accuracy"] = []
        with tempfile.TemporaryDirectory() as tmp:
            for section in a.models:
                ref = reference_accuracy(params, section, test_slots)
                out["accuracy"].append({"model": MODELS[section], "lever": "fp32 (reference)",
                                        "mse_db2": {f"{r:g}": v for r, v in ref.items()}})
                for row in [r for r in out["speed"] if r["model"] == MODELS[section]]:
                    changes_math = row.get("bf16") or row.get("batch_size") != params[section]["batch_size"]
                    if row.get("error") or row["speed_up"] < MIN_SPEED_UP or not changes_math:
                        continue
                    folder = Path(tmp) / f"{section}_{len(out['accuracy'])}"
                    folder.mkdir()
                    lever = {k: row[k] for k in ("bf16", "batch_size", "lr")}
                    lever["threads"] = runtime.threads_for(params)
                    model, nrm, secs = train_with_lever(params, section, lever, train_slots, folder)
                    mse = evaluate(params, section, model, nrm, test_slots)
                    out["accuracy"].append({"model": MODELS[section], "lever": row["lever"], "train_s": secs,
                                            "threads": lever["threads"], "mse_db2": {f"{r:g}": v for r, v in mse.items()}})
                    print(f"{MODELS[section]} {row['lever']}: " + ", ".join(
                        f"ρ {r:.0%} {mse[r]:.3f} vs {ref[r]:.3f}" for r in ref) + f" (trained in {secs:.0f} s)", flush=True)
    verdicts(out)
    save(path.name, out)


if __name__ == "__main__":
    main()
