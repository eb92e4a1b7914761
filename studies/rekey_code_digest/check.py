"""Recompute a sample of the re-keyed shipped results from scratch and compare them with the shipped values.

    .venv/bin/python -m studies.rekey_code_digest.check [--sample first|policies] [--out NAME]
                                                         (after `make repro`, in a clone or a checkout)

Moves data/'s result caches aside (restored afterwards), runs the sample's pool jobs with no shipped result read
(LAE_SHIPPED=0; the checkpoints they need are data/'s), then compares every result they wrote with the shipped
file of the same name: the same name means the re-keyed key is the one the code computes now, and
the values must agree within verify's tolerance for deterministic quantities (1e-4 relative). Writes
results/benchmarks/<NAME>.json (the CPU it ran on included).

Samples: `first` (issue 42 item 1's re-keying: every kind of result), `policies` (the re-keying after the critic
experiments left the package, which changed the closure of the policies' results only: a policy of each planner,
and two ablation runs, evaluated again).
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from laeutils.core import shipped
from laeutils.core.device import cpu_record
from laeutils.core.io import load_json, save_json
from laeutils.core.params import load
from laeutils.core.paths import project_root
from laeutils.pipeline import jobs as J
from laeutils.pipeline import runtime

SAMPLES = {"first": (("ablation", 16, 4, "stage1", "random"), ("ablation", 16, 4, "stage1", "static"),
                     ("ablation", None, 4, "stage1", "greedy"), ("planning", "quadrants", "tps"),
                     ("planner", "madp-stage1-s0")),
           "policies": (("planner", "madp-stage1-s1"), ("planner", "cnn_attention-stage1-s0"), ("planner", "cnn-stage1-s2"),
                        ("planner", "madp-u2-s0"), ("planner", "madp-nostatic-s1"))}
CACHES = ("planning", "planning_settings", "ablations")  # and planners/<run>/evaluation
REL = 1e-4


def leaves(obj, where=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from leaves(v, f"{where}/{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from leaves(v, f"{where}[{i}]")
    else:
        yield where, obj


def differences(a, b) -> list[str]:
    out = []
    for (wa, va), (wb, vb) in zip(leaves(a), leaves(b)):
        if wa != wb:
            return [f"structure differs at {wa} / {wb}"]
        if isinstance(va, float) or isinstance(vb, float):
            if abs(va - vb) > REL * max(abs(va), abs(vb), 1e-12):
                out.append(f"{wa}: {va} shipped, {vb} now")
        elif va != vb:
            out.append(f"{wa}: {va!r} shipped, {vb!r} now")
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sample", choices=sorted(SAMPLES), default="first")
    ap.add_argument("--out", default="rekey_check", help="results/benchmarks/<OUT>.json")
    a = ap.parse_args(argv)
    root = project_root()
    params = load()
    runtime.configure(1, seed=0)
    data = root / "data"
    aside = Path(tempfile.mkdtemp(prefix="rekey_check_", dir=root))
    caches = [data / c for c in CACHES] + sorted(data.glob("planners/*/evaluation"))
    for c in caches:  # no result of the sample can be read: each is computed
        if c.exists():
            (aside / c.relative_to(data)).parent.mkdir(parents=True, exist_ok=True)
            c.rename(aside / c.relative_to(data))
    os.environ[shipped.SWITCH] = "0"
    rows, compared, missing, bad = [], 0, [], {}
    try:
        for job in SAMPLES[a.sample]:
            t0 = time.perf_counter()
            J.run(params, job, data, aside / "results")
            rows.append({"job": list(job), "s": round(time.perf_counter() - t0, 1)})
        for f in sorted(p for c in caches if c.exists() for p in c.glob("*.json")):
            sub = f.relative_to(data).as_posix()
            ship = root / shipped.FOLDER / sub
            if not ship.is_file():
                missing.append(sub)
                continue
            compared += 1
            diff = differences(load_json(ship)["result"], load_json(f)["result"])
            if diff:
                bad[sub] = diff[:5]
    finally:  # data/ as it was
        for c in caches:
            shutil.rmtree(c, ignore_errors=True)
            if (aside / c.relative_to(data)).exists():
                (aside / c.relative_to(data)).rename(c)
        shutil.rmtree(aside, ignore_errors=True)
    out = {"what": "a sample of the re-keyed shipped results recomputed from scratch (LAE_SHIPPED=0) and compared",
           "sample": a.sample,
           "cpu": cpu_record(), "jobs": rows, "compared": compared, "rel_tolerance": REL,
           "not_shipped_under_this_name": missing, "differing": bad}
    save_json(root / "results" / "benchmarks" / f"{a.out}.json", out)
    print(f"{compared} results compared, {len(bad)} differ, {len(missing)} not shipped under the name computed now")
    raise SystemExit(1 if bad or missing else 0)


if __name__ == "__main__":
    main()
