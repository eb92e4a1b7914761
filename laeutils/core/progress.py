"""Progress bars that say what they count, wherever the code runs.

    for epoch in bar(range(n), desc="RecMAE epochs"): ...

LAE_PROGRESS selects the kind: `auto` (default: widgets in JupyterLab, text in a terminal), `text`
(plain text on the process's real stderr: under `dvc repro` the papermill kernel's stderr is the
terminal, so the bars show there and stay out of the executed notebooks), or `off`.
"""
from __future__ import annotations

import os
import sys


def bar(iterable=None, *, desc: str, total: int | None = None, disable: bool = False, **kw):
    """A tqdm bar labelled `desc` (what is counted, e.g. "Kriging slots")."""
    mode = os.environ.get("LAE_PROGRESS", "auto")
    if mode not in ("auto", "text", "off"):
        raise ValueError(f"LAE_PROGRESS={mode!r} must be one of 'auto', 'text', 'off'")
    if mode == "text":
        from tqdm.std import tqdm

        kw.setdefault("file", sys.__stderr__)
        kw.setdefault("mininterval", 2.0)
        kw.setdefault("dynamic_ncols", True)
    else:
        from tqdm.auto import tqdm
    return tqdm(iterable, desc=desc, total=total, disable=disable or mode == "off", **kw)
