"""The benchmarks record the machine with every timing (issue 42 item 5; issue 45: CPU flags with each timing)."""
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent


def _benchmark(name: str):
    """benchmarks/<name>.py as a module, loaded as `python benchmarks/<name>.py` runs it (benchmarks/ on sys.path)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        spec = importlib.util.spec_from_file_location(f"bench_{name}", ROOT / "benchmarks" / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    return mod


def _harness():
    return _benchmark("harness")


def test_a_benchmark_result_carries_the_cpu_flags_it_was_measured_with(tmp_path):
    harness = _harness()
    out = harness.save("x.json", {"slot_steps_per_s": 65.0}, root=tmp_path)
    saved = json.loads((tmp_path / "results" / "benchmarks" / "x.json").read_text())
    assert saved == out and saved["slot_steps_per_s"] == 65.0
    m = saved["machine"]
    assert set(m) == {"cpu", "cores", "torch_threads", "torch", "python"} and isinstance(m["cpu"]["simd"], list)
    kept = harness.save("y.json", {"machine": {"cpu": "recorded elsewhere"}}, root=tmp_path)
    assert kept["machine"] == {"cpu": "recorded elsewhere"}  # a script's own record is kept


def test_every_benchmark_writes_through_the_harness_or_records_the_cpu():
    for script in sorted((ROOT / "benchmarks").glob("*.py")):
        text = script.read_text()
        if script.name == "harness.py":
            continue
        assert "from harness import" in text or "cpu_record()" in text, script.name  # fresh_repro, test_suite: their own


def test_the_harness_sets_the_threads_and_reads_the_parameters():
    harness = _harness()
    args = harness.parser("Time something.\n\nMore text.").parse_args(["--threads", "1"])
    params, root = harness.setup(args)
    import torch

    assert torch.get_num_threads() == 1 and args.threads == 1
    assert (root / "dvc.yaml").is_file() and params["profile"] in ("smoke", "cpu", "paper")
    assert harness.parser("One line.\n\nRest.").description == "One line."
    args = harness.parser("x", threads=1).parse_args([])
    assert args.threads == 1  # a script's own default (planning_speed: one thread)


def _imports(script: Path) -> set[str]:
    import ast

    names = set()
    for node in ast.walk(ast.parse(script.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_no_benchmark_imports_another_and_each_has_a_make_line():
    """Issue 42 item 5: the scripts share the harness only, and `make` runs each one."""
    scripts = {p.stem: p for p in sorted((ROOT / "benchmarks").glob("*.py"))}
    makefile = (ROOT / "Makefile").read_text()
    for name, script in scripts.items():
        if name == "harness":
            continue
        assert _imports(script) & set(scripts) <= {"harness"}, f"{name} imports {_imports(script) & set(scripts)}"
        assert f"benchmarks/{name}.py" in makefile, f"no make target runs benchmarks/{name}.py"


def test_the_floor_counts_the_forwards_flops_by_hand_as_torch_counts_the_rest():
    """benchmarks/planning_speed.py's floor: the hand count of RecMAE's forward (all tokens kept) equals torch's
    FlopCounterMode on everything but the attention, which the counter does not count on the CPU; the attention is
    4·N²·D per block (QKᵀ and AV, 2 FLOPs per multiply-add), worked out here for N = 8, D = 8, 3 blocks."""
    import torch
    from torch.utils.flop_counter import FlopCounterMode

    from laeutils.core.device import without_mha_fastpath
    from laeutils.reconstruction.recmae import RecMAE

    bench = _benchmark("planning_speed")
    model = RecMAE(frames=4, size=(8, 8), patch=(2, 4, 4), dim=8, encoder_layers=2, decoder_layers=1, heads=2,
                   mlp_ratio=2.0).eval()
    flops = bench.forward_flops(model)
    assert model.n_tokens == 8 and flops["blocks_attention"] == 3 * 4 * 8 * 8 * 8
    assert flops["embed"] == 2 * 8 * (2 * 32) * 8 and flops["head"] == 2 * 8 * 8 * 32
    assert flops["blocks_linear"] == 3 * 2 * 8 * 8 * (4 * 8 + 2 * 16)
    x = torch.randn(3, 2, 4, 8, 8)
    with torch.inference_mode(), without_mha_fastpath(), FlopCounterMode(display=False) as fc:
        model(x, 0.0)  # the regular path, as the pipeline's reconstructions (the fused one is not counted)
    assert fc.get_total_flops() == 3 * (flops["embed"] + flops["blocks_linear"] + flops["head"])
    masked = bench.forward_flops(model, 0.5)  # the encoder's 2 blocks on the 4 kept tokens, the decoder's on all 8
    assert masked["blocks_attention"] == 2 * 4 * 4 * 4 * 8 + 4 * 8 * 8 * 8
    with torch.inference_mode(), without_mha_fastpath(), FlopCounterMode(display=False) as fc:
        model(x, 0.5, torch.Generator().manual_seed(0))
    assert fc.get_total_flops() == 3 * (masked["embed"] + masked["blocks_linear"] + masked["head"])


def test_the_suite_benchmark_lints_what_make_test_lints(tmp_path):
    """benchmarks/test_suite.py reads its ruff folders from the Makefile, so the two cannot drift apart."""
    bench = _benchmark("test_suite")
    assert bench.lint_paths(ROOT / "Makefile") == ["laeutils", "tests", "benchmarks", "studies"]
    (tmp_path / "Makefile").write_text("test:\n\tpytest\n")
    with pytest.raises(SystemExit, match="no `ruff check` line"):
        bench.lint_paths(tmp_path / "Makefile")


def test_fresh_repro_says_whether_the_clone_generated_the_same_dataset_bytes(tmp_path):
    """benchmarks/fresh_repro.py's `dataset`: another CPU family's maps differ in their last digits; the record
    tells a run that exercised other kernels from one that did not, and says nothing when the checkout has no data."""
    bench = _benchmark("fresh_repro")
    clone, checkout = tmp_path / "clone", tmp_path / "checkout"
    for root, maps in ((clone, b"maps of one CPU"), (checkout, b"maps of another")):
        (root / "data" / "dataset").mkdir(parents=True)
        (root / "data" / "dataset" / "test_maps.npy").write_bytes(maps)
        (root / "data" / "dataset" / "test_ue_xy.npy").write_bytes(b"positions")
    got = bench.dataset_bytes(clone, checkout)
    assert got["same_as_checkout"] == {"test_maps.npy": False, "test_ue_xy.npy": True}
    assert set(got["sha256"]) == {"test_maps.npy", "test_ue_xy.npy"}
    assert bench.dataset_bytes(clone, tmp_path / "none")["same_as_checkout"] is None


def test_fresh_repro_keeps_verifys_whole_table_beside_its_record(tmp_path, monkeypatch):
    """A from-scratch run's `verify` may find mismatches: which metrics, and by how much, are kept in a report
    (the record holds only the last line), so the docs can say what moved."""
    bench = _benchmark("fresh_repro")
    table = "metric  committed  regenerated  tolerance  ok\nplanning.json:a  1  2  ±0.1  FAIL\n1 metrics, 1 mismatched\n"
    monkeypatch.setattr(bench.subprocess, "run", lambda *a, **k: subprocess.CompletedProcess(a, 1, stdout=table))
    report = tmp_path / "benchmarks" / "fresh_repro_scratch_verify.txt"
    assert bench.verify(tmp_path, report) == (1, "1 metrics, 1 mismatched")
    assert report.read_text() == table
    assert bench.verify(tmp_path) == (1, "1 metrics, 1 mismatched")  # no report asked for: none written elsewhere
    assert sorted(p.name for p in tmp_path.rglob("*.txt")) == ["fresh_repro_scratch_verify.txt"]
