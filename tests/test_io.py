import json
import os

import numpy as np
import pytest

from laeutils import io


def test_atomic_write_leaves_no_partial_file(tmp_path):
    target = tmp_path / "out.json"
    io.save_json(target, {"a": 1})
    with pytest.raises(RuntimeError):
        with io.atomic_open(target, "w") as f:
            f.write('{"a": 2, "half')
            raise RuntimeError("crash mid-write")
    assert json.loads(target.read_text()) == {"a": 1}
    assert os.listdir(tmp_path) == ["out.json"]  # no temporary file left behind


def test_npy_round_trip_and_hash(tmp_path):
    a = np.arange(12, dtype=np.float32).reshape(3, 4)
    h = io.save_npy(tmp_path / "a.npy", a)
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), a)
    assert h == io.sha256_file(tmp_path / "a.npy") and len(h) == 64


def test_table_writers(tmp_path):
    rows = [{"method": "A", "mse_db2": 0.5}, {"method": "B", "mse_db2": 1.25}]
    paths = io.save_table(rows, tmp_path / "t", latex=True)
    assert [p.suffix for p in paths] == [".csv", ".md", ".tex"]
    assert (tmp_path / "t.csv").read_text().splitlines() == ["method,mse_db2", "A,0.5", "B,1.25"]
    assert "| B | 1.250 |" in (tmp_path / "t.md").read_text()
