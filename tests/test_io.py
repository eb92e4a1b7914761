import json
import os

import numpy as np
import pytest

from laeutils.core import io
from laeutils.reporting import files


def test_atomic_write_leaves_no_partial_file(tmp_path):
    target = tmp_path / "out.json"
    io.save_json(target, {"a": 1})
    with pytest.raises(RuntimeError):
        with io.atomic_open(target, "w") as f:
            f.write('{"a": 2, "half')
            raise RuntimeError("crash mid-write")
    assert json.loads(target.read_text()) == {"a": 1}
    assert os.listdir(tmp_path) == ["out.json"]  # no temporary file left behind


def test_sha256_matches_the_published_test_vectors(tmp_path):
    (tmp_path / "abc").write_bytes(b"abc")  # FIPS 180-2, appendix B.1
    assert io.sha256_file(tmp_path / "abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    (tmp_path / "empty").write_bytes(b"")
    assert io.sha256_file(tmp_path / "empty") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
    (tmp_path / "big").write_bytes(b"a" * 1_000_000)  # the million-'a' vector, read in several chunks
    assert io.sha256_file(tmp_path / "big", chunk=4096) == "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0"


def test_npy_round_trip_and_hash(tmp_path):
    a = np.arange(12, dtype=np.float32).reshape(3, 4)
    h = io.save_npy(tmp_path / "a.npy", a)
    b = np.load(tmp_path / "a.npy")
    np.testing.assert_array_equal(b, a)
    assert b.dtype == np.float32 and b.shape == (3, 4)
    a[0, 0] = 99.0  # another array, another hash
    assert io.save_npy(tmp_path / "b.npy", a) != h


def test_table_writers(tmp_path):
    rows = [{"method": "A", "mse_db2": 0.5}, {"method": "B", "mse_db2": 1.25}]
    paths = files.save_table(rows, tmp_path / "t", latex=True)
    assert [p.suffix for p in paths] == [".csv", ".md", ".tex"]
    assert (tmp_path / "t.csv").read_text().splitlines() == ["method,mse_db2", "A,0.5", "B,1.25"]
    assert "| B | 1.250 |" in (tmp_path / "t.md").read_text()


def test_metrics_are_written_at_six_significant_digits(tmp_path):
    """save_metrics rounds every float to 6 significant digits (worked out by hand), leaves ints, bools, strings and
    None alone, and still refuses a NaN; a value that differs in the 8th digit (another CPU's float32 sums) is
    written the same."""
    import numpy as np

    from laeutils.core.io import NonFiniteResultError, save_metrics, significant

    obj = {"madp": 134.37246421530386, "rho_3": [1.5615238831838374, 0.000123456789], "seeds": 3, "ok": True,
           "name": "x", "none": None, "f32": np.float32(0.36531552), "zero": 0.0, "arr": np.array([2.0 / 3.0])}
    got = significant(obj)
    assert got == {"madp": 134.372, "rho_3": [1.56152, 0.000123457], "seeds": 3, "ok": True, "name": "x", "none": None,
                   "f32": 0.365316, "zero": 0.0, "arr": [0.666667]}
    save_metrics(tmp_path / "a.json", {"v": 134.37246421530386})
    save_metrics(tmp_path / "b.json", {"v": 134.37246430000001})
    assert (tmp_path / "a.json").read_text() == (tmp_path / "b.json").read_text()
    with pytest.raises(NonFiniteResultError):
        save_metrics(tmp_path / "c.json", {"v": float("nan")})
