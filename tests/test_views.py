"""Terminal views fit 120 columns (issue 43 item 3): `make help`, `make status`'s parts."""
import json
import subprocess
from pathlib import Path

from laeutils.pipeline import status
from laeutils.reporting.summary import compact

ROOT = Path(__file__).parent.parent


def test_make_help_fits_120_columns():
    out = subprocess.run(["make", "-s", "help"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    lines = out.expandtabs().splitlines()
    assert len(lines) >= 10 and max(map(len, lines)) <= 120, max(lines, key=len)


def test_make_status_is_at_most_40_lines_of_120_columns():
    every = {f"train_planner@run-{i}": ["code", "outputs missing"] for i in range(23)}
    every |= {s: ["params", "notebook"] for s in ("recmae", "baselines", "planning", "ablations", *status.STUDIES)}
    shown = status.render(status.classify({s: [{"changed deps": {"laeutils/core/io.py": "modified"}}] for s in every}))
    view = shown + "\n\n" + compact(ROOT / "results")
    lines = view.splitlines()
    assert len(lines) <= 40 and max(map(len, lines)) <= 120, (len(lines), max(lines, key=len))
    assert "train_planner@… ×23" in shown and "make studies" in shown and "| MADP |" in view


def test_the_metrics_view_is_one_metric_per_line_in_reading_order():
    """`make metrics`: dvc metrics show on its side, ρ 10 / 5 / 3 % in that order, numbers by value; with a revision,
    the old value and the change (worked out by hand)."""
    now = {"table_II": {"recmae": {"rho_3": 1.5, "rho_10": 0.8, "rho_5": 1.0}}, "fig_ex2_2": {"16": 150.0, "4": 5.0}}
    was = {"table_II": {"recmae": {"rho_3": 1.5, "rho_10": 0.9, "rho_5": 1.0}}}
    lines = status.metrics_view(now).splitlines()
    assert [ln.split()[0] for ln in lines[1:]] == ["fig_ex2_2.4", "fig_ex2_2.16", "table_II.recmae.rho_10",
                                                   "table_II.recmae.rho_5", "table_II.recmae.rho_3"]
    diff = {ln.split()[0]: ln.split()[1:] for ln in status.metrics_view(now, was).splitlines()[1:]}
    assert diff["table_II.recmae.rho_10"] == ["0.8", "0.9", "-0.1"] and diff["table_II.recmae.rho_3"][-1] == "0"
    assert diff["fig_ex2_2.4"] == ["5", "—", "—"]  # not there at that revision
    real = status.metrics_view(json.loads((ROOT / "results" / "headline.json").read_text()))
    assert 20 <= len(real.splitlines()) <= 60 and max(map(len, real.splitlines())) <= 120
