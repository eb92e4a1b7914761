"""Do the regenerated metrics match the committed ones? (`make verify`)

    python -m laeutils.pipeline.verify                          # results/metrics and results/planners/*/metrics.json
                                                       # against git HEAD's copies
    python -m laeutils.pipeline.verify --committed DIR --results DIR   # metrics folders (their sibling planners/ too)

A rebuild on another CPU differs from the committed files in the last digits (float32 SIMD sums),
and training compounds that, so metrics are compared within tolerances by kind (`RULES`, first match
wins); timings are listed but never compared. Prints metric, committed, regenerated, tolerance, ok;
exits 1 on a mismatch, a missing metric or a missing file.
"""
from __future__ import annotations

import argparse
import fnmatch
import json
import subprocess
import sys
from pathlib import Path

from laeutils.core.io import load_json
from laeutils.core.paths import project_root

_RATIO = "a ratio of differences: amplifies the noise of both"
_RL = "RL training: float differences change the episodes it sees; compare the seed std"
# (pattern on "file:key/path", relative tolerance, absolute tolerance, why). None = not compared.
RULES = [
    ("*time*", None, None, "timing: depends on the machine"),
    ("*per_s", None, None, "a rate: depends on the machine"),
    ("*per_episode", None, None, "timing: depends on the machine"),
    ("planners/*:training/final_return", 0.25, 1e-3, _RL),
    ("planners/*:test/*", 0.25, 1e-3, _RL),
    ("*:*generation_s", None, None, "timing: depends on the machine"),
    ("*_std", 0.5, 0.05, "a spread over 3 seeds: noisy itself"),
    ("*:*/std", 0.5, 0.05, "a spread over repeats: noisy itself"),
    ("recmae.json:*", 0.10, 1e-3, "learned model: training compounds float32 differences across CPUs"),
    ("reconstruction.json:recmae/*", 0.10, 1e-3, "learned model"),
    ("reconstruction.json:recmae_tps/*", 0.10, 1e-3, "learned model"),
    ("reconstruction.json:ae/*", 0.10, 1e-3, "learned model (moved 5 % between two CPUs)"),
    ("planning_reconstructor.json:*/recmae_*", 0.10, 1e-3, "learned model"),
    ("*:*train_s", None, None, "timing: depends on the machine"),
    ("planning.json:*/room_captured", 0.25, 0.10, _RATIO),
    ("ablations.json:*/madp_room", 0.25, 0.10, _RATIO),
    ("planning_settings.json:*/oracle_share", 0.25, 0.10, _RATIO),
    ("*:*/madp*", 0.25, 1e-3, _RL),  # planning.json, ablations.json
    ("planning.json:*/cnn*", 0.25, 1e-3, _RL),
    ("*:*/seeds", 0.0, 0.0, "a count"),
    ("training_seeds.json:*margin_in_std", 0.5, 0.5, _RATIO),
    ("training_seeds.json:*", 0.10, 1e-3, "learned models"),
    ("recmae_scaling.json:*epochs_to_*", None, None, "an extrapolated crossing: exponential in the fit's noise (see its band)"),
    ("recmae_scaling.json:*", 0.25, 1e-3, "power laws fitted to learned models, extrapolated: amplify their noise"),
    *[(f"{f}.json:{under}{kind}/*", 0.10, 1e-3, "learned reward model") for kind in ("stage1", "tuned")
      for f, under in (("planning", ""), ("planning_heuristics", "*/"), ("ablations", "*/"), ("planning_settings", "*/"))],
    ("*", 1e-4, 1e-6, "deterministic given the data: float32 rounding only"),
]


def flatten(obj, prefix: str = "") -> dict:
    """{"a": {"b": 1}} -> {"a/b": 1}; lists of numbers become one entry per element."""
    out = {}
    if isinstance(obj, dict):
        for k, v in obj.items():
            out.update(flatten(v, f"{prefix}/{k}" if prefix else str(k)))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out.update(flatten(v, f"{prefix}[{i}]"))
    else:
        out[prefix] = obj
    return out


def rule_for(name: str):
    for pattern, rel, abs_, why in RULES:
        if fnmatch.fnmatchcase(name, pattern):
            return rel, abs_, why
    raise AssertionError(name)


