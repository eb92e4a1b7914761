"""What a notebook shows: result tables and Markdown text as rendered output (a table in JupyterLab, its Markdown
source in a terminal), not a list or dict repr."""
from __future__ import annotations

from laeutils.reporting.text import md_table


def show_markdown(text: str) -> None:
    """Display Markdown `text` (rendered in JupyterLab and in the executed notebook's HTML)."""
    from IPython.display import Markdown, display

    display(Markdown(text))


def show_table(rows: list[dict], cols: dict | None = None, floatfmt: str = ".3f") -> None:
    """Display `rows` as a Markdown table (reporting.text.md_table: every key of the first row, or `cols`)."""
    show_markdown("\n".join(md_table(rows, cols, floatfmt)))
