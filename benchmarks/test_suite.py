"""Where `make test`'s time goes (issue 25 item 5): the suite run once, timed per test and per file.

    .venv/bin/python benchmarks/test_suite.py [-- extra pytest arguments]

Runs what `make test` runs (ruff over laeutils, tests and benchmarks, then pytest with the project's
configuration) and reads pytest's JUnit XML for the time of every test (setup, call and teardown
together; a session fixture's build is charged to the first test that asks for it). Writes
results/benchmarks/test_suite.json: the wall time of the lint and of pytest (s), the outcome counts,
the seconds per test file (slowest first) and the 25 slowest tests. It does not build the venv, so the
"fresh clone" figure of the issue is this plus `make env`. Needs a quiet machine: a neighbour on the
two cores makes every number larger.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

from laeutils import io
from laeutils.paths import project_root


def timed(cmd: list[str], cwd: Path) -> tuple[int, float]:
    t0 = time.perf_counter()
    rc = subprocess.call(cmd, cwd=cwd)
    return rc, time.perf_counter() - t0


def per_test(junit: Path) -> list[dict]:
    """One row per test case of a JUnit XML file: its file, name, seconds and outcome."""
    rows = []
    for case in ET.parse(junit).getroot().iter("testcase"):
        outcome = next((child.tag for child in case if child.tag in ("failure", "error", "skipped")), "passed")
        file = case.get("classname", "").replace(".", "/") + ".py"
        rows.append({"file": file, "test": case.get("name"), "s": float(case.get("time", 0.0)), "outcome": outcome})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pytest_args", nargs="*", help="extra pytest arguments (after --)")
    args = ap.parse_args(argv)
    root = project_root()
    bin_dir = Path(sys.executable).parent
    lint_rc, lint_s = timed([str(bin_dir / "ruff"), "check", "laeutils", "tests", "benchmarks"], root)
    with tempfile.TemporaryDirectory() as tmp:
        junit = Path(tmp) / "junit.xml"
        rc, pytest_s = timed([sys.executable, "-m", "pytest", "-q", f"--junitxml={junit}", *args.pytest_args], root)
        rows = per_test(junit) if junit.exists() else []
    by_file = defaultdict(float)
    for r in rows:
        by_file[r["file"]] += r["s"]
    outcomes = defaultdict(int)
    for r in rows:
        outcomes[r["outcome"]] += 1
    out = {
        "what": "make test's lint and pytest, timed; per-test seconds from pytest's JUnit XML",
        "cpu_count": os.cpu_count(), "pytest_args": args.pytest_args,
        "lint_exit": lint_rc, "lint_s": round(lint_s, 1),
        "pytest_exit": rc, "pytest_s": round(pytest_s, 1), "pytest_min": round(pytest_s / 60, 1),
        "outcomes": dict(outcomes),
        "per_file_s": {f: round(s, 1) for f, s in sorted(by_file.items(), key=lambda kv: -kv[1])},
        "slowest": [{**r, "s": round(r["s"], 1)} for r in sorted(rows, key=lambda r: -r["s"])[:25]],
    }
    path = root / "results" / "benchmarks" / "test_suite.json"
    io.save_json(path, out)
    print(f"lint {lint_s:.0f} s, pytest {pytest_s / 60:.1f} min (exit {rc}), {dict(outcomes)}; wrote {path.relative_to(root)}")
    return rc or lint_rc


if __name__ == "__main__":
    sys.exit(main())
