"""`dvc plots show` works offline: the page inlines vega, vega-lite and vega-embed (docs/plots_offline.html, set as
plots.html_template in .dvc/config), and every Vega plot of the committed results renders to SVG with them (node)."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.smoke import ROOT

BIN = Path(sys.executable).parent


def test_the_template_inlines_the_three_libraries_and_loads_nothing():
    page = (ROOT / "docs" / "plots_offline.html").read_text()
    assert "{plot_divs}" in page and "{scripts}" not in page, "DVC's CDN scripts go into {scripts}: it must be absent"
    assert all(f"/* {name} " in page for name in ("vega", "vega-lite", "vega-embed"))
    assert "https://cdn" not in page
    assert "html_template = ../docs/plots_offline.html" in (ROOT / ".dvc" / "config").read_text()


@pytest.mark.skipif(shutil.which("node") is None, reason="node is not installed: the SVG rendering is not checked")
def test_every_vega_plot_renders_without_a_network(tmp_path):
    res = subprocess.run([str(BIN / "dvc"), "plots", "show", "-o", str(tmp_path / "plots")], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    page = tmp_path / "plots" / "index.html"
    out = json.loads(subprocess.run(["node", str(ROOT / "tests" / "render_plots.js"), str(page)], capture_output=True,
                                    text=True, timeout=300, check=True).stdout)
    assert out["libraries"] == ["vega", "vega-lite", "vega-embed"] and not out["cdn"]
    assert out["errors"] == []
    assert out["rendered"] >= 7, out  # the seven plots of dvc.yaml's `plots:`; a missing data file is `empty`


def test_a_line_plot_of_several_columns_colours_each_column(tmp_path):
    """The project's `lines` template (.dvc/plots/lines.json): Table II's methods get one colour each (DVC's
    `linear` template coloured by revision only, so all seven lines of one revision looked alike)."""
    res = subprocess.run([str(BIN / "dvc"), "plots", "show", "--json"], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr
    plots = json.loads(res.stdout)["data"]
    table_ii = [p["content"] for name, ps in plots.items() if name.startswith("Table II") for p in ps
                if p.get("type") == "vega"]
    assert table_ii, "the Table II plot is missing"
    spec = table_ii[0]
    assert spec["encoding"]["color"]["field"] == "field" and spec["encoding"]["strokeDash"]["field"] == "rev"
    methods = {d["field"] for d in spec["data"]["values"]}
    assert {"recmae", "kriging", "tps"} <= methods


def test_make_plots_draws_every_declared_plot_to_png_offline(tmp_path, monkeypatch):
    """`make plots` (laeutils.pipeline.dvc_plots): every plot of dvc.yaml has data in the committed results, and vl-convert
    draws them without a browser or a network (two drawn here, the whole set by `make plots`)."""
    from laeutils.pipeline import dvc_plots

    monkeypatch.chdir(ROOT)
    specs = dvc_plots.shown(ROOT)
    declared = [n for n in dvc_plots.declared(ROOT) if not n.endswith(".png")]
    assert set(declared) <= set(specs) and all(specs[n] is not None for n in declared), \
        [n for n in declared if specs.get(n) is None]
    table = next(n for n in declared if n.startswith("Table II"))
    written = dvc_plots.render({table: specs[table], "RecMAE training loss (training split)":
                                specs["RecMAE training loss (training split)"], "a plot without data": None}, tmp_path)
    assert written["a plot without data"] is None
    for name in (table, "RecMAE training loss (training split)"):
        png = written[name].read_bytes()
        assert png.startswith(dvc_plots.PNG_MAGIC) and len(png) > 10_000
    index = (tmp_path / "index.md").read_text()
    assert f"![{table}]({written[table].name})" in index and "- a plot without data: no data" in index


def test_dvc_plots_refuses_a_scale_that_draws_nothing(tmp_path):
    from laeutils.pipeline import dvc_plots

    with pytest.raises(ValueError, match="scale=0 is not allowed: expected a positive factor"):
        dvc_plots.render({}, tmp_path, scale=0)
    assert dvc_plots.slug("Table II, test MSE (dB²) vs ρ") == "table_ii_test_mse_db_vs"
