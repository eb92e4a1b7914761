"""Queue more training runs as DVC experiments, to run them in parallel or on other machines.

    python -m laeutils.pipeline.queue --seeds 1 2 --ablation          # one experiment per (ablation run, seed)
    python -m laeutils.pipeline.queue --seeds 1 --runs madp-u1-s0     # a seed of named runs
    python -m laeutils.pipeline.queue --seeds 1 --ablation --dry-run  # print the commands only
    python -m laeutils.pipeline.queue --seeds 1 --ablation --stage ablations   # reproduce only up to notebook 10
    dvc queue start -j 2                                     # then: N workers on this machine
    dvc queue status; dvc exp show                           # follow them, compare their metrics
    dvc exp apply <name>                                     # bring one into the workspace

Each experiment adds one `planner_runs` entry, a copy of an existing run with another seed, through DVC's
`-S '+planner_runs.<name>={...}'` override, so the queued workspace trains exactly that run (the DVC stage
train_planner@<name>) and reruns what depends on it (notebooks 08, 10, the summary); the experiment name is
the run's. `--stage ablations` makes each experiment reproduce only what that stage needs (its new run and
notebook 10, not 08 and the summary). Nothing here runs a stage itself.
"""
from __future__ import annotations

import argparse
import re
import shlex
import subprocess
import sys

from laeutils.core import params as P


def seed_name(name: str, seed: int) -> str:
    """The run name for another seed: a trailing -s<k> is replaced, else -s<seed> is appended."""
    return re.sub(r"-s\d+$", "", name) + f"-s{seed}"


def override(name: str, run: dict) -> str:
    """DVC's (Hydra's) override that appends one planner_runs entry: +planner_runs.<name>={key:value,...}."""
    def value(v):
        return "null" if v is None else str(v)
    return f"+planner_runs.{name}={{" + ",".join(f"{k}:{value(v)}" for k, v in run.items()) + "}"


def commands(params: dict, runs: list[str], seeds: list[int], stage: str | None = None) -> list[list[str]]:
    """`dvc exp run --queue` commands, one per (run, seed) not already in planner_runs; unknown runs are an error.
    `stage`: a dvc.yaml stage the experiment reproduces up to (and no further); None: the whole pipeline."""
    existing = params["planner_runs"]
    out = []
    for name in runs:
        if name not in existing:
            raise ValueError(f"run {name!r} is not in planner_runs: one of {list(existing)}")
        for seed in seeds:
            new = seed_name(name, seed)
            spec = {**existing[name], "seed": seed}
            if any(r == spec for r in existing.values()):
                continue  # already a run of the profile
            out.append(["dvc", "exp", "run", "--queue", "-n", new, "-S", override(new, spec), *([stage] if stage else [])])
    return out


def ablation_runs(params: dict) -> list[str]:
    """The runs of notebook 10's sweeps (laeutils.planning.ablations.ablation_configs), each configuration's first."""
    # imported on use: the ablation sweep pulls in torch, which the other commands of this CLI never need
    from laeutils.planning.ablations import ablation_configs

    configs = ablation_configs(params)
    return list(dict.fromkeys(runs[0] for found in configs.values() for _, _, runs in found))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m laeutils.pipeline.queue", description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", required=True, help="seeds to add (integers >= 0)")
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--runs", nargs="+", help="planner_runs entries to copy with the new seeds")
    group.add_argument("--ablation", action="store_true", help="every configuration of the ablation (notebook 10)")
    ap.add_argument("--params", default=None, help="params file (default: the project's params.yaml)")
    ap.add_argument("--stage", default=None, help="reproduce only up to this dvc.yaml stage (e.g. ablations)")
    ap.add_argument("--dry-run", action="store_true", help="print the commands, queue nothing")
    args = ap.parse_args(argv)
    if any(s < 0 for s in args.seeds):
        ap.error(f"--seeds {args.seeds}: seeds must be integers >= 0")
    params = P.load(args.params)
    cmds = commands(params, ablation_runs(params) if args.ablation else args.runs, args.seeds, args.stage)
    for cmd in cmds:
        print(shlex.join(cmd))
        if not args.dry_run:
            subprocess.run(cmd, check=True)
    print(f"{len(cmds)} experiment(s) {'to queue' if args.dry_run else 'queued'}; "
          "run them with `dvc queue start -j N`, follow with `dvc queue status`, compare with `dvc exp show`")
    return 0


if __name__ == "__main__":
    sys.exit(main())
