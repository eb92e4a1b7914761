"""Re-key the shipped cached results after a change of their code that computes the same results (docs note:
studies/rekey_code_digest/README.md, which lists each re-keying and how a sample was recomputed to check it).

    .venv/bin/python -m studies.rekey_code_digest.rekey --old-ref REF [--old-rule bytes|paths|ast] [--dry-run]

A shipped result (checkpoints/**/*.json) stores the code digest of the closure that computed it. For each of the
four (result kind, stage module) pairs, this computes the digest the closure had at --old-ref, the commit whose
code computed the shipped set (under --old-rule: `bytes`, the file bytes, the rule before issue 42 item 1; `paths`,
each file's path and syntax tree, the rule until the package's layers became folders; `ast`, today's
laeutils.core.deps.source_digest: the syntax trees alone, imports of laeutils as the names they bind), and the one
the working tree has now. A result whose stored digest is the old
one gets the new one and the file name the current Cache.key gives its spec; a result with any other digest is
left as it is and listed (it was stale already).
The manifest entries of the renamed files follow; nothing else is touched.

The edits between --old-ref and the working tree to files of these closures must compute the same results
(refusals of bad input, docstrings): the README says which, and how a sample of the re-keyed results was
recomputed and compared.
"""
from __future__ import annotations

import argparse
import ast
import hashlib
import subprocess
import tarfile
import tempfile
from pathlib import Path

from laeutils.core import deps, shipped
from laeutils.core.io import load_json, save_json, sha256_file
from laeutils.core.paths import project_root, rel
from laeutils.planning import cache as C

STAGE_MODULES = ("laeutils.planning.evaluation", "laeutils.planning.ablations")


def _cache_lists(tree: Path) -> dict[str, tuple]:
    """YARDSTICK_CODE, POLICY_CODE and NOT_COMPUTING as laeutils/planning/cache.py of `tree` defines them (a file
    moved between the two trees changes what the old digest left out)."""
    out = {}
    for node in ast.parse((tree / "laeutils" / "planning" / "cache.py").read_text()).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name) \
                and node.targets[0].id in ("YARDSTICK_CODE", "POLICY_CODE", "NOT_COMPUTING"):
            # our own constant expression (a tuple of strings, a starred generator of file names): evaluated bare
            out[node.targets[0].id] = tuple(eval(compile(ast.Expression(node.value), "cache.py", "eval"), {}))
    return out


def old_digest(what: str, stage_module: str, tree: Path, rule: str) -> str:
    """cache.source_digest of the tree at --old-ref: under rule "ast" today's (syntax trees), under "paths" the
    closure's paths and syntax trees with their imports, under "bytes" the closure's files' bytes, then the stage
    module's."""
    if rule in ("ast", "paths"):  # with the old tree's own lists of what a result runs and what computes nothing
        lists = _cache_lists(tree)
        modules = lists["YARDSTICK_CODE"] + (lists["POLICY_CODE"] if what == "policy" else ())
        stage_file = (tree / Path(*stage_module.split("."))).with_suffix(".py")
        if rule == "ast":
            h = hashlib.sha256(deps.source_digest(modules, tree, lists["NOT_COMPUTING"]).encode())
            h.update(deps.code_of(stage_file.read_text()).encode())
            return h.hexdigest()
        inner = hashlib.sha256()
        for rel_path in (p for p in deps.closure([f"import {m}" for m in modules], tree) if p not in lists["NOT_COMPUTING"]):
            inner.update(rel_path.encode() + b"\0" + _paths_code_of((tree / rel_path).read_text()).encode() + b"\0")
        h = hashlib.sha256(inner.hexdigest().encode())
        h.update(_paths_code_of(stage_file.read_text()).encode())
        return h.hexdigest()
    modules = C.YARDSTICK_CODE + (C.POLICY_CODE if what == "policy" else ())
    inner = hashlib.sha256()
    for rel_path in (p for p in deps.closure([f"import {m}" for m in modules], tree) if p not in C.NOT_COMPUTING):
        inner.update(rel_path.encode() + b"\0" + (tree / rel_path).read_bytes() + b"\0")
    h = hashlib.sha256(inner.hexdigest().encode())
    h.update((tree / Path(*stage_module.split("."))).with_suffix(".py").read_bytes())
    return h.hexdigest()


def _paths_code_of(text: str) -> str:
    """deps.code_of under the "paths" rule: the syntax tree without docstrings, its imports as written."""
    return ast.dump(deps.without_docstrings(ast.parse(text)), include_attributes=False)


def checkout(ref: str, root: Path, into: Path) -> Path:
    """laeutils/ as committed at `ref`, unpacked into `into`."""
    archive = into / "old.tar"
    subprocess.run(["git", "archive", "--format=tar", "-o", str(archive), ref, "laeutils"], cwd=root, check=True)
    with tarfile.open(archive) as t:
        t.extractall(into, filter="data")
    return into


def rekey_results(ship: Path, manifest: dict, field: str, mapping: dict[str, str], dry_run: bool) -> tuple[int, list]:
    """Give every shipped cached result whose spec[field] is a key of `mapping` the value it maps to, under the file
    name the current Cache.key gives its spec; `manifest` (edited in place, sorted) follows. -> (how many, the
    results whose spec has `field` at a value `mapping` lacks)."""
    renamed, others = 0, []
    for f in sorted(ship.glob("**/*.json")):
        if f.name == shipped.MANIFEST:
            continue
        stored = load_json(f)
        spec = stored["spec"]
        if field not in spec:
            continue
        if spec[field] not in mapping:
            others.append(rel(f))
            continue
        spec[field] = mapping[spec[field]]
        new = f.with_name(f"{spec['what']}-{spec['reward']}-{C.Cache.key(spec)[:20]}.json")
        old_sub, new_sub = f.relative_to(ship).as_posix(), new.relative_to(ship).as_posix()
        print(f"{old_sub} -> {new.name}")
        renamed += 1
        if dry_run:
            continue
        save_json(new, stored)
        if new != f:
            f.unlink()
        del manifest["files"][old_sub]
        manifest["files"][new_sub] = {"sha256": sha256_file(new), "bytes": new.stat().st_size}
    manifest["files"] = dict(sorted(manifest["files"].items()))
    return renamed, others


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--old-ref", required=True, help="the commit whose code computed the shipped results")
    ap.add_argument("--old-rule", choices=("bytes", "paths", "ast"), default="ast",
                    help="how the digest was computed at --old-ref (bytes: before issue 42 item 1; paths: before the "
                         "layers' folders)")
    ap.add_argument("--dry-run", action="store_true", help="list what would be renamed, write nothing")
    a = ap.parse_args(argv)
    root = project_root()
    ship = root / shipped.FOLDER
    with tempfile.TemporaryDirectory() as tmp:
        tree = checkout(a.old_ref, root, Path(tmp))
        mapping = {old_digest(w, m, tree, a.old_rule): C.source_digest(w, m) for w in ("policy", "other") for m in STAGE_MODULES}
    manifest = load_json(ship / shipped.MANIFEST)
    renamed, stale = rekey_results(ship, manifest, "source", mapping, a.dry_run)
    if not a.dry_run:
        save_json(ship / shipped.MANIFEST, manifest)
    print(f"{renamed} re-keyed, {len(stale)} left as they were (another code's digest): {stale[:5]}")


if __name__ == "__main__":
    main()
