"""Where `make test`'s time goes (issue 25 item 5): the suite run once, timed per test and per file.

    .venv/bin/python benchmarks/test_suite.py [--fresh-clone] [-- extra pytest arguments]

Runs what `make test` runs (ruff over the folders of the Makefile's `ruff check` line, then pytest with the project's
configuration) and reads pytest's JUnit XML for the time of every test (setup, call and teardown
together; a session fixture's build is charged to the first test that asks for it). Writes
results/benchmarks/test_suite.json: the wall time of the lint and of pytest (s), the outcome counts,
the seconds per test file (slowest first), the 25 slowest tests, and when the background DVC smoke
build and its queued experiments ended (`background_s`, seconds from the session's start;
tests/conftest.py). `--fresh-clone` measures the issue's figure: it clones the committed HEAD into a
temporary folder, times `make env` there (a new .venv; pip's own cache, if the machine has one, is
used as `make env` would use it) and runs the suite in the clone; uncommitted changes are not in it.
Needs a quiet machine: a neighbour on the two cores makes every number larger.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

from harness import timed

from laeutils.core import io
from laeutils.core.device import cpu_record
from laeutils.core.paths import project_root


def per_test(junit: Path) -> list[dict]:
    """One row per test case of a JUnit XML file: its file, name, seconds and outcome."""
    rows = []
    for case in ET.parse(junit).getroot().iter("testcase"):
        outcome = next((child.tag for child in case if child.tag in ("failure", "error", "skipped")), "passed")
        file = case.get("classname", "").replace(".", "/") + ".py"
        rows.append({"file": file, "test": case.get("name"), "s": float(case.get("time", 0.0)), "outcome": outcome})
    return rows


def lint_paths(makefile: Path) -> list[str]:
    """The folders `make test` lints: the arguments of the Makefile's `ruff check` line (one source for both)."""
    for line in makefile.read_text().splitlines():
        words = line.split()
        if len(words) > 2 and words[0].endswith("ruff") and words[1] == "check":
            return words[2:]
    raise SystemExit(f"{makefile.name} has no `ruff check` line: the suite would lint nothing")


def suite(cwd: Path, bin_dir: Path, pytest_args: list[str]) -> tuple[int, float, int, float, list[dict], dict]:
    """Lint and pytest in `cwd` with the tools of `bin_dir` -> (lint exit, lint s, pytest exit, pytest s, rows,
    the background build's seconds)."""
    lint_rc, lint_s = timed([str(bin_dir / "ruff"), "check", *lint_paths(cwd / "Makefile")], cwd)
    with tempfile.TemporaryDirectory() as tmp:
        junit, background = Path(tmp) / "junit.xml", Path(tmp) / "background.json"
        os.environ["LAE_SUITE_TIMINGS"] = str(background)
        rc, pytest_s = timed([str(bin_dir / "python"), "-m", "pytest", "-q", f"--junitxml={junit}", *pytest_args], cwd)
        rows = per_test(junit) if junit.exists() else []
        seconds = json.loads(background.read_text()) if background.exists() else {}
    return lint_rc, lint_s, rc, pytest_s, rows, seconds


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fresh-clone", action="store_true", help="clone HEAD, time `make env` there, run the suite there")
    ap.add_argument("pytest_args", nargs="*", help="extra pytest arguments (after --)")
    args = ap.parse_args(argv)
    root = project_root()
    clone = {}
    with tempfile.TemporaryDirectory() as scratch:
        cwd, bin_dir = root, Path(sys.executable).parent
        if args.fresh_clone:
            cwd = Path(scratch) / "clone"
            subprocess.run(["git", "clone", "-q", str(root), str(cwd)], check=True)
            commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=cwd, capture_output=True, text=True,
                                    check=True).stdout.strip()
            env_rc, env_s = timed(["make", "env"], cwd)
            if env_rc:
                raise SystemExit(f"make env failed in the clone (exit {env_rc})")
            clone = {"commit": commit, "make_env_s": round(env_s, 1)}
            bin_dir = cwd / ".venv" / "bin"
        lint_rc, lint_s, rc, pytest_s, rows, background = suite(cwd, bin_dir, args.pytest_args)
    by_file = defaultdict(float)
    for r in rows:
        by_file[r["file"]] += r["s"]
    outcomes = defaultdict(int)
    for r in rows:
        outcomes[r["outcome"]] += 1
    out = {
        "what": "make test's lint and pytest, timed; per-test seconds from pytest's JUnit XML",
        "cpu_count": os.cpu_count(), "cpu": cpu_record(), "pytest_args": args.pytest_args,
        "lint_exit": lint_rc, "lint_s": round(lint_s, 1),
        "pytest_exit": rc, "pytest_s": round(pytest_s, 1), "pytest_min": round(pytest_s / 60, 1),
        "outcomes": dict(outcomes), "background_s": background,
        **({"fresh_clone": clone, "total_min": round((clone["make_env_s"] + lint_s + pytest_s) / 60, 1)} if clone else {}),
        "per_file_s": {f: round(s, 1) for f, s in sorted(by_file.items(), key=lambda kv: -kv[1])},
        "slowest": [{**r, "s": round(r["s"], 1)} for r in sorted(rows, key=lambda r: -r["s"])[:25]],
    }
    path = root / "results" / "benchmarks" / "test_suite.json"
    io.save_json(path, out)
    env = f"make env {clone['make_env_s'] / 60:.1f} min (fresh clone of {clone['commit']}), " if clone else ""
    print(f"{env}lint {lint_s:.0f} s (exit {lint_rc}), pytest {pytest_s / 60:.1f} min (exit {rc}), {dict(outcomes)}; "
          f"wrote {path.relative_to(root)}")
    return rc or lint_rc


if __name__ == "__main__":
    sys.exit(main())
