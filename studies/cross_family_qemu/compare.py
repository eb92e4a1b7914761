"""Does holding the libraries to AVX2 kernels (`benchmarks/fresh_repro.py --isa avx2`) compute what an AVX2-only CPU
computes? Runs `probe.py` three ways and compares its results byte for byte:

    .venv/bin/python -m studies.cross_family_qemu.compare [--out studies/cross_family_qemu/results]

- `native`: this CPU as it is;
- `isa_limits`: the environment variables of `fresh_repro.ISA_LIMITS["avx2"]` (numpy's, ATen's, oneDNN's and MKL's
  dispatch held to AVX2) on this CPU;
- `qemu_epyc_rome`: the process run by `qemu-x86_64 -cpu EPYC-Rome` (Debian's `qemu-user`), which emulates an AMD
  EPYC of the Zen 2 family, AVX2 only (the family of issue 45's slow machine), down to its CPUID and vendor, so
  every library (glibc's libm, OpenBLAS, MKL and oneDNN included) picks the kernels it would pick on such a
  machine, and TCG carries out each instruction as the ISA defines it;
- `qemu_haswell`: the same as an Intel Haswell (AVX2 only, GenuineIntel): MKL takes its Intel paths there.
qemu is 10 to 200 times slower than native: fine for a probe, not for a pipeline. (TCG computes the approximate
reciprocal instructions exactly, where real CPUs differ by vendor; none of the results here differs by that.)

Writes `cross_family.json`: what each run's numpy and torch saw, the sha256 of each result, and for each pair of
runs whether the bytes are equal and the largest difference (dBm). Needs `qemu-x86_64` on PATH for the third run
(`apt-get install qemu-user`); without it that run is reported missing, never skipped silently.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from itertools import combinations
from pathlib import Path

import numpy as np

from laeutils.core import io
from laeutils.core.device import cpu_record
from laeutils.core.paths import project_root

ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def isa_limits() -> dict:
    """benchmarks/fresh_repro.py's ISA_LIMITS, kernel set -> environment (benchmarks/ is no package: its folder is on
    sys.path for the import only)."""
    bench = str(project_root() / "benchmarks")
    sys.path.insert(0, bench)
    try:
        from fresh_repro import ISA_LIMITS
    finally:
        sys.path.remove(bench)
    return ISA_LIMITS


def runs() -> dict:
    """name -> (command prefix, extra environment)."""
    qemu = shutil.which("qemu-x86_64")
    return {"native": ([], {}), "isa_limits": ([], isa_limits()["avx2"]),
            **{f"qemu_{cpu.replace('-', '_').lower()}": (([qemu, "-cpu", cpu] if qemu else None), {})
               for cpu in ("EPYC-Rome", "Haswell")}}


def qemu_version() -> str | None:
    """`qemu-x86_64 --version`'s first line, or None where it is not installed."""
    qemu = shutil.which("qemu-x86_64")
    return subprocess.run([qemu, "--version"], capture_output=True, text=True).stdout.splitlines()[0] if qemu else None


def probe(prefix: list[str], env: dict, out: Path) -> float:
    """Run probe.py into `out`; its wall time (s)."""
    t0 = time.perf_counter()
    subprocess.run([*prefix, sys.executable, "-m", "studies.cross_family_qemu.probe", str(out)], check=True,
                   cwd=project_root(), env={**os.environ, **ONE_THREAD, **env}, stderr=subprocess.DEVNULL)
    return round(time.perf_counter() - t0, 1)


def compare(a: Path, b: Path) -> dict:
    """Per result: are the bytes equal, and the largest |difference| (dBm for the maps and reconstructions, the
    operator's unit for op_*) and the share of elements that differ."""
    out = {}
    for name in sorted(p.stem for p in a.glob("*.npy")):
        x, y = np.load(a / f"{name}.npy"), np.load(b / f"{name}.npy")
        diff = np.abs(x.astype(np.float64) - y.astype(np.float64))
        out[name] = {"equal_bytes": x.tobytes() == y.tobytes(), "max_abs_diff_dbm": float(diff.max()),
                     "cells_differing": float(np.mean(diff > 0))}
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=project_root() / "studies" / "cross_family_qemu" / "results")
    a = ap.parse_args(argv)
    report = {"what": "probe.py run natively, held to AVX2 kernels by environment variables, and under qemu -cpu "
                      "Haswell; its results compared byte for byte", "cpu": cpu_record(), "qemu": qemu_version(), "runs": {}}
    with tempfile.TemporaryDirectory() as tmp:
        done = {}
        for name, (prefix, env) in runs().items():
            if prefix is None:
                report["runs"][name] = {"missing": "qemu-x86_64 not on PATH (apt-get install qemu-user)"}
                print(f"{name}: missing (qemu-x86_64 not on PATH)")
                continue
            wall = probe(prefix, env, Path(tmp) / name)
            done[name] = Path(tmp) / name
            seen = json.loads((done[name] / "cpu.json").read_text())
            report["runs"][name] = {"wall_s": wall, "command": [Path(c).name for c in prefix], "env": env, "saw": seen,
                                    "sha256": {p.stem: hashlib.sha256(p.read_bytes()).hexdigest()
                                               for p in sorted(done[name].glob("*.npy"))}}
            print(f"{name}: {wall} s, torch {seen['torch']}, numpy AVX-512: {any('512' in f for f in seen['numpy'])}")
        report["pairs"] = {f"{x} vs {y}": compare(done[x], done[y]) for x, y in combinations(done, 2)}
    for pair, results in report["pairs"].items():
        differ = {r: v["max_abs_diff_dbm"] for r, v in results.items() if not v["equal_bytes"]}
        print(f"{pair}: {len(results) - len(differ)} of {len(results)} equal"
              + "".join(f"; {r} differs by up to {d:.1e}" for r, d in differ.items()))
    io.save_json(a.out / "cross_family.json", report)


if __name__ == "__main__":
    main()
