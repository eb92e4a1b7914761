"""Wall time of the ablation's training runs one after another (`dvc repro`) and as queued DVC experiments
run `-j J` at a time on this machine.

    .venv/bin/python benchmarks/ablation_queue.py --jobs 2 --seed 1   # after `dvc repro`, on a committed workspace
    .venv/bin/python benchmarks/ablation_queue.py --sequential-only   # only the first number, no queue

Sequential: the wall time of the ablation's train_planner stages as `dvc repro` ran them one after another
(results/timings/07_planner_<run>.json: training and evaluation, 2 threads). Parallel: queues the same
configurations with another seed (python -m laeutils.pipeline.queue), runs `dvc queue start -j J` with LAE_THREADS =
cores / J, and times until the queue is empty; each experiment also reruns what depends on its run (notebooks
08, 10, the summary: seconds, their results cached) and checks out the workspace. The experiments stay in
`dvc exp show` (seed --seed of every configuration). Writes results/benchmarks/ablation_queue.json.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time

from harness import parser, save, setup

from laeutils.core import io
from laeutils.pipeline.queue import ablation_runs, commands


def main(argv=None) -> None:
    ap = parser(__doc__)
    ap.add_argument("--jobs", type=int, default=2, help="queue workers (default 2)")
    ap.add_argument("--seed", type=int, default=1, help="the seed the queued runs get (default 1)")
    ap.add_argument("--sequential-only", action="store_true", help="record the sequential time only")
    args = ap.parse_args(argv)
    params, root = setup(args)  # this process only reads; the queued experiments get LAE_THREADS below
    runs = ablation_runs(params)
    times = {r: io.load_json(root / "results" / "timings" / f"07_planner_{r}.json") for r in runs}
    out = {"profile": params["profile"], "cores": os.cpu_count(), "runs": runs,
           "sequential": {"threads": next(iter(times.values()))["threads"],
                          "wall_s": sum(t["from_scratch_s"] for t in times.values()),
                          "per_run_s": {r: t["from_scratch_s"] for r, t in times.items()},
                          "how": "dvc repro, one train_planner stage after another (training + test evaluation)"}}
    if not args.sequential_only:
        cmds = commands(params, runs, [args.seed])
        threads = max(1, (os.cpu_count() or 1) // args.jobs)
        env = {**os.environ, "LAE_THREADS": str(threads),  # jobs x threads = cores: more oversubscribes them
               **{v: str(threads) for v in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")}}
        for cmd in cmds:
            subprocess.run(cmd, cwd=root, check=True, env=env)
        start = time.perf_counter()
        subprocess.run(["dvc", "queue", "start", "-j", str(args.jobs)], cwd=root, check=True, env=env)
        restarts = 0
        while True:
            status = subprocess.run(["dvc", "queue", "status"], cwd=root, capture_output=True, text=True).stdout
            if "Queued" not in status and "Running" not in status:
                break
            if "Running" not in status and "0 active" in status:  # workers stop early (treeverse/dvc#10562)
                subprocess.run(["dvc", "queue", "start", "-j", str(args.jobs)], cwd=root, check=True, env=env)
                restarts += 1
            time.sleep(10)
        out["parallel"] = {"jobs": args.jobs, "threads_per_job": threads, "experiments": len(cmds),
                           "wall_s": time.perf_counter() - start, "succeeded": status.count("Success"),
                           "worker_restarts": restarts,
                           "how": f"dvc exp run --queue (seed {args.seed}) + dvc queue start -j {args.jobs}, "
                                  "LAE_THREADS per worker; includes each experiment's checkout and downstream stages"}
        out["speedup"] = out["sequential"]["wall_s"] / out["parallel"]["wall_s"]
    save("ablation_queue.json", out)
    print(out)


if __name__ == "__main__":
    sys.exit(main())
