"""`make repro` on a fresh clone (issue 25 item 1: every table and figure within 30 min on 2 cores, reusing the
shipped checkpoints and cached results).

    .venv/bin/python benchmarks/fresh_repro.py [--keep DIR] [--scratch] [--studies] [--isa avx2]

Clones the committed HEAD into a temporary folder (or DIR, kept afterwards), times `make env` there (a new
.venv) and `make repro` (the default profile, the Makefile's threads and jobs), then runs `python -m laeutils.pipeline.verify`
in the clone: the regenerated results against the committed ones, and lists what the run changed in the clone
(`changed`; `changed_outside_timings`: all but dvc.lock and the timing folders, issue 43 item 7), and whether
the clone generated the dataset with the same bytes as this checkout's data/ (`dataset`).
Writes results/benchmarks/fresh_repro.json (and verify's whole table beside it, fresh_repro_verify.txt): the
commit, the wall times (s), each pool phase's wall time and what its jobs computed, every stage's wall time, and
verify's exit status and last line, the CPU's model and SIMD flags, and how many pool results were computed
(`jobs_computed`): with the shipped set that must be 0, else the run fails (exit 3), naming the phases. Uncommitted
changes are not in it. Needs a quiet machine.

--scratch runs `make repro-scratch` instead (every checkpoint retrained, no shipped result read: issue 25 item 4,
the main pipeline from scratch within 150 min) and writes results/benchmarks/fresh_repro_scratch.json; its verify
compares what the scratch run computed with the committed results.

--studies then runs `make studies` in the same clone (issue 25 item 4: notebooks 09, 11 and 12 with the shipped
checkpoints and cached results, each within 60 min) and adds its wall time and each study's (`studies_s`,
`study_stages_s`, results/studies/timings/; each of its pool phases and what its jobs computed, `study_pool`),
then runs `verify` again, the studies' results included (`studies_verify_exit`).

--isa avx2 runs the clone with every numerical library held to AVX2 kernels on a CPU that has AVX-512
(`ISA_LIMITS`: numpy's dispatch, ATen's, oneDNN's and MKL's; OpenBLAS picks its Haswell kernels on these AMD CPUs
either way): the AVX2-only family's code paths without its machine. On this AMD host that is, bit for bit, what an
AVX2-only AMD EPYC computes (`studies/cross_family_qemu`: a probe under qemu's EPYC-Rome); an Intel AVX2 CPU differs
in MKL's vendor paths. The timings are this CPU's, not an AVX2 machine's. Writes
results/benchmarks/fresh_repro_avx2_emulated.json, with the limits it set (`isa_limits`).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from harness import timed  # benchmarks/ is on sys.path when run as a script

from laeutils.core import io
from laeutils.core.device import cpu_record
from laeutils.core.io import sha256_file
from laeutils.core.paths import project_root


def wall_times(timings: Path) -> dict:
    """Each stage's wall time (s) from the timing files in `timings` (results/timings/ or results/studies/timings/)."""
    return {p.stem: json.loads(p.read_text())["wall_s"] for p in sorted(timings.glob("*.json"))}


def pool_phases(timings: Path) -> dict:
    """Each pool phase's file in `timings`/pool/ without its job list, plus how many results its jobs computed."""
    out = {}
    for p in sorted((timings / "pool").glob("*.json")):
        phase = json.loads(p.read_text())
        jobs = phase.pop("jobs")
        out[p.stem] = phase | {"computed": sum(j.get("computed", 0) for j in jobs)}
    return out


def verify(clone: Path, report: Path | None = None) -> tuple[int, str]:
    """`python -m laeutils.pipeline.verify` in the clone, the rebuilt results against the committed ones: exit status,
    last line. Its whole table (every metric, committed and regenerated, tolerance, ok or FAIL) goes to `report`."""
    res = subprocess.run([str(clone / ".venv" / "bin" / "python"), "-m", "laeutils.pipeline.verify"], cwd=clone,
                         capture_output=True, text=True)
    if report:
        io.atomic_write_text(report, res.stdout)
    return res.returncode, (res.stdout.strip().splitlines() or [""])[-1]


ISA_LIMITS = {"avx2": {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR", "ATEN_CPU_CAPABILITY": "avx2",
                       "ONEDNN_MAX_CPU_ISA": "AVX2", "MKL_ENABLE_INSTRUCTIONS": "AVX2", "OPENBLAS_CORETYPE": "Haswell"}}
VOLATILE = ("dvc.lock", "results/timings/", "results/studies/timings/")  # what a rerun may rewrite (issue 43 item 7)


