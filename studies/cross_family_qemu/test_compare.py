"""The comparison's own logic: byte equality and differences worked out by hand, a missing qemu reported by name,
and the probe's operators deterministic (what makes a byte comparison across runs meaningful)."""
import numpy as np

from studies.cross_family_qemu import compare
from studies.cross_family_qemu.probe import ops


def test_compare_says_which_results_have_equal_bytes_and_by_how_much_the_others_differ(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    x = np.array([1.0, 2.0, 3.0, 4.0], np.float32)
    np.save(a / "maps.npy", x), np.save(b / "maps.npy", x)
    np.save(a / "tps.npy", x), np.save(b / "tps.npy", x + np.float32([0, 0, 0.5, 0]))
    out = compare.compare(a, b)
    assert out["maps"] == {"equal_bytes": True, "max_abs_diff_dbm": 0.0, "cells_differing": 0.0}
    assert out["tps"] == {"equal_bytes": False, "max_abs_diff_dbm": 0.5, "cells_differing": 0.25}


def test_without_qemu_its_runs_are_reported_missing_never_dropped(monkeypatch):
    monkeypatch.setattr(compare.shutil, "which", lambda name: None)
    runs = compare.runs()
    assert runs["qemu_epyc_rome"][0] is None and runs["qemu_haswell"][0] is None
    assert runs["isa_limits"][1]["ATEN_CPU_CAPABILITY"] == "avx2" and compare.qemu_version() is None


def test_the_probe_operators_give_the_same_bytes_twice_in_one_process():
    first, second = ops(), ops()
    assert sorted(first) == ["bmm", "conv2d", "exp", "gelu", "layernorm", "matmul", "sdpa", "softmax"]
    for name in first:
        assert first[name].numpy().tobytes() == second[name].numpy().tobytes(), name
