"""Result files that change only when their result does (laeutils.core.settled, io.write_settled; issue 43 item 7)."""
import io as _io
import subprocess

import numpy as np
import pytest
from PIL import Image

from laeutils.core import io, settled


@pytest.mark.parametrize("x, y, same", [
    ("2.4452", "2.4451", True),            # a rounding flip: one unit of the last printed digit
    ("2.4452", "2.4462", False),           # 4e-4 relative, ten units: a change
    ("0.000984999", "0.000984976", True),  # 2.3e-5 relative < 1e-4
    ("134.37", "134.38", True),
    ("134.37", "134.47", False),
    ("120", "121", False),                 # integers are counts: exact
    ("9.8e-04", "9.7e-04", True),          # one unit of 1e-5
    ("2.87e-12", "2.66e-12", True),        # under ABS (1e-9): noise around zero
    ("1.5", "-1.5", False),
])
def test_close_allows_float_rounding_only(x, y, same):
    assert settled.close(x, y) is same
    assert settled.close(y, x) is same


def test_unit_of_the_last_printed_digit():
    assert settled._unit("2.4452") == pytest.approx(1e-4)
    assert settled._unit("9.8e-04") == pytest.approx(1e-5)
    assert settled._unit("3e2") == pytest.approx(100)
    assert settled._unit("42") is None


def test_same_text_needs_the_same_words_and_as_many_numbers():
    row = "| RecMAE | 10 % | 2.4452 dB² |"
    assert settled.same_text(row, "| RecMAE | 10 % | 2.4451 dB² |")
    assert not settled.same_text(row, "| RecMAE | 11 % | 2.4452 dB² |")   # an integer moved
    assert not settled.same_text(row, "| Kriging | 10 % | 2.4452 dB² |")  # the words moved
    assert not settled.same_text(row, "| RecMAE | 10 % | 2.4452 2.1 dB² |")


def test_same_json_floats_within_rel_ints_and_keys_exact():
    a = {"rho_10": {"mse_db2": 2.4452, "seeds": 3, "ok": True, "note": "MADP 134.37 ± 3.76"}}
    assert settled.same_json(a, {"rho_10": {"mse_db2": 2.44521, "seeds": 3, "ok": True, "note": "MADP 134.37 ± 3.77"}})
    assert not settled.same_json(a, {"rho_10": {"mse_db2": 2.4462, "seeds": 3, "ok": True, "note": a["rho_10"]["note"]}})
    assert not settled.same_json(a, {"rho_10": {**a["rho_10"], "seeds": 4}})
    assert not settled.same_json(a, {"rho_10": {**a["rho_10"], "ok": 1}})
    assert not settled.same_json(a, {"rho_5": a["rho_10"]})


