"""The benchmarks record the machine with every timing (issue 42 item 5; issue 45: CPU flags with each timing)."""
import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).parent.parent


def _harness():
    spec = importlib.util.spec_from_file_location("harness", ROOT / "benchmarks" / "harness.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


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