def compare(committed: dict[str, dict], regenerated: dict[str, dict]) -> list[dict]:
    """Rows (metric, committed, regenerated, tolerance, ok) for every metric of every committed file."""
    rows = []
    for fname in sorted(committed):
        old = flatten(committed[fname])
        new = flatten(regenerated.get(fname, {})) if fname in regenerated else None
        for key, a in old.items():
            name = f"{fname}:{key}"
            rel, abs_, why = rule_for(name)
            if new is None or key not in new:  # a timing that left the file is no result lost (issue 43 item 7)
                rows.append({"metric": name, "committed": a, "regenerated": "missing",
                             "tolerance": "not compared" if rel is None else "", "ok": rel is None and new is not None})
                continue
            b = new[key]
            if rel is None:
                rows.append({"metric": name, "committed": a, "regenerated": b, "tolerance": "not compared", "ok": True})
                continue
            if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
                ok = abs(b - a) <= abs_ + rel * abs(a)
                tol = f"±({abs_:g} + {rel:g}·|x|)"
            else:
                ok, tol = a == b, "equal"
            rows.append({"metric": name, "committed": a, "regenerated": b, "tolerance": tol, "ok": bool(ok)})
        for key in sorted(set(new or {}) - set(old)):
            untimed = rule_for(f"{fname}:{key}")[0] is None
            rows.append({"metric": f"{fname}:{key}", "committed": "missing", "regenerated": new[key],
                         "tolerance": "not compared" if untimed else "", "ok": untimed})
    for fname in sorted(set(regenerated) - set(committed)):
        rows.append({"metric": fname, "committed": "missing", "regenerated": "(new file)", "tolerance": "", "ok": False})
    return rows


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def render(rows: list[dict], width: int = 100) -> str:
    """A table for a terminal of `width` columns (long metric names are shortened from the left)."""
    cols = (42, 12, 12, 22, 4)
    head = ["metric", "committed", "regenerated", "tolerance", "ok"]
    lines = ["  ".join(h.ljust(c) for h, c in zip(head, cols)).rstrip()]
    for r in rows:
        m = r["metric"] if len(r["metric"]) <= cols[0] else "…" + r["metric"][-(cols[0] - 1):]
        vals = [m, _fmt(r["committed"]), _fmt(r["regenerated"]), r["tolerance"], "ok" if r["ok"] else "FAIL"]
        lines.append("  ".join(v[:c].ljust(c) for v, c in zip(vals, cols)).rstrip()[:width])
    bad = sum(not r["ok"] for r in rows)
    lines.append(f"{len(rows)} metrics, {bad} mismatched" + ("" if bad else ": all within tolerance"))
    return "\n".join(lines)


PLANNERS = "planners"  # results/planners/<run>/metrics.json, named "planners/<run>/metrics.json"
STUDIES = "studies"  # results/studies/metrics: the studies (make studies: notebooks 09, 11, 12)


def load_dir(folder: Path) -> dict[str, dict]:
    """A metrics folder's *.json, and the per-run planner metrics of its sibling planners/ folder if there is one."""
    folder = Path(folder)
    out = {p.name: load_json(p) for p in sorted(folder.glob("*.json"))}  # strict: a file that is not JSON is named
    out.update({p.name: load_json(p) for p in sorted((folder.parent / STUDIES / folder.name).glob("*.json"))})
    runs = folder.parent / PLANNERS
    out.update({f"{PLANNERS}/{p.parent.name}/metrics.json": load_json(p) for p in sorted(runs.glob("*/metrics.json"))})
    return out


def _git(args: list[str], root: Path) -> str:
    """git's stdout; a failing git (an unknown ref, say) raises ValueError with git's own message."""
    res = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)
    if res.returncode != 0:
        raise ValueError(f"git {' '.join(args)} failed: {res.stderr.strip() or f'exit {res.returncode}'}")
    return res.stdout


def load_git(ref: str, folder: str, root: Path) -> dict[str, dict]:
    """load_dir of `folder` (results/metrics) as committed at `ref`."""
    planners, studies = str(Path(folder).parent / PLANNERS), str(Path(folder).parent / STUDIES / Path(folder).name)
    if subprocess.run(["git", "rev-parse", "--verify", "--quiet", f"{ref}^{{commit}}"], cwd=root,
                      capture_output=True).returncode != 0:
        raise ValueError(f"--committed git:{ref}: no such commit in this repository")
    names = _git(["ls-tree", "-r", "--name-only", ref, "--", folder, studies, planners], root).split()

    def read(path):
        try:
            return json.loads(_git(["show", f"{ref}:{path}"], root))
        except json.JSONDecodeError as e:
            raise ValueError(f"{path} at {ref} is not JSON ({e})") from None

    out = {Path(n).name: read(n) for n in names if n.endswith(".json") and str(Path(n).parent) in (folder, studies)}
    out.update({f"{PLANNERS}/{Path(n).parent.name}/metrics.json": read(n) for n in names
                if n.startswith(planners + "/") and n.endswith("/metrics.json")})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m laeutils.pipeline.verify", description=__doc__.splitlines()[0])
    ap.add_argument("--committed", default="git:HEAD", help="git:<ref> (default git:HEAD) or a metrics folder")
    ap.add_argument("--results", default=None, help="the regenerated metrics folder (default results/metrics)")
    args = ap.parse_args(argv)
    root = project_root()
    new_dir = Path(args.results) if args.results else root / "results" / "metrics"
    try:
        committed = (load_git(args.committed[4:], "results/metrics", root) if args.committed.startswith("git:")
                     else load_dir(Path(args.committed)))
        regenerated = load_dir(new_dir)
    except ValueError as e:  # an unknown ref, a metrics file that is not JSON: named, no traceback
        print(f"verify: {e}", file=sys.stderr)
        return 2
    if not committed:
        print(f"no committed metrics found in {args.committed}", file=sys.stderr)
        return 1
    rows = compare(committed, regenerated)
    print(render(rows))
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
