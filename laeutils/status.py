"""`make status`: what `dvc status` says, in a few lines a person can read.

    python -m laeutils.status           # "up to date", or which stages are stale and why, grouped
    python -m laeutils.status --full    # also every changed path (dvc status, as DVC prints it)
    python -m laeutils.status --headline   # then Table II and the planners (`make status`: at most 40 lines)

A stage is *stale* when its code, notebook, parameters or inputs changed since dvc.lock recorded it, and
*not built* when only its outputs are missing (a fresh clone has no data/: the project has no DVC remote).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import textwrap
from collections import Counter

STUDIES = ("planning_settings", "recmae_scaling", "training_seeds")  # `make studies`, beyond the paper


def classify(status: dict) -> dict[str, list[str]]:
    """{stage: reasons} from `dvc status --json`; reasons among 'code', 'notebook', 'params', 'inputs', 'command',
    'outputs missing', 'outputs modified'."""
    out = {}
    for stage, entries in status.items():
        reasons = set()
        for e in entries:
            if isinstance(e, str):
                reasons.add("command" if "command" in e else e)
                continue
            for path in e.get("changed deps", {}):
                reasons.add("code" if path.startswith("laeutils/") else "notebook" if path.startswith("notebooks/")
                            else "params" if path.startswith("params.yaml") else "inputs")
            for path, what in e.get("changed outs", {}).items():
                reasons.add("outputs missing" if what in ("deleted", "not in cache") else "outputs modified")
        out[stage] = sorted(reasons)
    return out


def _group(stages) -> str:
    """'recmae, baselines, train_planner@… ×17' (foreach stages counted, not listed)."""
    counts = Counter(s.split("@")[0] for s in stages)
    foreach = {s.split("@")[0] for s in stages if "@" in s}
    return ", ".join(f"{name}@… ×{n}" if name in foreach else name for name, n in counts.items())


def render(classes: dict[str, list[str]]) -> str:
    if not classes:
        return "Pipeline up to date: every stage matches dvc.lock (`make verify` compares the metrics with git)."
    main = {s: r for s, r in classes.items() if s.split("@")[0] not in STUDIES}
    studies = {s: r for s, r in classes.items() if s.split("@")[0] in STUDIES}
    lines = []
    if main:
        inputs = {s: [x for x in r if not x.startswith("outputs")] for s, r in main.items()}
        stale = [s for s, r in inputs.items() if r]
        missing_only = [s for s in main if s not in stale]
        lines.append(f"{len(main)} stage(s) of the main pipeline to run: `make repro`.")
        if stale:
            why = sorted({r for s in stale for r in inputs[s]})
            lines.append(f"  stale ({', '.join(why)} changed): {_group(stale)}")
        if missing_only:
            lines.append(f"  not built (outputs missing, e.g. a fresh clone's data/): {_group(missing_only)}")
    if studies:
        lines.append(f"The studies ({_group(studies)}) are stale or not built: `make studies` (minutes with the shipped "
                     "results, hours from scratch: docs/pipeline.md).")
    return "\n".join(textwrap.fill(ln, WIDTH, subsequent_indent="    ") for ln in lines)


WIDTH = 120  # columns: every line `make status` prints fits a terminal of this width


def dvc_json(stdout: str) -> dict:
    """The JSON object of `dvc status --json`'s stdout, after any lines that precede it (a warning, a hint);
    text that holds no such object raises ValueError quoting its start."""
    start = stdout.find("{")
    if not stdout.strip():
        return {}
    try:
        return json.loads(stdout[start:]) if start >= 0 else json.loads(stdout)
    except json.JSONDecodeError as e:
        raise ValueError(f"`dvc status --json` printed no JSON object ({e}); it began {stdout[:120]!r}") from None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m laeutils.status", description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="also print `dvc status` itself")
    ap.add_argument("--headline", action="store_true", help="then Table II and the planners (results/summary.md has all)")
    a = ap.parse_args(argv)
    res = subprocess.run([sys.executable, "-m", "dvc", "status", "--json"], capture_output=True, text=True)
    if res.returncode != 0:
        print(res.stderr.strip() or "dvc status failed", file=sys.stderr)
        return res.returncode
    print(render(classify(dvc_json(res.stdout))))
    if a.headline:
        from laeutils.paths import project_root
        from laeutils.reporting.summary import compact

        print("\n" + compact(project_root() / "results", WIDTH))
    if a.full:
        subprocess.run([sys.executable, "-m", "dvc", "status"], check=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