def dataset_bytes(clone: Path, checkout: Path) -> dict:
    """The sha256 of each generated dataset array in the clone, and whether the checkout's data/dataset holds the
    same bytes: on another CPU family (or under --isa) the maps differ in their last float32 digits, which shows
    that the run exercised other kernels; the results must agree all the same."""
    files = {p.name: sha256_file(p) for p in sorted((clone / "data" / "dataset").glob("*.npy"))}
    mine = {p.name: sha256_file(p) for p in sorted((checkout / "data" / "dataset").glob("*.npy"))}
    same = None if not mine else {name: mine.get(name) == digest for name, digest in files.items()}
    return {"sha256": files, "same_as_checkout": same}


def changed(clone: Path) -> list[str]:
    """The tracked and untracked files that the run changed in the clone (`git status --porcelain`), sorted."""
    res = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=clone, capture_output=True,
                         text=True, check=True)
    return sorted(line[3:] for line in res.stdout.splitlines())


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--keep", type=Path, help="clone into this folder and keep it (default: a temporary one)")
    ap.add_argument("--scratch", action="store_true", help="make repro-scratch: retrain everything (hours)")
    ap.add_argument("--studies", action="store_true", help="then make studies in the same clone")
    ap.add_argument("--isa", choices=sorted(ISA_LIMITS), help="hold numpy, torch, oneDNN and MKL to these kernels")
    a = ap.parse_args(argv)
    if a.isa and a.scratch:
        raise SystemExit("--isa with --scratch: emulate a CPU family for the shipped-results run only")
    target = "repro-scratch" if a.scratch else "repro"
    root = project_root()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True,
                            check=True).stdout.strip()
    base = a.keep or Path(tempfile.mkdtemp(prefix="fresh_repro_"))
    clone = base / "clone"
    if clone.exists():
        raise FileExistsError(f"{clone} exists: pass another --keep folder or remove it")
    subprocess.run(["git", "clone", "-q", "--no-hardlinks", str(root), str(clone)], check=True)
    drop = ("VIRTUAL_ENV", "PYTHONPATH", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_WAIT_POLICY")
    env = {k: v for k, v in os.environ.items() if k not in drop and not k.startswith("LAE_")}  # the Makefile's defaults
    env.update(ISA_LIMITS.get(a.isa, {}))
    os.environ.clear()
    os.environ.update(env)
    out: dict = {"what": f"make env and make {target} on a fresh clone of the committed HEAD", "commit": commit,
                 "cpu_count": os.cpu_count(), "cpu": cpu_record()}
    if a.isa:
        out["isa_limits"] = ISA_LIMITS[a.isa]
    rc, out["env_s"] = timed(["make", "env"], clone)
    if rc:
        raise SystemExit(f"make env failed ({rc})")
    rc, out["repro_s"] = timed(["make", target], clone)
    out["repro_exit"] = rc
    name = f"fresh_{target.replace('-', '_')}" + (f"_{a.isa}_emulated" if a.isa else "")
    out["verify_exit"], out["verify_last_line"] = verify(clone, root / "results" / "benchmarks" / f"{name}_verify.txt")
    out["total_min"] = round((out["env_s"] + out["repro_s"]) / 60, 1)
    if a.studies:
        rc_studies, out["studies_s"] = timed(["make", "studies"], clone)
        out["studies_exit"] = rc_studies
        studies = clone / "results" / "studies" / "timings"
        out["study_stages_s"], out["study_pool"] = wall_times(studies), pool_phases(studies)
        out["studies_verify_exit"], out["studies_verify_last_line"] = verify(clone)  # the studies' results too
        rc = rc or rc_studies or out["studies_verify_exit"]
    out["pool"], out["stages_s"] = pool_phases(clone / "results" / "timings"), wall_times(clone / "results" / "timings")
    phases = [*out["pool"].values(), *out.get("study_pool", {}).values()]
    out["jobs_computed"] = sum(ph["computed"] for ph in phases)
    out["dataset"] = dataset_bytes(clone, root)
    out["changed"] = changed(clone)
    out["changed_outside_timings"] = [f for f in out["changed"] if not f.startswith(VOLATILE)]
    if not a.scratch and out["jobs_computed"]:  # issue 41: a shipped result recomputed on this CPU is a failure
        print(f"{out['jobs_computed']} pool results were computed, not read from the shipped set: "
              + ", ".join(f"{name} {ph['computed']}" for name, ph in {**out["pool"], **out.get("study_pool", {})}.items()
                          if ph["computed"]), file=sys.stderr)
        rc = rc or 3
    io.save_json(root / "results" / "benchmarks" / f"{name}.json", out)
    print(json.dumps({k: v for k, v in out.items() if k not in ("stages_s", "pool")}, indent=1))
    if not a.keep:
        shutil.rmtree(base, ignore_errors=True)
    sys.exit(rc)


if __name__ == "__main__":
    main()