def _png(pixels: np.ndarray) -> bytes:
    buf = _io.BytesIO()
    Image.fromarray(pixels.astype(np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def test_same_image_within_pixel_levels():
    img = np.random.default_rng(0).integers(40, 200, size=(20, 30, 3))
    assert settled.same_image(_png(img), _png(img + settled.PIXEL))
    assert not settled.same_image(_png(img), _png(img + settled.PIXEL + 1))
    assert not settled.same_image(_png(img), _png(img[:, :29]))


def test_a_notebook_image_split_into_lines_is_compared_as_one_image():
    import base64

    img = np.random.default_rng(1).integers(40, 200, size=(20, 30, 3))
    lines = lambda pixels: [chunk + "\n" for chunk in _wrap(base64.b64encode(_png(pixels)).decode(), 76)]  # noqa: E731
    assert settled.same_json({"image/png": lines(img)}, {"image/png": lines(img + 2)})
    assert not settled.same_json({"image/png": lines(img)}, {"image/png": lines(img + 40)})


def _wrap(text: str, width: int) -> list[str]:
    return [text[i:i + width] for i in range(0, len(text), width)]


def test_same_by_suffix_and_undecodable_files():
    assert settled.same(b'{"a": 1.00001}', b'{"a": 1.0}', ".json")
    assert settled.same(b"x,1.2345\n", b"x,1.2346\n", ".csv")
    assert not settled.same(b"x,1.2345\n", b"x,1.2346\n", ".bin")   # an unknown kind: bytes, exactly
    assert not settled.same(b"{not json", b"{not json either", ".json")
    assert not settled.same(b"\xff\xfe", b"\xff\xfd", ".png")


def test_write_settled_keeps_a_file_with_the_same_result(tmp_path, monkeypatch):
    f = tmp_path / "table.csv"
    assert io.write_settled(f, "rho,mse_db2\n0.1,2.4452\n")
    assert not io.write_settled(f, "rho,mse_db2\n0.1,2.4451\n")          # float rounding: kept
    assert f.read_text() == "rho,mse_db2\n0.1,2.4452\n"
    assert io.write_settled(f, "rho,mse_db2\n0.1,2.4461\n")              # a change: written
    assert f.read_text().endswith("2.4461\n")
    monkeypatch.setenv("LAE_SETTLE", "0")
    assert io.write_settled(f, "rho,mse_db2\n0.1,2.4460\n")              # LAE_SETTLE=0: as computed
    assert f.read_text().endswith("2.4460\n")


def test_write_settled_keep_decides(tmp_path):
    f = tmp_path / "figure.pdf"
    f.write_bytes(b"old drawing")
    assert not io.write_settled(f, b"new drawing", keep=True) and f.read_bytes() == b"old drawing"
    assert io.write_settled(f, b"new drawing", keep=False) and f.read_bytes() == b"new drawing"


def test_write_settled_restores_the_committed_copy(tmp_path):
    """DVC deletes a stage's outputs before it runs it: the committed copy is the one compared then."""
    git = ["git", "-C", str(tmp_path), "-c", "user.email=t@t", "-c", "user.name=t"]
    subprocess.run([*git, "init", "-q"], check=True)
    f = tmp_path / "metrics.json"
    f.write_text('{"mse_db2": 2.4452}\n')
    subprocess.run([*git, "add", "metrics.json"], check=True)
    subprocess.run([*git, "commit", "-qm", "results"], check=True)
    f.unlink()
    assert not io.write_settled(f, '{"mse_db2": 2.44519}\n')
    assert f.read_text() == '{"mse_db2": 2.4452}\n'
    f.unlink()
    assert io.write_settled(f, '{"mse_db2": 2.5}\n') and f.read_text() == '{"mse_db2": 2.5}\n'


def test_save_metrics_refuses_nan_and_keeps_rounding(tmp_path):
    f = tmp_path / "m.json"
    io.save_metrics(f, {"mse_db2": 2.44520001})
    before = f.read_bytes()
    io.save_metrics(f, {"mse_db2": 2.44521})
    assert f.read_bytes() == before and io.load_json(f) == {"mse_db2": 2.4452}
    with pytest.raises(io.NonFiniteResultError, match="m.json"):
        io.save_metrics(f, {"mse_db2": float("nan")})


def test_a_figure_pdf_follows_its_png(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from laeutils.reporting.files import save_figure

    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1])
    save_figure(fig, tmp_path / "f", pdf=True)
    (tmp_path / "f.pdf").write_bytes(b"%PDF committed drawing")
    save_figure(fig, tmp_path / "f", pdf=True)                    # the same pixels: the PDF stays
    assert (tmp_path / "f.pdf").read_bytes() == b"%PDF committed drawing"
    ax.plot([0, 1], [1, 0])
    save_figure(fig, tmp_path / "f", pdf=True)                    # a new line: both written
    assert (tmp_path / "f.pdf").read_bytes().startswith(b"%PDF-")
    plt.close(fig)


def test_an_executed_notebook_that_shows_the_same_outputs_is_kept(tmp_path):
    """laeutils.pipeline.notebook.clean: papermill's copy, stripped of its timings, replaces OUT only when its
    outputs moved beyond float rounding."""
    import json

    from laeutils.pipeline.notebook import clean

    def executed(mse: str, **papermill) -> dict:
        out = {"output_type": "stream", "name": "stdout", "text": [f"RecMAE at ρ 10 %: {mse} dB²\n"]}
        cell = {"cell_type": "code", "execution_count": 1, "id": "c1", "metadata": {}, "outputs": [out],
                "source": ["print(mse)"]}
        return {"cells": [cell], "metadata": {"papermill": {"output_path": "x", **papermill}}, "nbformat": 4,
                "nbformat_minor": 5}

    out, running = tmp_path / "03.ipynb", tmp_path / ".03.running.ipynb"
    running.write_text(json.dumps(executed("2.4452", start_time="t0", duration=3.0)))
    assert clean(running, out)
    first = out.read_bytes()
    running.write_text(json.dumps(executed("2.4451", start_time="t1", duration=4.0)))
    assert not clean(running, out) and out.read_bytes() == first        # float rounding: kept
    running.write_text(json.dumps(executed("2.5100", start_time="t2", duration=4.0)))
    assert clean(running, out) and b"2.5100" in out.read_bytes()          # a change: written
    assert json.loads(out.read_text())["metadata"]["papermill"] == {"output_path": str(out)}
