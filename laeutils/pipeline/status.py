"""`make status`: what `dvc status` says, in a few lines a person can read.

    python -m laeutils.pipeline.status           # "up to date", or which stages are stale and why, grouped
    python -m laeutils.pipeline.status --full    # also every changed path (dvc status, as DVC prints it)
    python -m laeutils.pipeline.status --headline   # then Table II and the planners (`make status`: at most 40 lines)
    python -m laeutils.pipeline.status --metrics [--diff REV]   # `dvc metrics show` (or diff) turned on its side (`make metrics`)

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

from laeutils.core.paths import project_root
from laeutils.pipeline import verify
from laeutils.reporting.summary import compact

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


def flatten(d: dict) -> dict[str, object]:
    """{"table_II": {"recmae": {"rho_10": x}}} -> {"table_II.recmae.rho_10": x} (verify's flattening, dotted)."""
    return {k.replace("/", "."): v for k, v in verify.flatten(d).items()}


def _order(key: str):
    """Sort keys as a reader reads them: ρ 10 / 5 / 3 % (densest first), numbers by value, the rest by name."""
    return [(0, -int(p[4:]), "") if p.startswith("rho_") and p[4:].isdigit() else (1, int(p), "") if p.isdigit()
            else (2, 0, p) for p in key.split(".")]


def metrics_view(values: dict, old: dict | None = None, width: int = WIDTH) -> str:
    """One metric per line (`dvc metrics show` prints one row per file: ~30 columns): key and value (dB² or
    cumulative dB²), and with `old` (a revision's values) the old value and the change."""
    flat = flatten(values)
    prev = flatten(old) if old is not None else None
    key_w = min(max(map(len, flat), default=0), width - 40)
    cell = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = [f"{'metric':<{key_w}}  {'value':>10}" + (f"  {'was':>10}  {'change':>10}" if prev is not None else "")]
    for k in sorted(flat, key=_order):
        line = f"{k[:key_w]:<{key_w}}  {cell(flat[k]):>10}"
        if prev is not None:
            was = prev.get(k)
            change = flat[k] - was if isinstance(flat[k], (int, float)) and isinstance(was, (int, float)) else None
            delta = "—" if change is None else f"{change:+.3g}" if change else "0"
            line += f"  {cell(was) if was is not None else '—':>10}  {delta:>10}"
        lines.append(line)
    return "\n".join(lines)


def dvc_metrics(rev: str | None = None) -> tuple[dict, dict | None]:
    """(values, or None) of the DVC metrics files (results/headline.json) as `dvc metrics show` reads them, and
    the values committed at git revision `rev` (the file is committed: `cache: false`)."""
    def merged(data: dict) -> dict:
        out = {}
        for entry in data.values():
            out.update(entry.get("data", {}))
        return out

    shown = dvc_json(run_dvc("metrics", "show", "--json"))
    now = merged(shown.get("", shown.get("workspace", {})).get("data", {}))
    if rev is None:
        return now, None
    then = subprocess.run(["git", "show", f"{rev}:results/headline.json"], capture_output=True, text=True)
    if then.returncode != 0:
        raise SystemExit(f"--diff {rev}: git has no results/headline.json at {rev!r} ({then.stderr.strip()})")
    return now, json.loads(then.stdout)


def run_dvc(*args: str) -> str:
    """The stdout of `dvc ARGS` run by this interpreter (the venv's dvc, found without PATH); its stderr raises."""
    res = subprocess.run([sys.executable, "-m", "dvc", *args], capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(res.stderr.strip() or f"dvc {' '.join(args)} failed")
    return res.stdout


def dvc_json(stdout: str) -> dict:
    """The JSON object of `dvc status --json`'s (or `dvc metrics show --json`'s) stdout, after any lines that
    precede it (a warning, a hint);
    text that holds no such object raises ValueError quoting its start."""
    start = stdout.find("{")
    if not stdout.strip():
        return {}
    try:
        return json.loads(stdout[start:]) if start >= 0 else json.loads(stdout)
    except json.JSONDecodeError as e:
        raise ValueError(f"`dvc status --json` printed no JSON object ({e}); it began {stdout[:120]!r}") from None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m laeutils.pipeline.status", description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="also print `dvc status` itself")
    ap.add_argument("--headline", action="store_true", help="then Table II and the planners (results/summary.md has all)")
    ap.add_argument("--metrics", action="store_true", help="only the DVC metrics, one per line (`make metrics`)")
    ap.add_argument("--diff", metavar="REV", help="with --metrics: beside their values at git revision REV")
    a = ap.parse_args(argv)
    if a.diff and not a.metrics:
        ap.error("--diff REV goes with --metrics")
    if a.metrics:
        print(metrics_view(*dvc_metrics(a.diff)))
        return 0
    res = subprocess.run([sys.executable, "-m", "dvc", "status", "--json"], capture_output=True, text=True)
    if res.returncode != 0:
        print(res.stderr.strip() or "dvc status failed", file=sys.stderr)
        return res.returncode
    print(render(classify(dvc_json(res.stdout))))
    if a.headline:
        print("\n" + compact(project_root() / "results", WIDTH))
    if a.full:
        subprocess.run([sys.executable, "-m", "dvc", "status"], check=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
