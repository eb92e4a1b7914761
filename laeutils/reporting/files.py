"""The results' tables and figures as files: rows as CSV and Markdown (and LaTeX), a matplotlib figure as PNG (and
PDF) without time stamps, each written atomically unless it holds the result already there within float rounding
(laeutils.core.io.write_settled) and shown by the path relative to the project
root. A table whose rows hold NaN or ±inf is refused, naming the row and the column."""
from __future__ import annotations

import csv
import io as _io
from pathlib import Path

from laeutils.core.io import NonFiniteResultError, check_finite, write_settled
from laeutils.core.paths import rel
from laeutils.reporting.text import cell, md_table


def _shown(path: Path) -> Path:
    """`path` relative to the project root when inside it, so what a notebook displays has no machine path."""
    return Path(rel(path))


class Written(list):
    """The files a save_* call wrote (paths relative to the project root). A notebook cell ending in the call shows
    one line, `wrote results/figures/x.png, results/figures/x.pdf`, not a list of PosixPath reprs."""

    def __str__(self) -> str:
        return "wrote " + ", ".join(map(str, self))

    def _repr_pretty_(self, printer, cycle) -> None:
        printer.text(str(self))


def save_figure(fig, path: str | Path, pdf: bool = False) -> list[Path]:
    """Save a matplotlib figure as PNG (and PDF) atomically, without time stamps; return the paths
    (relative to the project root when inside it). A PNG within float rounding of the one there is kept
    (laeutils.core.io.write_settled), and the PDF with it: one figure, judged on its pixels."""
    path = Path(path).with_suffix(".png")
    kept = None
    for suffix, meta in ((".png", {"Software": None}), (".pdf", {"CreationDate": None, "Producer": None}))[: 2 if pdf else 1]:
        buf = _io.BytesIO()
        fig.savefig(buf, format=suffix[1:], dpi=120, bbox_inches="tight", metadata=meta)
        written = write_settled(path.with_suffix(suffix), buf.getvalue(), keep=kept)
        kept = not written
    return Written(_shown(path.with_suffix(s)) for s in (".png", ".pdf")[: 2 if pdf else 1])


def save_table(df_rows: list[dict], path_stem: str | Path, floatfmt: str = ".3f", latex: bool = False,
               allow_nonfinite: bool = False) -> list[Path]:
    """Write rows (list of dicts with the same keys) as CSV and Markdown (and LaTeX) atomically.

    A NaN or ±inf in a row raises NonFiniteResultError (naming row and column) unless allow_nonfinite,
    so a notebook whose result is not finite fails instead of writing it."""
    stem = Path(path_stem)
    if not allow_nonfinite:
        try:
            check_finite(df_rows)
        except NonFiniteResultError as e:
            raise NonFiniteResultError(f"refusing to write {stem.name}: {e}") from None
    cols = list(df_rows[0].keys()) if df_rows else []
    for i, r in enumerate(df_rows):  # every row checked before anything is written: no .csv without its .md
        if set(r) != set(cols):
            raise ValueError(f"refusing to write {stem.name}: row {i} lacks {sorted(set(cols) - set(r))} and has "
                             f"{sorted(set(r) - set(cols))} beyond row 0's columns {cols} (every row needs the same)")
    buf = _io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    w.writerows(df_rows)
    write_settled(stem.with_suffix(".csv"), buf.getvalue())  # kept when it holds the same result (float rounding)
    write_settled(stem.with_suffix(".md"), "\n".join(md_table(df_rows, floatfmt=floatfmt)) + "\n")
    out = [_shown(stem.with_suffix(".csv")), _shown(stem.with_suffix(".md"))]
    if latex:
        tex = ["\\begin{tabular}{" + "l" * len(cols) + "}", "\\hline", " & ".join(cols) + " \\\\", "\\hline"]
        tex += [" & ".join(cell(r[c], floatfmt) for c in cols) + " \\\\" for r in df_rows]
        tex += ["\\hline", "\\end{tabular}"]
        write_settled(stem.with_suffix(".tex"), "\n".join(tex) + "\n")
        out.append(_shown(stem.with_suffix(".tex")))
    return Written(out)
