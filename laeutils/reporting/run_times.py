"""The README's run-times block: what `make repro` and `make test` cost on a fresh clone, in words, from the
measurements of benchmarks/fresh_repro.py and benchmarks/test_suite.py in results/benchmarks/.

    run_times(results)   the block's lines (the README holds it between TIMES_START and TIMES_END)
"""
from __future__ import annotations

from pathlib import Path

from laeutils.core.io import load_json

TIMES_START, TIMES_END = "<!-- times:start -->", "<!-- times:end -->"


def _simd(cpu: dict | None) -> str:
    """A CPU record (device.cpu_record) in words: 'AMD EPYC, AVX-512 bf16', or 'CPU not recorded'."""
    if not cpu:
        return "CPU not recorded"
    simd = cpu.get("simd", [])
    best = ("AMX" if "amx_bf16" in simd else "AVX-512 bf16" if "avx512_bf16" in simd else "AVX-512" if "avx512f" in simd
            else "AVX2" if "avx2" in simd else "no AVX2")
    return f"{cpu.get('model', 'unknown')}, {best}"


def _repro(r: dict, ref: str) -> str:
    computed = r.get("jobs_computed")
    return (f"- `make repro`: {(r['env_s'] + r['repro_s']) / 60:.1f} min on a fresh clone with 2 cores (`make env` "
            f"{r['env_s'] / 60:.1f} + `make repro` {r['repro_s'] / 60:.1f} min; {_simd(r.get('cpu'))}), "
            + (f"{computed} shipped results recomputed, " if computed is not None else "")
            + f"and `python -m laeutils.pipeline.verify` then finds {r['verify_last_line']} ({ref}).")


def _emulated(r: dict, ref: str) -> str:
    outside = r.get("changed_outside_timings")
    return (f"- The same, held to AVX2 kernels (`--isa avx2`: the AVX2-only family's code paths, on a CPU with "
            f"{_simd(r.get('cpu')).split(', ')[-1]}): {(r['env_s'] + r['repro_s']) / 60:.1f} min, "
            f"{r.get('jobs_computed')} shipped results recomputed, `verify` {r['verify_last_line']}; "
            + ("nothing changed outside `dvc.lock` and the timings" if outside == [] else
               f"{len(outside or [])} files changed outside `dvc.lock` and the timings") + f" ({ref}).")


def _scratch(r: dict, ref: str) -> str:
    """Retrained, a run's results need not equal the shipped ones: the line says what `verify` found, and whether the
    run finished (`repro_exit`)."""
    failed = f", `make repro-scratch` failed (exit {r['repro_exit']})" if r.get("repro_exit") else ""
    return (f"- From scratch, nothing shipped (`make repro-scratch`): {(r['env_s'] + r['repro_s']) / 60:.1f} min "
            f"({_simd(r.get('cpu'))}{failed}); `verify`, its retrained results against the committed ones: "
            f"{r['verify_last_line']} ({ref}).")


def _suite(r: dict, ref: str) -> str:
    env_s = r.get("fresh_clone", {}).get("make_env_s", 0.0)
    return (f"- `make test`: {(env_s + r['lint_s'] + r['pytest_s']) / 60:.1f} min on a fresh clone (`make env` "
            f"{env_s / 60:.1f} + pytest {r['pytest_s'] / 60:.1f} min, "
            + ", ".join(f"{n} {k}" for k, n in r["outcomes"].items())
            + (f", ruff failed (exit {r['lint_exit']})" if r.get("lint_exit") else "")
            + f"; {_simd(r.get('cpu'))}; {ref}).")


LINES = {"fresh_repro.json": _repro, "fresh_repro_avx2_emulated.json": _emulated,
         "fresh_repro_scratch.json": _scratch, "test_suite.json": _suite}  # the block's order


def run_times(results: str | Path) -> str:
    """One line per measurement file present in `results`/benchmarks/, in the order of LINES."""
    bench = Path(results) / "benchmarks"
    return "\n".join(line(load_json(bench / name), f"`results/benchmarks/{name}`")
                     for name, line in LINES.items() if (bench / name).is_file()) + "\n"
