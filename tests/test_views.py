"""Terminal views fit 120 columns (issue 43 item 3): `make help`, `make status`'s parts."""
import subprocess
from pathlib import Path

from laeutils import status
from laeutils.reporting.summary import compact

ROOT = Path(__file__).parent.parent


def test_make_help_fits_120_columns():
    out = subprocess.run(["make", "-s", "help"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    lines = out.expandtabs().splitlines()
    assert len(lines) >= 10 and max(map(len, lines)) <= 120, max(lines, key=len)


def test_make_status_is_at_most_40_lines_of_120_columns():
    every = {f"train_planner@run-{i}": ["code", "outputs missing"] for i in range(23)}
    every |= {s: ["params", "notebook"] for s in ("recmae", "baselines", "planning", "ablations", *status.STUDIES)}
    shown = status.render(status.classify({s: [{"changed deps": {"laeutils/io.py": "modified"}}] for s in every}))
    view = shown + "\n\n" + compact(ROOT / "results")
    lines = view.splitlines()
    assert len(lines) <= 40 and max(map(len, lines)) <= 120, (len(lines), max(lines, key=len))
    assert "train_planner@… ×23" in shown and "make studies" in shown and "| MADP |" in view
