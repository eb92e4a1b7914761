"""`make html` (issue 43 item 2): the executed notebooks as pages that load nothing from the network."""
import re

import nbformat

from laeutils.pipeline import html


def test_pages_render_math_from_the_local_mathjax_and_load_nothing_remote(tmp_path):
    src = tmp_path / "notebooks"
    (src / "07_planner_training").mkdir(parents=True)
    for path in (src / "01_x.ipynb", src / "07_planner_training" / "run-s0.ipynb"):
        nb = nbformat.v4.new_notebook()
        nb.cells = [nbformat.v4.new_markdown_cell("The UAV count $M_d$ and $E_t = \\frac{1}{HW}\\sum (x - y)^2$."),
                    nbformat.v4.new_code_cell("1 + 1", outputs=[nbformat.v4.new_output(
                        "execute_result", data={"text/plain": "2"}, execution_count=1)])]
        nbformat.write(nb, path)
    out = tmp_path / "html"
    pages = html.build(src, out)
    assert sorted(p.relative_to(out).as_posix() for p in pages) == ["01_x.html", "07_planner_training/run-s0.html"]
    assert (out / "mathjax" / "MathJax.js").is_file()
    for page in pages:
        text = page.read_text()
        srcs = re.findall(r'<script[^>]*src="([^"]*)"', text)
        assert not [s for s in srcs if s.startswith(("http:", "https:", "//"))], srcs
        mj = [s for s in srcs if "MathJax.js" in s]
        assert len(mj) == 1 and (page.parent / mj[0].split("?")[0]).resolve() == (out / "mathjax" / "MathJax.js").resolve()
        assert "$M_d$" in text  # the TeX stays for MathJax to typeset
    index = (out / "index.html").read_text()
    assert 'href="01_x.html"' in index and 'href="07_planner_training/run-s0.html"' in index
