"""A 2-thread job beside a busy 1-thread neighbour, under OpenMP's default wait policy and PASSIVE (issue 25 item 3).

    .venv/bin/python benchmarks/thread_neighbour.py [--steps 6]

The job is RecMAE training steps (cpu profile, batch 4) at 2 threads, each case in a fresh process so that
OMP_WAIT_POLICY takes effect: alone, and beside a neighbour process running 1-thread matrix products.
OpenMP threads that spin while they wait for a core starve when a neighbour holds it; PASSIVE threads sleep.
Writes results/benchmarks/thread_neighbour.json: seconds per step per case and the slowdown beside the
neighbour. Needs a quiet machine: run it with nothing else on the two cores.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time

from harness import parser, save, setup

from laeutils.core.paths import project_root

JOB = """
import time, torch
from laeutils.core import params as P
from laeutils.reconstruction.recmae import RecMAE
from laeutils.reconstruction.recmae_fit import recmae_loss
torch.set_num_threads({threads})
p = P.load(); torch.manual_seed(0)
m = RecMAE.from_params(p); opt = torch.optim.AdamW(m.parameters(), 1e-4)
x = torch.randn(4, p["dataset"]["frames_per_slot"], 64, 64); g = torch.Generator().manual_seed(0)
def step():
    loss, _ = recmae_loss(m, x, torch.arange(4), g, 0.1, 0.75, 1.0); opt.zero_grad(); loss.backward(); opt.step()
step()
t0 = time.perf_counter()
for _ in range({steps}): step()
print((time.perf_counter() - t0) / {steps})
"""
NEIGHBOUR = """
import numpy as np, time
a = np.random.rand(400, 400)
t_end = time.time() + 600
while time.time() < t_end:
    a = a @ a; a /= np.abs(a).max()
"""


def run_case(policy: str | None, neighbour: bool, steps: int, threads: int = 2) -> float:
    env = {**os.environ, **{v: str(threads) for v in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")}}
    env.pop("OMP_WAIT_POLICY", None)
    if policy:
        env["OMP_WAIT_POLICY"] = policy
    other = None
    if neighbour:
        other = subprocess.Popen([sys.executable, "-c", NEIGHBOUR],
                                 env={**env, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"})
        time.sleep(1.0)
    try:
        out = subprocess.run([sys.executable, "-c", JOB.format(steps=steps, threads=threads)], env=env, capture_output=True,
                             text=True, check=True, cwd=project_root())
        return float(out.stdout.strip().splitlines()[-1])
    finally:
        if other is not None:
            other.kill()
            other.wait()


def main(argv=None):
    ap = parser(__doc__, threads=2)  # the job's threads (the neighbour holds one core of two)
    ap.add_argument("--steps", type=int, default=6)
    args = ap.parse_args(argv)
    setup(args)
    out = {"job": f"RecMAE training step, cpu profile, batch 4, {args.threads} threads", "steps": args.steps,
           "cases": {}}
    for policy in (None, "PASSIVE"):
        name = policy or "default"
        alone, beside = run_case(policy, False, args.steps, args.threads), run_case(policy, True, args.steps, args.threads)
        out["cases"][name] = {"alone_s_per_step": alone, "beside_neighbour_s_per_step": beside,
                              "slowdown": beside / alone}
        print(name, out["cases"][name], flush=True)
    save("thread_neighbour.json", out)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
