"""Re-save the shipped policies with today's config fields, and re-key the results cached under their digests.

    .venv/bin/python -m studies.rekey_code_digest.resave_policies [--dry-run]

The shipped policies (checkpoints/planners/<run>/policy.pt) were saved with four fields of experiments that have
since left the package, at the values that turned them off, and the trainer read them through a shim that dropped
those fields and filled in one added since. This loads each policy (its sha256 checked), writes its config as the
shim reads it (so as today's MADDPGConfig has it: the same values, the same training), saves it again
(`save_checkpoint`: the same tensors, a new file), and gives every shipped result cached under the old file's
sha256 (`spec.policy`: a policy's evaluation, an ablation's MADP rows) the new one, under the file name the current
Cache.key gives its spec. The manifest entries of the re-saved and renamed files follow; nothing else is touched.
Run it before the shim is deleted (it reads the configs through it); then re-key the code digest, which the
shim's deletion changes (rekey.py).
"""
from __future__ import annotations

import argparse

from laeutils.core import shipped
from laeutils.core.checkpoint import save_checkpoint
from laeutils.core.io import load_json, save_json, sha256_file
from laeutils.core.paths import project_root, rel
from laeutils.planning.trainer import load_verified, saved_config
from studies.rekey_code_digest.rekey import rekey_results


def resave(ship, dry_run: bool) -> dict[str, str]:
    """{old sha256: new sha256} of each shipped policy whose config differs from what today's loader reads."""
    mapping = {}
    for pt in sorted(ship.glob("planners/*/policy.pt")):
        state = load_verified(pt, "maddpg-policy", "policy")
        config = saved_config(state["config"])
        if config == state["config"]:
            continue
        old = sha256_file(pt)
        dropped, added = sorted(set(state["config"]) - set(config)), sorted(set(config) - set(state["config"]))
        print(f"{rel(pt)}: config without {dropped}, with {added}")
        if not dry_run:
            save_checkpoint(pt, {**state, "config": config})
            mapping[old] = sha256_file(pt)
        else:
            mapping[old] = old
    return mapping


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dry-run", action="store_true", help="list what would be re-saved and renamed, write nothing")
    a = ap.parse_args(argv)
    ship = project_root() / shipped.FOLDER
    manifest = load_json(ship / shipped.MANIFEST)
    mapping = resave(ship, a.dry_run)
    for old, new in mapping.items():
        for sub, entry in manifest["files"].items():
            if entry["sha256"] == old and not a.dry_run:
                manifest["files"][sub] = {"sha256": new, "bytes": (ship / sub).stat().st_size}
    renamed, stale = rekey_results(ship, manifest, "policy", mapping, a.dry_run)
    if not a.dry_run:
        save_json(ship / shipped.MANIFEST, manifest)
    print(f"{len(mapping)} policies re-saved, {renamed} cached results re-keyed, {len(stale)} under another policy's "
          f"sha256 left as they were: {stale[:5]}")


if __name__ == "__main__":
    main()
